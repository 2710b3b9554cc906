"""The ``paper`` planner: the paper's method as written, every extra off.

The switch list is read from docs/model.md ("What the paper lacks"), so a switch added
to the code without its row there, or not off in ``paper``, fails here.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import reference as ref_np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_planners import check_invariants

from apfplan._engine import kernels as K
from apfplan.cli import main
from apfplan.core.params import PlannerParams, ResolvedParams
from apfplan.core.result import Status
from apfplan.core.vehicle import heading_step
from apfplan.core.world import Bounds, World, edge_grid
from apfplan.planning.planners import (
    PAPER_PROFILE,
    PLANNERS,
    VEHICLE_RULES,
    Strategy,
    kernel_params,
    plan,
    prepare,
    rollout,
)
from apfplan.scenario.generators import forest
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.types import Scenario

MODEL = Path(__file__).resolve().parents[1] / "docs" / "model.md"


def _literal(cell: str) -> Any:
    text = cell.strip().strip("`")
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def documented_switches() -> dict[str, tuple[str, Any]]:
    """name -> (group, value in ``paper``) from the switch table of docs/model.md (the
    first table of its section "What the paper lacks")."""
    lines = MODEL.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("## What the paper lacks"))
    head = next(i for i in range(start, len(lines)) if lines[i].startswith("| switch |"))
    out: dict[str, tuple[str, Any]] = {}
    for line in lines[head + 2 :]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        out[cells[0].strip("`")] = (cells[1], _literal(cells[3]))
    return out


def _resolved(strategy: Strategy, sc: Scenario, **overrides: Any) -> ResolvedParams:
    return strategy.resolve(sc.planner_params(**overrides), sc.world)


def test_the_documented_switches_are_the_papers_profile_and_every_boolean() -> None:
    doc = documented_switches()
    assert len(doc) >= 18
    assert set(doc) == set(PAPER_PROFILE)
    # each switch in the group the table names (the group of ResolvedParams it is in)
    where = {g: {f.name for f in dataclasses.fields(c)} for g, c in ResolvedParams.groups().items()}
    for name, (group, _) in doc.items():
        assert name in where.get(group, set()), f"{name} is not in the group {group}"
    names = set(PlannerParams.names())
    assert set(doc) <= names
    booleans = {f.name for f in dataclasses.fields(PlannerParams) if str(f.type).startswith("bool")}
    assert booleans <= set(doc), f"switches missing from docs/model.md: {booleans - set(doc)}"
    assert set(VEHICLE_RULES) == {n for n, (group, _) in doc.items() if group == "vehicle"}


@pytest.mark.parametrize("name", ["paper", "forest-20", "sealed"])
def test_the_paper_planner_has_every_extra_off(name: str) -> None:
    """Every documented switch at its off value once resolved (on a scenario with its
    own ``planner:`` block and on ones without), its defaults the paper's, and the
    kernels' switches off in its parameter vector."""
    sc = load_scenario(name)
    strategy = PLANNERS["paper"]
    params = _resolved(strategy, sc)
    flat = params.to_dict()
    for switch, (_, off) in documented_switches().items():
        assert flat[switch] == off, switch
    assert strategy.guided and strategy.improved_fields
    assert strategy.profile.rho0_factor == 1.0 and strategy.profile.k_rep_factor == 1.0
    assert params.vehicle.kinematics == "heading"
    prm = kernel_params(params, strategy, sc.world)
    for slot in ("follow", "approach", "homing", "takeoff", "walls", "shielding", "capture"):
        assert prm[K.PARAM_SLOTS[slot][0]] == 0.0, slot
    assert prm[K.P_BACKWARD] == 0.0 and prm[K.P_IMPROVED] == 1.0 and prm[K.P_HEADING] == 1.0
    # and no other planner's defaults moved: every new switch is on for them
    for other in ("traditional", "guided", "improved"):
        q = _resolved(PLANNERS[other], sc)
        assert (
            q.field.bounds_repulsion
            and q.field.goal_shielding
            and q.vehicle.goal_capture
            and q.vehicle.backward_turn
        )


def test_a_given_parameter_beats_the_papers_profile() -> None:
    sc = load_scenario("paper")
    params = _resolved(PLANNERS["paper"], sc, backward_turn=True, stuck_retries=2)
    assert params.vehicle.backward_turn and params.stuck.stuck_retries == 2
    assert params.field.rho0 == 0.5 and params.field.k_rep == 3.0  # the scenario's block


def test_the_paper_planner_collides_on_the_collinear_trap() -> None:
    """As written, the UAV flies into the sphere on the start-goal line: the force there
    has no normal component to turn it (docs/model.md); Reading 9's turn alone, added
    back, reaches. Its pre-plan is the one-tree RRT, grown sample by sample."""
    sc = load_scenario("paper")
    for seed in range(3):
        r = plan(sc, "paper", seed=seed)
        assert r.status is Status.COLLIDED, seed
        assert r.rrt is not None and r.rrt.success and r.rrt.source == "rrt"
        assert r.rrt.iterations > 0
        ahead = r.positions[-1] - sc.start_array
        line = (sc.goal_array - sc.start_array) / np.linalg.norm(sc.goal_array - sc.start_array)
        assert np.linalg.norm(ahead - (ahead @ line) * line) < 1e-9  # never turned
        check_invariants(r, sc)
    turned = plan(sc, "paper", seed=0, backward_turn=True)
    assert turned.status is Status.REACHED
    check_invariants(turned, sc)


def test_plan_paper_with_the_paper_planner_runs_from_the_command_line(tmp_path: Path) -> None:
    code = main(["plan", "paper", "--planner", "paper", "--seed", "0", "--out", str(tmp_path)])
    res = json.loads((tmp_path / "result.json").read_text())
    assert code == 1 and res["status"] == "collided"  # not reached: exit 1
    assert res["planner"] == "paper" and res["rrt"]["source"] == "rrt"
    for switch, (_, off) in documented_switches().items():
        assert res["parameters"][switch] == off, switch


@settings(max_examples=20)
@given(st.integers(0, 120), st.integers(0, 10_000))
def test_reached_paths_of_the_paper_planner_are_certified(n: int, seed: int) -> None:
    sc = forest(n, seed, size=12.0, radius_range=(0.3, 1.5))
    r = plan(sc, "paper", seed=seed, rrt_max_iter=2000)
    check_invariants(r, sc)


@pytest.mark.parametrize("name", ["paper", "forest-60"])
@pytest.mark.parametrize("switch", ["", "backward_turn", "follow_waypoints"])
def test_the_paper_planner_agrees_with_the_numpy_roll_out(name: str, switch: str) -> None:
    sc = load_scenario(name)
    ref = plan(sc, "paper", seed=1, **({switch: True} if switch else {}))
    args = (sc.world, sc.start_array, sc.goal_array, ref.waypoints, ref.params, PLANNERS["paper"])
    (s1, p1, v1), (s2, p2, v2) = rollout(*args), ref_np.rollout_numpy(*args)
    assert s1 == s2 == ref.status and p1.shape == p2.shape
    assert np.allclose(p1, p2, atol=1e-9) and np.allclose(v1, v2, atol=1e-9)


# ------------------------------------------------- each new switch changes what it should


def _room(*obstacles: Any, start: Any = (1, 1, 1), goal: Any = (9, 9, 9)) -> Scenario:
    return Scenario("room", Bounds((0, 0, 0), (10, 10, 10)), start, goal, 0.1, obstacles)


@pytest.mark.parametrize("planner", ["traditional", "paper"])
def test_bounds_repulsion_pushes_off_a_face_and_off_leaves_the_line(planner: str) -> None:
    """0.3 m from the face y = 0 (the walls reach L = 0.5 m), flying along it: the face
    pushes the UAV off it, and without the walls it flies the straight line."""
    sc = _room(start=(1, 0.3, 5), goal=(9, 0.3, 5))
    strategy = PLANNERS[planner]
    for walls in (True, False):
        params = _resolved(strategy, sc, bounds_repulsion=walls)
        args = (sc.world, sc.start_array, sc.goal_array, np.zeros((0, 3)), params, strategy)
        (s1, p1, _), (s2, p2, _) = rollout(*args), ref_np.rollout_numpy(*args)
        assert s1 == s2 and p1.shape == p2.shape and np.allclose(p1, p2, atol=1e-9)
        off_line = float(np.max(np.abs(p1[:, 1] - 0.3)))
        if walls:
            assert off_line > 0.05
        else:
            assert s1 is Status.REACHED and off_line < 1e-12


def _one_step(p: Any, heading: Any, goal: Any, *obstacles: Any, **overrides: Any) -> np.ndarray:
    """The heading after one step of the ``paper`` planner's kernel from ``p`` with
    ``heading`` towards ``goal``, in a 10 m room with ``obstacles``."""
    world = World(Bounds((0, 0, 0), (10, 10, 10)), obstacles, 0.1)
    sc = Scenario("room", world.bounds, tuple(p), tuple(goal), 0.1, obstacles)
    strategy = PLANNERS["paper"]
    prm = kernel_params(_resolved(strategy, sc, **overrides), strategy, world)
    prepare(world)
    starts, goals = np.array([p], dtype=float), np.array([goal], dtype=float)
    F, Z, CAND = K.new_uav_state(starts, goals, len(world.geo), int(prm[K.P_WINDOW]))
    F[0, K.F_H : K.F_H + 3] = heading
    mark, work = K.scratch(len(world.geo))
    none = np.zeros((0, 3))
    rows = np.empty((2, 3))
    K.uav_fly(
        0, 0, 1, False, (F, Z, CAND), (none, np.zeros(0, dtype=np.int64), np.array([0, 0])),
        (world.geo, *edge_grid(world)), (mark, work), np.empty((0, 4)), 0, prm,
        (rows, rows.copy()),
    )  # fmt: skip
    return np.asarray(F[0, K.F_HN : K.F_HN + 3]).copy()


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(min(1.0, float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))))


def test_goal_capture_flies_straight_while_the_goal_is_in_the_turning_circle() -> None:
    """The goal 0.1 m to the left, inside the 0.25 m turning circle: with the rule the
    heading stays, without it the force turns it, as ``vehicle.heading_step`` does."""
    p, u, goal = np.array([5.0, 5, 5]), np.array([1.0, 0, 0]), np.array([5.0, 5.1, 5])
    assert np.array_equal(_one_step(p, u, goal, goal_capture=True), u)
    turned = _one_step(p, u, goal, goal_capture=False)
    assert turned[1] > 0.01
    params = _resolved(PLANNERS["paper"], _room(start=tuple(p), goal=tuple(goal)))
    force = params.field.k_att * (goal - p)
    args = (params.vehicle.speed, params.vehicle.dt, params.vehicle.max_turn_rate, False, False)
    _, expect = heading_step(p, u, force, *args)
    assert np.allclose(turned, expect, atol=1e-12)


def test_backward_turn_turns_a_backward_force_at_the_full_rate() -> None:
    """The goal behind the UAV: with Reading 9 the heading turns at the full rate (and
    towards a perpendicular when the force is exactly opposed); without it at
    |F_perp| / v, and not at all when the force has no normal component."""
    p, u = np.array([5.0, 5, 5]), np.array([1.0, 0, 0])
    params = _resolved(PLANNERS["paper"], _room())
    v, dt, turn = params.vehicle.speed, params.vehicle.dt, params.vehicle.max_turn_rate
    behind = np.array([3.0, 5.5, 5])  # F_perp = k_att * 0.5 = 2.5, below v * max_turn = 4
    assert 2.5 / v < turn
    on = _one_step(p, u, behind, backward_turn=True)
    off = _one_step(p, u, behind, backward_turn=False)
    assert _angle(on, u) == pytest.approx(turn * dt, abs=1e-12)
    assert _angle(off, u) == pytest.approx(2.5 / v * dt, abs=1e-12)
    for rule, got in ((True, on), (False, off)):
        force = params.field.k_att * (behind - p)
        _, expect = heading_step(p, u, force, v, dt, turn, False, rule)
        assert np.allclose(got, expect, atol=1e-12)
    opposed = np.array([3.0, 5, 5])
    assert _angle(_one_step(p, u, opposed, backward_turn=True), u) == pytest.approx(turn * dt)
    assert np.array_equal(_one_step(p, u, opposed, backward_turn=False), u)


def test_goal_shielding_fades_the_repulsion_near_the_goal_only() -> None:
    """An obstacle 0.2 m from the UAV (within rho0): with the goal 0.3 m away, inside
    the shield (2 rho0 = 1 m), the shield scales the repulsion by (0.3 / 1)^2; with the
    goal beyond the shield it changes nothing.
    Seen through the gradient vehicle, whose heading is the force's direction, against
    ``fields.improved_force``."""
    from apfplan.core.fields import improved_force
    from apfplan.core.geometry import Sphere

    p, u = np.array([5.0, 5, 5]), np.array([1.0, 0, 0])
    ball = Sphere((5.0, 5.0, 5.6), 0.3)
    params = _resolved(PLANNERS["paper"], _room(ball))
    rho0, shield = params.field.rho0, params.field.goal_shield
    assert (rho0, shield) == (0.5, 1.0)
    d, n = np.array([0.2]), np.array([[0.0, 0.0, -1.0]])
    for goal, inside in ((np.array([5.3, 5, 5]), True), (np.array([9.0, 5, 5]), False)):
        got = {
            on: _one_step(p, u, goal, ball, goal_shielding=on, vehicle="gradient")
            for on in (True, False)
        }
        for on, heading in got.items():
            force = improved_force(
                p, goal, goal, d, n, params.field.k_att, params.field.k_rep, rho0,
                params.field.force_floor * rho0, shield if on else None,
            )  # fmt: skip
            assert np.allclose(heading, force / np.linalg.norm(force), atol=1e-12)
        if inside:
            # attraction along x, repulsion along -z: the shield divides their ratio by
            # s = (d_g / goal_shield)^2
            tilt = {on: h[0] / -h[2] for on, h in got.items()}
            assert tilt[True] / tilt[False] == pytest.approx(1.0 / 0.3**2, rel=1e-9)
        else:
            assert np.array_equal(got[True], got[False])
