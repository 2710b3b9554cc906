"""Figures of planning results: 3D plots of obstacles, RRT trees and trajectories.

Everything is drawn off-screen with matplotlib's Agg canvas (no pyplot, no global
backend switch), and matplotlib is imported only when a function is called, so
importing this module stays cheap. No other module of the package imports it.

* :func:`plot_plan` -- one run, after the paper's Figure 4: the RRT tree, its
  backtracked and shortcut paths, the waypoints and the flown trajectory;
* :func:`plot_compare` -- several planners on one figure, after the paper's Figure 5;
* :func:`plot_fleet` -- a fleet run (:func:`apfplan.fleet.swarm.simulate`): one colour per
  UAV, moving obstacles' tracks and final positions, collisions;
* :func:`animate_fleet` -- the same run as an animated GIF;
* :func:`draw_obstacles` -- translucent obstacle surfaces on an existing 3D axes.

All coordinates are metres.
"""

from __future__ import annotations

import itertools
import math
import os
import pathlib
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from apfplan.core.geometry import Box, Cylinder, FloatArray, Obstacle, Sphere
from apfplan.core.result import PlanResult, RRTResult, Status
from apfplan.scenario.types import Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from apfplan.fleet.swarm import FleetResult

__all__ = ["animate_fleet", "draw_obstacles", "plot_compare", "plot_fleet", "plot_plan"]

#: colour of every obstacle surface
OBSTACLE_COLOR = "0.5"
#: line style of each known planner (others are drawn solid), after the paper's Figure 5
PLANNER_STYLES: dict[str, str] = {
    "traditional": ":", "guided": "--", "paper": "-", "traditional-heading": "-.",
    "improved": "-",
}  # fmt: skip
#: colour of each known planner (and ``compare``'s other runs); others take the next
#: colour of ``_EXTRA_COLORS``
PLANNER_COLORS: dict[str, str] = {
    "traditional": "tab:orange",
    "guided": "tab:blue",
    "paper": "tab:green",
    "traditional-heading": "tab:red",
    "improved": "tab:purple",
}
_EXTRA_COLORS = ("tab:brown", "tab:cyan", "tab:olive", "tab:pink", "black")
#: drawing order when lines overlap: dotted over dashed over solid
_STYLE_ZORDER = {":": 5.0, "--": 4.5, "-.": 4.2, "-": 4.0}
#: colour of the moving obstacles (final positions, animation markers)
MOVING_COLOR = "0.15"
#: colour of the moving obstacles' tracks
TRACK_COLOR = "0.45"
_DPI = 120
_FIGSIZE = (7.5, 6.5)
#: size of the animation, inches (about 350 x 280 pixels at the default 70 dpi)
_ANIM_FIGSIZE = (5.0, 4.0)
#: per-UAV legend entries up to this many UAVs, one entry for all beyond
_LEGEND_UAVS = 8


# --------------------------------------------------------------------------- obstacles


def draw_obstacles(
    ax: Any, obstacles: Iterable[Obstacle], alpha: float = 0.25, color: str = OBSTACLE_COLOR
) -> None:
    """Draw obstacles as translucent surfaces on a 3D axes.

    Spheres are drawn as meshed surfaces, boxes as six faces and vertical cylinders as
    their side surface plus both caps. Obstacles of another kind are drawn from their
    packed shape record (a sphere, cylinder or box of the same extent).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        Target axes, coordinates in m.
    obstacles : iterable of Obstacle
        Obstacles to draw (lengths in m).
    alpha : float, default 0.25
        Opacity of the surfaces, 0 (invisible) to 1 (opaque).
    color : str, default ``OBSTACLE_COLOR``
        Matplotlib colour of every surface.
    """
    for obs in obstacles:
        if isinstance(obs, Sphere):
            _draw_sphere(ax, np.array(obs.center), obs.radius, alpha, color)
        elif isinstance(obs, Box):
            _draw_box(ax, np.array(obs.min), np.array(obs.max), alpha, color)
        elif isinstance(obs, Cylinder):
            _draw_cylinder(ax, obs.center, obs.radius, (obs.z_min, obs.z_max), alpha, color)
        else:
            _draw_shape_record(ax, obs, alpha, color)


def _draw_sphere(ax: Any, center: FloatArray, radius: float, alpha: float, color: str) -> None:
    u, v = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 25), np.linspace(0.0, np.pi, 13))
    x = center[0] + radius * np.cos(u) * np.sin(v)
    y = center[1] + radius * np.sin(u) * np.sin(v)
    z = center[2] + radius * np.cos(v)
    ax.plot_surface(x, y, z, color=color, alpha=alpha, linewidth=0.0, shade=True)


def _draw_box(ax: Any, lo: FloatArray, hi: FloatArray, alpha: float, color: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    c = np.array([[hi[i] if (k >> i) & 1 else lo[i] for i in range(3)] for k in range(8)])
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    poly = Poly3DCollection(
        [c[f] for f in faces], facecolors=color, edgecolors=color, linewidths=0.5, alpha=alpha
    )
    ax.add_collection3d(poly)


def _draw_cylinder(
    ax: Any,
    center: tuple[float, float],
    radius: float,
    z_range: tuple[float, float],
    alpha: float,
    color: str,
) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    theta = np.linspace(0.0, 2.0 * np.pi, 33)
    cx, cy = center[0] + radius * np.cos(theta), center[1] + radius * np.sin(theta)
    t, z = np.meshgrid(theta, np.asarray(z_range, dtype=np.float64))
    x, y = center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)
    ax.plot_surface(x, y, z, color=color, alpha=alpha, linewidth=0.0, shade=True)
    caps = [np.column_stack([cx, cy, np.full_like(cx, zc)]) for zc in z_range]
    ax.add_collection3d(Poly3DCollection(caps, facecolors=color, edgecolors="none", alpha=alpha))


def _draw_shape_record(ax: Any, obs: Obstacle, alpha: float, color: str) -> None:
    """Fallback for foreign obstacle kinds: draw the packed record's solid."""
    s = obs.shapes()
    center, half, rounding = s.center[0], s.half[0], float(s.rounding[0])
    if bool(s.radial[0]):
        z = (center[2] - half[2], center[2] + half[2])
        _draw_cylinder(ax, (center[0], center[1]), half[0] + rounding, z, alpha, color)
    elif not np.any(half > 0.0):
        _draw_sphere(ax, center, rounding, alpha, color)
    else:
        _draw_box(ax, center - half - rounding, center + half + rounding, alpha, color)


# --------------------------------------------------------------------------- figures


def plot_plan(result: PlanResult, scenario: Scenario, path: str | os.PathLike[str]) -> pathlib.Path:
    """Plot one planning run in 3D and save it as a PNG.

    In the manner of the paper's Figure 4: obstacles, the RRT tree (faint), its
    backtracked raw path and shortcut path, the waypoints, plus the flown trajectory,
    start and goal. Runs without a pre-plan (``result.rrt is None``) show the
    trajectory only.

    Parameters
    ----------
    result : PlanResult
        The run to plot (positions in m).
    scenario : Scenario
        Its scenario: bounds, start, goal and obstacles (m).
    path : str or os.PathLike
        Output PNG file; missing parent folders are created.

    Returns
    -------
    pathlib.Path
        The written file (PNG, 120 dpi).
    """
    fig, ax = _new_axes(scenario)
    draw_obstacles(ax, scenario.obstacles)
    if result.rrt is not None:
        _draw_rrt(ax, result.rrt)
    _polyline(ax, result.positions, color="tab:blue", lw=2.0, label="trajectory", zorder=4)
    _draw_start_goal(ax, scenario)
    m = result.metrics
    ax.set_title(
        f"{scenario.name}: {result.planner} ({result.status})\n"
        f"length {m.length:.2f} m, planning time {1e3 * m.planning_time:.1f} ms",
        fontsize=10,
    )
    _legend(ax, scenario)
    return _save(fig, path)


def plot_compare(
    results: Mapping[str, PlanResult], scenario: Scenario, path: str | os.PathLike[str]
) -> pathlib.Path:
    """Plot the trajectories of several planners on one 3D figure and save it as a PNG.

    In the manner of the paper's Figure 5: traditional APF dotted, RRT-guided APF
    dashed, improved APF solid (any other planner solid), one colour per planner. Runs
    that did not reach the goal have their last position marked with a cross.

    Parameters
    ----------
    results : mapping of str to PlanResult
        Runs keyed by planner name (positions in m), drawn in mapping order.
    scenario : Scenario
        The shared scenario: bounds, start, goal and obstacles (m).
    path : str or os.PathLike
        Output PNG file; missing parent folders are created.

    Returns
    -------
    pathlib.Path
        The written file (PNG, 120 dpi).
    """
    fig, ax = _new_axes(scenario)
    draw_obstacles(ax, scenario.obstacles)
    extra = itertools.cycle(_EXTRA_COLORS)
    for name, res in results.items():
        color = PLANNER_COLORS.get(name) or next(extra)
        p = res.positions
        label = f"{name} ({res.status}, {res.metrics.length:.1f} m)"
        style = PLANNER_STYLES.get(name, "-")
        z = _STYLE_ZORDER.get(style, 4.0)
        ax.plot(*p.T, linestyle=style, color=color, lw=2.2, label=label, zorder=z)
        if res.status is not Status.REACHED and len(p):
            ax.plot(*p[-1], marker="x", color=color, ms=8, mew=2.0, ls="none", zorder=6)
    _draw_start_goal(ax, scenario)
    ax.set_title(f"{scenario.name}: planner comparison", fontsize=10)
    _legend(ax, scenario)
    return _save(fig, path)


def slice_axes(scenario: Scenario) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Origin and unit axes (e1, e2) of the plane through start and goal used for field slices.

    ``e1`` runs from start to goal; ``e2`` is the direction in that plane closest to
    vertical (the horizontal normal-ish ``e_x`` when the line itself is vertical).
    """
    s, g = scenario.start_array, scenario.goal_array
    e1 = (g - s) / max(float(np.linalg.norm(g - s)), 1e-12)
    up = np.array([0.0, 0.0, 1.0]) if abs(e1[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    e2 = up - (up @ e1) * e1
    return s, e1, e2 / float(np.linalg.norm(e2))


def plot_field_slice(
    scenario: Scenario,
    path: str | os.PathLike[str],
    params: Any = None,
    trajectories: Mapping[str, FloatArray] | None = None,
    resolution: int = 160,
) -> pathlib.Path:
    """Traditional potential on the plane through start and goal: heat map and force arrows.

    This is what shows why traditional APF stalls: the goal's bowl, the obstacle on the
    start-goal line, and the point in front of it where the arrows meet head-on.
    Trajectories (N, 3) are drawn projected onto the plane. The potential uses the
    scenario's resolved planner parameters (``params``:
    :class:`~apfplan.core.params.ResolvedParams`; None: the scenario's own, for the
    traditional planner).

    Parameters
    ----------
    scenario : the scenario (m).
    path : output PNG file.
    params : resolved planner parameters, or None.
    trajectories : name -> positions (N, 3) to overlay, m.
    resolution : grid cells along the longer side.

    Returns
    -------
    pathlib.Path
        The written file (PNG, 120 dpi).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    from apfplan.core.fields import traditional_field
    from apfplan.core.geometry import signed_distance_and_gradient

    world = scenario.world
    if params is None:
        from apfplan.planning.planners import PLANNERS

        params = PLANNERS["traditional"].resolve(scenario.planner_params(), world)
    o, e1, e2 = slice_axes(scenario)
    length = float(np.linalg.norm(scenario.goal_array - o))
    diag = float(np.linalg.norm(world.bounds.hi - world.bounds.lo))
    a = np.linspace(-0.15 * length, 1.15 * length, resolution)
    b = np.linspace(-0.5 * diag, 0.5 * diag, resolution)
    aa, bb = np.meshgrid(a, b)
    pts = o + aa.reshape(-1, 1) * e1 + bb.reshape(-1, 1) * e2
    inside = world.bounds.contains(pts)
    field = params.field
    rho0 = field.rho0
    if len(world.shapes):
        sd, normals = signed_distance_and_gradient(pts, world.shapes)
        sd = sd - world.clearance
        blocked = np.min(sd, axis=1) <= 0
    else:
        sd, normals = np.full((len(pts), 0), np.inf), np.zeros((len(pts), 0, 3))
        blocked = np.zeros(len(pts), dtype=bool)
    u, f = traditional_field(
        pts, scenario.goal_array, sd, normals, field.k_att, field.k_rep, rho0,
        field.force_floor * rho0,
    )  # fmt: skip
    u = np.where(inside & ~blocked, u, np.nan).reshape(aa.shape)
    fig = Figure(figsize=(8.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    finite = u[np.isfinite(u)]
    vmin = max(float(finite.min()), 1e-3) if finite.size else 1e-3
    vmax = max(float(finite.max()) if finite.size else 1.0, vmin * 10)
    mesh = ax.pcolormesh(aa, bb, u, shading="auto", cmap="viridis", norm=LogNorm(vmin, vmax))
    fig.colorbar(mesh, ax=ax, label="traditional potential U_att + sum U_rep")
    obstacle = np.where(blocked & inside, 1.0, np.nan).reshape(aa.shape)
    ax.contourf(aa, bb, obstacle, levels=[0.5, 1.5], colors=[OBSTACLE_COLOR], alpha=0.9)
    step = max(1, resolution // 24)
    fa = (f @ e1).reshape(aa.shape)[::step, ::step]
    fb = (f @ e2).reshape(aa.shape)[::step, ::step]
    norm = np.hypot(fa, fb)
    keep = (inside & ~blocked).reshape(aa.shape)[::step, ::step] & (norm > 0)
    fa, fb = (
        np.where(keep, fa / np.where(norm > 0, norm, 1), np.nan),
        np.where(keep, fb / np.where(norm > 0, norm, 1), np.nan),
    )
    ax.quiver(aa[::step, ::step], bb[::step, ::step], fa, fb, color="white", width=0.002,
              scale=40, alpha=0.85)  # fmt: skip
    for name, traj in (trajectories or {}).items():
        rel = np.asarray(traj) - o
        ax.plot(rel @ e1, rel @ e2, PLANNER_STYLES.get(name, "-"), lw=2,
                color=PLANNER_COLORS.get(name, "white"), label=name)  # fmt: skip
    ax.plot(0, 0, "o", color="green", ms=8, mec="black", label="start")
    ax.plot(length, 0, "*", color="red", ms=14, mec="black", label="goal")
    ax.set_xlabel("along start -> goal (m)")
    ax.set_ylabel("across, in the vertical plane (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{scenario.name}: traditional field on the start-goal plane", fontsize=10)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.8)
    return _save(fig, path)


# --------------------------------------------------------------------------- fleets


def plot_fleet(
    result: FleetResult, scenario: Scenario, path: str | os.PathLike[str]
) -> pathlib.Path:
    """Plot a fleet run in 3D and save it as a PNG.

    Static obstacles translucent; one colour per UAV, its trajectory with start (circle)
    and goal (star); the moving obstacles' tracks as thin grey lines and their final
    positions as translucent solids (spheres, or boxes for box obstacles). UAVs that
    collided are marked with a red cross at their last position, UAVs that stopped
    short otherwise (stuck, timeout, out of bounds, no pre-plan) with a hollow square.
    The title gives the number that reached their goal and the minimum separation.

    Parameters
    ----------
    result : FleetResult
        The run to plot (positions in m).
    scenario : Scenario
        Its scenario: bounds, obstacles and moving obstacles (m).
    path : str or os.PathLike
        Output PNG file; missing parent folders are created.

    Returns
    -------
    pathlib.Path
        The written file (PNG, 120 dpi).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def key(marker: str, label: str, **style: Any) -> Line2D:
        return Line2D([], [], ls="none", marker=marker, label=label, **style)

    fig, ax = _new_axes(scenario)
    draw_obstacles(ax, scenario.obstacles)
    pos, obs = result.positions, result.obstacle_positions
    n, n_moving = pos.shape[1], obs.shape[1]
    colors = _uav_colors(n)
    handles: list[Any] = []
    # moving obstacles: tracks, then their solids at the final instant
    for j in range(n_moving):
        ax.plot(*obs[:, j].T, color=TRACK_COLOR, lw=0.7, alpha=0.8, zorder=2)
        _draw_moving(ax, scenario, j, obs[-1, j], float(result.obstacle_radius[j]))
    # trajectories, starts and goals
    lw = 1.8 if n <= 10 else 1.0
    for i in range(n):
        label = f"UAV {i} ({result.statuses[i]})" if n <= _LEGEND_UAVS else None
        ax.plot(*pos[:, i].T, color=colors[i], lw=lw, label=label, zorder=4)
    if n > _LEGEND_UAVS:
        handles.append(Line2D([], [], color="0.2", lw=lw, label=f"{n} UAV trajectories"))
    ms = 7.0 if n <= 20 else 4.0
    marks = {"c": colors, "edgecolors": "black", "linewidths": 0.6, "depthshade": False}
    ax.scatter(*pos[0].T, marker="o", s=ms**2, zorder=6, **marks)
    goals = np.array([u.goal for u in scenario.fleet], dtype=np.float64).reshape(-1, 3)
    if len(goals) == n:
        ax.scatter(*goals.T, marker="*", s=(1.7 * ms) ** 2, zorder=6, **marks)
    handles.append(key("o", "start", color="white", mec="black"))
    handles.append(key("*", "goal", color="white", mec="black", ms=10))
    # outcomes
    collided = [i for i, s in enumerate(result.statuses) if s is Status.COLLIDED]
    short = [i for i, s in enumerate(result.statuses) if s not in (Status.COLLIDED, Status.REACHED)]
    if collided:
        ax.scatter(
            *pos[-1, collided].T,
            marker="x",
            c="red",
            s=90,
            linewidths=2.2,
            depthshade=False,
            zorder=7,
        )
        handles.append(key("x", f"collision ({len(collided)})", color="red", mew=2.2))
    if short:
        edge = [colors[i] for i in short]
        ax.scatter(
            *pos[-1, short].T,
            marker="s",
            facecolors="none",
            edgecolors=edge,
            s=60,
            linewidths=1.5,
            depthshade=False,
            zorder=7,
        )
        handles.append(key("s", f"stopped short ({len(short)})", mfc="none", mec="0.2", mew=1.5))
    if scenario.obstacles:
        handles.append(Patch(facecolor=OBSTACLE_COLOR, alpha=0.4, label="obstacles"))
    if n_moving:
        handles.append(
            Patch(facecolor=MOVING_COLOR, alpha=0.4, label=f"moving obstacles ({n_moving}), final")
        )
        handles.append(Line2D([], [], color=TRACK_COLOR, lw=0.7, label="moving obstacle tracks"))
    own, labels = ax.get_legend_handles_labels()
    ax.legend(
        [*own, *handles],
        [*labels, *(h.get_label() for h in handles)],
        loc="upper left",
        fontsize=7 if n <= _LEGEND_UAVS else 8,
        framealpha=0.8,
    )
    ax.set_title(_fleet_title(result, scenario), fontsize=10)
    return _save(fig, path)


def animate_fleet(
    result: FleetResult,
    scenario: Scenario,
    path: str | os.PathLike[str],
    max_frames: int = 120,
    dpi: int = 70,
    fps: int = 15,
) -> pathlib.Path:
    """Animate a fleet run and save it as a GIF.

    Each frame shows the static obstacles, every UAV's current position (one colour per
    UAV, as in :func:`plot_fleet`) with a short trail, the goals (faint stars), the
    moving obstacles as grey markers sized by their bounding radius, collisions (red
    crosses, from the moment the UAV stopped) and the simulated time in the title.

    The T samples are subsampled evenly to at most ``max_frames`` frames (first and last
    always kept). The artists are created once and updated in place for every frame.

    Parameters
    ----------
    result : FleetResult
        The run to animate (positions in m, times in s).
    scenario : Scenario
        Its scenario: bounds, obstacles and goals (m).
    path : str or os.PathLike
        Output GIF file; missing parent folders are created.
    max_frames : int, default 120
        Most frames in the GIF (>= 1).
    dpi : int, default 70
        Resolution; the figure is 5 x 4 inches (350 x 280 pixels at 70 dpi).
    fps : int, default 15
        Frames per second of the GIF (> 0).

    Returns
    -------
    pathlib.Path
        The written file (GIF, looping).
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    if max_frames < 1:
        raise ValueError("max_frames must be >= 1")
    if fps <= 0:
        raise ValueError("fps must be > 0")
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    pos, times = result.positions, result.times
    n_t, n = pos.shape[0], pos.shape[1]
    frames = np.unique(np.round(np.linspace(0, n_t - 1, min(n_t, max_frames))).astype(np.intp))
    trail = max(1, min(10, len(frames) // 8))  # trail length, frames
    colors = _uav_colors(n)

    fig, ax = _new_axes(scenario, figsize=_ANIM_FIGSIZE)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.93)
    _frame_bounds(fig, ax, scenario)
    if scenario.obstacles:
        # one coarse, shaded mesh: redrawn every frame, so it must be cheap to project
        mesh = _obstacle_mesh(
            scenario.obstacles, scenario, 12 if len(scenario.obstacles) <= 60 else 8
        )
        style = {"facecolors": OBSTACLE_COLOR, "edgecolors": OBSTACLE_COLOR, "linewidths": 0.0}
        ax.add_collection3d(Poly3DCollection(mesh, alpha=0.3, shade=True, zorder=1, **style))
    goals = np.array([u.goal for u in scenario.fleet], dtype=np.float64).reshape(-1, 3)
    small = n > 20
    if len(goals) == n:
        ax.scatter(
            *goals.T,
            c=colors,
            marker="*",
            s=30 if small else 60,
            alpha=0.45,
            linewidths=0,
            depthshade=False,
            zorder=3,
        )
    trails = Line3DCollection(
        [pos[:1, i] for i in range(n)], colors=colors, linewidths=0.8 if small else 1.2, zorder=4
    )
    ax.add_collection3d(trails)
    uavs = ax.scatter(
        *pos[0].T,
        c=colors,
        s=9 if small else 25,
        edgecolors="black",
        linewidths=0.3,
        depthshade=False,
        zorder=5,
    )
    obs, radius = result.obstacle_positions, result.obstacle_radius
    moving = None
    if obs.shape[1]:
        scale = _points_per_metre(fig, ax, scenario)
        sizes = np.maximum((2.0 * radius * scale) ** 2, 9.0)
        moving = ax.scatter(
            *obs[0].T,
            s=sizes,
            c=MOVING_COLOR,
            alpha=0.5,
            linewidths=0,
            depthshade=False,
            zorder=4.5,
        )
    hits = ax.scatter(
        [], [], [], marker="x", c="red", s=40, linewidths=1.8, depthshade=False, zorder=6
    )
    collided = np.array([s is Status.COLLIDED for s in result.statuses], dtype=bool)
    stop = _stop_index(result)
    arrival = np.array(
        [
            t if (t is not None and s is Status.REACHED) else math.inf
            for t, s in zip(result.metrics.arrival_times, result.statuses, strict=True)
        ]
    )
    # a figure text, not the axes title: placing an axes title costs a layout pass per frame
    title = fig.text(0.5, 0.96, "", ha="center", va="top", fontsize=9)

    writer = _gif_writer(fps)
    with writer.saving(fig, out, dpi):
        for f, k in enumerate(frames):
            k0 = int(frames[max(0, f - trail)])
            stride = max(1, (k - k0) // 30)
            seg = [np.vstack([pos[k0:k:stride, i], pos[k, i]]) for i in range(n)]
            trails.set_segments(seg)
            uavs._offsets3d = tuple(pos[k].T)
            if moving is not None:
                moving._offsets3d = tuple(obs[k].T)
            hit = collided & (stop <= k)
            hits._offsets3d = tuple(pos[k, hit].T)
            t = float(times[k])
            reached = int(np.sum(arrival <= t + 1e-9))
            title.set_text(f"{scenario.name}   t = {t:6.1f} s   reached {reached}/{n}")
            writer.grab_frame()
    return out


def _obstacle_mesh(
    obstacles: Iterable[Obstacle], scenario: Scenario, segments: int = 12
) -> list[FloatArray]:
    """Coarse outward-facing polygons of ``obstacles`` (for one shaded collection).

    Spheres are ``segments`` x ``segments / 2`` quads, cylinders ``segments`` side quads
    and two caps, boxes six faces; other kinds are meshed from their packed record.
    Unbounded extents are clipped to the scenario's bounds.
    """
    lo, hi = scenario.bounds.lo, scenario.bounds.hi
    ball, side, caps, cube = _mesh_templates(segments)
    polys: list[FloatArray] = []

    def cylinder(cx: float, cy: float, r: float, z0: float, z1: float) -> None:
        z0, z1 = max(z0, float(lo[2])), min(z1, float(hi[2]))
        c, scale = np.array([cx, cy, 0.5 * (z0 + z1)]), np.array([r, r, 0.5 * (z1 - z0)])
        polys.extend(c + scale * side)
        polys.extend(c + scale * caps)

    def box(b0: FloatArray, b1: FloatArray) -> None:
        b0, b1 = np.maximum(b0, lo), np.minimum(b1, hi)
        polys.extend(0.5 * (b0 + b1) + 0.5 * (b1 - b0) * cube)

    for obs in obstacles:
        if isinstance(obs, Sphere):
            polys.extend(np.array(obs.center, dtype=np.float64) + obs.radius * ball)
        elif isinstance(obs, Box):
            box(np.array(obs.min, dtype=np.float64), np.array(obs.max, dtype=np.float64))
        elif isinstance(obs, Cylinder):
            cylinder(obs.center[0], obs.center[1], obs.radius, obs.z_min, obs.z_max)
        else:
            rec = obs.shapes()
            c, half, rounding = rec.center[0], rec.half[0], float(rec.rounding[0])
            if bool(rec.radial[0]):
                cylinder(c[0], c[1], half[0] + rounding, c[2] - half[2], c[2] + half[2])
            elif not np.any(half > 0.0):
                polys.extend(c + rounding * ball)
            else:
                box(c - half - rounding, c + half + rounding)
    return polys


def _mesh_templates(segments: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Unit solids as outward-oriented polygon stacks (K, V, 3): sphere quads, cylinder
    side quads and caps (radius 1, z in [-1, 1]), cube faces ([-1, 1]^3). Scaling by
    positive factors and translating keeps them outward."""
    u = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    v = np.linspace(0.0, np.pi, segments // 2 + 1)
    su, cu, sv, cv = np.sin(u), np.cos(u), np.sin(v), np.cos(v)
    p = np.stack([np.outer(sv, cu), np.outer(sv, su), np.outer(cv, np.ones_like(u))], axis=-1)
    ball = np.stack([p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]], axis=2).reshape(-1, 4, 3)
    ring = np.column_stack([cu, su])
    a, b = ring[:-1], ring[1:]
    lo, hi = -np.ones((segments, 1)), np.ones((segments, 1))
    side = np.stack(
        [np.hstack([a, lo]), np.hstack([b, lo]), np.hstack([b, hi]), np.hstack([a, hi])], axis=1
    )
    caps = np.stack([np.hstack([a, lo]), np.hstack([a, hi])])
    corners = np.array([[1.0 if (k >> i) & 1 else -1.0 for i in range(3)] for k in range(8)])
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    cube = corners[faces]
    return _outward(ball), _outward(side), _outward(caps), _outward(cube)


def _outward(polys: FloatArray) -> FloatArray:
    """Polygons (K, V, 3) reordered so that their normals (Newell's) point away from the
    origin."""
    normal = np.cross(polys, np.roll(polys, -1, axis=1)).sum(axis=1)
    inward = np.einsum("kd,kd->k", normal, polys.mean(axis=1)) < 0.0
    out = polys.copy()
    out[inward] = polys[inward, ::-1]
    return out


def _gif_writer(fps: int) -> Any:
    """A :class:`~matplotlib.animation.PillowWriter` that palettises every frame as it is
    grabbed, with Pillow's fast octree quantiser and no dithering: several times faster
    than the median cut Pillow applies when saving RGB frames to GIF, and the flat
    colours compress better."""
    from io import BytesIO

    from matplotlib.animation import PillowWriter
    from PIL import Image

    class _Writer(PillowWriter):
        def setup(self, fig: Any, outfile: Any, dpi: float | None = None) -> None:
            super().setup(fig, outfile, dpi=dpi)
            self._palettised: list[Image.Image] = []

        def grab_frame(self, **savefig_kwargs: Any) -> None:
            buf = BytesIO()
            self.fig.savefig(buf, **{**savefig_kwargs, "format": "rgba", "dpi": self.dpi})
            size = self.frame_size
            rgba = Image.frombuffer("RGBA", size, buf.getvalue(), "raw", "RGBA", 0, 1)
            frame = rgba.convert("RGB").quantize(
                255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
            )
            self._palettised.append(frame)

        def finish(self) -> None:
            first, *rest = self._palettised
            first.save(
                self.outfile,
                save_all=True,
                append_images=rest,
                duration=round(1000 / self.fps),
                loop=0,
            )

    return _Writer(fps=fps)


def _fleet_title(result: FleetResult, scenario: Scenario) -> str:
    m = result.metrics
    n = len(result.statuses)
    if math.isfinite(m.min_separation):
        sep = f"min separation {m.min_separation:.2f} m"
        if scenario.separation is not None:
            sep += f" (d_min {scenario.separation.d_min:g} m)"
    else:
        sep = "min separation n/a"
    return (
        f"{scenario.name}: {m.reached}/{n} UAVs reached, {sep}\n"
        f"{m.separation_violations} separation violations, {m.uav_collisions} UAV and "
        f"{m.obstacle_collisions} obstacle collisions, t = {float(result.times[-1]):.1f} s"
    )


def _uav_colors(n: int) -> list[tuple[float, float, float, float]]:
    """``n`` distinct colours: tab10 (up to 10), tab20 (up to 20), else turbo."""
    from matplotlib import colormaps

    if n <= 10:
        return [colormaps["tab10"](i) for i in range(n)]
    if n <= 20:
        return [colormaps["tab20"](i) for i in range(n)]
    cmap = colormaps["turbo"]
    return [cmap(float(x)) for x in np.linspace(0.05, 0.95, n)]


def _draw_moving(ax: Any, scenario: Scenario, j: int, center: FloatArray, radius: float) -> None:
    """Moving obstacle ``j`` at ``center``: its box when the scenario says so, else a sphere."""
    specs = scenario.moving_obstacles
    if j < len(specs) and specs[j].kind == "box":
        half = np.array(specs[j].half)
        _draw_box(ax, center - half, center + half, 0.3, MOVING_COLOR)
    else:
        _draw_sphere(ax, center, radius, 0.3, MOVING_COLOR)


def _stop_index(result: FleetResult) -> Any:
    """Per UAV, the first sample from which it no longer moves (T when it never stops)."""
    moving = np.any(result.velocities != 0.0, axis=2)  # (T, N)
    n_t = moving.shape[0]
    last = n_t - 1 - np.argmax(moving[::-1], axis=0)
    return np.where(moving.any(axis=0), last + 1, 0)


def _points_per_metre(fig: Figure, ax: Any, scenario: Scenario) -> float:
    """Rough scale of the 3D box on the figure (the longest side over ~70 % of the axes)."""
    box = ax.get_position()
    width_pt = 72.0 * min(fig.get_figwidth() * box.width, fig.get_figheight() * box.height)
    extent = float(np.max(scenario.bounds.hi - scenario.bounds.lo))
    return float(0.7 * width_pt / extent)


# --------------------------------------------------------------------------- helpers


def _frame_bounds(fig: Figure, ax: Any, scenario: Scenario) -> None:
    """Light axes for animations: the bounds' edges and a floor grid instead of the 3D
    axis panes and tick labels (those cost most of the drawing time of a frame)."""
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    ax.set_axis_off()
    lo, hi = scenario.bounds.lo, scenario.bounds.hi
    ax.set_box_aspect(tuple(hi - lo), zoom=1.0)
    c = np.array([[hi[i] if (k >> i) & 1 else lo[i] for i in range(3)] for k in range(8)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    ax.add_collection3d(
        Line3DCollection([c[[a, b]] for a, b in edges], colors="0.6", linewidths=0.6, zorder=0.5)
    )
    ticks = MaxNLocator(6).tick_values(0.0, float(np.max(hi[:2] - lo[:2])))
    step = float(ticks[1] - ticks[0])
    xs = np.arange(math.ceil(lo[0] / step), math.floor(hi[0] / step) + 1) * step
    ys = np.arange(math.ceil(lo[1] / step), math.floor(hi[1] / step) + 1) * step
    floor = [np.array([[x, lo[1], lo[2]], [x, hi[1], lo[2]]]) for x in xs]
    floor += [np.array([[lo[0], y, lo[2]], [hi[0], y, lo[2]]]) for y in ys]
    ax.add_collection3d(Line3DCollection(floor, colors="0.85", linewidths=0.5, zorder=0.4))
    size = " x ".join(f"{e:g}" for e in hi - lo)
    fig.text(0.015, 0.02, f"{size} m, floor grid {step:g} m", fontsize=7, color="0.4")


def _new_axes(scenario: Scenario, figsize: tuple[float, float] = _FIGSIZE) -> tuple[Figure, Any]:
    """Off-screen figure with one 3D axes spanning the bounds at equal aspect."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    # fixed drawing order (obstacles, tree, paths, markers) instead of depth sorting,
    # so that translucent surfaces never hide the lines
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    lo, hi = scenario.bounds.lo, scenario.bounds.hi
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    return fig, ax


def _draw_rrt(ax: Any, rrt: RRTResult) -> None:
    """Tree edges (one collection), raw and shortcut paths, waypoints; for the APF
    probe's pre-plan (Reading 23) or the overflight (Reading 24) their raw and pulled
    routes instead (no tree)."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    child = np.flatnonzero(rrt.parents >= 0)
    raw_label, path_label = "RRT path (raw)", "RRT path (shortcut)"
    if rrt.source == "apf-probe":
        raw_label, path_label = "APF probe (flown)", "APF probe route (shortcut)"
    elif rrt.source == "overflight":
        raw_label, path_label = "overflight (climb, level, descent)", "overflight (taut)"
    elif len(child):
        if rrt.source == "rrt+apf-probe":
            path_label = "RRT path finished by the APF probe"
        segs = np.stack([rrt.nodes[child], rrt.nodes[rrt.parents[child]]], axis=1)
        tree = Line3DCollection(
            segs, colors="0.55", linewidths=0.4, alpha=0.6, label="RRT tree", zorder=1.5
        )
        ax.add_collection3d(tree)
    _polyline(ax, rrt.raw_path, color="tab:orange", ls="--", lw=1.2, label=raw_label, zorder=2.5)
    _polyline(ax, rrt.path, color="tab:purple", ls="-.", lw=1.4, label=path_label, zorder=2.6)
    w = rrt.waypoints
    if len(w):
        ax.plot(w[:, 0], w[:, 1], w[:, 2], "o", color="black", ms=3, label="waypoints", zorder=3)


def _polyline(ax: Any, points: FloatArray, **style: Any) -> None:
    """A 3D polyline through ``points`` (N, 3); nothing when empty."""
    if len(points):
        ax.plot(points[:, 0], points[:, 1], points[:, 2], **style)


def _draw_start_goal(ax: Any, scenario: Scenario) -> None:
    ax.plot(*scenario.start, "o", color="green", ms=8, mec="black", label="start", zorder=6)
    ax.plot(*scenario.goal, "*", color="red", ms=14, mec="black", label="goal", zorder=6)


def _legend(ax: Any, scenario: Scenario) -> None:
    """Legend of the labelled artists, plus a patch for the obstacles when there are any."""
    from matplotlib.patches import Patch

    handles, labels = ax.get_legend_handles_labels()
    if scenario.obstacles:
        handles.append(Patch(facecolor=OBSTACLE_COLOR, alpha=0.4, label="obstacles"))
        labels.append("obstacles")
    ax.legend(handles, labels, loc="upper left", fontsize=8, framealpha=0.8)


def _save(fig: Figure, path: str | os.PathLike[str]) -> pathlib.Path:
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=_DPI, format="png")
    return out
