"""The compiled engine agrees with the numpy references (``tests/reference.py``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import reference as ref_np
from conftest import obstacles
from hypothesis import given
from hypothesis import strategies as st

from apfplan import Status
from apfplan._engine import kernels as K
from apfplan.core import world as W
from apfplan.core.geometry import Obstacle, pack, segment_distance
from apfplan.planning.planners import PLANNERS, plan, rollout
from apfplan.scenario.schema import load_scenario


@given(st.lists(obstacles(), min_size=1, max_size=6), st.integers(0, 2**31))
def test_point_and_segment_kernels_agree(obs: list[Obstacle], seed: int) -> None:
    """The world's compiled shape queries (``apfplan.core.world``'s brute-force scans) and
    the point kernel against their numpy references."""
    shapes = pack(obs)
    rng = np.random.default_rng(seed)
    p = rng.uniform(-3, 3, 3)
    d1, g1 = K.sd_grad_point(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)
    d2, g2 = ref_np.sd_grad_point(p, shapes)
    assert np.allclose(d1, d2, atol=1e-12) and np.allclose(g1, g2, atol=1e-12)
    k = len(shapes)
    a, b = rng.uniform(-3, 3, (k, 3)), rng.uniform(-3, 3, (k, 3))
    assert np.allclose(
        segment_distance(a, b, shapes),
        ref_np.segment_distance_pairs(a, b, shapes),
        atol=1e-9,
    )
    brad = shapes.bounding_radius
    a, b = rng.uniform(-3, 3, (5, 3)), rng.uniform(-3, 3, (5, 3))
    m1 = W._segments_min_distance(a, b, shapes, brad, 0.3)
    m2 = ref_np.segments_min_distance(a, b, shapes, brad, 0.3)
    assert np.array_equal(np.isinf(m1), np.isinf(m2))
    assert np.allclose(m1[np.isfinite(m1)], m2[np.isfinite(m2)], atol=1e-9)
    assert set(W._near_point(p, shapes, brad, 0.5)) == set(ref_np.near_point(p, shapes, brad, 0.5))
    points = rng.uniform(-3, 3, (8, 3))
    s1, i1 = W._nearest_shape(points, shapes)
    s2, _ = ref_np.nearest_shape(points, shapes)
    assert np.allclose(s1, s2, atol=1e-12)
    # the index names a nearest shape (the same one, or one as near to rounding)
    for q, j, d in zip(points, i1, s2, strict=True):
        assert abs(ref_np.sd_grad_point(q, shapes)[0][j] - d) <= 1e-12
    nodes = rng.uniform(-3, 3, (12, 3))
    n = int(rng.integers(1, 13))
    assert np.array_equal(K.nearest_nodes(points, nodes, n), ref_np.nearest_nodes(points, nodes, n))


def _both_twins(sc: Any, ref: Any) -> tuple[Any, Any]:
    """The compiled and the numpy roll-out of ``ref``'s waypoints and parameters."""
    args = (sc.world, sc.start_array, sc.goal_array, ref.waypoints, ref.params)
    strategy = PLANNERS[ref.planner]
    return rollout(*args, strategy), ref_np.rollout_numpy(*args, strategy)


@pytest.mark.parametrize("name", ["paper", "forest-60"])
@pytest.mark.parametrize(
    ("planner", "approach"),
    [("traditional", None), ("guided", None), ("improved", True), ("improved", False)],
)
def test_compiled_rollout_matches_numpy(name: str, planner: str, approach: bool | None) -> None:
    sc = load_scenario(name)
    ref = plan(sc, planner, seed=1, approach_repulsion=approach)
    (s1, p1, v1), (s2, p2, v2) = _both_twins(sc, ref)
    assert s1 == s2
    assert p1.shape == p2.shape
    assert np.allclose(p1, p2, atol=1e-9) and np.allclose(v1, v2, atol=1e-9)


@pytest.mark.parametrize("homing", [True, False])
def test_compiled_rollout_matches_numpy_around_a_missed_goal(homing: bool) -> None:
    """Reading 19's turn and margin in both twins, on the city run whose UAV misses its
    goal (``tests/test_planners.py``): with ``goal_homing`` it homes on it, without it
    it orbits until the shock test stops it."""
    from apfplan.scenario.sets import SETS

    sc = next(s for s in SETS["city-scaling"](0) if s.name == "city-250-s0")
    ref = plan(sc, "improved", seed=3596990799, goal_homing=homing, stuck_retries=0)
    assert ref.status is (Status.REACHED if homing else Status.STUCK)
    (s1, p1, v1), (s2, p2, v2) = _both_twins(sc, ref)
    assert s1 == s2 == ref.status
    if not homing:
        # an orbit of some 1,800 steps: the twins' rounding (1e-9 m by step 770) grows
        # along it, so the shock test stops them some steps apart; compare the start
        p1, p2, v1, v2 = p1[:700], p2[:700], v1[:700], v2[:700]
    assert p1.shape == p2.shape
    assert np.allclose(p1, p2, atol=1e-9) and np.allclose(v1, v2, atol=1e-9)


def _geo(obs: list[Obstacle]) -> np.ndarray:
    from apfplan.core.world import Bounds, World

    return World(Bounds((-9, -9, -9), (9, 9, 9)), tuple(obs)).geo


@given(
    st.lists(obstacles(), min_size=1, max_size=6),
    st.integers(0, 2**31),
    st.floats(0.0, 1.0),
)
def test_step_segment_test_gives_the_exact_verdict(
    obs: list[Obstacle], seed: int, margin: float
) -> None:
    """The roll-out's segment test (bounding-sphere prefilter, quick accept, early
    exit) clears ``margin`` exactly when the exact distance to every shape exceeds it."""
    shapes = pack(obs)
    geo = _geo(obs)
    rng = np.random.default_rng(seed)
    every = np.arange(len(shapes))
    work = np.empty(16)
    for _ in range(10):
        a, b = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        exact = ref_np.segment_distance_pairs(
            np.broadcast_to(a, (len(shapes), 3)), np.broadcast_to(b, (len(shapes), 3)), shapes
        ).min()
        if abs(exact - margin) < 1e-9:
            continue  # a tie within rounding: either verdict is right
        qpad = 1e-5 * 10.0
        for idx, n in ((every, len(shapes)), (every, -1)):
            assert K._segment_clear(a, b, geo, idx, n, margin, qpad, work) == (exact > margin)


@given(st.lists(obstacles(), min_size=1, max_size=8), st.integers(0, 2**31))
def test_segment_shape_lists_are_supersets(obs: list[Obstacle], seed: int) -> None:
    """The list the roll-out keeps for its goal-line test holds every shape the
    brute-force prefilter would keep for any segment it is used for."""
    geo = _geo(obs)
    rng = np.random.default_rng(seed)
    q, goal = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
    margin, skin = 0.2, 0.5
    out = np.zeros(len(geo), dtype=np.intp)

    def near(a: np.ndarray, b: np.ndarray, m: float) -> set[int]:
        return set(out[: K._near_segment_into(out, a, b, geo, m)].tolist())

    kept = near(q, goal, margin + skin)
    step = rng.normal(size=3)
    p = q + rng.uniform(0, skin) * step / np.linalg.norm(step)  # within skin of q
    assert near(p, goal, margin) <= kept
    # the scan (squared distances, no division) keeps every shape the exact tests'
    # prefilter keeps
    ab = p - goal
    den = max(float(ab @ ab), 1e-300)
    for m in (margin, margin + skin):
        exact = {j for j in range(len(geo)) if K._near(*goal, *(p - goal), den, geo, j, m)}
        assert exact <= near(goal, p, m)


def _grid_world(obs: list[Obstacle]) -> tuple[Any, Any, Any, Any]:
    """An 8 m box world of ``obs`` (clearance 0.1 m), its edge-test grid, a scratch
    ``mark`` and a shape-index list for the grid kernels."""
    from apfplan.core.world import Bounds, World, edge_grid

    w = World(Bounds((-4, -4, -4), (4, 4, 4)), tuple(obs), clearance=0.1)
    mark, _ = K.scratch(len(w.shapes))
    return w, edge_grid(w), mark, np.zeros(len(w.shapes), dtype=np.intp)


@given(
    st.lists(obstacles(), min_size=1, max_size=40),
    st.integers(0, 2**31),
    st.floats(0.0, 3.0),
)
def test_grid_neighbour_list_holds_every_shape_within_the_radius(
    obs: list[Obstacle], seed: int, radius: float
) -> None:
    """The roll-out's force list, read from the edge-test grid: every shape whose
    surface comes within ``radius`` of the point is in it, in increasing order."""
    w, (fpar, ipar, cstart, citems), mark, out = _grid_world(obs)
    rng = np.random.default_rng(seed)
    for p in rng.uniform(-4, 4, (5, 3)):
        n = K._near_grid_into(out, p, w.geo, radius, fpar, ipar, cstart, citems, mark)
        got = out[:n].tolist()
        assert got == sorted(got)
        sd, _ = ref_np.sd_grad_point(p, w.shapes)
        assert set(np.flatnonzero(sd <= radius).tolist()) <= set(got)


@given(
    st.lists(obstacles(), min_size=1, max_size=40),
    st.integers(0, 2**31),
    st.floats(0.0, 3.0),
)
def test_free_flight_look_is_a_lower_bound_of_the_distance(
    obs: list[Obstacle], seed: int, radius: float
) -> None:
    """Free flight's look ahead (``_near_grid_min``): never more than the least exact
    distance (less the clearance) to any shape, equal to it when a shape is within the
    radius, and ``radius - clearance`` at most."""
    w, (fpar, ipar, cstart, citems), mark, out = _grid_world(obs)
    for p in np.random.default_rng(seed).uniform(-4, 4, (5, 3)):
        low = K._near_grid_min(out, p, w.geo, radius, 0.1, fpar, ipar, cstart, citems, mark)
        sd, _ = ref_np.sd_grad_point(p, w.shapes)
        true = float(np.min(sd)) - 0.1
        assert low <= true + 1e-12 and low <= radius - 0.1
        if float(np.min(sd)) <= radius:
            assert low == pytest.approx(true, abs=1e-12)


@given(
    st.lists(obstacles(), min_size=1, max_size=40),
    st.integers(0, 2**31),
    st.integers(2, 12),
)
def test_path_least_distance_on_the_grid_is_the_brute_force_one(
    obs: list[Obstacle], seed: int, n: int
) -> None:
    """The metrics' least distance of a polyline, read from the grid, is the least of
    every segment's exact distance to every shape."""
    from apfplan.core.world import Bounds, World, edge_grid

    w = World(Bounds((-4, -4, -4), (4, 4, 4)), tuple(obs), clearance=0.1)
    rng = np.random.default_rng(seed)
    p = rng.uniform(-4, 4, (n, 3))
    if rng.random() < 0.5:  # short steps, as a flight's
        p = p[0] + np.cumsum(rng.normal(scale=0.2, size=(n, 3)), axis=0)
    brute = float(np.min(w.segment_distances(p[:-1], p[1:], extra=1e3)))
    assert K.path_min_distance(p, w.geo, *edge_grid(w)) == brute
    # the certification reads it too: the verdict of every segment's exact test
    assert w.path_free(p) == bool(np.all(w.segments_free(p[:-1], p[1:])))


@given(
    st.lists(obstacles(), min_size=1, max_size=6),
    st.integers(0, 2**31),
    st.floats(1e-3, 1.0),
)
def test_scalar_blocker_tests_only_say_blocked_when_the_exact_distance_agrees(
    obs: list[Obstacle], seed: int, margin: float
) -> None:
    """``_surely_blocks`` (after the prefilter) and the hint test built on it decide
    "blocked" only for a shape within ``margin`` of the segment; segments aimed through
    the shapes' centres make them say so often."""
    shapes = pack(obs)
    geo = _geo(obs)
    rng = np.random.default_rng(seed)
    for _ in range(20):
        a = rng.uniform(-3, 3, 3)
        j = int(rng.integers(len(shapes)))
        b = (
            geo[j, :3] + rng.normal(scale=0.3, size=3)
            if rng.random() < 0.7
            else rng.uniform(-3, 3, 3)
        )
        ab = b - a
        den = max(float(ab @ ab), 1e-300)
        for k in range(len(shapes)):
            exact = ref_np.segment_distance_pairs(a[None], b[None], shapes.take(np.array([k])))[0]
            near = K._near(a[0], a[1], a[2], ab[0], ab[1], ab[2], den, geo, k, margin)
            if near and K._surely_blocks(a[0], a[1], a[2], ab[0], ab[1], ab[2], geo, k, margin):
                assert exact <= margin + 1e-9
            assert K._hint_blocks(a, b, geo, k, margin) == bool(
                near and K._surely_blocks(a[0], a[1], a[2], ab[0], ab[1], ab[2], geo, k, margin)
            )
        assert not K._hint_blocks(a, b, geo, -1, margin)


def test_scalar_blocker_test_decides_segments_through_each_kind_of_shape() -> None:
    from apfplan.core.geometry import Box, Cylinder, Sphere

    geo = _geo([Sphere((0, 0, 0), 1.0), Box((2, -1, -1), (4, 1, 1)), Cylinder((6, 0), 1, -1, 1)])
    through = {0: (-2.0, 0.0), 1: (1.5, 4.5), 2: (4.5, 7.5)}  # x from -> to, at y = z = 0.1
    for j, (x0, x1) in through.items():
        a, ab = np.array([x0, 0.1, 0.1]), np.array([x1 - x0, 0.0, 0.0])
        assert K._surely_blocks(*a, *ab, geo, j, 0.05)
        assert (
            not K._surely_blocks(*a, *ab, geo, j, 0.0) or j == 0
        )  # a box or cylinder: margin 0 is undecided
        assert K._hint_blocks(a, a + ab, geo, j, 0.05)
    # passing beside the box and the cylinder (2 m off their axis) leaves them undecided
    a, ab = np.array([1.5, 2.0, 0.0]), np.array([6.0, 0.0, 0.0])
    assert not K._surely_blocks(*a, *ab, geo, 1, 0.05)
    assert not K._surely_blocks(*a, *ab, geo, 2, 0.05)


# ------------------------------------------------------------ free flight's short path


def _without_cruise(sc: Any, ref: Any) -> tuple[Any, Any]:
    """The compiled roll-out of ``ref``'s waypoints and parameters, with free flight's
    short path (``_kernels._cruise_step``, the default) and without it."""
    from apfplan.planning.planners import kernel_params

    strategy = PLANNERS[ref.planner]
    prm = kernel_params(ref.params, strategy, sc.world)
    assert prm[K.P_CRUISE] == 1.0
    off = prm.copy()
    off[K.P_CRUISE] = 0.0
    args = (sc.world, sc.start_array, sc.goal_array, ref.waypoints, ref.params, strategy)
    return rollout(*args, prm=prm), rollout(*args, prm=off)


def _same_bits(a: Any, b: Any) -> None:
    assert a[0] == b[0]
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])


@pytest.mark.parametrize(
    "name", ["paper", "forest-20", "forest-500", "urban", "trap", "floors", "window", "city"]
)
@pytest.mark.parametrize("planner", ["traditional", "guided", "improved"])
def test_free_flight_short_path_changes_no_bit(name: str, planner: str) -> None:
    """Steps with no shape in reach take a short path (no shape lists, no repulsion,
    the margin tracked): the roll-out is the same to the last bit without it."""
    from apfplan.scenario.sets import SETS

    sc = SETS[name](0)[0]
    for seed in range(2):
        ref = plan(sc, planner, seed=seed)
        _same_bits(*_without_cruise(sc, ref))


@given(
    st.lists(obstacles(), min_size=1, max_size=8),
    st.integers(0, 100),
    st.sampled_from(["traditional", "guided", "improved"]),
)
def test_free_flight_short_path_changes_no_bit_on_random_worlds(
    obs: list[Obstacle], seed: int, planner: str
) -> None:
    from apfplan.core.world import Bounds
    from apfplan.scenario.types import Scenario

    sc = Scenario("random", Bounds((-6, -6, -6), (6, 6, 6)), (-5, -5, -5), (5, 5, 5), 0.05, obs)
    if not sc.world.points_free(np.stack([sc.start_array, sc.goal_array])).all():
        return
    ref = plan(sc, planner, seed=seed)
    _same_bits(*_without_cruise(sc, ref))


unit = st.floats(-1.0, 1.0)


@given(
    st.tuples(unit, unit, unit),
    st.tuples(unit, unit, unit).filter(lambda u: float(np.linalg.norm(u)) > 0.1),
    st.floats(0.001, 2.0),
    st.floats(0.001, 1.0),
    st.floats(0.9, 1.1),
)
def test_goal_out_of_reach_only_where_the_goal_test_fails(
    goal_dir: tuple[float, float, float],
    heading: tuple[float, float, float],
    step: float,
    tol: float,
    scale: float,
) -> None:
    """The goal test's skip: whenever it says out of reach, no point of the step from
    p comes within the tolerance, also at the edge of reach."""
    u = np.array(heading) / np.linalg.norm(heading)
    p = np.array([3.0, -2.0, 1.0])
    d = np.array(goal_dir)
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    goal = p + scale * (tol + step) * d  # around the edge of reach
    reach2 = ((tol + step) * (1.0 + 1e-9)) ** 2
    if K._goal_out_of_reach(p, goal, reach2):
        s = step * u
        t = min(max(float((goal - p) @ s) / float(s @ s), 0.0), 1.0)
        assert float(np.linalg.norm(goal - (p + t * s))) > tol


@pytest.mark.parametrize("along", [True, False])
def test_a_followed_flight_takes_off_along_its_route_in_both_twins(along: bool) -> None:
    """Reading 21: following the waypoints from take-off, the first heading points at
    the first waypoint (``takeoff_along_route``), or at the goal without it; the twins
    agree either way. In the bug trap the route starts away from the goal."""
    from apfplan.scenario.sets import SETS

    sc = SETS["bug-trap"](0)[1]
    ref = plan(sc, "improved", seed=0, takeoff_along_route=along)
    route_aim, goal_aim = (t - sc.start_array for t in (ref.waypoints[0], sc.goal_array))
    route_aim, goal_aim = route_aim / np.linalg.norm(route_aim), goal_aim / np.linalg.norm(goal_aim)
    assert float(route_aim @ goal_aim) < 0.9  # the two choices differ here
    aim = route_aim if along else goal_aim
    # row 0 is the heading after the first step's turn: within one step's turn of the
    # take-off heading (none along the route, where the attraction points along it)
    turn = float(ref.params.vehicle.max_turn_rate) * float(ref.params.vehicle.dt)
    for _, _pos, vel in _both_twins(sc, ref):
        u = vel[0] / np.linalg.norm(vel[0])
        angle = float(np.arccos(np.clip(u @ aim, -1.0, 1.0)))
        assert angle <= turn * (1 + 1e-9) + 1e-12
        if along:
            assert np.allclose(u, aim, atol=1e-12)
        else:
            assert angle > 0.5 * turn  # it had to turn towards its waypoint
    (s1, p1, v1), (s2, p2, v2) = _both_twins(sc, ref)
    assert s1 == s2 and p1.shape == p2.shape
    assert np.allclose(p1, p2, atol=1e-9) and np.allclose(v1, v2, atol=1e-9)


def test_parameter_slots_tile_the_vector_in_declaration_order() -> None:
    ends = 0
    for start, width in K.PARAM_SLOTS.values():
        assert start == ends and width >= 1
        ends += width
    assert ends == K.N_PARAMS
    slots = K.PARAM_SLOTS
    assert [slots["lo"][0], slots["hi"][0], K.N_PARAMS - 1] == [K.P_LO, K.P_HI, K.P_BACKWARD]


def test_pack_params_refuses_a_missing_or_unknown_slot() -> None:
    full = {name: [1.0] * w if w > 1 else 1.0 for name, (_, w) in K.PARAM_SLOTS.items()}
    assert K.pack_params(full).tolist() == [1.0] * K.N_PARAMS
    with pytest.raises(ValueError, match=r"missing \['takeoff'\], unknown \[\]"):
        K.pack_params({k: v for k, v in full.items() if k != "takeoff"})
    with pytest.raises(ValueError, match=r"unknown \['typo'\]"):
        K.pack_params({**full, "typo": 0.0})
