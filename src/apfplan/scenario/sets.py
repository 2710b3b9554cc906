"""Benchmark scenario sets: seeded urban and trap generators, MovingAI 3D voxel files.

Groundwork for comparing the planners with sampling-based ones (OMPL): every generator
draws from ``numpy.random.default_rng(seed)`` only, so the same arguments give the same
:class:`~apfplan.scenario.types.Scenario`, and every scenario passes the schema validator.

* :func:`urban` -- box buildings on a block grid with thin poles in the streets.
* :func:`trap` -- the classic APF local-minimum trap: a concave U wall or a cup facing
  the start, with the goal behind it on the straight start-goal line.
* MovingAI 3D voxel files: :func:`write_voxel_map` / :func:`read_voxel_map` (``.3dmap``:
  a header line ``voxel W H D`` then one ``x y z`` line per blocked voxel),
  :func:`write_voxel_scenarios` / :func:`read_voxel_scenarios` (``.3dscen``: optional
  header lines, then ``sx sy sz gx gy gz optimal_length heuristic_ratio`` lines),
  :func:`voxel_scenario` (one problem of a pair as a Scenario) and
  :func:`make_voxel_maze` (a small random map + scen pair, optimal lengths by Dijkstra).
* :data:`SETS` -- named sets: a function of a root seed returning a few scenarios.

Voxel moves are 26-connected with octile-3D costs 1, sqrt 2, sqrt 3 (voxel units); a
diagonal move is allowed only when every voxel of the move's bounding cube is free (no
corner cutting), so the straight segment between the voxel centres stays in free
voxels and the optimal length is the length of a path a continuous planner could fly.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfplan.core.geometry import Box, Cylinder, Obstacle
from apfplan.core.world import Bounds, World
from apfplan.scenario.generators import forest
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.types import Scenario

Point = tuple[float, float, float]
Voxel = tuple[int, int, int]
IntArray = NDArray[np.int64]

#: free margin kept between any pole and the start/goal, on top of clearance and radius, m
_POLE_KEEP_OUT = 2.0
#: give up after this many rejected draws per requested pole or voxel problem
_MAX_TRIES = 1000


# --------------------------------------------------------------------------- urban


def urban(
    seed: int,
    size: tuple[float, float, float] = (100.0, 100.0, 60.0),
    blocks: tuple[int, int] = (5, 5),
    clearance: float = 0.5,
    n_poles: int = 40,
) -> Scenario:
    """A city: ``blocks`` box buildings on a regular block grid plus poles in the streets.

    The ground inside a 4 m border is cut into ``blocks[0] x blocks[1]`` equal cells;
    each holds one building whose footprint keeps 4 to 6 m (drawn per side) from its
    cell's edges, so streets between buildings are 8 to 12 m wide and the outer ring
    street 8 to 10 m. Heights are uniform in 10 to 55 m (capped 2 m below ``size[2]``).
    ``n_poles`` vertical cylinders (radius 0.2 to 0.4 m, height 3 to 12 m) stand in the
    streets, >= 1 m from any building. Start is at ``(4, 4)`` m in the ring street's
    corner, goal at the opposite corner, both at street level (z 5 to 10 m, drawn) and
    clear (4 m from the bounds, so a fast UAV does not leave them turning at the goal).

    >>> urban(0) == urban(0)
    True
    """
    _check_seed(seed)
    width, depth, height = (float(v) for v in size)
    nx, ny = blocks
    if nx < 1 or ny < 1 or n_poles < 0 or clearance < 0:
        raise ValueError("need blocks >= 1, n_poles >= 0 and clearance >= 0")
    border = 4.0
    px, py = (width - 2 * border) / nx, (depth - 2 * border) / ny
    if min(px, py) <= 14.0 or height <= 12.0:
        raise ValueError("blocks too small: each cell needs > 14 m, the height > 12 m")
    rng = np.random.default_rng(seed)
    buildings: list[Box] = []
    for i, j in itertools.product(range(nx), range(ny)):
        m = rng.uniform(4.0, 6.0, 4)  # margins: x low, x high, y low, y high
        h = float(rng.uniform(10.0, min(55.0, height - 2.0)))
        lo = (border + i * px + float(m[0]), border + j * py + float(m[2]), 0.0)
        hi = (border + (i + 1) * px - float(m[1]), border + (j + 1) * py - float(m[3]), h)
        buildings.append(Box(lo, hi))
    z0, z1 = rng.uniform(5.0, 10.0, 2)
    start: Point = (border, border, float(z0))
    goal: Point = (width - border, depth - border, float(z1))
    ends = np.array([start, goal])
    blocked = World(Bounds((0.0, 0.0, 0.0), (width, depth, height)), _obstacles(buildings))
    poles: list[Cylinder] = []
    for _ in range(_MAX_TRIES * n_poles):
        if len(poles) == n_poles:
            break
        r = float(rng.uniform(0.2, 0.4))
        x, y = rng.uniform((r, r), (width - r, depth - r))
        top = float(rng.uniform(3.0, 12.0))
        gap = float(np.min(np.hypot(ends[:, 0] - x, ends[:, 1] - y))) - r
        if gap <= _POLE_KEEP_OUT + clearance:
            continue
        # the footprint's distance to the buildings, measured at ground level
        if float(blocked.signed_distance([x, y, 0.0])[0][0]) <= r + 1.0:
            continue
        poles.append(Cylinder((float(x), float(y)), r, 0.0, top))
    if len(poles) < n_poles:
        raise ValueError(f"could not place {n_poles} poles in the streets")
    name = f"urban-s{seed}"
    return Scenario(
        name=name,
        bounds=Bounds((0.0, 0.0, 0.0), (width, depth, height)),
        start=start,
        goal=goal,
        clearance=float(clearance),
        obstacles=_obstacles([*buildings, *poles]),
        seed=seed,
        meta={
            "generator": "urban",
            "seed": seed,
            "size": [width, depth, height],
            "blocks": [nx, ny],
            "clearance": float(clearance),
            "n_poles": n_poles,
        },
        source=f"generator:{name}",
    )


# --------------------------------------------------------------------------- trap


def trap(
    seed: int,
    kind: Literal["u", "cup"] = "u",
    size: float = 20.0,
    clearance: float = 0.1,
) -> Scenario:
    """The APF local-minimum trap: a concave obstacle open towards the start.

    A cube of side ``size`` (m); start at ``(0.1, 0.5, 0.5) * size``, goal at
    ``(0.9, 0.5, 0.5) * size``, so the straight start-goal line runs along x through
    the middle. A back wall (across x, at about ``0.65 * size``) sits on that line;
    ``"u"`` adds two side walls (left/right in y, 3 boxes, open at top and bottom),
    ``"cup"`` adds four (left/right and top/bottom, 5 boxes: a box open only towards
    the start). Opening (0.35 to 0.5 * size), depth (0.2 to 0.3 * size) and a small
    off-centre shift (<= 0.02 * size) are drawn from ``seed``; walls are 0.05 * size
    thick. Traditional APF flies into the pocket and stalls where attraction and the
    back wall's repulsion cancel.
    """
    _check_seed(seed)
    if kind not in ("u", "cup"):
        raise ValueError(f"unknown trap kind {kind!r} (choose 'u' or 'cup')")
    if not (size > 0 and clearance >= 0):
        raise ValueError("need size > 0 and clearance >= 0")
    s = float(size)
    rng = np.random.default_rng(seed)
    half = float(rng.uniform(0.175, 0.25)) * s  # half the opening
    depth = float(rng.uniform(0.2, 0.3)) * s
    dy, dz = (float(v) for v in rng.uniform(-0.02, 0.02, 2) * s)
    t = 0.05 * s
    back_x = 0.65 * s
    cy, cz = 0.5 * s + dy, 0.5 * s + dz
    x0, x1 = back_x - depth, back_x + t  # the pocket's mouth and the back wall's far face
    y0, y1 = cy - half - t, cy + half + t  # outer faces of the side walls
    z0, z1 = cz - half - t, cz + half + t
    walls = [
        Box((back_x, y0, z0), (x1, y1, z1)),  # back wall
        Box((x0, y0, z0), (back_x, cy - half, z1)),  # left
        Box((x0, cy + half, z0), (back_x, y1, z1)),  # right
    ]
    if kind == "cup":
        walls += [
            Box((x0, cy - half, z0), (back_x, cy + half, cz - half)),  # bottom
            Box((x0, cy - half, cz + half), (back_x, cy + half, z1)),  # top
        ]
    name = f"trap-{kind}-s{seed}"
    return Scenario(
        name=name,
        bounds=Bounds((0.0, 0.0, 0.0), (s, s, s)),
        start=(0.1 * s, 0.5 * s, 0.5 * s),
        goal=(0.9 * s, 0.5 * s, 0.5 * s),
        clearance=float(clearance),
        obstacles=_obstacles(walls),
        seed=seed,
        meta={
            "generator": "trap",
            "seed": seed,
            "kind": kind,
            "size": s,
            "clearance": float(clearance),
        },
        source=f"generator:{name}",
    )


# --------------------------------------------------------------------------- voxel files


def write_voxel_map(
    path: str | os.PathLike[str],
    blocked: Iterable[Sequence[int]] | ArrayLike,
    dims: tuple[int, int, int],
) -> None:
    """Write a MovingAI ``.3dmap``: ``voxel W H D`` then ``x y z`` per blocked voxel.

    ``blocked`` is a set of ``(x, y, z)`` tuples or a (K, 3) integer array; voxels are
    written sorted and once each. Raises ValueError on a voxel outside ``dims``.
    """
    cells = _as_voxels(blocked)
    w, h, d = dims
    if cells.size and (cells.min() < 0 or np.any(cells >= np.array([w, h, d]))):
        raise ValueError(f"{os.fspath(path)}: blocked voxel outside the {w} x {h} x {d} map")
    lines = [f"voxel {w} {h} {d}"] + [f"{x} {y} {z}" for x, y, z in cells.tolist()]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_voxel_map(path: str | os.PathLike[str]) -> tuple[tuple[int, int, int], IntArray]:
    """Read a ``.3dmap``: returns ``(dims, blocked)``, blocked a sorted unique (K, 3) array.

    Blank lines are skipped. Raises ValueError naming the file and line on a missing or
    malformed header, a line that is not three integers, or a voxel outside the map.
    """
    name = os.fspath(path)
    dims: tuple[int, int, int] | None = None
    cells: list[tuple[int, int, int]] = []
    for lineno, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        tokens = line.split()
        if not tokens:
            continue
        where = f"{name}, line {lineno}"
        if dims is None:
            if len(tokens) != 4 or tokens[0].lower() != "voxel":
                raise ValueError(f"{where}: expected header 'voxel W H D', got {line.strip()!r}")
            w, h, d = _ints(tokens[1:], where)
            if min(w, h, d) <= 0:
                raise ValueError(f"{where}: map dimensions must be > 0, got {w} {h} {d}")
            dims = (w, h, d)
            continue
        if len(tokens) != 3:
            raise ValueError(f"{where}: expected 'x y z', got {line.strip()!r}")
        x, y, z = _ints(tokens, where)
        if not (0 <= x < dims[0] and 0 <= y < dims[1] and 0 <= z < dims[2]):
            raise ValueError(f"{where}: voxel ({x}, {y}, {z}) outside the map {dims}")
        cells.append((x, y, z))
    if dims is None:
        raise ValueError(f"{name}: empty file, expected header 'voxel W H D'")
    return dims, _as_voxels(cells)


def write_voxel_scenarios(
    path: str | os.PathLike[str],
    problems: Iterable[tuple[Voxel, Voxel, float, float]],
    map_name: str | None = None,
) -> None:
    """Write a ``.3dscen``: ``version 1``, the map name (if given), then one
    ``sx sy sz gx gy gz optimal_length heuristic_ratio`` line per problem."""
    lines = ["version 1"] + ([map_name] if map_name else [])
    for (sx, sy, sz), (gx, gy, gz), length, ratio in problems:
        lines.append(f"{sx} {sy} {sz} {gx} {gy} {gz} {length:.10g} {ratio:.10g}")
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_voxel_scenarios(
    path: str | os.PathLike[str],
) -> list[tuple[Voxel, Voxel, float, float]]:
    """Read a ``.3dscen``: a list of ``(start, goal, optimal_length, ratio)``.

    Header lines (any line with a non-numeric token, e.g. ``version 1`` or the map
    name) are skipped while they come before the first problem; blank lines anywhere.
    Every other line must hold 8 numbers, the first six integers. Raises ValueError
    naming the file and line otherwise, and when the file holds no problem.
    """
    name = os.fspath(path)
    out: list[tuple[Voxel, Voxel, float, float]] = []
    for lineno, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        tokens = line.split()
        if not tokens:
            continue
        where = f"{name}, line {lineno}"
        numeric = all(_is_number(t) for t in tokens)
        if not numeric and not out:
            continue  # header
        if not numeric or len(tokens) != 8:
            raise ValueError(
                f"{where}: expected 'sx sy sz gx gy gz optimal_length heuristic_ratio', "
                f"got {line.strip()!r}"
            )
        sx, sy, sz, gx, gy, gz = _ints(tokens[:6], where)
        length, ratio = float(tokens[6]), float(tokens[7])
        if not (math.isfinite(length) and math.isfinite(ratio)):
            raise ValueError(f"{where}: optimal_length and heuristic_ratio must be finite")
        out.append(((sx, sy, sz), (gx, gy, gz), length, ratio))
    if not out:
        raise ValueError(f"{name}: no scenario lines (expected 8 numbers per line)")
    return out


def voxel_boxes(blocked: ArrayLike, voxel_size: float = 1.0) -> list[Box]:
    """Blocked voxels as boxes, each run of voxels adjacent along x merged into one."""
    cells = _as_voxels(blocked)
    boxes: list[Box] = []
    vs = float(voxel_size)
    # walk the voxels ordered by (y, z, x), so each x run is consecutive
    order = np.lexsort((cells[:, 0], cells[:, 2], cells[:, 1]))
    run: list[int] | None = None  # [x0, x1, y, z]
    for x, y, z in cells[order].tolist():
        if run is not None and run[2] == y and run[3] == z and run[1] + 1 == x:
            run[1] = x
            continue
        if run is not None:
            boxes.append(_run_box(run, vs))
        run = [x, x, y, z]
    if run is not None:
        boxes.append(_run_box(run, vs))
    return boxes


def voxel_scenario(
    map_path: str | os.PathLike[str],
    scen_path: str | os.PathLike[str],
    index: int,
    voxel_size: float = 1.0,
    clearance: float = 0.0,
) -> Scenario:
    """Problem ``index`` of a ``.3dscen`` on its ``.3dmap`` as a Scenario.

    Bounds are the map's ``W x H x D`` voxels times ``voxel_size`` (m); blocked voxels
    become boxes (x runs merged, :func:`voxel_boxes`); start and goal are their voxel
    centres. ``meta`` keeps ``optimal_length`` (m, the file's voxel units times
    ``voxel_size``) and ``heuristic_ratio``. Raises ValueError on a bad index, a start
    or goal outside the map or in a blocked voxel, or ``clearance >= voxel_size / 2``.
    """
    if not voxel_size > 0:
        raise ValueError("voxel_size must be > 0")
    if not 0 <= clearance < voxel_size / 2:
        raise ValueError("clearance must be >= 0 and < voxel_size / 2 (voxel centres)")
    dims, blocked = read_voxel_map(map_path)
    problems = read_voxel_scenarios(scen_path)
    if not 0 <= index < len(problems):
        raise ValueError(f"{os.fspath(scen_path)}: no scenario {index} (has {len(problems)})")
    start, goal, length, ratio = problems[index]
    occupied = {tuple(c) for c in blocked.tolist()}
    for label, v in (("start", start), ("goal", goal)):
        if not all(0 <= c < n for c, n in zip(v, dims, strict=True)):
            raise ValueError(f"{os.fspath(scen_path)}: scenario {index} {label} {v} off the map")
        if v in occupied:
            raise ValueError(f"{os.fspath(scen_path)}: scenario {index} {label} {v} is blocked")
    vs = float(voxel_size)
    map_name = Path(map_path).stem
    return Scenario(
        name=f"{map_name}-{index}",
        bounds=Bounds((0.0, 0.0, 0.0), (dims[0] * vs, dims[1] * vs, dims[2] * vs)),
        start=_centre(start, vs),
        goal=_centre(goal, vs),
        clearance=float(clearance),
        obstacles=_obstacles(voxel_boxes(blocked, vs)),
        meta={
            "generator": "voxel",
            "map": os.fspath(map_path),
            "scen": os.fspath(scen_path),
            "index": index,
            "voxel_size": vs,
            "optimal_length": length * vs,
            "heuristic_ratio": ratio,
        },
        source=os.fspath(map_path),
    )


def octile3d(a: Sequence[int], b: Sequence[int]) -> float:
    """Octile-3D distance between voxels (voxel units): the 26-connected length ignoring
    obstacles, ``sqrt3 * d_min + sqrt2 * (d_mid - d_min) + (d_max - d_mid)``."""
    lo, mid, hi = sorted(abs(int(p) - int(q)) for p, q in zip(a, b, strict=True))
    return math.sqrt(3.0) * lo + math.sqrt(2.0) * (mid - lo) + (hi - mid)


def voxel_distances(free: NDArray[np.bool_], source: Sequence[int]) -> NDArray[np.float64]:
    """Dijkstra from ``source`` over the free voxels of the boolean grid ``free`` (W, H, D).

    26-connected, costs 1, sqrt 2, sqrt 3; a diagonal move needs every voxel of its
    bounding cube free (no corner cutting). Returns the (W, H, D) array of path lengths
    (voxel units), ``inf`` where unreachable or blocked.
    """
    dims = free.shape
    dist = np.full(dims, np.inf)
    s = (int(source[0]), int(source[1]), int(source[2]))
    if not free[s]:
        return dist
    moves = [m for m in itertools.product((-1, 0, 1), repeat=3) if m != (0, 0, 0)]
    cost = {m: math.sqrt(sum(abs(c) for c in m)) for m in moves}
    dist[s] = 0.0
    heap: list[tuple[float, Voxel]] = [(0.0, s)]
    while heap:
        d, (x, y, z) = heapq.heappop(heap)
        if d > dist[x, y, z]:
            continue
        for m in moves:
            n = (x + m[0], y + m[1], z + m[2])
            if not all(0 <= c < k for c, k in zip(n, dims, strict=True)) or not free[n]:
                continue
            if sum(abs(c) for c in m) > 1 and not _cube_free(free, (x, y, z), m):
                continue
            nd = d + cost[m]
            if nd < dist[n]:
                dist[n] = nd
                heapq.heappush(heap, (nd, n))
    return dist


def make_voxel_maze(
    seed: int,
    dims: tuple[int, int, int] = (16, 16, 8),
    fill: float = 0.2,
    folder: str | os.PathLike[str] | None = None,
    n_scenarios: int = 5,
) -> tuple[Path, Path]:
    """Write a random voxel map and its scenarios; returns ``(map_path, scen_path)``.

    Each voxel is blocked with probability ``fill``. ``n_scenarios`` start/goal pairs
    are drawn among free voxels, connected and at least half the map's longest side
    apart (octile); their optimal lengths come from :func:`voxel_distances`. Files are
    ``voxel-maze-s{seed}.3dmap`` / ``.3dscen`` in ``folder`` (None: a new temp dir).
    """
    _check_seed(seed)
    if not 0 <= fill < 1 or min(dims) < 2 or n_scenarios < 1:
        raise ValueError("need 0 <= fill < 1, dims >= 2 and n_scenarios >= 1")
    rng = np.random.default_rng(seed)
    blocked_grid = rng.random(dims) < fill
    free = ~blocked_grid
    free_cells = np.argwhere(free)
    min_apart = max(dims) / 2
    problems: list[tuple[Voxel, Voxel, float, float]] = []
    for _ in range(_MAX_TRIES * n_scenarios):
        if len(problems) == n_scenarios:
            break
        i, j = rng.integers(0, len(free_cells), 2)
        a = _voxel(free_cells[i])
        b = _voxel(free_cells[j])
        h = octile3d(a, b)
        if h < min_apart:
            continue
        length = float(voxel_distances(free, a)[b])
        if math.isfinite(length):
            problems.append((a, b, length, length / h))
    if len(problems) < n_scenarios:
        raise ValueError(f"could not draw {n_scenarios} connected problems (fill too high?)")
    out = Path(folder) if folder is not None else Path(tempfile.mkdtemp(prefix="voxel-maze-"))
    out.mkdir(parents=True, exist_ok=True)
    stem = f"voxel-maze-s{seed}"
    map_path, scen_path = out / f"{stem}.3dmap", out / f"{stem}.3dscen"
    write_voxel_map(map_path, np.argwhere(blocked_grid), dims)
    write_voxel_scenarios(scen_path, problems, map_name=map_path.name)
    return map_path, scen_path


# --------------------------------------------------------------------------- sets


def _paper_set(seed: int) -> list[Scenario]:
    return [load_scenario("paper")]


def _forest_set(n: int, seed: int) -> list[Scenario]:
    return [forest(n, seed + i) for i in range(3)]


def _urban_set(seed: int) -> list[Scenario]:
    return [urban(seed + i) for i in range(3)]


def _trap_set(seed: int) -> list[Scenario]:
    return [trap(seed + i, kind) for i in range(2) for kind in ("u", "cup")]


def _voxel_set(seed: int) -> list[Scenario]:
    with tempfile.TemporaryDirectory(prefix="voxel-maze-") as folder:
        map_path, scen_path = make_voxel_maze(seed, folder=folder, n_scenarios=4)
        out = []
        for i in range(4):
            s = voxel_scenario(map_path, scen_path, i, clearance=0.05)
            meta = {k: v for k, v in s.meta.items() if k not in ("map", "scen")}
            out.append(
                dataclasses.replace(
                    s,
                    name=f"voxel-maze-s{seed}-{i}",
                    seed=seed,
                    meta={**meta, "maze_seed": seed},
                    source=f"generator:voxel-maze-s{seed}-{i}",
                )
            )
        return out


def _bind(n: int) -> Callable[[int], list[Scenario]]:
    return lambda seed: _forest_set(n, seed)


#: set name -> function of a root seed returning a few scenarios
SETS: dict[str, Callable[[int], list[Scenario]]] = {
    "paper": _paper_set,
    **{f"forest-{n}": _bind(n) for n in (20, 60, 150)},
    "urban": _urban_set,
    "trap": _trap_set,
    "voxel": _voxel_set,
}


# --------------------------------------------------------------------------- helpers


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise ValueError("seed must be >= 0")


def _obstacles(shapes: Sequence[Box | Cylinder]) -> tuple[Obstacle, ...]:
    # cast: Obstacle declares `kind` settable, the frozen shapes have it read-only
    return cast(tuple[Obstacle, ...], tuple(shapes))


def _as_voxels(blocked: Iterable[Sequence[int]] | ArrayLike) -> IntArray:
    """Sorted unique (K, 3) int64 array of voxels."""
    if isinstance(blocked, set | frozenset):
        blocked = sorted(blocked)
    a = np.asarray(blocked, dtype=np.int64).reshape(-1, 3)
    return np.unique(a, axis=0) if len(a) else a


def _ints(tokens: Sequence[str], where: str) -> tuple[int, ...]:
    try:
        return tuple(int(t) for t in tokens)
    except ValueError:
        raise ValueError(f"{where}: expected integers, got {' '.join(tokens)!r}") from None


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _voxel(cell: ArrayLike) -> Voxel:
    c = np.asarray(cell)
    return (int(c[0]), int(c[1]), int(c[2]))


def _centre(v: Voxel, vs: float) -> Point:
    return ((v[0] + 0.5) * vs, (v[1] + 0.5) * vs, (v[2] + 0.5) * vs)


def _run_box(run: list[int], vs: float) -> Box:
    x0, x1, y, z = run
    return Box((x0 * vs, y * vs, z * vs), ((x1 + 1) * vs, (y + 1) * vs, (z + 1) * vs))


def _cube_free(free: NDArray[np.bool_], v: Voxel, m: tuple[int, ...]) -> bool:
    """True when every voxel of the cube spanned by ``v`` and ``v + m`` is free."""
    ranges = [(c,) if d == 0 else (c, c + d) for c, d in zip(v, m, strict=True)]
    return all(bool(free[p]) for p in itertools.product(*ranges))


# --------------------------------------------------------------------------- harder sets

# bug trap, floors, window wall, big forests, cities; apfplan.scenario.hard_sets does not import
# this module, so importing it here makes no cycle
from apfplan.scenario.hard_sets import HARD_SETS  # noqa: E402

SETS.update(HARD_SETS)
