"""Reading 23: the APF probe, the improved planner's first pre-plan.

The probe flies the planner's own field goal first, with no waypoints; where it
reaches, its shortcut trajectory is the route and no tree is grown. Where it fails, the
plan is the one the trees alone make, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref_np
from conftest import trees_by_hand
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan import PLANNERS, Status, plan
from apfplan.planning.rrt import path_length
from apfplan.scenario.generators import forest
from apfplan.scenario.sets import SETS
from apfplan.scenario.types import Scenario


def _limit(sc: Scenario, detour: float) -> float:
    return (1.0 + detour) * math.dist(sc.start_array, sc.goal_array)


def test_the_probe_is_on_for_the_improved_single_uav_only() -> None:
    from apfplan.fleet.swarm import simulate

    sc = SETS["urban"](0)[0]
    for name, on in [("improved", True), ("guided", False), ("traditional", False)]:
        resolved = PLANNERS[name].resolve(sc.planner_params(), sc.world)
        assert resolved.preplan.apf_probe is on and resolved.preplan.overflight is on
    from apfplan.scenario.schema import load_scenario

    fleet = simulate(load_scenario("swarm-demo"), seed=0, duration=0.2)
    assert fleet.params.preplan.apf_probe is False and fleet.params.preplan.overflight is False


@pytest.mark.parametrize("index", range(3))
def test_a_probed_route_is_free_and_joins_start_to_goal(index: int) -> None:
    """urban: the probe threads the streets; its route is the pre-plan, drawn with no
    sample (the same for every seed), free under the exact test, within the detour
    limit, and its shortcut is no longer than the probe's trajectory."""
    sc = SETS["urban"](0)[index]
    runs = [plan(sc, "improved", seed=seed) for seed in range(3)]
    r = runs[0]
    assert r.reached and r.rrt is not None and r.rrt.source == "apf-probe" and r.rrt.iterations == 0
    path, traj = r.rrt.path, r.rrt.raw_path
    assert np.array_equal(path[0], sc.start_array) and np.array_equal(path[-1], sc.goal_array)
    assert np.array_equal(r.rrt.waypoints[-1], sc.goal_array)
    assert sc.world.path_free(path) and sc.world.path_free(traj)
    assert path_length(path) <= min(path_length(traj), _limit(sc, r.params.preplan.rrt_detour))
    assert np.linalg.norm(traj[-1] - sc.goal_array) <= r.params.guidance.goal_tolerance + 1e-12
    for other in runs[1:]:
        assert np.array_equal(other.positions, r.positions)
    # the flight flown in the probe's compiled call is the roll-out of its waypoints
    from apfplan.planning.planners import rollout

    status, pos, _ = rollout(
        sc.world, sc.start_array, sc.goal_array, r.rrt.waypoints, r.params, PLANNERS["improved"]
    )
    assert status is r.status and np.array_equal(pos, r.positions)
    assert r.metrics.min_clearance > sc.clearance


@pytest.mark.parametrize("name", ["trap", "window", "floors"])
def test_where_the_probe_fails_the_trees_plan_as_without_it(name: str) -> None:
    sc = SETS[name](0)[0]
    for seed in range(2):
        got = plan(sc, "improved", seed=seed, overflight=False)
        trees = plan(sc, "improved", seed=seed, apf_probe=False, overflight=False)
        assert got.rrt is not None and got.rrt.source == "rrt" and got.rrt.iterations > 0
        assert np.array_equal(got.positions, trees.positions)
        assert np.array_equal(got.rrt.path, trees.rrt_path)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 120), st.integers(0, 10_000), st.integers(0, 3))
def test_a_plan_is_the_probes_the_overflights_or_the_trees_alone(
    n: int, world_seed: int, seed: int
) -> None:
    """Whatever the forest: either the probe's route or the overflight was kept, free,
    and its flight is certified, or the plan is the trees' own, bit for bit (neither
    draws a sample)."""
    sc = forest(n, world_seed)
    got = plan(sc, "improved", seed=seed)
    assert got.rrt is not None
    if got.rrt.source != "rrt":
        assert got.rrt.source in ("apf-probe", "overflight")
        assert sc.world.path_free(got.rrt.path) and got.rrt.iterations == 0
        if got.status is Status.REACHED:
            assert sc.world.path_free(got.positions)
    else:
        trees = plan(sc, "improved", seed=seed, apf_probe=False, overflight=False)
        assert np.array_equal(got.positions, trees.positions)
        assert got.status is trees.status


def test_a_long_probe_route_competes_with_the_trees() -> None:
    """With no detour allowed (``rrt_detour`` 0) the probe's route is only the first
    candidate, and one route of the ``rrt_tries`` budget (3): two trees are grown and
    the shortest of all is kept."""
    import apfplan.planning.planners as P

    sc = SETS["urban"](0)[1]
    strategy = PLANNERS["improved"]
    opts = {"rrt_detour": 0.0, "rrt_tries": 3, "overflight": False}
    params = strategy.resolve(sc.planner_params(**opts), sc.world)
    start, goal = sc.start_array, sc.goal_array
    probe = P._probe_setup(sc.world, start, goal, params, strategy)
    assert probe is not None
    probed, probe_length, _ = P._probe(sc.world, start, goal, params, probe, None)
    assert probed is not None and probe_length > _limit(sc, 0.0)
    rng = np.random.default_rng(5)
    got = P.preplan(sc.world, start, goal, params, rng)
    # the probe's route is one route of the budget; with no detour allowed both trees grow
    lengths, _, hand = trees_by_hand(sc, params, 5, 2, 0)
    assert path_length(got.path) == min(probe_length, *lengths)
    assert (got.source == "apf-probe") is (probe_length <= min(lengths))
    assert rng.random() == hand.random()  # both trees were grown


@pytest.mark.parametrize(("name", "index"), [("urban", 0), ("forest-60", 0), ("trap", 0)])
def test_the_compiled_and_numpy_probes_agree(name: str, index: int) -> None:
    import apfplan.planning.planners as P

    sc = SETS[name](0)[index]
    strategy = PLANNERS["improved"]
    params = strategy.resolve(sc.planner_params(), sc.world)
    start, goal = sc.start_array, sc.goal_array
    probe = P._probe_setup(sc.world, start, goal, params, strategy)
    assert probe is not None
    compiled = P._probe(sc.world, start, goal, params, probe, None)
    python = ref_np.probe(sc.world, start, goal, params, strategy, probe[0])
    assert (compiled[0] is None) == (python[0] is None) == (name == "trap")
    if compiled[0] is not None and python[0] is not None:
        assert compiled[0].raw_path.shape == python[0].raw_path.shape
        assert np.allclose(compiled[0].raw_path, python[0].raw_path, atol=1e-9)
        assert np.allclose(compiled[0].path, python[0].path, atol=1e-9)
        assert np.allclose(compiled[0].waypoints, python[0].waypoints, atol=1e-9)
        assert compiled[1] == pytest.approx(python[1], abs=1e-9)


def test_a_free_straight_segment_is_kept_without_a_probe() -> None:
    """Where the straight segment is free it is the pre-plan (no sample), as without
    the probe and the overflight: neither is flown."""
    from apfplan.planning.rrt import straight_free

    free = [
        sc for sc in SETS["forest-20"](1) if straight_free(sc.world, sc.start_array, sc.goal_array)
    ]
    assert free  # two of the three at this root seed
    for sc in free:
        got = plan(sc, "improved", seed=0)
        trees = plan(sc, "improved", seed=0, apf_probe=False, overflight=False)
        assert got.rrt is not None and got.rrt.source == "rrt" and got.rrt.iterations == 0
        assert len(got.rrt.path) == 2 and np.array_equal(got.positions, trees.positions)


@pytest.mark.parametrize("index", range(3))
def test_a_hard_route_is_finished_by_the_probe_where_that_is_shorter(index: int) -> None:
    """Reading 25: on the bug trap (a hard first tree) the kept route is the trees' own
    or, where the probe flown from one of its vertices reaches and the joined route
    pulls tauter, that joined route: the same trees, free, joining start and goal."""
    from apfplan.planning.planners import preplan
    from apfplan.planning.rrt import taut_length

    sc = SETS["bug-trap"](0)[index]
    strategy = PLANNERS["improved"]
    start, goal = sc.start_array, sc.goal_array
    finished = 0
    for seed in range(3):
        params = strategy.resolve(sc.planner_params(), sc.world)
        # without the probe (its finish is part of it): the trees alone, where the probe
        # flown from the start fails
        trees = strategy.resolve(sc.planner_params(apf_probe=False), sc.world)
        rng, hand = np.random.default_rng(seed), np.random.default_rng(seed)
        got = preplan(sc.world, start, goal, params, rng)
        own = preplan(sc.world, start, goal, trees, hand)
        assert own.source == "rrt"
        assert got.iterations == own.iterations and np.array_equal(got.raw_path, own.raw_path)
        assert rng.random() == hand.random()  # the same trees; the probe draws nothing
        if got.source == "rrt":
            assert np.array_equal(got.path, own.path)
            continue
        finished += 1
        assert got.source == "rrt+apf-probe"
        assert np.array_equal(got.path[0], start) and np.array_equal(got.path[-1], goal)
        assert sc.world.path_free(got.path)
        assert taut_length(sc.world, got.path, 2) < taut_length(sc.world, own.path, 2)
        assert np.array_equal(got.waypoints[-1], goal)
    if index == 0:
        assert finished > 0  # the case is exercised
