"""Harder benchmark scenario sets: bug trap, stacked floors, window wall, big forests, city.

Same conventions as :mod:`apfplan.scenario.sets`: every generator draws from
``numpy.random.default_rng(seed)`` only, so the same arguments give the same
:class:`~apfplan.scenario.types.Scenario`; ``meta`` holds the arguments (``generator`` plus
the keyword arguments that rebuild it); every scenario passes the schema validator and
has a free start and goal.

* :func:`bug_trap` -- the start is shut in a box chamber whose only exit is a tube
  reaching *into* the chamber (a lobster pot); the goal is outside, behind the far wall.
* :func:`stacked_floors` -- 3 or 4 slabs across the whole bounds, each with one window.
* :func:`window_wall` -- one wall across the bounds, its window off the start-goal line.
* :func:`big_forest` -- :func:`apfplan.scenario.generators.forest` with 500 or 1000 spheres.
* :func:`city` -- a block grid of box buildings, 2,000 on 1 km x 1 km by default, and
  the fixed-size scaling family :data:`CITY_SCALING` (250 to 2,000 buildings).
* :data:`HARD_SETS` -- the named sets (merged into ``scenario_sets.SETS``).

Openings (window, tunnel) are drawn 4 to 5 m wide. The planners' fields reach the
vehicle's scale ``L = max(0.5, E / 40)`` (E the largest side of the bounds: 0.7 to
0.75 m for the 28 to 30 m rooms here; the improved planner's ``rho1 = 2 rho0 = L``), so
an opening of side ``w`` leaves a lane clear of all repulsion when
``w > 2 (clearance + L)``, about 1.7 m. :func:`witness_path` gives a
collision-free route built with each trap, floor, wall or city scenario.

This module does not import :mod:`apfplan.scenario.sets`, which imports it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import cast

import numpy as np

from apfplan.core.geometry import Box, FloatArray, Obstacle
from apfplan.core.world import Bounds
from apfplan.scenario.generators import forest
from apfplan.scenario.types import Scenario

Point = tuple[float, float, float]
Span = tuple[float, float]

#: side of every window and tunnel opening is drawn in this range, m
OPENING = (4.0, 5.0)
#: big forests: sphere count -> cube side, m (the same density, ~0.008 spheres per m^3)
FOREST_SIZES: dict[int, float] = {500: 40.0, 1000: 50.0}
#: big forests: sphere radii, m (naive volume fill, overlaps counted twice, ~33 %)
FOREST_RADII = (1.0, 3.0)
#: building counts of the city scaling family (all on the same 1 km x 1 km ground)
CITY_SCALING = (250, 500, 1000, 2000)
#: give up after this many rejected draws
_MAX_TRIES = 1000


# --------------------------------------------------------------------------- bug trap


def bug_trap(seed: int, size: float = 28.0, clearance: float = 0.1) -> Scenario:
    """A 3D bug trap: the start is inside a closed chamber whose only exit is a tunnel
    reaching into it, like a lobster pot, so the way out opens *inside* the chamber.

    Bounds are a cube of side ``size`` (m, >= 24). The chamber is a hollow box with
    walls 0.5 to 1 m thick (one box per wall); its interior half-extents are 0.19 to
    0.23 ``size`` per axis (10.6 to 12.9 m sides at 28 m) and its centre is within 1 m
    of the cube's, so ``0.27 size - 2`` m or more (5.5 m at 28 m) separate it from every
    face of the bounds. The exit is a square tube
    along x with an inner side of 4 to 5 m and walls as thick as the chamber's (4 boxes):
    it pierces the -x wall (that wall is 4 boxes around the tube's hole) and reaches
    0.3 to 0.45 of the interior length into the chamber, its axis within 1 m of the
    chamber's centre line. The start is in the chamber between the tube's inner mouth
    and the +x wall, >= 2.5 m from every wall and >= 2.5 m in x past the mouth; the goal
    is outside beyond the +x wall (in the middle 20 % of that gap, its y and z within
    0.15 ``size`` of the middle). So the straight start-goal segment is blocked, and the
    only way is back into the tube's mouth, out through the -x wall and round the chamber.

    >>> bug_trap(0) == bug_trap(0)
    True
    >>> len(bug_trap(0).obstacles)
    13
    """
    obstacles, start, goal, _ = _bug_trap_layout(seed, size, clearance)
    name = f"bug-trap-s{seed}"
    meta = {"generator": "bug_trap", "seed": seed, "size": float(size)}
    return _scenario(name, seed, float(size), start, goal, clearance, obstacles, meta)


def _bug_trap_layout(
    seed: int, size: float, clearance: float
) -> tuple[list[Box], Point, Point, list[Point]]:
    _check_room(seed, size, clearance)
    s = float(size)
    rng = np.random.default_rng(seed)
    c = s / 2 + rng.uniform(-1.0, 1.0, 3)  # chamber centre
    hin = s * rng.uniform(0.19, 0.23, 3)  # interior half extents
    t = float(rng.uniform(0.5, 1.0))  # wall thickness
    w = float(rng.uniform(*OPENING))  # tunnel inner side
    # the tube's outer walls stay >= 0.5 m inside the chamber's interior
    off = np.clip(hin[1:] - w / 2 - t - 0.5, 0.0, 1.0)
    ay, az = (float(v) for v in c[1:] + rng.uniform(-off, off))
    tube_len = float(2 * hin[0] * rng.uniform(0.3, 0.45))
    lo_in, hi_in = c - hin, c + hin
    lo_out, hi_out = lo_in - t, hi_in + t
    mouth = float(lo_in[0]) + tube_len  # x of the tube's inner opening
    start_lo = np.array([mouth + 2.5, lo_in[1] + 2.5, lo_in[2] + 2.5])
    start_hi = hi_in - 2.5
    start = _point(rng.uniform(start_lo, start_hi))
    gap_x = s - float(hi_out[0])  # free gap between the +x wall and the bounds
    gx = float(hi_out[0]) + gap_x * float(rng.uniform(0.4, 0.6))
    gy, gz = (float(v) for v in s / 2 + rng.uniform(-0.15, 0.15, 2) * s)
    goal = (gx, gy, gz)

    walls: list[Box] = []
    for axis in range(3):
        for side in (0, 1):
            if axis == 0 and side == 0:
                continue  # the -x wall has the hole: below
            span = (lo_out[axis], lo_in[axis]) if side == 0 else (hi_in[axis], hi_out[axis])
            lo, hi = lo_out.copy(), hi_out.copy()
            lo[axis], hi[axis] = span
            walls.append(Box(_point(lo), _point(hi)))
    h = w / 2
    walls += _plate_with_hole(
        0,
        (float(lo_out[0]), float(lo_in[0])),
        (float(lo_out[1]), float(lo_out[2])),
        (float(hi_out[1]), float(hi_out[2])),
        (ay - h, az - h),
        (ay + h, az + h),
    )
    x0 = float(lo_in[0])
    walls += [
        Box((x0, ay - h - t, az - h - t), (mouth, ay + h + t, az - h)),  # tube floor
        Box((x0, ay - h - t, az + h), (mouth, ay + h + t, az + h + t)),  # tube roof
        Box((x0, ay - h - t, az - h), (mouth, ay - h, az + h)),  # tube -y side
        Box((x0, ay + h, az - h), (mouth, ay + h + t, az + h)),  # tube +y side
    ]
    # witness: to the mouth, out along the tube's axis, up over the chamber, to the goal
    out_x = float(lo_out[0]) / 2
    top_z = (float(hi_out[2]) + s) / 2
    route = [start, (mouth + 1.0, ay, az), (out_x, ay, az), (out_x, ay, top_z)]
    route += [(gx, gy, top_z), goal]
    return walls, start, goal, route


# --------------------------------------------------------------------------- floors


def stacked_floors(
    seed: int, n_floors: int | None = None, size: float = 30.0, clearance: float = 0.1
) -> Scenario:
    """A building of ``n_floors`` horizontal slabs, each with one square window.

    Bounds are a cube of side ``size`` (m). ``n_floors`` None: 3 or 4, drawn. The slabs
    span the whole bounds horizontally; slab ``i`` (from 0 at the bottom) is centred at
    ``(i + 1) size / (n_floors + 1)`` +- 0.3 m and is 0.3 to 0.6 m thick, so storeys are
    6 m (4 floors at 30 m) or 7.5 m high. Each slab is 4 boxes around its window: a
    square of side 4 to 5 m whose edges keep >= 3 m from the bounds, its centre >= 10 m
    (horizontally) from the window of the slab below, so the route zig-zags. The start
    is below the lowest slab, halfway between the ground and it; the goal is above the
    top slab, halfway between it and the ceiling; both at random x, y >= 3 m from the
    sides. A storey must be >= 5 m high (``size / (n_floors + 1)``).

    >>> stacked_floors(0) == stacked_floors(0)
    True
    """
    obstacles, start, goal, _, n = _floors_layout(seed, n_floors, size, clearance)
    name = f"floors-s{seed}"
    meta = {"generator": "stacked_floors", "seed": seed, "n_floors": n, "size": float(size)}
    return _scenario(name, seed, float(size), start, goal, clearance, obstacles, meta)


def _floors_layout(
    seed: int, n_floors: int | None, size: float, clearance: float
) -> tuple[list[Box], Point, Point, list[Point], int]:
    _check_seed(seed)
    s = float(size)
    rng = np.random.default_rng(seed)
    drawn = int(rng.integers(3, 5))  # always drawn, so an explicit n_floors keeps the stream
    n = drawn if n_floors is None else int(n_floors)
    if not (n >= 1 and s / (n + 1) >= 5.0 and 0.0 <= clearance < 1.0):
        raise ValueError("need n_floors >= 1, storeys >= 5 m high and 0 <= clearance < 1 m")
    storey = s / (n + 1)
    centres = storey * np.arange(1, n + 1) + rng.uniform(-0.3, 0.3, n)
    thick = rng.uniform(0.3, 0.6, n)
    bottoms, tops = centres - thick / 2, centres + thick / 2
    windows: list[tuple[float, float, float]] = []  # (x, y, side)
    for _ in range(_MAX_TRIES * n):
        if len(windows) == n:
            break
        side = float(rng.uniform(*OPENING))
        x, y = rng.uniform(3.0 + side / 2, s - 3.0 - side / 2, 2)
        if windows and math.hypot(x - windows[-1][0], y - windows[-1][1]) < 10.0:
            continue
        windows.append((float(x), float(y), side))
    if len(windows) < n:
        raise ValueError(f"could not place {n} windows 10 m apart in a {s:g} m building")
    slabs: list[Box] = []
    for (x, y, side), z0, z1 in zip(windows, bottoms, tops, strict=True):
        h = side / 2
        slabs += _plate_with_hole(
            2, (float(z0), float(z1)), (0.0, 0.0), (s, s), (x - h, y - h), (x + h, y + h)
        )
    sx, sy, gx, gy = (float(v) for v in rng.uniform(3.0, s - 3.0, 4))
    # storey k's middle height: between slab k - 1's top (the ground) and slab k's bottom
    mids = (np.concatenate([[0.0], tops]) + np.concatenate([bottoms, [s]])) / 2
    start: Point = (sx, sy, float(mids[0]))
    goal: Point = (gx, gy, float(mids[-1]))
    route: list[Point] = [start]
    for k, (x, y, _) in enumerate(windows):
        route += [(x, y, float(mids[k])), (x, y, float(mids[k + 1]))]
    route.append(goal)
    return slabs, start, goal, route, n


# --------------------------------------------------------------------------- window wall


def window_wall(seed: int, size: float = 30.0, clearance: float = 0.1) -> Scenario:
    """One wall across the whole bounds with one square window off the start-goal line.

    Bounds are a cube of side ``size`` (m, >= 24). The wall is normal to x, 0.5 to 1 m
    thick, centred within 1 m of the middle, built as 4 boxes around the window. Start
    is at ``x = 0.15 size``, goal at ``x = 0.85 size``, their y and z within 2 m of the
    middle. The window (side 4 to 5 m) is centred 0.2 to 0.3 ``size`` (6 to 9 m) from
    where the straight start-goal line meets the wall, in a random direction, its edges
    >= 2 m from the bounds; so the straight segment hits the wall >= 2 m from the window.

    >>> window_wall(0) == window_wall(0)
    True
    """
    obstacles, start, goal, _ = _window_layout(seed, size, clearance)
    name = f"window-s{seed}"
    meta = {"generator": "window_wall", "seed": seed, "size": float(size)}
    return _scenario(name, seed, float(size), start, goal, clearance, obstacles, meta)


def _window_layout(
    seed: int, size: float, clearance: float
) -> tuple[list[Box], Point, Point, list[Point]]:
    _check_room(seed, size, clearance)
    s = float(size)
    rng = np.random.default_rng(seed)
    xc = s / 2 + float(rng.uniform(-1.0, 1.0))
    t = float(rng.uniform(0.5, 1.0))
    x0, x1 = xc - t / 2, xc + t / 2
    sy, sz, gy, gz = (float(v) for v in s / 2 + rng.uniform(-2.0, 2.0, 4))
    start: Point = (0.15 * s, sy, sz)
    goal: Point = (0.85 * s, gy, gz)
    f = (xc - start[0]) / (goal[0] - start[0])
    cy, cz = sy + f * (gy - sy), sz + f * (gz - sz)  # where the line meets the wall
    side = float(rng.uniform(*OPENING))
    h = side / 2
    for _ in range(_MAX_TRIES):
        r = float(rng.uniform(0.2, 0.3)) * s
        a = float(rng.uniform(0.0, 2.0 * math.pi))
        wy, wz = cy + r * math.cos(a), cz + r * math.sin(a)
        if all(2.0 + h <= v <= s - 2.0 - h for v in (wy, wz)):
            break
    else:
        raise ValueError("could not place the window")  # pragma: no cover
    wall = _plate_with_hole(0, (x0, x1), (0.0, 0.0), (s, s), (wy - h, wz - h), (wy + h, wz + h))
    route = [start, (x0 - 2.0, wy, wz), (x1 + 2.0, wy, wz), goal]
    return wall, start, goal, route


# --------------------------------------------------------------------------- big forests


def big_forest(n_spheres: int, seed: int) -> Scenario:
    """:func:`apfplan.scenario.generators.forest` with ``n_spheres`` spheres of radius 1 to 3 m.

    The cube's side is :data:`FOREST_SIZES` (500 -> 40 m, 1000 -> 50 m: the same
    ~0.008 spheres per m^3, a naive fill of ~33 % of the volume); other counts keep that
    density (side ``40 (n / 500)^(1/3)`` m). Start and goal are at 1/20 and 19/20 of the
    diagonal; a free route is likely (the RRT finds one) but not guaranteed.

    >>> big_forest(500, 0) == big_forest(500, 0)
    True
    """
    size = FOREST_SIZES.get(n_spheres, 40.0 * (n_spheres / 500.0) ** (1.0 / 3.0))
    return forest(n_spheres, seed, size=size, radius_range=FOREST_RADII)


# --------------------------------------------------------------------------- city


def city(
    seed: int,
    n_buildings: int = 2000,
    size: float = 1000.0,
    height: float = 150.0,
    clearance: float = 0.5,
) -> Scenario:
    """A city of ``n_buildings`` box buildings on a ``size`` x ``size`` m block grid.

    The ground inside a border of ``0.06 size`` (60 m) is cut into ``g x g`` equal lots,
    ``g = ceil(sqrt(n_buildings))`` (45 x 45 for 2,000); ``g^2 - n_buildings`` lots,
    drawn, stay empty (25 for 2,000). A building keeps 0.12 to 0.25 of the lot pitch
    ``p`` (drawn per side) from its lot's edges, so streets are 0.24 to 0.5 ``p`` wide
    (4.7 to 9.8 m for 2,000 buildings, ``p`` = 19.6 m) and about 40 % of the ground is
    built on. Heights are uniform in 10 m to ``0.8 height`` (120 m at 150 m). Start and
    goal are in opposite corners of the ring street, ``0.03 size`` (30 m) from both
    sides and >= 30 m from the nearest lot, at mid-height, z in 0.25 to 0.4 ``height``
    (37.5 to 60 m), where most buildings are taller. The 30 m exceed the planners'
    default rho0 = E / 40 = 25 m: the bounds' faces repel within rho0, and a goal 15 m
    from two faces is not reached even in an empty 1 km box. A free route exists by
    construction: up to ``0.9 height``, 15 m above every roof, straight over the city,
    and down (see :func:`witness_path`).

    Scaling (:data:`CITY_SCALING`, set ``city-scaling``): the size stays fixed and the
    buildings get smaller (the lot pitch shrinks as ``1 / sqrt(n_buildings)``, the built
    fraction stays ~40 %). Then the bounds, hence every derived planner parameter (rho0,
    speed, time step, step budget, RRT step) and the start-goal distance are the same
    for every N, so planning time vs N isolates the cost of the obstacle count; growing
    the ground with ``sqrt(N)`` at constant density would lengthen the route and change
    rho0 = E / 40 with N, mixing path length and parameter drift into the measurement.

    >>> city(0, n_buildings=250) == city(0, n_buildings=250)
    True
    >>> len(city(0, n_buildings=250).obstacles)
    250
    """
    obstacles, start, goal, _ = _city_layout(seed, n_buildings, size, height, clearance)
    name = f"city-{n_buildings}-s{seed}"
    meta = {
        "generator": "city",
        "seed": seed,
        "n_buildings": n_buildings,
        "size": float(size),
        "height": float(height),
    }
    bounds = Bounds((0.0, 0.0, 0.0), (float(size), float(size), float(height)))
    return _scenario(name, seed, bounds, start, goal, clearance, obstacles, meta)


def _city_layout(
    seed: int, n_buildings: int, size: float, height: float, clearance: float
) -> tuple[list[Box], Point, Point, list[Point]]:
    _check_seed(seed)
    s, top = float(size), float(height)
    if not (n_buildings >= 1 and top > 20.0 and clearance >= 0.0):
        raise ValueError("need n_buildings >= 1, height > 20 m and clearance >= 0")
    g = math.ceil(math.sqrt(n_buildings))
    border = 0.06 * s
    pitch = (s - 2 * border) / g
    if not 0.12 * pitch > clearance:
        raise ValueError("lots too small for the clearance: streets would be closed")
    rng = np.random.default_rng(seed)
    empty = set(rng.choice(g * g, g * g - n_buildings, replace=False).tolist())
    margins = rng.uniform(0.12, 0.25, (g * g, 4)) * pitch  # x low, x high, y low, y high
    heights = rng.uniform(10.0, 0.8 * top, g * g)
    z0, z1 = (float(v) for v in rng.uniform(0.25, 0.4, 2) * top)
    buildings: list[Box] = []
    for k, (i, j) in enumerate(itertools.product(range(g), range(g))):
        if k in empty:
            continue
        m = margins[k]
        lo = (border + i * pitch + m[0], border + j * pitch + m[2], 0.0)
        hi = (border + (i + 1) * pitch - m[1], border + (j + 1) * pitch - m[3], heights[k])
        buildings.append(Box(_point(lo), _point(hi)))
    a, b = border / 2, s - border / 2
    start: Point = (a, a, z0)
    goal: Point = (b, b, z1)
    over = 0.9 * top
    route = [start, (a, a, over), (b, b, over), goal]
    return buildings, start, goal, route


# --------------------------------------------------------------------------- witness


def witness_path(scenario: Scenario) -> FloatArray:
    """A collision-free polyline (N, 3) from start to goal, built with the scenario.

    For scenarios of :func:`bug_trap`, :func:`stacked_floors`, :func:`window_wall` and
    :func:`city` (read from ``meta``); it keeps >= 1 m from every obstacle, so it is
    free for any clearance those generators accept. Its length bounds the optimum.
    Raises ValueError for other scenarios (a forest has no route by construction).

    >>> s = window_wall(0)
    >>> s.world.path_free(witness_path(s))
    True
    """
    m = scenario.meta
    kind = m.get("generator")
    c = scenario.clearance
    route: list[Point]
    if kind == "bug_trap":
        route = _bug_trap_layout(m["seed"], m["size"], c)[3]
    elif kind == "stacked_floors":
        route = _floors_layout(m["seed"], m["n_floors"], m["size"], c)[3]
    elif kind == "window_wall":
        route = _window_layout(m["seed"], m["size"], c)[3]
    elif kind == "city":
        route = _city_layout(m["seed"], m["n_buildings"], m["size"], m["height"], c)[3]
    else:
        raise ValueError(f"no witness path for generator {kind!r}")
    return np.array(route, dtype=np.float64)


# --------------------------------------------------------------------------- sets


def bug_trap_set(seed: int) -> list[Scenario]:
    """Bug traps of seeds ``seed`` to ``seed + 2``."""
    return [bug_trap(seed + i) for i in range(3)]


def floors_set(seed: int) -> list[Scenario]:
    """Stacked floors of seeds ``seed`` to ``seed + 2``."""
    return [stacked_floors(seed + i) for i in range(3)]


def window_set(seed: int) -> list[Scenario]:
    """Window walls of seeds ``seed`` to ``seed + 2``."""
    return [window_wall(seed + i) for i in range(3)]


def big_forest_set(n_spheres: int, seed: int) -> list[Scenario]:
    """Big forests of ``n_spheres`` spheres, seeds ``seed`` to ``seed + 2``."""
    return [big_forest(n_spheres, seed + i) for i in range(3)]


def city_set(seed: int) -> list[Scenario]:
    """One 2,000-building city of seed ``seed``."""
    return [city(seed)]


def city_scaling_set(seed: int) -> list[Scenario]:
    """Cities of seed ``seed`` with :data:`CITY_SCALING` buildings, all 1 km x 1 km."""
    return [city(seed, n_buildings=n) for n in CITY_SCALING]


def _forest_binding(n: int) -> Callable[[int], list[Scenario]]:
    return lambda seed: big_forest_set(n, seed)


#: set name -> function of a root seed returning a few scenarios
HARD_SETS: dict[str, Callable[[int], list[Scenario]]] = {
    "bug-trap": bug_trap_set,
    "floors": floors_set,
    "window": window_set,
    **{f"forest-{n}": _forest_binding(n) for n in FOREST_SIZES},
    "city": city_set,
    "city-scaling": city_scaling_set,
}


# --------------------------------------------------------------------------- helpers


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise ValueError("seed must be >= 0")


def _check_room(seed: int, size: float, clearance: float) -> None:
    """The checks of the single-room layouts (bug trap, window wall)."""
    _check_seed(seed)
    if not (size >= 24.0 and 0.0 <= clearance < 1.0):
        raise ValueError("need size >= 24 m and 0 <= clearance < 1 m")


def _point(p: Sequence[float] | FloatArray) -> Point:
    return (float(p[0]), float(p[1]), float(p[2]))


def _plate_with_hole(
    axis: int, span: Span, outer_lo: Span, outer_hi: Span, hole_lo: Span, hole_hi: Span
) -> list[Box]:
    """A plate normal to ``axis`` (from ``span[0]`` to ``span[1]`` on it) covering
    ``outer_lo``..``outer_hi`` on the two other axes (in increasing order) except the
    rectangle ``hole_lo``..``hole_hi``: four boxes, two full-length strips either side
    of the hole along the first other axis and two short ones across the second."""
    if not all(
        o0 < h0 < h1 < o1
        for o0, h0, h1, o1 in zip(outer_lo, hole_lo, hole_hi, outer_hi, strict=True)
    ):
        raise ValueError("the hole must lie strictly inside the plate")
    b, c = (k for k in range(3) if k != axis)

    def box(rb: Span, rc: Span) -> Box:
        lo, hi = [0.0] * 3, [0.0] * 3
        lo[axis], hi[axis] = span
        lo[b], hi[b] = rb
        lo[c], hi[c] = rc
        return Box(_point(lo), _point(hi))

    (ob0, oc0), (ob1, oc1) = outer_lo, outer_hi
    (hb0, hc0), (hb1, hc1) = hole_lo, hole_hi
    return [
        box((ob0, hb0), (oc0, oc1)),
        box((hb1, ob1), (oc0, oc1)),
        box((hb0, hb1), (oc0, hc0)),
        box((hb0, hb1), (hc1, oc1)),
    ]


def _scenario(
    name: str,
    seed: int,
    bounds: float | Bounds,
    start: Point,
    goal: Point,
    clearance: float,
    obstacles: Sequence[Box],
    meta: dict[str, object],
) -> Scenario:
    if isinstance(bounds, float):
        bounds = Bounds((0.0, 0.0, 0.0), (bounds, bounds, bounds))
    return Scenario(
        name=name,
        bounds=bounds,
        start=start,
        goal=goal,
        clearance=float(clearance),
        # cast: Obstacle declares `kind` settable, the frozen shapes have it read-only
        obstacles=cast(tuple[Obstacle, ...], tuple(obstacles)),
        seed=seed,
        meta={**meta, "clearance": float(clearance)},
        source=f"generator:{name}",
    )
