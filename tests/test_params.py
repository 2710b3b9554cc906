"""Derived parameter defaults (docs/model.md, Defaults and Readings 17 and 20)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from apfplan.core import fields as F
from apfplan.core.params import PlannerParams
from apfplan.core.world import Bounds, World
from apfplan.planning.planners import PLANNERS

#: what the vehicle is: the same for every planner's field
VEHICLE = ("scale", "speed", "dt", "max_turn_rate", "waypoint_spacing", "stuck_window")

extents = st.floats(2.0, 2000.0)
clearances = st.floats(0.0, 1.0)


@given(extents, clearances)
def test_every_planner_flies_the_same_vehicle_and_its_fields_reach_the_scale(
    extent: float, clearance: float
) -> None:
    resolved = {
        name: s.resolve(PlannerParams(), _world(extent, clearance)) for name, s in PLANNERS.items()
    }
    base = resolved["traditional"]
    scale = float(base.scale or 0.0)
    assert scale == pytest.approx(max(0.5, extent / 40.0))
    for p in resolved.values():
        for name in VEHICLE:
            assert getattr(p, name) == getattr(base, name), name
    # the paper's gain carried to the scale, a tenth of it for the improved single UAV
    # (Reading 20)
    assert resolved["guided"].k_rep == base.k_rep
    assert resolved["improved"].k_rep == pytest.approx(0.1 * float(base.k_rep or 0.0))
    # traditional reach rho0 = L; improved reach rho1 = 2 rho0 = L
    assert base.rho0 == scale
    assert 2.0 * float(resolved["improved"].rho0 or 0.0) == pytest.approx(scale)
    # both repulsions are on just inside L and off at L
    imp = resolved["improved"]
    k_rep, rho_i = float(base.k_rep or 0.0), float(imp.rho0 or 0.0)
    inside, at = np.array([0.999 * scale]), np.array([scale])
    assert F.repulsive_magnitude(inside, k_rep, scale, 0.0)[0] > 0
    assert F.lam(inside, rho_i)[0] * F.repulsive_magnitude(inside, k_rep, 2 * rho_i, 0.0)[0] > 0
    assert F.repulsive_magnitude(at, k_rep, scale, 0.0)[0] == 0.0
    assert F.lam(at, rho_i)[0] * F.repulsive_magnitude(at, k_rep, 2 * rho_i, 0.0)[0] == 0.0


@given(extents, st.floats(0.05, 50.0), st.one_of(st.none(), st.floats(0.05, 50.0)))
def test_a_given_rho0_is_kept_and_sets_the_scale_unless_the_scale_is_given(
    extent: float, rho0: float, scale: float | None
) -> None:
    for strategy in PLANNERS.values():
        p = strategy.resolve(PlannerParams(rho0=rho0, scale=scale), _world(extent, 0.1))
        assert p.rho0 == rho0
        assert p.scale == (rho0 if scale is None else scale)
        assert p.speed == pytest.approx(2.0 * float(p.scale or 0.0))


def test_the_papers_scenario_keeps_its_fields() -> None:
    from apfplan.scenario.schema import load_scenario

    sc = load_scenario("paper")  # planner: {k_att: 5, k_rep: 3, rho0: 0.5}
    for strategy in PLANNERS.values():
        p = strategy.resolve(sc.planner_params(), sc.world)
        assert (p.rho0, p.scale, p.k_rep, p.speed) == (0.5, 0.5, 3.0, 1.0)


def _world(extent: float, clearance: float) -> World:
    return World(Bounds((0.0, 0.0, 0.0), (extent, extent / 2, extent / 4)), (), clearance)


def test_switches_and_counts_are_checked_by_their_annotation() -> None:
    """Every ``bool`` field takes true or false only, every ``int`` one integers only;
    the sets are read off the annotations, so a new field is checked too."""
    from apfplan.core.params import _BOOLEAN, _INTEGER, ParameterError

    assert {"fly_both", "apf_probe", "probe_finish", "overflight"} <= _BOOLEAN
    assert {"rrt_tries", "max_steps", "rrt_hard_tries"} <= _INTEGER
    for name in _BOOLEAN:
        with pytest.raises(ParameterError, match=f"{name}.*true or false"):
            PlannerParams(**{name: 1})
    for name in _INTEGER:
        with pytest.raises(ParameterError, match=f"{name}.*integer"):
            PlannerParams(**{name: 2.5})
    assert PlannerParams(rrt_tries=3.0).rrt_tries == 3  # an integral float is taken
