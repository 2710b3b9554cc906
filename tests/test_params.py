"""Derived parameter defaults (docs/model.md, Defaults and Readings 17 and 20)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.core import fields as F
from apfplan.core.params import (
    DEFAULTS,
    REMOVED,
    ParameterError,
    PlannerParams,
    ResolvedParams,
    resolve,
)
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
    scale = float(base.vehicle.scale or 0.0)
    assert scale == pytest.approx(max(0.5, extent / 40.0))
    for p in resolved.values():
        for name in VEHICLE:
            assert p.to_dict()[name] == base.to_dict()[name], name
    # the paper's gain carried to the scale, a tenth of it for the improved single UAV
    # (Reading 20)
    assert resolved["guided"].field.k_rep == base.field.k_rep
    assert resolved["improved"].field.k_rep == pytest.approx(0.1 * float(base.field.k_rep or 0.0))
    # traditional reach rho0 = L; improved reach rho1 = 2 rho0 = L
    assert base.field.rho0 == scale
    assert 2.0 * float(resolved["improved"].field.rho0 or 0.0) == pytest.approx(scale)
    # both repulsions are on just inside L and off at L
    imp = resolved["improved"]
    k_rep, rho_i = float(base.field.k_rep or 0.0), float(imp.field.rho0 or 0.0)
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
        assert p.field.rho0 == rho0
        assert p.vehicle.scale == (rho0 if scale is None else scale)
        assert p.vehicle.speed == pytest.approx(2.0 * float(p.vehicle.scale or 0.0))


def test_the_papers_scenario_keeps_its_fields() -> None:
    from apfplan.scenario.schema import load_scenario

    sc = load_scenario("paper")  # planner: {k_att: 5, k_rep: 3, rho0: 0.5}
    for strategy in PLANNERS.values():
        p = strategy.resolve(sc.planner_params(), sc.world)
        assert (p.field.rho0, p.vehicle.scale, p.field.k_rep, p.vehicle.speed) == (
            0.5,
            0.5,
            3.0,
            1.0,
        )


def _world(extent: float, clearance: float) -> World:
    return World(Bounds((0.0, 0.0, 0.0), (extent, extent / 2, extent / 4)), (), clearance)


def test_switches_and_counts_are_checked_by_their_annotation() -> None:
    """Every ``bool`` field takes true or false only, every ``int`` one integers only;
    the sets are read off the annotations, so a new field is checked too."""
    from apfplan.core.params import _BOOLEAN, _INTEGER, ParameterError

    assert {"apf_probe", "overflight", "goal_homing"} <= _BOOLEAN
    assert {"rrt_tries", "max_steps", "rrt_hard_tries", "follow_lookahead", "rrt_hard_taut"} <= (
        _INTEGER
    )
    for name in _BOOLEAN:
        with pytest.raises(ParameterError, match=f"{name}.*true or false"):
            PlannerParams(**{name: 1})
    for name in _INTEGER:
        with pytest.raises(ParameterError, match=f"{name}.*integer"):
            PlannerParams(**{name: 2.5})
    assert PlannerParams(rrt_tries=3.0).rrt_tries == 3  # an integral float is taken


# ------------------------------------------------------- groups, resolved once


def test_every_parameter_is_in_exactly_one_group() -> None:
    """The flat names of the groups' fields are the names of PlannerParams, each once."""
    seen: list[str] = []
    for cls in ResolvedParams.groups().values():
        for f in dataclasses.fields(cls):
            seen.append(f.metadata.get("key", f.name))
    assert sorted(seen) == sorted(PlannerParams.names())
    assert len(seen) == len(set(seen))


def _partial_inputs() -> st.SearchStrategy[dict[str, Any]]:
    """Random partial inputs: any subset of the parameters, each valid."""
    lengths = st.floats(0.05, 5.0)
    values: dict[str, st.SearchStrategy[Any]] = {
        "k_att": st.floats(0.0, 20.0), "scale": lengths, "k_rep": st.floats(0.0, 50.0),
        "rho0": lengths, "speed": st.floats(0.2, 5.0), "dt": st.floats(0.01, 0.2),
        "max_turn_rate": st.floats(0.1, 10.0), "vehicle": st.sampled_from(["gradient", "heading"]),
        "goal_tolerance": lengths, "max_steps": st.integers(1, 10**5),
        "stuck_window": lengths, "stuck_progress": st.floats(0.0, 1.0),
        "stuck_retries": st.integers(0, 3), "escape_reach": st.one_of(st.none(), st.integers(0, 9)),
        "goal_shield": lengths, "force_floor": st.floats(0.01, 1.0),
        "rrt_method": st.sampled_from(["connect", "rrt"]), "rrt_step": lengths,
        "rrt_goal_bias": st.floats(0.0, 1.0), "rrt_goal_range": lengths,
        "waypoint_spacing": lengths, "probe_dt_factor": st.floats(0.5, 8.0),
        "probe_reach": st.floats(0.5, 4.0), "follow_lookahead": st.integers(1, 20),
        "rrt_hard_taut": st.integers(0, 4), "overflight_taut": st.integers(0, 4),
    }  # fmt: skip
    for name in PlannerParams.names():
        if name not in values and name in DEFAULTS and isinstance(DEFAULTS[name], bool):
            values[name] = st.booleans()
        elif name not in values and name in DEFAULTS:
            values[name] = st.integers(1, 10)
        elif name not in values:
            values[name] = st.booleans()  # the planner's switches
    return st.fixed_dictionaries({}, optional=values)


@settings(max_examples=200, deadline=None)
@given(_partial_inputs(), st.sampled_from([*sorted(PLANNERS), "fleet"]), extents)
def test_the_resolved_parameters_have_no_none_anywhere(
    given_values: dict[str, Any], planner: str, extent: float
) -> None:
    """Whatever a user gives (a partial input), every planner's resolved parameters
    hold a concrete value in every field of every group, the given ones kept, and
    their flat form (result files) has every name and resolves to itself."""
    from apfplan.fleet.swarm import FLEET

    world = _world(extent, 0.1)
    strategy = FLEET if planner == "fleet" else PLANNERS[planner]
    try:
        r = strategy.resolve(PlannerParams(**given_values), world)
    except ParameterError as exc:  # a step too short to cross the map: refused, named
        assert exc.field == "dt"
        return
    assert isinstance(r, ResolvedParams)
    for group in ResolvedParams.groups():
        for f in dataclasses.fields(getattr(r, group)):
            assert getattr(getattr(r, group), f.name) is not None, (group, f.name)
    flat = r.to_dict()
    assert list(flat) == list(PlannerParams.names())
    assert all(value is not None for value in flat.values())
    for name, value in given_values.items():
        if value is not None:
            assert flat[name] == value, name
    assert strategy.resolve(PlannerParams(**flat), world) == r


def test_resolution_happens_in_one_function(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every planner's plan() and the fleet's simulate() get their parameters from
    :func:`apfplan.core.params.resolve`, and no module but core/params.py builds a
    ResolvedParams (other than by ``replace``-ing one)."""
    import ast
    from pathlib import Path

    import apfplan.planning.planners as P
    from apfplan.fleet.swarm import simulate
    from apfplan.scenario.schema import load_scenario

    made: list[ResolvedParams] = []

    def spy(*args: Any, **kwargs: Any) -> ResolvedParams:
        out = resolve(*args, **kwargs)
        made.append(out)
        return out

    monkeypatch.setattr(P, "resolve", spy)
    room = load_scenario("paper")
    for name in PLANNERS:
        made.clear()
        r = P.plan(room, name, seed=0)
        assert made and r.params in made, name
    made.clear()
    fleet = simulate(load_scenario("crossing"), seed=0, duration=0.2)
    assert made == [fleet.params]
    src = Path(P.__file__).resolve().parents[1]
    for path in src.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "ResolvedParams":
                assert path.name == "params.py", path


def test_flat_keys_round_trip_from_a_planner_block_and_set(tmp_path: Any) -> None:
    """Scenario files' ``planner:`` block and ``--set key=value`` take the flat names,
    and the resolved parameters (and result files) give them back by the same names."""
    from apfplan.cli import parse_set
    from apfplan.scenario.schema import load_scenario

    block = {"rho0": 0.4, "vehicle": "gradient", "probe_reach": 3.0, "follow_lookahead": 4,
             "rrt_hard_taut": 1, "escape_reach": 2, "goal_homing": False}  # fmt: skip
    text = (
        "name: flat\nbounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [1, 1, 1]\n"
        "goal: [9, 9, 9]\nclearance: 0.1\nobstacles: []\nplanner: {"
        + ", ".join(
            f"{k}: {str(v).lower() if isinstance(v, bool) else v}" for k, v in block.items()
        )
        + "}\n"
    )
    path = tmp_path / "flat.yaml"
    path.write_text(text)
    sc = load_scenario(path)
    assert sc.planner == block
    set_items = [f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in block.items()]
    assert parse_set(set_items) == block
    r = PLANNERS["improved"].resolve(sc.planner_params(), sc.world)
    flat = r.to_dict()
    assert {k: flat[k] for k in block} == block
    assert r.field.rho0 == 0.4 and r.vehicle.kinematics == "gradient"
    assert r.preplan.probe_reach == 3.0 and r.guidance.follow_lookahead == 4
    overridden = PLANNERS["improved"].resolve(
        sc.planner_params(**parse_set(["rho0=0.3"])), sc.world
    )
    assert overridden.field.rho0 == 0.3 and overridden.vehicle.scale == 0.3


@pytest.mark.parametrize("name", sorted(REMOVED))
def test_removed_parameters_are_refused_naming_them(name: str, tmp_path: Any) -> None:
    from apfplan.cli import InputError, parse_set
    from apfplan.core.errors import ScenarioError
    from apfplan.scenario.schema import load_scenario

    with pytest.raises(ParameterError, match=f"{name}: removed parameter") as exc:
        PlannerParams.from_mapping({name: 1})
    assert exc.value.field == name
    with pytest.raises(InputError, match=f"--set {name}: removed parameter"):
        parse_set([f"{name}=1"])
    path = tmp_path / "old.yaml"
    path.write_text(
        "name: old\nbounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [1, 1, 1]\n"
        f"goal: [9, 9, 9]\nclearance: 0.1\nobstacles: []\nplanner: {{{name}: 1}}\n"
    )
    with pytest.raises(ScenarioError, match=f"planner.{name}: removed parameter"):
        load_scenario(path)


def test_the_lifted_constants_are_parameters() -> None:
    """The probe's time step factor and reach, the follow look-ahead and the taut rounds
    are parameters with today's values as defaults, and act where they belong."""
    import numpy as np

    from apfplan.planning.planners import kernel_params, probe_params
    from apfplan.scenario.schema import load_scenario

    assert {k: DEFAULTS[k] for k in ("probe_dt_factor", "probe_reach", "follow_lookahead")} == {
        "probe_dt_factor": 4.0, "probe_reach": 2.0, "follow_lookahead": 8,
    }  # fmt: skip
    assert DEFAULTS["rrt_hard_taut"] == 2 and DEFAULTS["overflight_taut"] == 2
    sc = load_scenario("paper")
    strategy = PLANNERS["improved"]
    r = strategy.resolve(sc.planner_params(probe_dt_factor=2.0, follow_lookahead=3), sc.world)
    pp = probe_params(r, sc.start_array, sc.goal_array)
    assert pp.vehicle.dt == 2.0 * r.vehicle.dt
    from apfplan._engine import kernels as K

    assert kernel_params(r, strategy, sc.world)[K.P_FOLLOW] == 3.0
    assert np.isfinite(kernel_params(r, strategy, sc.world)).all()
