"""Figures of planning results: 3D plots of obstacles, RRT trees and trajectories.

Everything is drawn off-screen with matplotlib's Agg canvas (no pyplot, no global
backend switch), and matplotlib is imported only when a function is called, so
importing this module stays cheap. No other module of the package imports it.

* :func:`plot_plan` -- one run, after the paper's Figure 4: the RRT tree, its
  backtracked and shortcut paths, the waypoints and the flown trajectory;
* :func:`plot_compare` -- several planners on one figure, after the paper's Figure 5;
* :func:`draw_obstacles` -- translucent obstacle surfaces on an existing 3D axes.

All coordinates are metres.
"""

from __future__ import annotations

import itertools
import os
import pathlib
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from apfplan.geometry import Box, Cylinder, FloatArray, Obstacle, Sphere
from apfplan.result import PlanResult, RRTResult, Status
from apfplan.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["draw_obstacles", "plot_compare", "plot_plan"]

#: colour of every obstacle surface
OBSTACLE_COLOR = "0.5"
#: line style of each known planner (others are drawn solid), after the paper's Figure 5
PLANNER_STYLES: dict[str, str] = {"traditional": ":", "guided": "--", "improved": "-"}
#: colour of each known planner; others take the next colour of ``_EXTRA_COLORS``
PLANNER_COLORS: dict[str, str] = {
    "traditional": "tab:orange",
    "guided": "tab:blue",
    "improved": "tab:purple",
}
_EXTRA_COLORS = ("tab:brown", "tab:cyan", "tab:olive", "tab:pink", "black")
#: drawing order when lines overlap: dotted over dashed over solid
_STYLE_ZORDER = {":": 5.0, "--": 4.5, "-": 4.0}
_DPI = 120
_FIGSIZE = (7.5, 6.5)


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


# --------------------------------------------------------------------------- helpers


def _new_axes(scenario: Scenario) -> tuple[Figure, Any]:
    """Off-screen figure with one 3D axes spanning the bounds at equal aspect."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=_FIGSIZE)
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
    """Tree edges (one collection), raw and shortcut paths, waypoints."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    child = np.flatnonzero(rrt.parents >= 0)
    if len(child):
        segs = np.stack([rrt.nodes[child], rrt.nodes[rrt.parents[child]]], axis=1)
        tree = Line3DCollection(
            segs, colors="0.55", linewidths=0.4, alpha=0.6, label="RRT tree", zorder=1.5
        )
        ax.add_collection3d(tree)
    _polyline(
        ax, rrt.raw_path, color="tab:orange", ls="--", lw=1.2, label="RRT path (raw)", zorder=2.5
    )
    _polyline(
        ax, rrt.path, color="tab:purple", ls="-.", lw=1.4, label="RRT path (shortcut)", zorder=2.6
    )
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
