"""Reading 24: the overflight, straight up to the transit altitude, level, straight down.

Where its three edges are free it is pulled taut and is a candidate pre-plan, kept with
no tree within the detour limit; the city's route.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref_np
from conftest import trees_by_hand

from apfplan import PLANNERS, plan
from apfplan.planning.rrt import path_length, taut_length
from apfplan.scenario.sets import SETS
from apfplan.scenario.types import Scenario


def _overflight(sc: Scenario, **overrides: object):  # type: ignore[no-untyped-def]
    import apfplan.planning.planners as P

    strategy = PLANNERS["improved"]
    params = strategy.resolve(sc.planner_params(**overrides), sc.world)
    return P._overflight(sc.world, sc.start_array, sc.goal_array, params, strategy, None), params


def test_the_city_is_flown_over() -> None:
    """The city's streets are narrower than the vehicle's scale and the probe crashes;
    the overflight is free, pulled taut within the detour limit, the pre-plan for every
    seed, and its flight (flown in its compiled call) is the roll-out of its
    waypoints."""
    from apfplan.planning.planners import rollout

    sc = SETS["city"](0)[0]
    runs = [plan(sc, "improved", seed=seed) for seed in range(2)]
    r = runs[0]
    assert r.reached and r.rrt is not None
    assert r.rrt.source == "overflight" and r.rrt.iterations == 0
    level = sc.world.bounds.hi[2] - 2 * float(r.params.field.rho0 or 0)
    raw = r.rrt.raw_path
    expected = [sc.start, (*sc.start[:2], level), (*sc.goal[:2], level), sc.goal]
    assert np.array_equal(raw, np.array(expected))
    path = r.rrt.path
    assert np.array_equal(path[0], sc.start_array) and np.array_equal(path[-1], sc.goal_array)
    assert sc.world.path_free(path) and sc.world.path_free(raw)
    limit = (1 + r.params.preplan.rrt_detour) * math.dist(sc.start, sc.goal)
    assert path_length(path) <= min(path_length(raw), limit)
    assert np.max(path[:, 2]) <= level + 1e-9  # pulled down, never up
    assert np.array_equal(runs[1].positions, r.positions)
    status, pos, _ = rollout(
        sc.world, sc.start_array, sc.goal_array, r.rrt.waypoints, r.params, PLANNERS["improved"]
    )
    assert status is r.status and np.array_equal(pos, r.positions)


@pytest.mark.parametrize("name", ["floors", "bug-trap", "window"])
def test_an_overflight_through_a_ceiling_or_a_closed_chamber_is_blocked(name: str) -> None:
    sc = SETS[name](0)[0]
    (got, length, flight), _ = _overflight(sc)
    assert got is None and length == 0.0 and flight is None
    r = plan(sc, "improved", seed=0)
    assert r.rrt is not None and r.rrt.source == "rrt"


def test_no_overflight_where_an_end_is_at_the_transit_altitude() -> None:
    sc = SETS["city"](0)[0]
    (got, _, _), params = _overflight(sc, rho0=80.0)  # level 150 - 160 m: below the ends
    assert got is None
    assert sc.world.bounds.hi[2] - 2 * float(params.field.rho0 or 0) <= max(sc.start[2], sc.goal[2])


@pytest.mark.parametrize("index", range(4))
def test_a_longer_overflight_competes_with_the_trees(index: int) -> None:
    """trap: the overflight is free but longer than the detour limit, so it is only a
    candidate, and one route of the ``rrt_tries`` budget; the pre-plan kept is the
    shortest of it (pulled taut) and the trees (as refined), grown while none is within
    the limit."""
    import apfplan.planning.planners as P

    sc = SETS["trap"](0)[index]
    (over, over_length, _), params = _overflight(sc)
    start, goal = sc.start_array, sc.goal_array
    limit = (1 + params.preplan.rrt_detour) * math.dist(start, goal)
    assert over is not None and over_length > limit
    assert over_length == pytest.approx(taut_length(sc.world, over.raw_path, 2), abs=1e-12)
    for seed in range(3):
        rng = np.random.default_rng(seed)
        got = P.preplan(sc.world, start, goal, params, rng)
        # the overflight is one route of the budget
        trees, samples, hand = trees_by_hand(sc, params, seed, params.preplan.rrt_tries - 1, 0)
        assert all(n < params.preplan.rrt_hard_samples for n in samples)
        lengths = [over_length, *trees]
        kept = over_length if got.source == "overflight" else path_length(got.path)
        assert got.source in ("overflight", "rrt")
        assert kept == min(lengths)
        assert rng.random() == hand.random()  # as many trees


@pytest.mark.parametrize(("name", "index"), [("city", 0), ("trap", 1), ("floors", 0)])
def test_the_compiled_and_numpy_overflights_agree(name: str, index: int) -> None:
    sc = SETS[name](0)[index]
    (compiled, c_length, _), params = _overflight(sc)
    python, p_length = ref_np.overflight(
        sc.world, sc.start_array, sc.goal_array, params, PLANNERS["improved"]
    )
    assert (compiled is None) == (python is None) == (name == "floors")
    if compiled is not None and python is not None:
        assert np.array_equal(compiled.raw_path, python.raw_path)
        assert np.allclose(compiled.path, python.path, atol=1e-9)
        assert np.allclose(compiled.waypoints, python.waypoints, atol=1e-9)
        assert c_length == pytest.approx(p_length, abs=1e-9)
