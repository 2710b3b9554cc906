"""Interactive 3D viewer: a result dir as ONE self-contained HTML file (plotly, optional).

:func:`write_view` reads the files that ``apfplan plan`` / ``compare`` / ``swarm``
write into a result dir (see :mod:`apfplan.io.output`) and writes ``view.html``: plotly.js
is embedded, so the file opens offline in any browser and needs no server.

What it shows (trace order, which :func:`expected_trace_count` follows):

1. static obstacles as translucent meshes, one trace per kind present (sphere, box,
   cylinder), from the run's scenario (see :func:`build_figure`);
2. saved RRT paths and waypoints, one trace per file (``rrt_path.csv``,
   ``waypoints.csv``; ``rrt_path-PLANNER.csv``, ``waypoints-PLANNER.csv`` in compare dirs;
   columns ``x,y,z``, fleets ``uav,x,y,z``), when the dir has them -- nothing is
   recomputed, a missing file is only noted on the figure;
3. the trajectories: one trace for ``plan``, one per ``trajectory-PLANNER.csv`` for
   ``compare``, one per UAV for fleets; hovering a point shows time (s), speed (m/s)
   and clearance (m, to the nearest static obstacle surface, from
   :meth:`apfplan.core.world.World.signed_distance`; fleets also to the nearest moving one);
4. start and goal markers (two traces; all UAVs' in fleets);
5. fleets only: the moving obstacles' tracks (when there are moving obstacles), then
   the animated traces -- UAV positions, their short trails and the moving obstacles
   (when any) -- with a time slider and play/pause buttons (at most
   :data:`MAX_FRAMES` frames).

plotly is an optional extra (``pip install apfplan[viewer]``): it is imported only when
a figure is built, and its absence raises :class:`ViewerUnavailable`. All lengths are
metres.
"""

from __future__ import annotations

import importlib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfplan.core.geometry import Box, Cylinder, FloatArray, Obstacle, Sphere
from apfplan.io.resultdir import ResultDir, ResultDirError, check_scenario, read_result
from apfplan.scenario.types import Scenario

__all__ = [
    "MAX_FRAMES",
    "ViewerError",
    "ViewerUnavailable",
    "build_figure",
    "expected_trace_count",
    "write_html",
    "write_view",
]

IntArray = NDArray[np.int64]

#: at most this many animation frames (the file grows with every frame) ...
MAX_FRAMES = 150
#: ... and about this many coordinates over all frames (4 to 5 bytes each in the file)
FRAME_NUMBERS = 400_000
#: at most this many points per trajectory trace ...
MAX_TRACK_POINTS = 2000
#: ... and about this many over all trajectory traces of a figure
MAX_TOTAL_POINTS = 40_000
#: length of the UAVs' trails in the animation, s
TRAIL_SECONDS = 3.0
#: points per trail: at most 20, about this many over all UAVs (at least 4 each)
TRAIL_POINTS_TOTAL = 800
#: name of the file :func:`write_view` writes by default
VIEW_FILE = "view.html"
#: obstacle kinds, in trace order
OBSTACLE_KINDS = ("sphere", "box", "cylinder")
OBSTACLE_COLOR = "#808080"
MOVING_COLOR = "#303030"
OBSTACLE_OPACITY = 0.3
#: up to this many static obstacles spheres are drawn finer (162 instead of 42 vertices)
SMOOTH_OBSTACLES = 60
#: legend entries for at most this many UAVs (the others' traces are still drawn)
LEGEND_UAVS = 8
#: saved pre-plan files: stem -> (legend name, drawn as markers)
SAVED_PATHS: dict[str, tuple[str, bool]] = {
    "rrt_path": ("RRT path", False),
    "waypoints": ("waypoints", True),
}

_LINE_DASH = {":": "dot", "--": "dash", "-.": "dashdot", "-": "solid"}
_EXTRA_COLORS = ("#8c564b", "#17becf", "#bcbd22", "#e377c2", "#000000")
_START_COLOR, _GOAL_COLOR = "#2ca02c", "#d62728"
_PLAN_COLOR = "#1f77b4"
#: run once the plot exists: no page margin (no scroll bars), a tab title, fit the window
_POST_SCRIPT = (
    "document.body.style.margin = '0'; document.title = TITLE; "
    "Plotly.Plots.resize(document.getElementById('{plot_id}'));"
)
#: drawing order and width of line styles: where lines coincide the one drawn last
#: shows, so solid first, dotted last and widest (as in the PNGs: dotted over solid)
_DASH_ORDER = {"solid": 0, "dashdot": 1, "dash": 2, "dot": 3}
_DASH_WIDTH = {"solid": 4, "dashdot": 5, "dash": 6, "dot": 7}


class ViewerUnavailable(ImportError):
    """plotly is not installed: the viewer is an optional extra."""


class ViewerError(ValueError):
    """A result dir the viewer cannot show (missing or inconsistent files)."""


# --------------------------------------------------------------------------- public API


def build_figure(result_dir: str | Path, scenario: Scenario | str | Path | None = None) -> Any:
    """The interactive figure (a ``plotly.graph_objects.Figure``) of a result dir.

    Parameters
    ----------
    result_dir : a folder written by ``apfplan plan``, ``compare`` or ``swarm``.
    scenario : the run's scenario (a :class:`~apfplan.scenario.types.Scenario`, file or
        built-in name); None: a ``scenario.yaml``/``.json`` saved in the dir, else the
        ``scenario_source`` recorded in ``result.json`` (a built-in or a file that
        still exists), else the scenario ``result.json`` names (built-ins only).

    Raises
    ------
    ViewerUnavailable : plotly is not installed.
    ViewerError : a file of the dir is missing or bad (read and checked by
        :func:`apfplan.io.resultdir.read_result`: the message names the file and the field
        or line and column), or the trajectories are not the scenario's (they must
        start at its starts and, where ``result.json`` says reached, end within the
        planner's ``goal_tolerance`` of its goals).
    ScenarioError : ``scenario`` cannot be loaded.
    """
    go = _plotly()
    run = _load(Path(result_dir), scenario)
    traces: list[Any] = []
    traces += _obstacle_traces(go, run.scenario.obstacles)
    traces += [_saved_path_trace(go, p) for p in run.saved]
    traces += _track_traces(go, run)
    traces += _endpoint_traces(go, run)
    frames: list[Any] = []
    if run.fleet is not None:
        fleet_traces, frames = _fleet_animation(go, run, run.fleet, first=len(traces))
        traces += fleet_traces
    n = _count(run)
    assert len(traces) == n, (len(traces), n)
    fig = go.Figure(data=traces, frames=frames)
    fig.update_layout(_layout(run, n, frames))
    return fig


def expected_trace_count(
    result_dir: str | Path, scenario: Scenario | str | Path | None = None
) -> int:
    """How many traces :func:`build_figure` draws for ``result_dir`` (plotly not needed).

    Counted from the files and the scenario alone (see the module docstring), so a
    browser test can check the rendered plot against it.
    """
    return _count(_load(Path(result_dir), scenario))


def write_html(fig: Any, path: str | Path) -> Path:
    """Write ``fig`` as one self-contained HTML file (plotly.js embedded, works offline).

    The animation, if any, does not start on its own; missing parent folders are
    created.
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    title = f"apfplan: {fig.layout.title.text or out.stem}"
    fig.write_html(
        str(out),
        include_plotlyjs=True,
        full_html=True,
        auto_play=False,
        config={"displaylogo": False, "responsive": True},
        post_script=_POST_SCRIPT.replace("TITLE", json.dumps(title).replace("<", "\\u003c")),
    )
    return out


def write_view(
    result_dir: str | Path,
    out: str | Path | None = None,
    scenario: Scenario | str | Path | None = None,
) -> Path:
    """Build the figure of ``result_dir`` and write it to ``out`` (default
    ``RESULT_DIR/view.html``); returns the written path. Raises as :func:`build_figure`.
    """
    target = Path(result_dir) / VIEW_FILE if out is None else Path(out)
    return write_html(build_figure(result_dir, scenario), target)


def _plotly() -> ModuleType:
    """``plotly.graph_objects``, or :class:`ViewerUnavailable`."""
    try:
        return importlib.import_module("plotly.graph_objects")
    except ImportError as exc:
        raise ViewerUnavailable(
            "the interactive viewer needs plotly: install apfplan[viewer] "
            "(pip install 'apfplan[viewer]')"
        ) from exc


# --------------------------------------------------------------------------- reading a dir


@dataclass
class _Track:
    """One trajectory trace: samples (decimated), styling, hover data."""

    name: str
    legend: str
    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    color: str
    dash: str = "solid"
    show_legend: bool = True
    moving_clearance: FloatArray | None = None
    rank: int = 0  # legend position (the traces are drawn in line-style order)


@dataclass
class _Saved:
    """A saved pre-plan polyline (RRT path) or point set (waypoints)."""

    name: str
    points: FloatArray  # (K, 3), NaN rows separate UAVs
    markers: bool
    color: str


@dataclass
class _Fleet:
    """What the animation needs: full-rate samples of every UAV and moving obstacle."""

    times: FloatArray  # (T,)
    positions: FloatArray  # (T, N, 3)
    obstacles: FloatArray  # (T, M, 3)
    radius: FloatArray  # (M,)
    colors: list[str]
    statuses: list[str]


@dataclass
class _Run:
    kind: str  # "plan", "compare" or "fleet"
    scenario: Scenario
    summary: Any
    tracks: list[_Track]
    saved: list[_Saved]
    fleet: _Fleet | None = None
    notes: list[str] = field(default_factory=list)


def _load(result_dir: Path, given: Scenario | str | Path | None) -> _Run:
    """The result dir read and checked (:mod:`apfplan.io.resultdir`), against its scenario."""
    try:
        result = read_result(result_dir)
    except ResultDirError as exc:
        raise ViewerError(str(exc)) from None
    try:
        scenario = result.scenario(given)
        check_scenario(result, scenario)
        if result.kind == "compare":
            return _load_compare(result, scenario)
        if result.kind == "fleet":
            return _load_fleet(result, scenario)
        return _load_plan(result, scenario)
    except ResultDirError as exc:
        raise ViewerError(str(exc)) from None


def _load_plan(result: ResultDir, scenario: Scenario) -> _Run:
    traj = result.trajectories[0]
    t, p, v = traj.times, traj.positions[:, 0], traj.velocities[:, 0]
    idx = _decimate(len(t), MAX_TRACK_POINTS)
    summary = result.summary
    legend = f"trajectory ({_status_text(summary)})"
    tracks = [_Track("trajectory", legend, t[idx], p[idx], v[idx], _PLAN_COLOR)]
    saved, notes = _saved_paths(result, "", summary.get("rrt") is not None, "")
    return _Run("plan", scenario, summary, tracks, saved, notes=notes)


def _load_compare(result: ResultDir, scenario: Scenario) -> _Run:
    from apfplan.io.viz import PLANNER_COLORS, PLANNER_STYLES

    limit = _points_per_track(len(result.trajectories))
    tracks: list[_Track] = []
    saved: list[_Saved] = []
    notes: list[str] = []
    extra = itertools.cycle(_EXTRA_COLORS)
    missing_rrt: list[str] = []
    for rank, traj in enumerate(result.trajectories):  # result.json's run order
        name, info = traj.name, traj.summary
        t, p, v = traj.times, traj.positions[:, 0], traj.velocities[:, 0]
        color = _hex(PLANNER_COLORS[name]) if name in PLANNER_COLORS else next(extra)
        dash = _LINE_DASH.get(PLANNER_STYLES.get(name, "-"), "solid")
        legend = f"{name} ({_status_text(info)})"
        idx = _decimate(len(t), limit)
        tracks.append(_Track(name, legend, t[idx], p[idx], v[idx], color, dash, rank=rank))
        had_rrt = info.get("rrt") is not None
        found, missing = _saved_paths(result, name, had_rrt, f" ({name})", color)
        saved += found
        if missing:
            missing_rrt.append(name)
    if missing_rrt:
        notes.append(_missing_note(", ".join(missing_rrt)))
    tracks.sort(key=lambda tr: _DASH_ORDER.get(tr.dash, 0))  # stable
    return _Run("compare", scenario, result.summary, tracks, saved, notes=notes)


def _load_fleet(result: ResultDir, scenario: Scenario) -> _Run:
    traj = result.trajectories[0]
    times, positions, velocities = traj.times, traj.positions, traj.velocities
    n_uav = traj.uavs
    notes: list[str] = []
    moving = result.obstacles()
    if moving is not None:
        centres, radius = moving.centres, moving.radius
    else:
        centres, radius = np.zeros((len(times), 0, 3)), np.zeros(0)
        if scenario.moving_obstacles:
            notes.append("obstacles.csv is missing: moving obstacles are not drawn")
    statuses = list(traj.statuses)
    colors = _uav_colors(n_uav)
    limit = _points_per_track(n_uav)
    stop = _stop_index(velocities)
    tracks = []
    for j in range(n_uav):
        keep = np.arange(min(len(times), int(stop[j]) + 1))
        idx = keep[_decimate(len(keep), limit)]
        track = _Track(
            f"UAV {j}",
            f"UAV {j} ({statuses[j]})",
            times[idx],
            positions[idx, j],
            velocities[idx, j],
            colors[j],
            show_legend=j < LEGEND_UAVS,
        )
        if centres.shape[1]:
            track.moving_clearance = _moving_distance(
                scenario, positions[idx, j], centres[idx], radius
            )
        tracks.append(track)
    any_rrt = bool(result.summary.get("rrt"))
    saved, missing = _saved_paths(result, "", any_rrt, "")
    notes += missing
    fleet = _Fleet(times, positions, centres, radius, colors, statuses)
    return _Run("fleet", scenario, result.summary, tracks, saved, fleet, notes)


def _saved_paths(
    result: ResultDir, name: str, had_rrt: bool, label: str, color: str = "#ff7f0e"
) -> tuple[list[_Saved], list[str]]:
    """Saved RRT path / waypoints of one run; a note when the run had them but the dir not."""
    out: list[_Saved] = []
    for stem, (legend, markers) in SAVED_PATHS.items():
        found = result.saved_points(stem, name)
        if found is not None:
            points = _polylines(*found)
            out.append(_Saved(legend + label, points, markers, "#000000" if markers else color))
    notes = [] if out or not had_rrt else [_missing_note("")]
    return out, notes


def _missing_note(which: str) -> str:
    runs = f" of {which}" if which else ""
    return (
        f"the RRT path and waypoints{runs} are not saved in this result dir (result.json "
        "only counts them): not drawn"
    )


def _polylines(points: FloatArray, uav: IntArray) -> FloatArray:
    """Points (K, 3) of one polyline per UAV index, NaN rows between the UAVs."""
    parts: list[FloatArray] = []
    for j in np.unique(uav):
        parts += [points[uav == j], np.full((1, 3), np.nan)]
    return np.concatenate(parts[:-1]) if parts else np.zeros((0, 3))


# --------------------------------------------------------------------------- scenario


# --------------------------------------------------------------------------- data helpers


def _status_text(info: Any) -> str:
    status = info.get("status", "?") if isinstance(info, dict) else "?"
    length = (info.get("metrics") or {}).get("length") if isinstance(info, dict) else None
    return f"{status}, {length:.1f} m" if isinstance(length, int | float) else str(status)


def _points_per_track(n_tracks: int) -> int:
    return max(200, min(MAX_TRACK_POINTS, MAX_TOTAL_POINTS // max(1, n_tracks)))


def _decimate(n: int, limit: int) -> IntArray:
    """At most ``limit`` indices into ``range(n)``, evenly spread, first and last kept.

    >>> _decimate(10, 4).tolist()
    [0, 3, 6, 9]
    >>> _decimate(3, 10).tolist()
    [0, 1, 2]
    """
    if n <= limit:
        return np.arange(n, dtype=np.int64)
    return np.unique(np.round(np.linspace(0, n - 1, limit)).astype(np.int64))


def _stop_index(velocities: FloatArray) -> IntArray:
    """Per UAV, the last sample it moves at (T - 1 when it never stops; 0 if never moves)."""
    moving = np.any(velocities != 0.0, axis=2)  # (T, N)
    last = moving.shape[0] - 1 - np.argmax(moving[::-1], axis=0)
    return np.where(moving.any(axis=0), np.minimum(last + 1, moving.shape[0] - 1), 0)


def _clearance(scenario: Scenario, points: FloatArray) -> FloatArray:
    """Distance (N,) to the nearest static obstacle surface, m (inf without obstacles)."""
    if not len(points):
        return np.zeros(0)
    return scenario.world.signed_distance(points)[0]


def _moving_distance(
    scenario: Scenario, points: FloatArray, centres: FloatArray, radius: FloatArray
) -> FloatArray:
    """Distance (K,) from ``points[k]`` to the nearest moving obstacle at sample ``k``, m.

    Spheres by their radius, boxes by the scenario's half extents (the bounding radius
    of ``obstacles.csv`` when the scenario does not describe them).
    """
    specs = scenario.moving_obstacles
    out = np.full(len(points), np.inf)
    for m in range(centres.shape[1]):
        u = points - centres[:, m]
        if m < len(specs) and specs[m].kind == "box":
            q = np.abs(u) - np.array(specs[m].half)
            d = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
        else:
            r = specs[m].radius if m < len(specs) else float(radius[m])
            d = np.linalg.norm(u, axis=1) - r
        out = np.minimum(out, d)
    return out


def _hex(color: str) -> str:
    from matplotlib.colors import to_hex

    return str(to_hex(color))


def _uav_colors(n: int) -> list[str]:
    """The fleet figures' colours (tab10, tab20, else turbo) as hex strings."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    if n <= 10:
        return [str(to_hex(colormaps["tab10"](i))) for i in range(n)]
    if n <= 20:
        return [str(to_hex(colormaps["tab20"](i))) for i in range(n)]
    cmap = colormaps["turbo"]
    return [str(to_hex(cmap(float(x)))) for x in np.linspace(0.05, 0.95, n)]


def _f32(a: FloatArray) -> NDArray[np.float32]:
    """Compact copy for the HTML file (plotly writes numpy arrays as typed arrays)."""
    return np.ascontiguousarray(a, dtype=np.float32)


# --------------------------------------------------------------------------- meshes


@cache
def _icosphere(subdivisions: int) -> tuple[FloatArray, IntArray]:
    """Unit icosphere: vertices (V, 3) and triangles (F, 3)."""
    g = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [
        (-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g),
        (0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
        (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
        (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    v: list[tuple[float, float, float]] = [(float(a), float(b), float(c)) for a, b, c in verts]
    for _ in range(subdivisions):
        mids: dict[tuple[int, int], int] = {}
        split = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(v, mids, x, y) for x, y in ((a, b), (b, c), (c, a)))
            split += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = split
    arr = np.array(v)
    arr /= np.linalg.norm(arr, axis=1, keepdims=True)
    return arr, np.array(faces, dtype=np.int64)


def _midpoint(
    v: list[tuple[float, float, float]], mids: dict[tuple[int, int], int], a: int, b: int
) -> int:
    """Index of the midpoint of edge ``a``-``b`` (appended to ``v`` once per edge)."""
    key = (min(a, b), max(a, b))
    if key not in mids:
        pa, pb = v[a], v[b]
        v.append(((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, (pa[2] + pb[2]) / 2))
        mids[key] = len(v) - 1
    return mids[key]


_BOX_QUADS = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
#: the 12 triangles of a box whose corner ``k`` takes ``max`` on the axes of ``k``'s bits
BOX_TRIANGLES = np.array(
    [t for a, b, c, d in _BOX_QUADS for t in ((a, b, c), (a, c, d))], dtype=np.int64
)


def _box_mesh(lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, IntArray]:
    """8 corners and 12 triangles of an axis-aligned box."""
    corners = np.array([[hi[i] if (k >> i) & 1 else lo[i] for i in range(3)] for k in range(8)])
    return corners, BOX_TRIANGLES


def _cylinder_mesh(
    cx: float, cy: float, r: float, z0: float, z1: float, segments: int = 32
) -> tuple[FloatArray, IntArray]:
    """Vertical cylinder: side (2 x segments triangles) and both caps (fans)."""
    a = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])
    verts = np.vstack(
        [
            np.column_stack([ring, np.full(segments, z0)]),
            np.column_stack([ring, np.full(segments, z1)]),
            [[cx, cy, z0], [cx, cy, z1]],
        ]
    )
    i = np.arange(segments)
    i1 = (i + 1) % segments
    n = segments
    tris = np.concatenate(
        [
            np.column_stack([i, i1, n + i1]),
            np.column_stack([i, n + i1, n + i]),
            np.column_stack([np.full(n, 2 * n), i1, i]),
            np.column_stack([np.full(n, 2 * n + 1), n + i, n + i1]),
        ]
    )
    return verts, tris.astype(np.int64)


def _sphere_mesh(center: FloatArray, radius: float, subdivisions: int = 2) -> Any:
    verts, tris = _icosphere(subdivisions)
    return center + radius * verts, tris


def _obstacle_mesh(obs: Obstacle, subdivisions: int = 2) -> tuple[str, FloatArray, IntArray]:
    """(kind, vertices, triangles) of a static obstacle; foreign kinds by shape record.

    Spheres are icospheres of ``subdivisions`` (2: 162 vertices, 1: 42).
    """
    if isinstance(obs, Sphere):
        v, t = _sphere_mesh(np.array(obs.center), obs.radius, subdivisions)
        return "sphere", v, t
    if isinstance(obs, Box):
        v, t = _box_mesh(np.array(obs.min), np.array(obs.max))
        return "box", v, t
    if isinstance(obs, Cylinder):
        v, t = _cylinder_mesh(obs.center[0], obs.center[1], obs.radius, obs.z_min, obs.z_max)
        return "cylinder", v, t
    s = obs.shapes()
    c, h, rounding = s.center[0], s.half[0], float(s.rounding[0])
    if bool(s.radial[0]):
        z0, z1 = c[2] - h[2] - rounding, c[2] + h[2] + rounding
        v, t = _cylinder_mesh(c[0], c[1], h[0] + rounding, z0, z1)
        return "cylinder", v, t
    if not np.any(h > 0.0):
        v, t = _sphere_mesh(c, rounding, subdivisions)
        return "sphere", v, t
    v, t = _box_mesh(c - h - rounding, c + h + rounding)
    return "box", v, t


def _merge(parts: list[tuple[FloatArray, IntArray]]) -> tuple[FloatArray, IntArray]:
    """One mesh from several (vertex indices shifted)."""
    verts, tris, offset = [], [], 0
    for v, t in parts:
        verts.append(v)
        tris.append(t + offset)
        offset += len(v)
    return np.concatenate(verts), np.concatenate(tris)


def _obstacle_kinds(obstacles: Sequence[Obstacle]) -> list[str]:
    """The kinds drawn (one trace each), in :data:`OBSTACLE_KINDS` order."""
    kinds = {_obstacle_mesh(o)[0] if o.kind not in OBSTACLE_KINDS else o.kind for o in obstacles}
    return [k for k in OBSTACLE_KINDS if k in kinds]


# --------------------------------------------------------------------------- traces


def _count(run: _Run) -> int:
    """Trace count, from the run's description alone (see the module docstring)."""
    n = len(_obstacle_kinds(run.scenario.obstacles)) + len(run.saved) + len(run.tracks) + 2
    if run.fleet is not None:
        moving = run.fleet.obstacles.shape[1] > 0
        n += 2 + 2 * int(moving)  # [tracks of moving obstacles], UAVs, trails, [moving]
    return n


def _mesh_trace(
    go: ModuleType, name: str, verts: FloatArray, tris: IntArray, color: str, **kw: Any
) -> Any:
    return go.Mesh3d(
        x=_f32(verts[:, 0]),
        y=_f32(verts[:, 1]),
        z=_f32(verts[:, 2]),
        i=tris[:, 0].astype(np.int32),
        j=tris[:, 1].astype(np.int32),
        k=tris[:, 2].astype(np.int32),
        name=name,
        color=color,
        opacity=OBSTACLE_OPACITY,
        flatshading=False,
        lighting={"ambient": 0.6, "diffuse": 0.6, "specular": 0.1, "roughness": 0.9},
        hoverinfo="name",
        showlegend=True,
        **kw,
    )


def _obstacle_traces(go: ModuleType, obstacles: Sequence[Obstacle]) -> list[Any]:
    meshes: dict[str, list[tuple[FloatArray, IntArray]]] = {k: [] for k in OBSTACLE_KINDS}
    subdivisions = 2 if len(obstacles) <= SMOOTH_OBSTACLES else 1  # keep big maps small
    for obs in obstacles:
        kind, v, t = _obstacle_mesh(obs, subdivisions)
        meshes[kind].append((v, t))
    out = []
    for kind in OBSTACLE_KINDS:
        if meshes[kind]:
            verts, tris = _merge(meshes[kind])
            n = len(meshes[kind])
            name = f"{n} {kind}" if n == 1 else f"{n} {kind}{'es' if kind == 'box' else 's'}"
            out.append(_mesh_trace(go, name, verts, tris, OBSTACLE_COLOR, legendrank=100))
    return out


def _saved_path_trace(go: ModuleType, saved: _Saved) -> Any:
    p = saved.points
    style: dict[str, Any] = (
        {"mode": "markers", "marker": {"size": 3, "color": saved.color}}
        if saved.markers
        else {"mode": "lines", "line": {"width": 3, "color": saved.color, "dash": "dashdot"}}
    )
    return go.Scatter3d(
        x=_f32(p[:, 0]),
        y=_f32(p[:, 1]),
        z=_f32(p[:, 2]),
        name=saved.name,
        legendrank=200,
        hovertemplate=f"{saved.name}<br>({_XYZ})<extra></extra>",
        **style,
    )


_XYZ = "%{x:.2f}, %{y:.2f}, %{z:.2f}) m"


def _track_traces(go: ModuleType, run: _Run) -> list[Any]:
    out = []
    for tr in run.tracks:
        speed = np.linalg.norm(tr.velocities, axis=1)
        clear = _clearance(run.scenario, tr.positions)
        cols = [tr.times, speed]
        lines = [
            f"<b>{tr.name}</b>",
            "t = %{customdata[0]:.2f} s",
            "speed = %{customdata[1]:.2f} m/s",
        ]
        if np.all(np.isfinite(clear)):
            cols.append(clear)
            lines.append(f"clearance = %{{customdata[{len(cols) - 1}]:.3f}} m")
        else:
            lines.append("clearance: no static obstacles")
        if tr.moving_clearance is not None:
            cols.append(tr.moving_clearance)
            lines.append(f"to moving obstacles = %{{customdata[{len(cols) - 1}]:.2f}} m")
        lines.append(f"({_XYZ}")
        out.append(
            go.Scatter3d(
                x=_f32(tr.positions[:, 0]),
                y=_f32(tr.positions[:, 1]),
                z=_f32(tr.positions[:, 2]),
                mode="lines",
                name=tr.legend,
                legendgroup=tr.name,
                legendrank=300 + tr.rank,
                showlegend=tr.show_legend,
                line={"color": tr.color, "width": _DASH_WIDTH.get(tr.dash, 4), "dash": tr.dash},
                customdata=_f32(np.column_stack(cols)),
                hovertemplate="<br>".join(lines) + "<extra></extra>",
            )
        )
    return out


def _endpoint_traces(go: ModuleType, run: _Run) -> list[Any]:
    fleet = run.scenario.fleet
    fleet_run = run.kind == "fleet"
    out = []
    for end, color, symbol, size in (
        ("start", _START_COLOR, "circle", 7),
        ("goal", _GOAL_COLOR, "diamond", 8),
    ):
        p = np.array([getattr(u, end) for u in fleet])
        text = [f"UAV {j} {end}" if fleet_run else end for j in range(len(p))]
        out.append(
            go.Scatter3d(
                x=p[:, 0],
                y=p[:, 1],
                z=p[:, 2],
                mode="markers",
                name=f"{end}s" if fleet_run and len(p) > 1 else end,
                legendrank=400,
                text=text,
                marker={
                    "size": size,
                    "color": color,
                    "symbol": symbol,
                    "line": {"color": "black", "width": 1},
                },
                hovertemplate=f"%{{text}}<br>({_XYZ}<extra></extra>",
            )
        )
    return out


# --------------------------------------------------------------------------- animation


def _trail_points(n_uav: int) -> int:
    return max(4, min(20, TRAIL_POINTS_TOTAL // max(1, n_uav)))


def _frame_samples(fleet: _Fleet) -> IntArray:
    """The samples the frames show: at most :data:`MAX_FRAMES`, fewer for big fleets
    (about :data:`FRAME_NUMBERS` numbers over all frames, at least 30 frames)."""
    n_t, n = fleet.positions.shape[:2]
    n_m = fleet.obstacles.shape[1]
    per_frame = 3 * (n + n * (_trail_points(n) + 1) + n_m * (42 if n_m <= 8 else 12))
    return _decimate(n_t, min(MAX_FRAMES, max(30, FRAME_NUMBERS // max(1, per_frame))))


def _trail(fleet: _Fleet, k: int, window: int, points: int) -> FloatArray:
    """Trails of every UAV up to sample ``k``: ``points`` rows per UAV, then a NaN row.

    Always ``N * (points + 1)`` rows (early trails repeat samples), so the per-vertex
    colours of the trail trace never change from frame to frame.
    """
    idx = np.round(np.linspace(max(0, k - window), k, points)).astype(np.int64)
    body = fleet.positions[idx].transpose(1, 0, 2)  # (N, P, 3)
    gap = np.full((body.shape[0], 1, 3), np.nan)
    return np.concatenate([body, gap], axis=1).reshape(-1, 3)


def _moving_mesh(scenario: Scenario, centres: FloatArray, radius: FloatArray) -> Any:
    """Merged low-resolution meshes of the moving obstacles at ``centres`` (M, 3)."""
    specs = scenario.moving_obstacles
    subdivisions = 1 if len(centres) <= 8 else 0  # 42 or 12 vertices a sphere
    parts = []
    for m, c in enumerate(centres):
        if m < len(specs) and specs[m].kind == "box":
            h = np.array(specs[m].half)
            parts.append(_box_mesh(c - h, c + h))
        else:
            r = specs[m].radius if m < len(specs) else float(radius[m])
            parts.append(_sphere_mesh(c, r, subdivisions))
    return _merge(parts)


def _discrete_scale(colors: list[str]) -> list[list[Any]]:
    """Colour scale giving ``colors[j]`` to values in [j, j + 1) over [0, len(colors)]."""
    n = len(colors)
    out: list[list[Any]] = []
    for j, c in enumerate(colors):
        out += [[j / n, c], [(j + 1) / n, c]]
    return out


def _fleet_animation(
    go: ModuleType, run: _Run, fleet: _Fleet, first: int
) -> tuple[list[Any], list[Any]]:
    """Static moving-obstacle tracks plus the animated traces, and the frames."""
    n_t, n = fleet.positions.shape[:2]
    n_m = fleet.obstacles.shape[1]
    dt = float(np.median(np.diff(fleet.times))) if n_t > 1 else 1.0
    window = max(1, round(TRAIL_SECONDS / dt)) if dt > 0 else 1
    trail_points = _trail_points(n)
    traces: list[Any] = []
    if n_m:
        gap = np.full((1, n_m, 3), np.nan)
        idx = _decimate(n_t, 400)
        tracks = np.concatenate([fleet.obstacles[idx], gap]).transpose(1, 0, 2).reshape(-1, 3)
        traces.append(
            go.Scatter3d(
                x=_f32(tracks[:, 0]),
                y=_f32(tracks[:, 1]),
                z=_f32(tracks[:, 2]),
                mode="lines",
                name="moving obstacle tracks",
                legendrank=500,
                line={"color": "#707070", "width": 2, "dash": "dot"},
                hoverinfo="skip",
            )
        )
    animated = first + len(traces)
    text = [f"UAV {j} ({fleet.statuses[j]})" for j in range(n)]

    def state(k: int) -> list[Any]:
        p = fleet.positions[k]
        xyz = _trail(fleet, k, window, trail_points)
        data = [
            go.Scatter3d(x=_f32(p[:, 0]), y=_f32(p[:, 1]), z=_f32(p[:, 2])),
            go.Scatter3d(x=_f32(xyz[:, 0]), y=_f32(xyz[:, 1]), z=_f32(xyz[:, 2])),
        ]
        if n_m:
            v, _ = _moving_mesh(run.scenario, fleet.obstacles[k], fleet.radius)
            data.append(go.Mesh3d(x=_f32(v[:, 0]), y=_f32(v[:, 1]), z=_f32(v[:, 2])))
        return data

    start = state(0)
    start[0].update(
        mode="markers",
        name="UAVs (now)",
        legendrank=510,
        text=text,
        marker={
            "size": 6,
            "color": fleet.colors,
            "symbol": "circle",
            "line": {"color": "black", "width": 1},
        },
        hovertemplate=f"%{{text}}<br>({_XYZ}<extra></extra>",
    )
    start[1].update(
        mode="lines",
        name=f"trails (last {TRAIL_SECONDS:g} s)",
        showlegend=False,
        hoverinfo="skip",
        line={
            "width": 7,
            "color": _f32(np.repeat(np.arange(n) + 0.5, trail_points + 1)),  # UAV j: j + 0.5
            "colorscale": _discrete_scale(fleet.colors),
            "cmin": 0.0,
            "cmax": float(n),
        },
    )
    if n_m:
        _, tris = _moving_mesh(run.scenario, fleet.obstacles[0], fleet.radius)
        mesh = _mesh_trace(go, f"{n_m} moving obstacles", np.zeros((0, 3)), tris, MOVING_COLOR)
        mesh.update(legendrank=520, x=start[2].x, y=start[2].y, z=start[2].z, opacity=0.45)
        start[2] = mesh
    traces += start
    frames = []
    if n_t > 1:
        which = list(range(animated, animated + len(start)))
        for k in _frame_samples(fleet).tolist():
            frames.append(go.Frame(name=f"sample {k}", data=state(k), traces=which))
    return traces, frames


def _animation_controls(names: list[str], times: FloatArray) -> dict[str, Any]:
    """Play/pause buttons and a time slider over the frames ``names`` at ``times`` (s)."""
    step_s = float(np.median(np.diff(times))) if len(times) > 1 else 0.1
    frame_ms = int(min(200, max(40, 1000 * step_s)))  # about real time, within limits
    still = {
        "mode": "immediate",
        "frame": {"duration": 0, "redraw": True},
        "transition": {"duration": 0},
    }
    play = {
        "frame": {"duration": frame_ms, "redraw": True},
        "fromcurrent": True,
        "transition": {"duration": 0},
        "mode": "immediate",
    }
    return {
        "updatemenus": [
            {
                "type": "buttons",
                "direction": "left",
                "showactive": False,
                "x": 0.02,
                "y": 0.02,
                "xanchor": "left",
                "yanchor": "bottom",
                "pad": {"r": 10, "t": 10},
                "buttons": [
                    {"label": "▶ play", "method": "animate", "args": [None, play]},
                    {"label": "❚❚ pause", "method": "animate", "args": [[None], still]},
                ],
            }
        ],
        "sliders": [
            {
                "active": 0,
                "x": 0.2,
                "len": 0.78,
                "y": 0.02,
                "yanchor": "bottom",
                "pad": {"t": 0, "b": 10},
                "currentvalue": {"prefix": "t = ", "suffix": " s", "font": {"size": 13}},
                "steps": [
                    {"label": f"{t:.2f}", "method": "animate", "args": [[n], still]}
                    for n, t in zip(names, times.tolist(), strict=True)
                ],
            }
        ],
    }


def _title(run: _Run) -> str:
    s = run.scenario
    if run.kind == "plan":
        return f"{s.name}: {run.summary.get('planner', '?')} planner ({_status_text(run.summary)})"
    if run.kind == "compare":
        names = [t.name for t in sorted(run.tracks, key=lambda t: t.rank)]
        return f"{s.name}: planner comparison ({', '.join(names)})"
    assert run.fleet is not None
    reached = sum(st == "reached" for st in run.fleet.statuses)
    n, n_m = len(run.fleet.statuses), run.fleet.obstacles.shape[1]
    dur = float(run.fleet.times[-1])
    return f"{s.name}: {n} UAVs, {reached} reached, {n_m} moving obstacles, {dur:.1f} s simulated"


def _layout(run: _Run, n_traces: int, frames: list[Any]) -> dict[str, Any]:
    b = run.scenario.bounds
    pts = [b.lo[None], b.hi[None]] + [t.positions for t in run.tracks]
    allp = np.concatenate(pts)
    lo, hi = np.nanmin(allp, axis=0), np.nanmax(allp, axis=0)
    ext = np.maximum(hi - lo, 1e-9)
    ratio = ext / ext.max()

    def axis(i: int, name: str) -> dict[str, Any]:
        return {
            "title": {"text": f"{name} (m)"},
            "range": [float(lo[i]), float(hi[i])],
            "backgroundcolor": "#f4f4f6",
            "showbackground": True,
        }

    notes = list(run.notes)
    layout: dict[str, Any] = {
        "title": {"text": _title(run), "x": 0.01, "xanchor": "left", "font": {"size": 15}},
        "scene": {
            "xaxis": axis(0, "x"),
            "yaxis": axis(1, "y"),
            "zaxis": axis(2, "z"),
            "aspectmode": "manual",
            "aspectratio": {"x": ratio[0], "y": ratio[1], "z": ratio[2]},
            "camera": {"eye": {"x": 1.25, "y": -1.25, "z": 0.8}},
            "domain": {"x": [0.16, 1.0], "y": [0.15 if frames else 0.0, 1.0]},
        },
        "legend": {"x": 0.01, "y": 0.93, "bgcolor": "rgba(255,255,255,0.75)"},
        "margin": {"l": 0, "r": 0, "t": 70 if notes else 50, "b": 0},
        "uirevision": "apfplan",
        "meta": {"apfplan": {"traces": n_traces, "frames": len(frames), "notes": notes}},
    }
    if notes:
        layout["annotations"] = [
            {
                "text": "<br>".join(f"note: {n}" for n in notes),
                "xref": "paper",
                "yref": "paper",
                "x": 0.01,
                "y": 1.0,
                "xanchor": "left",
                "yanchor": "bottom",
                "showarrow": False,
                "align": "left",
                "font": {"size": 11, "color": "#666666"},
            }
        ]
    if frames and run.fleet is not None:
        times = run.fleet.times[_frame_samples(run.fleet)]
        layout.update(_animation_controls([f.name for f in frames], times))
    return layout
