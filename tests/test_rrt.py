"""RRT pre-planner, shortcutting and waypoints."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref_np
from conftest import obstacles
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.core.geometry import Box, Cylinder, Obstacle
from apfplan.core.world import Bounds, World
from apfplan.planning.rrt import cut_waypoints, path_length, rrt, rrt_connect, shortcut_path
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.sets import SETS

B = Bounds((-5, -5, -5), (5, 5, 5))
START, GOAL = np.array([-4.5, -4.5, -4.5]), np.array([4.5, 4.5, 4.5])


def _world(obs: list[Obstacle]) -> World | None:
    w = World(B, tuple(obs), clearance=0.05)
    return w if w.points_free(np.stack([START, GOAL])).all() else None


@given(st.lists(obstacles(), max_size=6), st.integers(0, 1000))
def test_rrt_edges_free_and_shortcut_never_longer(obs: list[Obstacle], seed: int) -> None:
    w = _world(obs)
    if w is None:
        return
    r = rrt(w, START, GOAL, np.random.default_rng(seed), step=1.0, max_iter=3000)
    child = np.flatnonzero(r.parents >= 0)
    assert w.segments_free(r.nodes[r.parents[child]], r.nodes[child]).all()
    if not r.success:
        assert len(r.path) == 0
        return
    assert np.array_equal(r.raw_path[0], START) and np.array_equal(r.raw_path[-1], GOAL)
    assert w.path_free(r.raw_path) and w.path_free(r.path)
    assert path_length(r.path) <= path_length(r.raw_path) + 1e-9
    assert np.array_equal(r.waypoints[-1], GOAL)
    gaps = np.linalg.norm(np.diff(np.vstack([START, r.waypoints]), axis=0), axis=1)
    assert np.all(gaps <= 1.0 + 1e-9)


def test_shortcut_keeps_a_collision_free_path() -> None:
    sc = load_scenario("paper")
    r = rrt(sc.world, sc.start_array, sc.goal_array, np.random.default_rng(0), step=0.5)
    again = shortcut_path(sc.world, r.raw_path)
    assert np.array_equal(again, r.path)
    assert len(r.path) < len(r.raw_path)


def test_waypoints_lie_on_path_at_spacing() -> None:
    path = np.array([[0.0, 0, 0], [3, 0, 0], [3, 4, 0]])
    w = cut_waypoints(path, 2.0)
    assert w.tolist() == [[2, 0, 0], [3, 1, 0], [3, 3, 0], [3, 4, 0]]


def test_same_seed_same_bits_and_failure_is_a_status() -> None:
    sc = load_scenario("paper")
    a = rrt(sc.world, sc.start_array, sc.goal_array, np.random.default_rng(7), step=0.5)
    b = rrt(sc.world, sc.start_array, sc.goal_array, np.random.default_rng(7), step=0.5)
    assert np.array_equal(a.nodes, b.nodes) and np.array_equal(a.path, b.path)
    sealed = load_scenario("sealed")
    r = rrt(
        sealed.world,
        sealed.start_array,
        sealed.goal_array,
        np.random.default_rng(0),
        step=0.5,
        max_iter=400,
    )
    assert not r.success and r.iterations == 400


# --------------------------------------------------------------------------- RRT-Connect


@given(st.lists(obstacles(), max_size=6), st.integers(0, 1000))
@settings(deadline=None)
def test_rrt_connect_edges_free_and_path_certified(obs: list[Obstacle], seed: int) -> None:
    w = _world(obs)
    if w is None:
        return
    r = rrt_connect(w, START, GOAL, np.random.default_rng(seed), step=2.0, max_iter=2000, refine=3)
    child = np.flatnonzero(r.parents >= 0)
    assert w.segments_free(r.nodes[r.parents[child]], r.nodes[child]).all()
    if not r.success:
        assert len(r.path) == 0 and r.iterations == 2000
        return
    assert np.array_equal(r.raw_path[0], START) and np.array_equal(r.raw_path[-1], GOAL)
    assert w.path_free(r.raw_path) and w.path_free(r.path)
    assert path_length(r.path) <= path_length(r.raw_path) + 1e-9
    assert np.array_equal(r.path[0], START) and np.array_equal(r.path[-1], GOAL)


@pytest.mark.parametrize(
    "name", ["paper", "trap", "urban", "bug-trap", "floors", "forest-150", "voxel", "city"]
)
def test_rrt_connect_compiled_and_python_grow_the_same_trees(name: str) -> None:
    sc = SETS[name](0)[0]
    w, args = sc.world, (sc.start_array, sc.goal_array)
    step = sc.world.bounds.extent / 5
    compiled = rrt_connect(w, *args, np.random.default_rng(3), step=step, max_iter=3000, refine=3)
    python = ref_np.rrt_connect(
        w, *args, np.random.default_rng(3), step=step, max_iter=3000, refine=3
    )
    assert compiled.iterations == python.iterations
    assert np.array_equal(compiled.nodes, python.nodes)
    assert np.array_equal(compiled.parents, python.parents)
    assert np.array_equal(compiled.raw_path, python.raw_path)
    assert np.allclose(compiled.path, python.path, atol=1e-12)
    assert np.allclose(compiled.waypoints, python.waypoints, atol=1e-12)


def test_compiled_segment_verdicts_are_those_of_the_kernels_distances() -> None:
    # the edge and roll-out tests use allocation-free, early-leaving verdicts of the
    # exact distances
    from apfplan._engine import kernels as K

    rng = np.random.default_rng(0)
    work = np.empty(16)
    for _ in range(4000):
        a, b, c = rng.uniform(-3, 3, (3, 3))
        if rng.random() < 0.3:  # axis-parallel or degenerate segments
            b[rng.integers(3)] = a[rng.integers(3)]
        h = rng.uniform(0, 2, 3) * (rng.random(3) < 0.9)  # some flat boxes
        r = float(rng.choice([0.0, 0.3]))
        box = max(np.sqrt(max(K._box_sqdist(a, b, c, h), 0.0)) - r, 0.0)
        cyl = max(np.sqrt(max(K._cylinder_sqdist(a, b, c, h[0], h[2]), 0.0)) - r, 0.0)
        # margins about the distances themselves, where the verdicts flip
        for m in (0.0, 0.1, box, np.nextafter(box, -1.0), np.nextafter(box, 9.0), 0.5 * box):
            assert K._box_clear(a, b, c, h, r, m, work) == (box > m)
        for m in (0.0, 0.1, cyl, np.nextafter(cyl, -1.0), np.nextafter(cyl, 9.0), 0.5 * cyl):
            assert K._cylinder_clear(a, b, c, h[0], h[2], r, m, work) == (cyl > m)


@pytest.mark.parametrize("name", ["paper", "forest-150", "urban", "voxel", "city"])
def test_compiled_edge_test_on_the_grid_agrees_with_the_world(name: str) -> None:
    from apfplan._engine import rrt_kernels as RK
    from apfplan.core.world import packed_shapes as _packed

    w = SETS[name](0)[0].world
    packed = _packed(w)
    rng = np.random.default_rng(1)
    lo, hi = w.bounds.lo, w.bounds.hi
    pad = 0.05 * (hi - lo)
    a = rng.uniform(lo - pad, hi + pad, (600, 3))  # some start outside the bounds
    scale = rng.choice([0.02, 0.2, 1.0], size=(600, 1))
    b = np.clip(a + scale * rng.uniform(lo - hi, hi - lo, (600, 3)), lo, hi)
    mark, work = RK.scratch(len(w.shapes))
    got = [RK._edge_free(a[k], b[k], *packed, mark, work) for k in range(len(a))]
    # the end is in the bounds; the kernel leaves the start to its callers
    assert got == (w.segment_distances(a, b) > w.clearance).tolist()
    assert 0 < sum(got) < len(got)


def test_rrt_connect_takes_the_straight_line_when_it_is_free_and_fails_as_a_status() -> None:
    w = World(B)
    r = rrt_connect(w, START, GOAL, np.random.default_rng(0), step=1.0)
    assert r.success and r.iterations == 0 and r.path.tolist() == [START.tolist(), GOAL.tolist()]
    # the goal's corner of the bounds walled off by three slabs
    sealed_goal = np.array([4.9, 4.9, 4.9])
    boxed = World(
        B,
        tuple(
            Box(lo, hi)
            for lo, hi in [
                ((3.0, 3.0, 3.0), (5.0, 5.0, 3.5)),
                ((3.0, 3.0, 3.0), (5.0, 3.5, 5.0)),
                ((3.0, 3.0, 3.0), (3.5, 5.0, 5.0)),
            ]
        ),
        clearance=0.05,
    )
    assert boxed.points_free(sealed_goal[None])[0]
    r = rrt_connect(boxed, START, sealed_goal, np.random.default_rng(0), step=1.0, max_iter=500)
    assert not r.success and r.iterations == 500 and len(r.waypoints) == 0


@pytest.mark.parametrize("far", [1.0, 1e4])
def test_compiled_edge_test_near_the_clearance_agrees_with_the_world(far: float) -> None:
    # segments along a box face or past a cylinder at about the clearance, where the
    # kernel's quick test of the bounding boxes hands over to the exact one
    from apfplan._engine import rrt_kernels as RK
    from apfplan.core.world import packed_shapes as _packed

    o = np.array([far, far, far])

    def at(x: float, y: float, z: float) -> np.ndarray:
        return o + np.array([x, y, z])

    w = World(
        Bounds(tuple(o - 10), tuple(o + 10)),
        (
            Box(tuple(at(-1, -1, -1)), tuple(at(1, 2, 3))),
            Cylinder((far + 5, far), 0.5, far - 2, far + 2),
        ),
        clearance=0.1,
    )
    packed = _packed(w)
    qpad = packed[1][11]
    rng = np.random.default_rng(2)
    offsets = 0.1 + qpad * np.concatenate(
        [[-1e-6, 0.0, 1e-6, 0.5, 1.0, 1.001, 2.0], rng.uniform(-3, 3, 40)]
    )
    a, b = [], []
    for d in offsets:
        for lift in (0.0, 1e-3, 0.3):
            a += [at(-3, -3, 3 + d), at(5.5 + d, -3, -1), at(2, 2 + d, 4)]
            b += [at(3, 3, 3 + d + lift), at(5.5 + d + lift, 3, 1), at(-2, 2 + d + lift, -4)]
    a, b = np.array(a), np.array(b)
    mark, work = RK.scratch(len(w.shapes))
    got = [RK._edge_free(a[k], b[k], *packed, mark, work) for k in range(len(a))]
    assert got == (w.segment_distances(a, b) > w.clearance).tolist()
    assert 0 < sum(got) < len(got)


# --------------------------------------------------------------------------- taut gauge


@given(st.lists(obstacles(), max_size=6), st.integers(0, 1000), st.integers(0, 4))
@settings(deadline=None)
def test_taut_length_is_a_free_path_between_the_line_and_the_route(
    obs: list[Obstacle], seed: int, rounds: int
) -> None:
    from apfplan.planning.rrt import taut_length

    w = _world(obs)
    if w is None:
        return
    r = rrt_connect(w, START, GOAL, np.random.default_rng(seed), step=2.0, max_iter=2000)
    if not r.success:
        return
    length = taut_length(w, r.path, rounds)
    assert float(np.linalg.norm(GOAL - START)) - 1e-9 <= length <= path_length(r.path) + 1e-9
    if rounds == 0:
        assert length == path_length(r.path)
    # one pass by hand: every edge of the cut path is free (the invariant the gauge
    # rests on: it measures paths the UAV could take)
    cut = ref_np.corner_cut(w, r.path)
    assert np.array_equal(cut[0], START) and np.array_equal(cut[-1], GOAL)
    assert w.path_free(cut) and w.path_free(ref_np.greedy_shortcut(w, cut))
    assert path_length(cut) <= path_length(r.path) + 1e-9


@pytest.mark.parametrize("name", ["trap", "urban", "bug-trap", "floors", "forest-150", "city"])
def test_taut_length_compiled_and_python_agree(name: str) -> None:
    from apfplan.planning.rrt import taut_length

    sc = SETS[name](0)[0]
    w = sc.world
    r = rrt_connect(
        w, sc.start_array, sc.goal_array, np.random.default_rng(1),
        step=w.bounds.extent / 5, max_iter=5000, refine=3,
    )  # fmt: skip
    assert r.success
    compiled = [taut_length(w, r.path, k) for k in (0, 1, 2, 8)]
    python = [ref_np.taut_length(w, r.path, k) for k in (0, 1, 2, 8)]
    assert np.allclose(compiled, python, rtol=1e-12, atol=0)
    assert compiled[0] >= compiled[1] >= compiled[2] >= compiled[3]
    if name in ("trap", "urban", "bug-trap"):
        # round obstacles' corners the refined route still has slack
        assert compiled[2] < 0.99 * compiled[0]
