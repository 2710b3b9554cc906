"""The three planners: the paper's trap, guarantees of a reached path, reproducibility."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from conftest import trees_by_hand
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan import PLANNERS, Status, plan
from apfplan.core.geometry import Sphere
from apfplan.core.params import PlannerParams, ResolvedParams
from apfplan.core.world import Bounds
from apfplan.scenario.generators import forest
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.types import Scenario


def check_invariants(r, sc: Scenario) -> None:  # type: ignore[no-untyped-def]
    """Constant speed always; a reached path ends at the goal and is certified free."""
    speeds = np.linalg.norm(r.velocities, axis=1)
    assert np.allclose(speeds, r.params.vehicle.speed, rtol=0, atol=1e-12), (sc.name, r.seed)
    steps = np.linalg.norm(np.diff(r.positions, axis=0), axis=1)
    full = r.params.vehicle.speed * r.params.vehicle.dt
    assert np.allclose(steps[:-1], full, atol=1e-12)
    assert steps[-1] <= full + 1e-12 if len(steps) else True
    assert np.all(np.diff(r.times) > 0)
    if r.status is Status.REACHED:
        assert (
            np.linalg.norm(r.positions[-1] - sc.goal_array)
            <= r.params.guidance.goal_tolerance + 1e-12
        )
        assert sc.world.path_free(r.positions), f"reproduce: {sc.name} seed={r.seed}"
        assert r.metrics.min_clearance > sc.clearance


@pytest.mark.parametrize("seed", range(4))
def test_paper_trap(seed: int) -> None:
    sc = load_scenario("paper")
    trad = plan(sc, "traditional", seed=seed)
    assert trad.status is Status.STUCK
    # it stalls in front of the sphere on the start-goal line
    centre = np.array([5.0, 5.0, 5.0])
    assert np.linalg.norm(trad.positions[-1] - centre) < 1.0 + 0.5 + 0.2
    for name in ("guided", "improved"):
        r = plan(sc, name, seed=seed)
        assert r.status is Status.REACHED, (name, seed)
        check_invariants(r, sc)
    check_invariants(trad, sc)


def test_improved_turns_less_than_guided_on_paper() -> None:
    sc = load_scenario("paper")
    g, i = plan(sc, "guided", seed=0), plan(sc, "improved", seed=0)
    assert i.metrics.turns < g.metrics.turns
    assert i.metrics.max_curvature <= i.params.vehicle.max_turn_rate / i.params.vehicle.speed + 1e-9


@pytest.mark.parametrize("name", list(PLANNERS))
def test_same_seed_same_bits(name: str) -> None:
    sc = load_scenario("forest-60")
    a, b = plan(sc, name, seed=5), plan(sc, name, seed=5)
    assert a.status == b.status
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.velocities.tobytes() == b.velocities.tobytes()
    if a.rrt is not None and b.rrt is not None:
        assert a.rrt.nodes.tobytes() == b.rrt.nodes.tobytes()


def test_sealed_start_fails_within_budget() -> None:
    sc = load_scenario("sealed")
    for name in PLANNERS:
        r = plan(sc, name, seed=0, rrt_max_iter=500, max_steps=2000)
        assert r.status in (Status.NO_PREPLAN, Status.STUCK, Status.TIMEOUT), name
        if name != "traditional":
            assert r.status is Status.NO_PREPLAN and r.rrt is not None
            assert r.rrt.iterations == 500
        assert len(r.positions) <= 2001
        check_invariants(r, sc)


def test_goal_next_to_obstacle_is_reachable_with_shield() -> None:
    # an obstacle 0.35 m from the goal: traditional repulsion would hold the UAV off
    obs = (Sphere((8.0, 8.0, 8.45), 0.5),)
    sc = Scenario("near-goal", Bounds((0, 0, 0), (10, 10, 10)), (1, 1, 1), (8, 8, 7.6), 0.1, obs)
    r = plan(sc, "improved", seed=0)
    assert r.status is Status.REACHED
    check_invariants(r, sc)
    g = plan(sc, "guided", seed=0, stuck_retries=0)  # the same rho0, without the shield
    assert g.status is not Status.REACHED


def test_vehicle_override_changes_kinematics() -> None:
    sc = load_scenario("paper")
    r = plan(sc, "improved", seed=0, vehicle="gradient")
    assert r.params.vehicle.kinematics == "gradient"
    assert r.positions.tobytes() != plan(sc, "improved", seed=0).positions.tobytes()
    check_invariants(r, sc)


def test_unknown_planner_and_parameter_are_errors() -> None:
    sc = load_scenario("paper")
    with pytest.raises(ValueError, match="unknown planner"):
        plan(sc, "improvd")
    with pytest.raises(ValueError, match="did you mean 'k_att'"):
        plan(sc, "improved", k_at=3)


@settings(max_examples=25)
@given(st.integers(0, 150), st.integers(0, 10_000), st.sampled_from(list(PLANNERS)))
def test_every_reached_trajectory_is_collision_free(n: int, seed: int, name: str) -> None:
    sc = forest(n, seed, size=12.0, radius_range=(0.3, 1.5))
    r = plan(sc, name, seed=seed)
    check_invariants(r, sc)


@pytest.mark.parametrize("kind", ["u", "cup"])
@pytest.mark.parametrize("seed", range(3))
def test_improved_escapes_concave_traps(kind: str, seed: int) -> None:
    # the escape aims at the farthest waypoint in plain sight, never through a wall
    from apfplan.scenario.sets import trap

    sc = trap(seed, kind)
    assert plan(sc, "traditional", seed=0).status is not Status.REACHED
    r = plan(sc, "improved", seed=0)
    assert r.status is Status.REACHED, f"reproduce: trap({seed}, {kind!r})"
    check_invariants(r, sc)


# --------------------------------------------------------------------------- issue 4 readings


@pytest.mark.parametrize("seed", range(3))
def test_following_the_waypoints_from_take_off_shortens_the_trap_detour(seed: int) -> None:
    from apfplan.scenario.sets import trap

    sc = trap(seed, "u")
    paper_way = plan(sc, "improved", seed=seed, follow_waypoints=False)
    followed = plan(sc, "improved", seed=seed)
    assert followed.reached and paper_way.reached
    assert followed.metrics.length < 0.9 * paper_way.metrics.length
    check_invariants(followed, sc)


def test_guided_keeps_the_papers_waypoint_use() -> None:
    sc = load_scenario("paper")
    default = plan(sc, "guided", seed=0)
    explicit = plan(sc, "guided", seed=0, follow_waypoints=False)
    assert np.array_equal(default.positions, explicit.positions)
    assert not np.array_equal(
        default.positions, plan(sc, "guided", seed=0, follow_waypoints=True).positions
    )


def test_rrt_tries_keeps_the_shortest_pre_plan() -> None:
    from apfplan.planning.rrt import path_length, taut_length
    from apfplan.scenario.sets import urban

    sc = urban(1)
    trees = {"apf_probe": False, "overflight": False}  # the trees alone
    one = plan(sc, "improved", seed=0, rrt_tries=1, **trees)
    four = plan(sc, "improved", seed=0, rrt_tries=4, **trees)
    # shortest as refined (no hard first tree here), or pulled taut after a hard one
    assert path_length(four.rrt_path) <= path_length(one.rrt_path) + 1e-9
    assert four.rrt is not None and four.rrt.iterations > 0
    hard = plan(sc, "improved", seed=0, rrt_tries=4, rrt_hard_samples=1, **trees)
    assert taut_length(sc.world, hard.rrt_path, 2) <= taut_length(sc.world, one.rrt_path, 2)


def _gauge(sc: Scenario, path: np.ndarray, taut: int) -> float:
    from apfplan.planning.rrt import path_length, taut_length

    return taut_length(sc.world, path, taut) if taut else path_length(path)


@pytest.mark.parametrize("detour", [0.0, 0.05, 0.3])
def test_rrt_detour_grows_trees_until_one_is_short_enough(detour: float) -> None:
    from apfplan.planning.planners import PLANNERS as STRATEGIES
    from apfplan.planning.planners import preplan
    from apfplan.scenario.sets import urban

    sc = urban(1)
    params = STRATEGIES["improved"].resolve(
        sc.planner_params(rrt_tries=5, rrt_detour=detour, apf_probe=False, overflight=False),
        sc.world,
    )
    used = np.random.default_rng(3)
    got = preplan(sc.world, sc.start_array, sc.goal_array, params, used)
    lengths, samples, rng = trees_by_hand(sc, params, 3, 5, 0)
    assert samples[0] < params.preplan.rrt_hard_samples  # no hard first tree here
    assert _gauge(sc, got.path, 0) == min(lengths)
    # as many trees: the generator is left where the last one left it
    assert used.random() == rng.random()
    if detour == 0.0:
        assert len(lengths) == 5  # no route here is straight
    if detour == 0.3:
        assert len(lengths) < 5  # a route within 30 % came before the last tree


@pytest.mark.parametrize("hard_samples", [500, 0])
def test_a_hard_first_tree_raises_the_tree_budget(hard_samples: int) -> None:
    """Reading 22: the floors' first tree draws hundreds of samples, so with
    ``rrt_hard_samples`` 500 up to ``rrt_hard_tries`` (6) trees are grown, compared by
    the taut gauge (2 rounds), instead of ``rrt_tries`` (2) by the refined length; 0
    turns it off."""
    from apfplan.planning.planners import PLANNERS as STRATEGIES
    from apfplan.planning.planners import preplan
    from apfplan.scenario.sets import SETS

    sc = SETS["floors"](0)[0]
    params = STRATEGIES["improved"].resolve(
        sc.planner_params(rrt_hard_samples=hard_samples), sc.world
    )
    pre = params.preplan
    assert pre.rrt_tries == 2 and pre.rrt_hard_taut == 2 and pre.rrt_hard_tries == 6
    used = np.random.default_rng(1)
    got = preplan(sc.world, sc.start_array, sc.goal_array, params, used)
    hard = hard_samples > 0
    taut = pre.rrt_hard_taut if hard else 0
    lengths, samples, rng = trees_by_hand(sc, params, 1, 6 if hard else 2, taut)
    assert samples[0] >= 500  # a hard first tree
    assert _gauge(sc, got.path, taut) == min(lengths)
    assert len(lengths) == (6 if hard else 2)  # the floors' routes all detour
    assert used.random() == rng.random()  # as many trees


def test_the_papers_single_tree_rrt_is_still_available() -> None:
    sc = load_scenario("paper")
    r = plan(sc, "improved", seed=0, rrt_method="rrt")
    assert r.reached and r.rrt is not None and r.rrt.iterations > 0
    with pytest.raises(ValueError, match="rrt_method"):
        plan(sc, "improved", seed=0, rrt_method="prm")


def test_a_stuck_run_is_flown_again_with_half_the_influence_radius() -> None:
    from apfplan.scenario.sets import SETS

    sc = SETS["voxel"](0)[3]
    # 1 m corridors against rho1 = 2 rho0 = 1 m (the zone of the traditional reach,
    # twice the default since Reading 17), the full repulsion (no Reading 18) and the
    # paper's gain (ten times the default since Reading 20): stuck at full radius
    paper_gain = PLANNERS["paper"].resolve(PlannerParams(scale=0.5), sc.world).field.k_rep
    wide = {"rho0": 0.5, "scale": 0.5, "approach_repulsion": False, "k_rep": paper_gain}
    once = plan(sc, "improved", seed=0, stuck_retries=0, **wide)
    again = plan(sc, "improved", seed=0, **wide)
    assert once.status is Status.STUCK
    assert again.reached and again.params.field.rho0 == once.params.field.rho0 / 2
    assert again.notes and "flown again" in again.notes[0]
    assert again.rrt is not None and once.rrt is not None
    assert np.array_equal(again.rrt_path, once.rrt_path)  # the same pre-plan
    # the same vehicle: only the fields narrow
    for name in ("scale", "speed", "dt", "max_turn_rate", "waypoint_spacing", "k_rep"):
        assert again.params.to_dict()[name] == once.params.to_dict()[name], name
    assert np.array_equal(again.waypoints, once.waypoints)
    # the default field is that narrower one, and needs no retry here
    default = plan(sc, "improved", seed=0)
    assert default.reached and not default.notes
    assert default.params.field.rho0 == again.params.field.rho0
    check_invariants(again, sc)


def test_a_uav_that_misses_its_goal_homes_on_it_instead_of_orbiting() -> None:
    """Reading 19, the one stuck run of the city scaling family before it: the goal is
    30 m from two faces; the UAV passed it and circled it in both flights, the
    proportional turn too weak to meet it. Homing at the full rate, with the margin,
    reaches it in the first flight."""
    from apfplan.scenario.sets import SETS

    sc = next(s for s in SETS["city-scaling"](0) if s.name == "city-250-s0")
    r = plan(sc, "improved", seed=3596990799)
    assert r.reached and not r.notes
    check_invariants(r, sc)
    # the switch restores the proportional turn: stuck, and stuck again in the retry
    old = plan(sc, "improved", seed=3596990799, goal_homing=False)
    assert old.status is Status.STUCK and old.notes


@pytest.mark.parametrize("name", ["paper", "trap"])
@pytest.mark.parametrize("earlier_crashes", [True, False])
def test_a_flight_that_crashes_with_the_approach_factor_is_flown_again(
    monkeypatch: pytest.MonkeyPatch, name: str, earlier_crashes: bool
) -> None:
    """A crashed flight is flown again as the earlier defaults fly it (the paper's gain,
    taking off for the goal), and if that crashes too, without the approach factor
    (Reading 18). The paper's room gives its own ``k_rep`` (3), flown as given; the
    trap's is derived, a tenth of the paper's carried to the scale (Reading 20), so the
    fallbacks fly ten times it."""
    import apfplan.planning.planners as P
    from apfplan.scenario.sets import SETS

    sc = load_scenario("paper") if name == "paper" else SETS["trap"](0)[0]
    real = P.rollout

    def crashes(params: ResolvedParams) -> bool:
        # every flight with the factor, or only the first (taking off along the route)
        return bool(params.field.approach_repulsion) and (
            earlier_crashes or params.guidance.takeoff_along_route
        )

    def crashing(*args: Any, **kwargs: Any) -> Any:
        status, pos, vel = real(*args, **kwargs)
        params, strategy = args[4], args[5]
        if P.approach_active(params, strategy) and crashes(params):
            return Status.COLLIDED, pos[:3], vel[:3]
        return status, pos, vel

    monkeypatch.setattr(P, "rollout", crashing)
    # the first flight is flown inside the pre-plan's last compiled call
    from apfplan._engine import kernels as K

    real_preplan = P._preplan

    def crashing_preplan(*args: Any, **kwargs: Any) -> Any:
        pre, flown = real_preplan(*args, **kwargs)
        prm = args[5] if len(args) > 5 else None
        if flown is not None and prm is not None and prm[K.P_APPROACH] > 0.5:
            return pre, (K.COLLIDED, flown[1][:3], flown[2][:3])
        return pre, flown

    monkeypatch.setattr(P, "_preplan", crashing_preplan)
    fell_back = P.plan(sc, "improved", seed=0)
    default = P.PLANNERS["improved"].resolve(sc.planner_params(), sc.world)
    factor = 1.0 if name == "paper" else P.PLANNERS["improved"].profile.k_rep_factor
    gain = float(default.field.k_rep or 0.0) / factor
    earlier = {"k_rep": gain, "takeoff_along_route": False}
    full = {**earlier, "approach_repulsion": not earlier_crashes}
    monkeypatch.undo()
    # the same pre-plan, flown with those parameters
    params = P.PLANNERS["improved"].resolve(sc.planner_params(**full), sc.world)
    assert fell_back.rrt is not None
    _, expected, _ = P.rollout(
        sc.world, sc.start_array, sc.goal_array, fell_back.rrt.waypoints, params,
        P.PLANNERS["improved"],
    )  # fmt: skip
    assert fell_back.reached and fell_back.params.field.k_rep == pytest.approx(gain, rel=1e-12)
    assert fell_back.params.guidance.takeoff_along_route is False
    assert fell_back.params.field.approach_repulsion is (not earlier_crashes)
    assert any("earlier defaults" in n for n in fell_back.notes)
    assert any("full repulsion" in n for n in fell_back.notes) is earlier_crashes
    assert np.array_equal(fell_back.positions, expected)
    # the traditional fields never use the factor, so nothing falls back there
    assert not P.plan(sc, "guided", seed=0).notes
    check_invariants(fell_back, sc)


def test_warm_up_compiles_the_world_queries_of_big_maps() -> None:
    """After ``warm_up`` no plan (with the paper's single-tree RRT too, and every kind
    of pre-plan of Readings 23-25) and no exact query of a map, small or above the k-d
    tree's threshold, compiles anything: plans and the benchmark's OMPL checkers call
    them inside a clock. In a fresh interpreter, so this session's earlier
    compilations do not count."""
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(
        """
        import numpy as np
        from numba.core.registry import CPUDispatcher
        from apfplan._engine import kernels as _kernels
        from apfplan._engine import rrt_kernels as _rrt_kernels
        from apfplan.scenario.generators import forest
        from apfplan.fleet.warmup import warm_up

        def compiled():
            mods = (_kernels, _rrt_kernels)
            return sum(len(f.signatures) for m in mods for f in vars(m).values()
                       if isinstance(f, CPUDispatcher))

        warm_up()
        before = compiled()
        from apfplan.scenario.schema import load_scenario
        from apfplan.planning.planners import plan
        paper = load_scenario("paper")
        for options in ({}, {"rrt_method": "rrt"}):
            plan(paper, "improved", seed=0, **options)
        # the probe kept (urban), failed with an overflight candidate (trap), finishing
        # a hard route (bug trap); the overflight kept and flown in its call (a city)
        from apfplan.scenario.hard_sets import city
        from apfplan.scenario.sets import SETS
        for name in ("urban", "trap", "bug-trap"):
            plan(SETS[name](0)[0], "improved", seed=0)
        plan(city(0, n_buildings=250), "improved", seed=0)
        import dataclasses
        from apfplan import simulate
        # a free straight line (no tree), and fleets
        plan(dataclasses.replace(paper, start=(1.0, 9.0, 1.0), goal=(9.0, 9.0, 1.0)), "improved")
        simulate(load_scenario("crossing"), seed=0, duration=1.0)
        for n in (300, 2100):
            w = forest(n, 0, radius_range=(0.05, 0.1)).world
            ends = np.array([[1.0, 1.0, 1.0], [19.0, 19.0, 19.0]])
            w.signed_distance(ends)
            w.segment_distances(ends[:1], ends[1:])
            w.segments_free(ends[:1], ends[1:])
            w.path_free(ends)
        print(compiled() - before)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=600
    )
    assert out.stdout.strip().splitlines()[-1] == "0", out.stdout + out.stderr


@pytest.mark.parametrize("name", ["paper", "forest-20", "urban", "trap", "window"])
@pytest.mark.parametrize(("tries", "hard"), [(1, 500), (2, 500), (3, 500), (3, 1)])
def test_pre_plan_flown_in_its_last_call_is_the_pre_plan_then_the_roll_out(
    name: str, tries: int, hard: int
) -> None:
    """plan()'s improved flight flown inside the pre-plan's last compiled call (the
    tree it keeps) is the same, bit for bit, as preplan() then rollout(), with either
    gauge (``rrt_hard_samples`` 1: every first tree hard, compared pulled taut)."""
    from apfplan.planning.planners import PLANNERS as STRATEGIES
    from apfplan.planning.planners import preplan, rollout
    from apfplan.scenario.sets import SETS

    sc = SETS[name](0)[0]
    strategy = STRATEGIES["improved"]
    opts = {"rrt_tries": tries, "rrt_hard_samples": hard, "stuck_retries": 0}
    for seed in range(3):
        got = plan(sc, "improved", seed=seed, **opts)
        params = strategy.resolve(sc.planner_params(**opts), sc.world)
        pre = preplan(sc.world, sc.start_array, sc.goal_array, params, np.random.default_rng(seed))
        status, pos, vel = rollout(
            sc.world, sc.start_array, sc.goal_array, pre.waypoints, params, strategy
        )
        assert got.rrt is not None
        assert np.array_equal(got.rrt.path, pre.path)
        assert np.array_equal(got.rrt.nodes, pre.nodes)
        if "approach_repulsion" not in " ".join(got.notes):
            assert got.status is status
            assert np.array_equal(got.positions, pos) and np.array_equal(got.velocities, vel)
