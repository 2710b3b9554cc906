"""Harder benchmark sets: bug trap, stacked floors, window wall, big forests, city."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy import ndimage

from apfplan.core.geometry import Box
from apfplan.core.result import Status
from apfplan.planning.planners import PLANNERS, plan
from apfplan.planning.rrt import rrt
from apfplan.scenario import sets as scenario_sets
from apfplan.scenario.hard_sets import (
    CITY_SCALING,
    FOREST_SIZES,
    HARD_SETS,
    OPENING,
    big_forest,
    bug_trap,
    city,
    stacked_floors,
    window_wall,
    witness_path,
)
from apfplan.scenario.schema import parse_scenario
from apfplan.scenario.types import Scenario

GENERATORS: dict[str, Callable[..., Scenario]] = {
    "bug_trap": bug_trap,
    "stacked_floors": stacked_floors,
    "window_wall": window_wall,
    "city": city,
}


def _validates(s: Scenario) -> None:
    again = parse_scenario(s.to_dict(), "x")
    assert dataclasses.replace(again, source=s.source) == s
    assert s.world.points_free([s.start, s.goal]).all()


def _boxes(s: Scenario) -> list[Box]:
    boxes = [o for o in s.obstacles if isinstance(o, Box)]
    assert len(boxes) == len(s.obstacles)
    return boxes


def _rebuilt(s: Scenario) -> Scenario:
    meta = dict(s.meta)
    return GENERATORS[meta.pop("generator")](**meta)


def _connected(s: Scenario, extra: tuple[Box, ...] = (), cell: float = 0.5) -> bool:
    """Start and goal in the same 6-connected component of free voxel centres."""
    world = dataclasses.replace(s, obstacles=s.obstacles + extra).world
    lo, hi = world.bounds.lo, world.bounds.hi
    axes = [np.arange(a + cell / 2, b, cell) for a, b in zip(lo, hi, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    free = world.points_free(grid.reshape(-1, 3)).reshape(grid.shape[:3])
    labels, _ = ndimage.label(free)
    ends = [tuple(np.floor((np.array(p) - lo) / cell).astype(int)) for p in (s.start, s.goal)]
    a, b = (int(labels[e]) for e in ends)
    assert a > 0 and b > 0  # both ends' voxels are free
    return a == b


# --------------------------------------------------------------------------- every generator


@pytest.mark.parametrize(
    "make",
    [bug_trap, stacked_floors, window_wall, lambda seed: city(seed, n_buildings=250)],
    ids=["bug-trap", "floors", "window", "city"],
)
def test_deterministic_valid_and_rebuilt_from_meta(make: Callable[[int], Scenario]) -> None:
    s = make(0)
    assert s == make(0)
    assert s.obstacles != make(1).obstacles
    assert s.name.endswith("-s0") and s.source == f"generator:{s.name}" and s.seed == 0
    _validates(s)
    assert _rebuilt(s) == s
    # a route exists by construction, with a margin beyond the clearance
    path = witness_path(s)
    assert np.array_equal(path[0], s.start) and np.array_equal(path[-1], s.goal)
    assert s.world.path_free(path)
    assert s.world.segments_free(path[:-1], path[1:], extra=0.5).all()
    # and the straight line is blocked
    assert not s.world.segments_free(s.start, s.goal)[0]


@pytest.mark.parametrize("make", [bug_trap, stacked_floors, window_wall])
@pytest.mark.parametrize("seed", range(1, 8))
def test_witness_free_for_many_seeds(make: Callable[[int], Scenario], seed: int) -> None:
    s = make(seed)
    assert s.world.points_free([s.start, s.goal]).all()
    assert s.world.path_free(witness_path(s))
    assert not s.world.segments_free(s.start, s.goal)[0]


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="seed"):
        bug_trap(-1)
    with pytest.raises(ValueError, match="size"):
        window_wall(0, size=10.0)
    with pytest.raises(ValueError, match="storeys"):
        stacked_floors(0, n_floors=6)
    with pytest.raises(ValueError, match="no witness"):
        witness_path(big_forest(500, 0))


# --------------------------------------------------------------------------- bug trap


def test_bug_trap_tunnel_reaches_into_the_chamber() -> None:
    s = bug_trap(0)
    boxes = _boxes(s)
    assert len(boxes) == 13
    lo = np.min([b.min for b in boxes], axis=0)
    hi = np.max([b.max for b in boxes], axis=0)
    # the chamber is closed and clear of the bounds by > 4 m on every side
    assert (lo - np.array(s.bounds.min) > 4.0).all() and (np.array(s.bounds.max) - hi > 4.0).all()
    assert (np.array(s.start) > lo).all() and (np.array(s.start) < hi).all()
    assert s.goal[0] > hi[0]
    # the -x wall's four boxes end at the interior face; the tube starts there
    inner_x = min(b.max[0] for b in boxes)
    tube = [b for b in boxes if b.min[0] == inner_x]
    assert len(tube) == 4
    mouth = max(b.max[0] for b in tube)
    far_x = max(b.min[0] for b in boxes)  # the +x wall's interior face
    assert 0.3 - 1e-9 <= (mouth - inner_x) / (far_x - inner_x) <= 0.45 + 1e-9
    assert s.start[0] >= mouth + 2.5
    # the tube's inner side (its outer size less two wall thicknesses) is 4 to 5 m
    tlo = np.min([b.min for b in tube], axis=0)
    thi = np.max([b.max for b in tube], axis=0)
    t = tube[0].max[2] - tube[0].min[2]
    inner = thi[1:] - tlo[1:] - 2 * t
    assert (inner >= OPENING[0] - 1e-9).all() and (inner <= OPENING[1] + 1e-9).all()
    # the tube is the only way out: free space connects start and goal, a plug across
    # the tube's mouth (inside the chamber) cuts them apart
    assert _connected(s)
    plug = Box((mouth - 0.5, tlo[1], tlo[2]), (mouth, thi[1], thi[2]))
    assert not _connected(s, (plug,))


def test_traditional_apf_is_caught_in_the_bug_trap() -> None:
    assert plan(bug_trap(0), "traditional").status is not Status.REACHED


# --------------------------------------------------------------------------- floors


@pytest.mark.parametrize("seed", range(3))
def test_floors_slabs_and_windows(seed: int) -> None:
    s = stacked_floors(seed)
    n = s.meta["n_floors"]
    assert n in (3, 4)
    boxes = _boxes(s)
    assert len(boxes) == 4 * n
    size = s.bounds.max[0]
    slabs = [boxes[4 * i : 4 * i + 4] for i in range(n)]
    assert s.start[2] < min(b.min[2] for b in slabs[0])
    assert s.goal[2] > max(b.max[2] for b in slabs[-1])
    centres = []
    for slab in slabs:
        # the four boxes tile the whole bounds except one square window of 4 to 5 m
        area = sum((b.max[0] - b.min[0]) * (b.max[1] - b.min[1]) for b in slab)
        x0, x1 = slab[0].max[0], slab[1].min[0]
        y0, y1 = slab[2].max[1], slab[3].min[1]
        assert x1 - x0 == pytest.approx(y1 - y0)
        assert OPENING[0] <= x1 - x0 <= OPENING[1]
        assert area == pytest.approx(size * size - (x1 - x0) * (y1 - y0))
        assert min(b.min[0] for b in slab) == 0.0 and max(b.max[0] for b in slab) == size
        # a vertical segment through the window's centre crosses the slab freely
        c = ((x0 + x1) / 2, (y0 + y1) / 2)
        z0, z1 = slab[0].min[2] - 1.0, slab[0].max[2] + 1.0
        assert s.world.segments_free((*c, z0), (*c, z1))[0]
        off = (x0 + 0.05, c[1], z0)  # next to the window's edge: blocked
        assert not s.world.segments_free(off, (off[0], off[1], z1))[0]
        centres.append(c)
    assert all(math.dist(a, b) >= 10.0 for a, b in itertools.pairwise(centres))
    assert s.world.path_free(witness_path(s))


def test_floors_explicit_count_keeps_the_stream() -> None:
    s = stacked_floors(0)
    assert stacked_floors(0, n_floors=s.meta["n_floors"]) == s
    assert len(stacked_floors(0, n_floors=2).obstacles) == 8


# --------------------------------------------------------------------------- window wall


@pytest.mark.parametrize("seed", range(3))
def test_window_off_the_line(seed: int) -> None:
    s = window_wall(seed)
    wall = _boxes(s)
    assert len(wall) == 4
    size = s.bounds.max[0]
    y0, y1 = wall[0].max[1], wall[1].min[1]
    z0, z1 = wall[2].max[2], wall[3].min[2]
    assert OPENING[0] <= y1 - y0 <= OPENING[1] and y1 - y0 == pytest.approx(z1 - z0)
    assert min(y0, z0) >= 2.0 and max(y1, z1) <= size - 2.0
    xa, xb = wall[0].min[0], wall[0].max[0]
    assert 0.5 <= xb - xa <= 1.0
    # where the start-goal line crosses the wall it is >= 2 m from the window
    f = ((xa + xb) / 2 - s.start[0]) / (s.goal[0] - s.start[0])
    cy = s.start[1] + f * (s.goal[1] - s.start[1])
    cz = s.start[2] + f * (s.goal[2] - s.start[2])
    gap = math.hypot(max(y0 - cy, 0.0, cy - y1), max(z0 - cz, 0.0, cz - z1))
    assert gap >= 2.0
    wy, wz = (y0 + y1) / 2, (z0 + z1) / 2
    assert s.world.segments_free((xa - 1.0, wy, wz), (xb + 1.0, wy, wz))[0]


def test_improved_flies_through_the_window() -> None:
    assert plan(window_wall(0), "improved").status is Status.REACHED


# --------------------------------------------------------------------------- forests


@pytest.mark.parametrize("n", sorted(FOREST_SIZES))
def test_big_forest_and_rrt(n: int) -> None:
    s = big_forest(n, 0)
    assert s == big_forest(n, 0) and len(s.obstacles) == n
    assert s.bounds.max == (FOREST_SIZES[n],) * 3
    assert s.name == f"forest-{n}-s0"
    _validates(s)
    step = FOREST_SIZES[n] / 20
    r = rrt(s.world, s.start, s.goal, np.random.default_rng(0), step=step, max_iter=5000)
    assert r.success and s.world.path_free(r.path)


# --------------------------------------------------------------------------- city


def test_city_2000() -> None:
    s = city(0)
    boxes = _boxes(s)
    assert len(boxes) == 2000 and s.name == "city-2000-s0"
    assert s.bounds.max == (1000.0, 1000.0, 150.0)
    assert all(b.min[2] == 0.0 and 10.0 <= b.max[2] <= 120.0 for b in boxes)
    # start and goal in opposite corners, >= 30 m from the sides, at mid-height
    assert s.start[:2] == (30.0, 30.0) and s.goal[:2] == (970.0, 970.0)
    assert all(37.5 <= p[2] <= 60.0 for p in (s.start, s.goal))
    foot = np.array([[b.min[0], b.min[1], b.max[0], b.max[1]] for b in boxes])
    assert (foot[:, 2:] - foot[:, :2] >= 0.5 * 880 / 45 - 1e-9).all()  # footprint >= half a lot
    assert s.world.points_free([s.start, s.goal]).all()
    assert s.world.path_free(witness_path(s))
    _validates(s)


def test_city_scaling_keeps_the_bounds() -> None:
    family = HARD_SETS["city-scaling"](0)
    assert [len(s.obstacles) for s in family] == list(CITY_SCALING)
    assert len({s.bounds for s in family}) == 1
    assert len({s.start[:2] + s.goal[:2] for s in family}) == 1
    params = {PLANNERS["paper"].resolve(s.planner_params(), s.world) for s in family}
    assert len(params) == 1  # every derived planner parameter is the same for every N


def test_rrt_crosses_the_smallest_city() -> None:
    s = city(0, n_buildings=CITY_SCALING[0])
    r = rrt(s.world, s.start, s.goal, np.random.default_rng(0), step=50.0, max_iter=5000)
    assert r.success and s.world.path_free(r.path)


# --------------------------------------------------------------------------- sets


def test_sets_registered() -> None:
    assert set(HARD_SETS) == {
        "bug-trap",
        "floors",
        "window",
        "forest-500",
        "forest-1000",
        "city",
        "city-scaling",
    }
    for name, make in HARD_SETS.items():
        assert scenario_sets.SETS[name] is make


@pytest.mark.parametrize("name", ["bug-trap", "floors", "window", "forest-500", "forest-1000"])
def test_sets_deterministic_valid_and_solvable(name: str) -> None:
    scenarios = HARD_SETS[name](0)
    assert len(scenarios) == 3 and scenarios == HARD_SETS[name](0)
    assert [s.seed for s in scenarios] == [0, 1, 2]
    assert len({s.name for s in scenarios}) == 3
    for s in scenarios:
        _validates(s)
    # an RRT with the planners' step finds a way (a larger budget than the default 5,000
    # samples: threading 3 or 4 windows takes up to ~15,000)
    s = scenarios[0]
    p = PLANNERS["paper"].resolve(s.planner_params(), s.world)
    r = rrt(
        s.world, s.start, s.goal, np.random.default_rng(0), step=p.preplan.rrt_step, max_iter=40000
    )
    assert r.success and s.world.path_free(r.path)


def test_city_sets() -> None:
    assert [s.name for s in HARD_SETS["city"](1)] == ["city-2000-s1"]
    assert [s.name for s in HARD_SETS["city-scaling"](1)] == [f"city-{n}-s1" for n in CITY_SCALING]
