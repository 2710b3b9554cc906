"""Fleets: interval forces, communication, moving obstacles, continuous collisions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import separation as S
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import minimum_spanning_tree

from apfplan._engine import kernels as K
from apfplan.core.result import Status
from apfplan.core.world import Bounds
from apfplan.fleet.comms import Network, true_beliefs
from apfplan.fleet.moving import advance, initial_state, model_of
from apfplan.fleet.swarm import InfeasibleSeparation, simulate
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.specs import Comms, MovingObstacleSpec, Separation, UAVSpec
from apfplan.scenario.types import Scenario

D_MIN, D_MAX, D_COL, K_REP, K_ATT, CAP, FLOOR = 2.0, 6.0, 1.0, 3.0, 5.0, 15.0, 0.05


def sep_vector(swirl: float = 0.0) -> np.ndarray:
    return np.array([D_MIN, D_MAX, D_COL, K_REP, K_ATT, CAP, FLOOR, math.inf, swirl])


@given(st.floats(0.0, 20.0))
def test_interval_forces_zero_inside_and_signs_outside(d: float) -> None:
    rep = float(S.repulsion_magnitude(d, D_MIN, D_COL, K_REP, FLOOR))
    att = float(S.attraction_magnitude(d, D_MAX, K_ATT, CAP))
    if D_MIN <= d <= D_MAX:
        assert rep == 0.0 and att == 0.0
    if d < D_MIN:
        assert rep > 0.0 and att == 0.0
    if d > D_MAX:
        assert att > 0.0 and rep == 0.0 and att <= CAP


@pytest.mark.parametrize("at", [D_MIN, D_MAX])
def test_interval_forces_continuous_at_the_ends(at: float) -> None:
    for fn in (
        lambda d: S.repulsion_magnitude(d, D_MIN, D_COL, K_REP, FLOOR),
        lambda d: S.attraction_magnitude(d, D_MAX, K_ATT, CAP),
    ):
        assert float(fn(at - 1e-9)) == pytest.approx(float(fn(at + 1e-9)), abs=1e-6)


@given(st.floats(1.01, 1.99), st.floats(0.001, 0.5))
def test_repulsion_grows_as_uavs_close(d: float, dd: float) -> None:
    closer = max(d - dd, 1.0)
    a = S.repulsion_magnitude(closer, D_MIN, D_COL, K_REP, FLOOR)
    assert a >= S.repulsion_magnitude(d, D_MIN, D_COL, K_REP, FLOOR)


@settings(max_examples=40)
@given(st.integers(0, 10_000), st.integers(2, 6))
def test_compiled_interval_force_matches_reference(seed: int, n: int) -> None:
    # reference: repulsion + RNG-edge pull (no swirl, goal far away)
    rng = np.random.default_rng(seed)
    others = rng.uniform(-8, 8, (n, 3))
    p = others[0]
    valid = np.ones(n, dtype=bool)
    pull = S.rng_adjacency(others)[0]
    goal = np.array([100.0, 0, 0])  # far: no fading of the pull
    got = K.interval_force(0, p, goal, others, valid, valid, pull, sep_vector())
    ref = S.interval_force(p, others[1:], pull[1:], D_MIN, D_MAX, D_COL, K_REP, K_ATT, CAP, FLOOR)
    assert np.allclose(got, ref, rtol=1e-9, atol=1e-9)


@given(st.integers(0, 10_000), st.integers(2, 14))
def test_rng_edges_match_reference_and_contain_the_mst(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 50, (n, 3))
    ones = np.ones(n, dtype=bool)
    bp, valid, fly = true_beliefs(pts, ones, ones)
    ref = S.rng_adjacency(pts)
    for i in range(n):
        for j in range(n):
            if i != j:
                d = float(np.linalg.norm(pts[i] - pts[j]))
                assert K.rng_edge(i, j, pts[i], bp[i], valid[i], fly[i], d) == ref[i, j]
        row = K.rng_edges_row(i, pts[i], bp[i], valid[i], fly[i], 20.0)
        far = np.linalg.norm(pts - pts[i], axis=1) > 20.0
        assert np.array_equal(row, ref[i] & far)
    tree = minimum_spanning_tree(np.linalg.norm(pts[:, None] - pts[None], axis=2)).toarray() > 0
    assert np.all(ref[tree | tree.T])


@given(st.lists(st.floats(-5, 5), min_size=12, max_size=12))
def test_closest_approach_is_exact(v: list[float]) -> None:
    a0, a1, b0, b1 = (np.array(v[i : i + 3]) for i in range(0, 12, 3))
    t = np.linspace(0, 1, 4001)[:, None]
    sampled = np.min(np.linalg.norm((a0 + t * (a1 - a0)) - (b0 + t * (b1 - b0)), axis=1))
    exact = float(S.closest_approach(a0, a1, b0, b1)[0])
    assert exact <= sampled + 1e-12 and sampled - exact < 1e-3
    dmin, *_ = K.pair_separation(np.stack([a0, b0]), np.stack([a1, b1]), np.ones(2, bool), 1, 0.5)
    assert dmin == pytest.approx(exact, abs=1e-12)


def fleet(starts: list, goals: list, **kw: object) -> Scenario:  # type: ignore[type-arg]
    uavs = tuple(UAVSpec(tuple(s), tuple(g)) for s, g in zip(starts, goals, strict=True))
    return Scenario(
        "test-fleet",
        Bounds((0, 0, 0), (20, 20, 10)),
        uavs[0].start,
        uavs[0].goal,
        0.2,
        (),
        uavs=uavs,
        separation=kw.pop("separation", Separation(1.5, 6.0)),  # type: ignore[arg-type]
        **kw,  # type: ignore[arg-type]
    )


def test_crossing_traffic_resolves_without_contact() -> None:
    sc = load_scenario("crossing")
    for seed in range(3):
        r = simulate(sc, seed=seed)
        assert all(s is Status.REACHED for s in r.statuses), seed
        assert r.metrics.uav_collisions == 0
        assert r.metrics.min_separation > r.separation.collision


def test_head_on_pair_passes() -> None:
    sc = fleet([[1, 10, 5], [19, 10, 5]], [[19, 10, 5], [1, 10, 5]])
    r = simulate(sc, seed=0)
    assert all(s is Status.REACHED for s in r.statuses)
    assert r.metrics.min_separation > r.separation.collision


def test_too_tight_an_interval_is_an_input_error() -> None:
    sc = fleet(
        [[1, 10, 5], [19, 10, 5]], [[19, 10, 5], [1, 10, 5]], separation=Separation(1.0, 6.0)
    )
    with pytest.raises(InfeasibleSeparation, match="raise d_min"):
        simulate(sc, seed=0)


def test_perfect_comms_match_centralised() -> None:
    sc = load_scenario("crossing")
    moving = (MovingObstacleSpec("sphere", (10, 5, 5), (0.5, 0.2, 0), radius=0.6),)
    base = Scenario(**{**sc.__dict__, "moving_obstacles": moving, "comms": None})
    perfect = Scenario(**{**base.__dict__, "comms": Comms()})
    a, b = simulate(base, seed=3), simulate(perfect, seed=3)
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.statuses == b.statuses


def test_lossy_comms_are_reproducible_and_seed_dependent() -> None:
    sc = load_scenario("crossing")
    lossy = Scenario(**{**sc.__dict__, "comms": Comms(rate_hz=5, latency_s=0.2, loss=0.5)})
    a, b, c = simulate(lossy, seed=1), simulate(lossy, seed=1), simulate(lossy, seed=2)
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.positions.tobytes() != c.positions.tobytes()


def test_uav_beyond_comms_range_has_no_effect() -> None:
    # two UAVs on parallel lines 15 m apart (> d_max): without comms range they would pull
    starts, goals = [[1, 2, 5], [1, 17, 5]], [[19, 2, 5], [19, 17, 5]]
    far = fleet(starts, goals, comms=Comms(range=5.0))
    solo = fleet(starts[:1], goals[:1], comms=Comms(range=5.0))
    joined = fleet(starts, goals)
    a, b, c = simulate(far, seed=0), simulate(solo, seed=0), simulate(joined, seed=0)
    n = min(len(a.times), len(b.times))
    assert np.array_equal(a.positions[:n, 0], b.positions[:n, 0])
    assert not np.array_equal(
        c.positions[: min(n, len(c.times)), 0], b.positions[: min(n, len(c.times)), 0]
    )


def test_network_delivers_with_latency_and_drops_stale() -> None:
    net = Network(Comms(rate_hz=10, latency_s=0.1), 2, 0.05)
    rng = np.random.default_rng(0)
    p = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    v = np.array([[1.0, 0, 0], [0.0, 1, 0]])
    fly = np.ones(2, bool)
    net.exchange(0.0, p, v, fly, fly, rng)
    assert not net.beliefs(0.0)[1].any()  # nothing has arrived yet
    net.exchange(0.05, p + 0.05 * v, v, fly, fly, rng)
    net.exchange(0.1, p + 0.1 * v, v, fly, fly, rng)
    pos, valid, _ = net.beliefs(0.1)
    assert valid[0, 1] and valid[1, 0] and not valid[0, 0]
    # sent at t = 0, extrapolated at constant velocity to t = 0.1
    assert np.allclose(pos[0, 1], p[1] + 0.1 * v[1])
    assert not net.beliefs(10.0)[1].any()


def test_moving_obstacles_stay_in_bounds_and_are_seeded() -> None:
    b = Bounds((0, 0, 0), (10, 10, 10))
    specs = (
        MovingObstacleSpec("sphere", (5, 5, 5), (3, 1, 0), radius=1.0, turn_interval=0.5),
        MovingObstacleSpec("box", (2, 2, 2), (0, 2, 0), half=(0.5, 0.5, 0.5), motion="linear"),
        MovingObstacleSpec("sphere", (0, 0, 0), (1, 0, 0), radius=0.5, motion="path",
                           path=((1, 1, 1), (9, 1, 1))),
    )  # fmt: skip

    def run(seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        st_ = initial_state(specs)
        model = model_of(specs, 0.05)
        out = []
        for _ in range(400):
            st_ = advance(st_, model, b, rng)
            out.append(st_.center.copy())
            ext = st_.half + st_.rounding[:, None]
            assert np.all(st_.center - ext >= -1e-9) and np.all(st_.center + ext <= 10 + 1e-9)
            assert np.allclose(np.linalg.norm(st_.velocity, axis=1), [s.speed for s in specs])
        return np.array(out)

    a, b2 = run(0), run(0)
    assert np.array_equal(a, b2) and not np.array_equal(a, run(1))
    assert np.all(np.abs(a[:, 2, 1] - 1.0) < 1e-12)  # the scripted one stays on its path


def test_moving_obstacle_hit_is_detected_continuously() -> None:
    # with dt = 0.5 s the sphere jumps 2 m a step and straddles the UAV's line: at the
    # samples (t = 2.0 and 2.5 s) they are 0.62 m apart, in between they meet
    moving = (MovingObstacleSpec("sphere", (5.5, 19, 5), (0, -4.0, 0), radius=0.5,
                                 motion="linear"),)  # fmt: skip
    sc = fleet([[1, 10, 5]], [[19, 10, 5]], moving_obstacles=moving, separation=None)
    r = simulate(sc, seed=0, k_rep=0.0, dt=0.5, speed=2.0)  # no repulsion: it must be hit
    assert r.statuses[0] is Status.COLLIDED and r.metrics.moving_collisions == 1
    # hit during the step from t = 2.0 s: the UAV stays where it was at 2.0 s
    assert r.times[-1] == pytest.approx(2.5)
    assert np.array_equal(r.positions[-1, 0], r.positions[-2, 0])


@settings(max_examples=12)
@given(st.integers(0, 10_000))
def test_random_fleets_keep_apart_with_perfect_comms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 6))
    starts: list[np.ndarray] = []
    while len(starts) < n:
        s = np.array([1.0, rng.uniform(1, 19), rng.uniform(2, 8)])
        if all(np.linalg.norm(s - q) >= 1.5 for q in starts):
            starts.append(s)
    goals = [np.array([19.0, *rng.permutation([q[1] for q in starts])[:1], q[2]]) for q in starts]
    # goals: the starts mirrored and shuffled, so straight lines cross
    ys = rng.permutation([q[1] for q in starts])
    goals = [np.array([19.0, y, q[2]]) for y, q in zip(ys, starts, strict=True)]
    sc = fleet([s.tolist() for s in starts], [g.tolist() for g in goals], comms=Comms())
    r = simulate(sc, seed=seed)
    assert r.metrics.uav_collisions == 0, f"reproduce: seed={seed}"
    assert r.metrics.min_separation > r.separation.collision, f"reproduce: seed={seed}"


@pytest.mark.parametrize("name", ["swarm-demo", "swarm-large"])
def test_fleet_builtins_run_and_repeat_bit_for_bit(name: str) -> None:
    sc = load_scenario(name)
    a = simulate(sc, seed=4, duration=3.0)
    b = simulate(sc, seed=4, duration=3.0)
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.obstacle_positions.tobytes() == b.obstacle_positions.tobytes()
    assert a.metrics.uav_collisions == 0 and a.metrics.obstacle_collisions == 0
    assert a.positions.shape == (len(a.times), len(sc.uavs), 3)
    speeds = np.linalg.norm(a.velocities, axis=2)
    flying = speeds > 0
    assert np.allclose(speeds[flying], a.params.vehicle.speed)


def test_fleets_take_off_for_their_goals_by_default() -> None:
    """Reading 21's route take-off is for one UAV: a fleet that follows its waypoints
    takes off for the goals unless told otherwise, and a fleet's first headings are
    then those of a goal-first fleet."""
    from apfplan.core.params import PlannerParams
    from apfplan.planning.planners import PLANNERS

    sc = load_scenario("swarm-demo")
    one = PLANNERS["improved"].resolve(PlannerParams(), sc.world)
    assert one.guidance.takeoff_along_route is True
    following = simulate(sc, seed=1, duration=0.5, follow_waypoints=True)
    along = simulate(sc, seed=1, duration=0.5, follow_waypoints=True, takeoff_along_route=True)
    assert following.params.guidance.takeoff_along_route is False
    assert along.params.guidance.takeoff_along_route is True
    goals = np.array([u.goal for u in sc.uavs]) - np.array([u.start for u in sc.uavs])
    goals = goals / np.linalg.norm(goals, axis=1)[:, None]
    h0 = following.velocities[0] / np.linalg.norm(following.velocities[0], axis=1)[:, None]
    # the first row is the heading after one step: within one step's turn of the goal's
    turn = float(following.params.vehicle.max_turn_rate) * float(following.params.vehicle.dt)
    assert np.all(np.einsum("ij,ij->i", h0, goals) >= math.cos(turn) - 1e-9)
    assert not np.array_equal(following.velocities[0], along.velocities[0])
