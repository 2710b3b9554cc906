"""OMPL planners on apfplan's exact geometry (skipped without OMPL)."""

from __future__ import annotations

import importlib.util
import sys
from typing import Any

import numpy as np
import pytest

pytest.importorskip("ompl", reason="OMPL is not installed (optional extra apfplan[ompl])")

from ompl import base as ob
from ompl import geometric as og

from apfplan.bench import ompl_planners
from apfplan.bench.ompl_planners import (
    OMPL_PLANNERS,
    OmplProblem,
    StateChecker,
    exact_motion_validator,
    ompl_missing,
    reference,
    seed_ompl,
    solve,
)
from apfplan.core.geometry import Box
from apfplan.core.world import Bounds
from apfplan.scenario.generators import forest
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.types import Scenario

#: a full-height wall (x in [12.00, 12.02] m) splitting a 100 m cube
THIN = Box((12.0, -1.0, -1.0), (12.02, 101.0, 101.0))


@pytest.fixture(scope="module", autouse=True)
def _kernels_loaded() -> None:
    """Load apfplan's kernels (all obstacle kinds) before anything is timed."""
    solve(load_scenario("paper"), "ompl-rrtconnect", seed=0)


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def _split(wall: Box, size: float, start_x: float, goal_x: float) -> Scenario:
    mid = size / 2
    return Scenario(
        name="split",
        bounds=Bounds((0, 0, 0), (size, size, size)),
        start=(start_x, mid, mid),
        goal=(goal_x, mid, mid),
        obstacles=(wall,),
    )


def _state(space: Any, xyz: tuple[float, float, float]) -> Any:
    s = space.allocState()
    for i in range(3):
        s[i] = xyz[i]
    return s


def test_ompl_available() -> None:
    assert ompl_missing() is None


def test_without_ompl(monkeypatch: pytest.MonkeyPatch) -> None:
    # with OMPL unimportable, a fresh copy of the module still imports (it imports OMPL
    # lazily) and reports the missing OMPL in one line
    for name in ("ompl", "ompl.base", "ompl.geometric", "ompl.util"):
        monkeypatch.setitem(sys.modules, name, None)
    spec = importlib.util.spec_from_file_location("_no_ompl_copy", ompl_planners.__file__)
    assert spec is not None and spec.loader is not None
    copy = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(copy)
    assert copy.ompl_missing() == "OMPL is not installed: pip install 'apfplan[ompl]'"
    assert ompl_missing() == copy.ompl_missing()


@pytest.mark.parametrize("name", list(OMPL_PLANNERS))
@pytest.mark.parametrize("scenario", ["paper", "forest"])
def test_planners_solve_with_certified_paths(name: str, scenario: str) -> None:
    sc = load_scenario("paper") if scenario == "paper" else forest(40, seed=0)
    out = solve(sc, name, seed=3, time_limit=0.3)
    assert out.success and out.status == "reached"
    path = np.asarray(out.path)
    assert path.ndim == 2 and path.shape[1] == 3 and len(path) >= 2
    np.testing.assert_allclose(path[0], sc.start_array, rtol=0, atol=1e-9)
    np.testing.assert_allclose(path[-1], sc.goal_array, rtol=0, atol=1e-9)
    assert sc.world.path_free(path)
    assert out.planning_time > 0 and out.post_time > 0


@pytest.mark.parametrize("name", ["ompl-rrt", "ompl-rrtconnect"])
def test_first_solution_planners_are_reproducible(name: str) -> None:
    sc = forest(40, seed=1)
    a = solve(sc, name, seed=7, simplify=False)
    b = solve(sc, name, seed=7, simplify=False)
    assert a.success and b.success
    np.testing.assert_array_equal(a.path, b.path)
    # simplification is seeded too, and never lengthens the path
    sa = solve(sc, name, seed=7)
    sb = solve(sc, name, seed=7)
    np.testing.assert_array_equal(sa.path, sb.path)
    assert _length(sa.path) <= _length(a.path) + 1e-9
    assert sc.world.path_free(sa.path)


def test_simplified_no_longer_than_raw_for_optimisers() -> None:
    sc = load_scenario("paper")
    for name in ("ompl-rrtstar", "ompl-informedrrtstar"):
        problem = OmplProblem(sc, name, seed=2)
        status, elapsed = problem.solve(0.2)
        # uses (nearly) its whole budget; timer granularity can leave it a hair short
        assert status == "reached" and elapsed >= 0.19
        raw = problem.path()
        problem.simplify()
        simple = problem.path()
        assert _length(simple) <= _length(raw) + 1e-9
        assert sc.world.path_free(raw) and sc.world.path_free(simple)


def test_edge_budget_makes_optimisers_reproducible() -> None:
    sc = load_scenario("paper")
    a = solve(sc, "ompl-rrtstar", seed=4, time_limit=5.0, simplify=False, edge_budget=800)
    b = solve(sc, "ompl-rrtstar", seed=4, time_limit=5.0, simplify=False, edge_budget=800)
    assert a.success
    np.testing.assert_array_equal(a.path, b.path)


def test_range_is_passed_to_the_planner() -> None:
    sc = load_scenario("paper")
    problem = OmplProblem(sc, "ompl-rrtconnect", seed=0, range_=0.5)
    assert problem.planner.getRange() == 0.5
    problem.solve(0.5)
    steps = np.linalg.norm(np.diff(problem.path(), axis=0), axis=1)
    assert np.all(steps <= 0.5 + 1e-9)


@pytest.mark.parametrize("name", list(OMPL_PLANNERS))
def test_impossible_goal_fails_within_the_time_limit(name: str) -> None:
    # a wall across the whole volume: the goal cannot be reached
    sc = _split(Box((4.9, -1, -1), (5.1, 11, 11)), 10.0, 1.0, 9.0)
    out = solve(sc, name, seed=0, time_limit=0.2)
    assert not out.success
    assert out.status in ("no_solution", "approximate")
    assert out.planning_time < 0.2 + 0.5
    assert out.post_time == 0.0


def test_exact_validator_catches_a_wall_that_sampling_misses() -> None:
    sc = _split(THIN, 100.0, 10.0, 90.0)
    world = sc.world
    space = ob.RealVectorStateSpace(3)
    space.setBounds(0.0, 100.0)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(StateChecker(world))
    si.setup()  # OMPL's default: discrete checks every 1 % of the diagonal (1.73 m)
    s1, s2 = _state(space, (10.0, 50.0, 50.0)), _state(space, (13.0, 50.0, 50.0))
    assert si.isValid(s1) and si.isValid(s2)
    assert si.getStateValidityCheckingResolution() == pytest.approx(0.01)
    assert si.checkMotion(s1, s2)  # the default validator steps over the wall
    validator = exact_motion_validator(si, world)
    assert not validator.checkMotion(s1, s2)
    assert validator.checkMotion(s1, _state(space, (11.9, 50.0, 50.0)))
    assert (validator.calls, validator.rejected) == (2, 1)


def test_checks_agree_with_the_world() -> None:
    sc = forest(60, seed=0)
    world = sc.world
    space = ob.RealVectorStateSpace(3)
    space.setBounds(-2.0, 22.0)  # some states outside the scenario's bounds
    si = ob.SpaceInformation(space)
    checker = StateChecker(world)
    validator = exact_motion_validator(si, world)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-2.0, 22.0, (400, 3))
    pts[:5] = [[0, 0, 0], [20, 20, 20], [0, 10, 20], [-1e-12, 5, 5], [20 + 1e-12, 5, 5]]
    states = [_state(space, tuple(p)) for p in pts]
    assert [checker(s) for s in states] == world.points_free(pts).tolist()
    a, b = pts[:200], pts[200:]
    got = [validator.checkMotion(s1, s2) for s1, s2 in zip(states[:200], states[200:], strict=True)]
    expected = world.segments_free(a, b)
    assert got == expected.tolist()
    assert 0 < expected.sum() < len(expected)
    assert validator.rejected == int((~expected).sum())


def test_planning_uses_the_exact_validator() -> None:
    sc = _split(THIN, 100.0, 10.0, 90.0)
    # OMPL with only the state checker "solves" it through the thin wall ...
    seed_ompl(0)
    space = ob.RealVectorStateSpace(3)
    space.setBounds(0.0, 100.0)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(StateChecker(sc.world))
    ss.setStartAndGoalStates(_state(space, sc.start), _state(space, sc.goal))
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    ss.solve(0.5)
    assert ss.haveExactSolutionPath()
    crossing = np.array([(s[0], s[1], s[2]) for s in ss.getSolutionPath().getStates()])
    assert not sc.world.path_free(crossing)
    # ... with the exact validator installed, every edge goes through it and none crosses
    problem = OmplProblem(sc, "ompl-rrtconnect", seed=0)
    assert problem.si.getMotionValidator() is problem.validator
    status, _ = problem.solve(0.2)
    assert status != "reached"
    assert problem.validator.calls > 0 and problem.validator.rejected > 0


def test_validator_counts_the_search_and_the_simplifier() -> None:
    problem = OmplProblem(load_scenario("paper"), "ompl-rrt", seed=1)
    problem.solve(0.5)
    searched = problem.validator.calls
    assert searched > 0
    problem.simplify()
    assert problem.validator.calls > searched


def test_reference_is_a_short_certified_path() -> None:
    sc = load_scenario("paper")
    ref = reference(sc, seed=0, time_limit=0.3)
    assert ref.success and sc.world.path_free(ref.path)
    first = solve(sc, "ompl-rrtconnect", seed=0, simplify=False)
    assert _length(ref.path) <= _length(first.path) + 1e-9
    straight = float(np.linalg.norm(sc.goal_array - sc.start_array))
    assert straight <= _length(ref.path)


def test_bad_arguments() -> None:
    sc = load_scenario("paper")
    with pytest.raises(ValueError, match="unknown OMPL planner"):
        solve(sc, "ompl-prm", seed=0)
    with pytest.raises(ValueError, match="seed"):
        solve(sc, "ompl-rrt", seed=-1)
    with pytest.raises(ValueError, match="time_limit"):
        solve(sc, "ompl-rrt", seed=0, time_limit=0)
    with pytest.raises(ValueError, match="range_"):
        solve(sc, "ompl-rrt", seed=0, range_=0)
    assert solve(sc, "RRTConnect", seed=0).success  # the OMPL class name works too
