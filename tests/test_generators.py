"""Seeded scenario generators: deterministic, valid, start and goal clear."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.core.geometry import Cylinder, Sphere
from apfplan.scenario.generators import GENERATED_BUILTINS, forest, swarm_demo, swarm_large
from apfplan.scenario.schema import load_scenario, parse_scenario
from apfplan.scenario.types import Scenario


def test_same_seed_same_scenario() -> None:
    assert forest(30, seed=7) == forest(30, seed=7)


def test_different_seed_different_scenario() -> None:
    assert forest(30, seed=7).obstacles != forest(30, seed=8).obstacles


def test_does_not_touch_global_random_state() -> None:
    # the legacy global generator is exactly what must stay untouched
    before = np.random.get_state(legacy=False)  # noqa: NPY002
    forest(10, seed=0)
    after = np.random.get_state(legacy=False)  # noqa: NPY002
    assert before["state"]["pos"] == after["state"]["pos"]
    assert np.array_equal(before["state"]["key"], after["state"]["key"])


def test_layout_and_naming() -> None:
    s = forest(12, seed=3, size=10.0, clearance=0.2)
    assert s.name == "forest-12-s3"
    assert s.bounds.min == (0.0, 0.0, 0.0) and s.bounds.max == (10.0, 10.0, 10.0)
    assert s.start == (0.5, 0.5, 0.5) and s.goal == (9.5, 9.5, 9.5)
    assert s.clearance == 0.2 and s.seed == 3
    assert s.meta["generator"] == "forest"
    assert (s.meta["n_spheres"], s.meta["seed"]) == (12, 3)


def test_meta_rebuilds_the_scenario() -> None:
    s = forest(8, seed=2, size=15.0, radius_range=(0.5, 0.9))
    args = {k: v for k, v in s.meta.items() if k != "generator"}
    args["radius_range"] = tuple(args["radius_range"])
    assert forest(**args) == s


def test_passes_schema_validation() -> None:
    s = forest(40, seed=1)
    again = parse_scenario(s.to_dict(), "x")
    assert dataclasses.replace(again, source=s.source) == s


@settings(max_examples=25, deadline=None)
@given(n=st.integers(0, 200), seed=st.integers(0, 2**32 - 1))
def test_start_and_goal_clear(n: int, seed: int) -> None:
    s = forest(n, seed)
    assert len(s.obstacles) == n
    assert all(isinstance(o, Sphere) and 0.4 <= o.radius <= 1.2 for o in s.obstacles)
    if n:
        d, _ = s.world.signed_distance([s.start, s.goal])
        assert np.all(d > 1.0 + s.clearance)
    assert s.world.points_free([s.start, s.goal]).all()


@pytest.mark.parametrize("name", sorted(n for n in GENERATED_BUILTINS if n.startswith("forest")))
def test_builtin_forests(name: str) -> None:
    n = int(name.split("-")[1])
    s = load_scenario(name)
    assert dataclasses.replace(s, source="") == dataclasses.replace(forest(n, 0), source="")
    assert len(s.obstacles) == n


def test_impossible_placement_raises() -> None:
    with pytest.raises(ValueError, match="could not place"):
        forest(3, seed=0, size=1.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_spheres": -1, "seed": 0},
        {"n_spheres": 1, "seed": -1},
        {"n_spheres": 1, "seed": 0, "size": 0.0},
        {"n_spheres": 1, "seed": 0, "clearance": -0.1},
        {"n_spheres": 1, "seed": 0, "radius_range": (1.0, 0.5)},
        {"n_spheres": 1, "seed": 0, "radius_range": (0.0, 0.5)},
    ],
)
def test_bad_arguments(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        forest(**kwargs)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- fleets

SWARMS = {"swarm-demo": swarm_demo, "swarm-large": swarm_large}
# name -> (UAVs, static obstacles, moving obstacles, min start/goal spacing, keep-out of
#          static and of moving obstacles from starts and goals, m)
COUNTS = {"swarm-demo": (6, 40, 4, 3.0, 2.5, 4.0), "swarm-large": (100, 200, 20, 4.0, 5.0, 5.0)}


def pairwise(points: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None] - points[None, :], axis=2)
    return np.asarray(d[np.triu_indices(len(points), k=1)])


@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarm_deterministic(name: str) -> None:
    make = SWARMS[name]
    assert make(0) == make(0) == make()
    assert make(3) == make(3)
    assert make(3).obstacles != make(4).obstacles
    assert make(3).moving_obstacles != make(4).moving_obstacles


@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarm_does_not_touch_global_random_state(name: str) -> None:
    before = np.random.get_state(legacy=False)  # noqa: NPY002
    SWARMS[name](1)
    after = np.random.get_state(legacy=False)  # noqa: NPY002
    assert before["state"]["pos"] == after["state"]["pos"]
    assert np.array_equal(before["state"]["key"], after["state"]["key"])


@pytest.mark.parametrize("seed", [0, 1, 2, 17])
@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarm_passes_schema_validation(name: str, seed: int) -> None:
    s = SWARMS[name](seed)
    again = parse_scenario(s.to_dict(), "x")
    assert dataclasses.replace(again, source=s.source) == s


@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarm_builtin(name: str) -> None:
    s = load_scenario(name)
    assert dataclasses.replace(s, source="") == dataclasses.replace(SWARMS[name](0), source="")
    n_uavs, n_static, n_moving, spacing, static_gap, moving_gap = COUNTS[name]
    assert (len(s.uavs), len(s.obstacles), len(s.moving_obstacles)) == (n_uavs, n_static, n_moving)
    assert s.separation is not None and s.sensing is not None and s.comms is not None
    starts = np.array([u.start for u in s.uavs])
    goals = np.array([u.goal for u in s.uavs])
    assert pairwise(starts).min() >= s.separation.d_min
    assert pairwise(starts).min() >= spacing and pairwise(goals).min() >= spacing
    ends = np.vstack([starts, goals])
    assert s.bounds.contains(ends).all()
    d, _ = s.world.signed_distance(ends)
    assert d.min() >= static_gap
    for m in s.moving_obstacles:
        assert m.kind == "sphere" and m.motion == "random"
        assert np.linalg.norm(ends - m.initial_center, axis=1).min() - m.radius >= moving_gap
        assert s.world.signed_distance(m.initial_center)[0][0] > m.radius  # clear of static
    assert s.meta["generator"] == name.replace("-", "_") and s.seed == 0


@pytest.mark.parametrize("name", ["crossing", *sorted(SWARMS)])
def test_fleet_builtin_separation_is_feasible(name: str) -> None:
    """The simulator accepts the interval with the scenario's own planner settings."""
    from apfplan.fleet.swarm import FLEET, resolve_separation

    s = load_scenario(name)
    params = FLEET.resolve(s.planner_params(), s.world)
    resolve_separation(s.separation, params, s.bounds.extent, s.clearance)  # raises if not


def _obstacle_kinds(s: Scenario) -> tuple[int, int]:
    cylinders = [o for o in s.obstacles if isinstance(o, Cylinder)]
    spheres = [o for o in s.obstacles if isinstance(o, Sphere)]
    assert len(cylinders) + len(spheres) == len(s.obstacles)
    for c in cylinders:  # full height
        assert (c.z_min, c.z_max) == (s.bounds.min[2], s.bounds.max[2])
    return len(cylinders), len(spheres)


def test_swarm_demo_layout() -> None:
    s = swarm_demo(5)
    assert s.bounds.min == (0.0, 0.0, 0.0) and s.bounds.max == (40.0, 40.0, 12.0)
    assert s.clearance == 0.2
    assert _obstacle_kinds(s) == (20, 20)
    for o in s.obstacles:
        assert isinstance(o, Cylinder | Sphere)
        low, high = (0.4, 1.0) if isinstance(o, Cylinder) else (0.5, 1.5)
        assert low <= o.radius <= high
        assert 7.0 <= o.center[0] <= 33.0 and 7.0 <= o.center[1] <= 33.0
    for m in s.moving_obstacles:
        assert 0.6 <= m.radius <= 1.0 and 0.5 <= m.speed <= 1.0
    assert s.separation is not None
    assert (s.separation.d_min, s.separation.d_max) == (1.5, 10.0)
    assert s.sensing is not None and s.sensing.range == 8.0
    assert s.comms is not None
    assert (s.comms.rate_hz, s.comms.latency_s, s.comms.loss, s.comms.range) == (
        10.0,
        0.1,
        0.05,
        60.0,
    )


def test_swarm_demo_is_crossing_traffic() -> None:
    """4 UAVs fly west->east, 2 south->north; every W-E line crosses every S-N line in the
    middle, and both UAVs reach the crossing point after about the same distance."""
    s = swarm_demo(0)
    heading = [np.array(u.goal) - np.array(u.start) for u in s.uavs]
    east = [u for u, h in zip(s.uavs, heading, strict=True) if h[0] > 30 and abs(h[1]) < 1e-9]
    north = [u for u, h in zip(s.uavs, heading, strict=True) if h[1] > 30 and abs(h[0]) < 1e-9]
    assert (len(east), len(north)) == (4, 2)
    for a in east:
        for b in north:
            cross = np.array([b.start[0], a.start[1]])  # where the lines meet in plan view
            assert np.all((cross > 10) & (cross < 30))
            da = cross[0] - a.start[0]
            db = cross[1] - b.start[1]
            assert 0.5 <= da / db <= 2.0
            assert abs(a.start[2] - b.start[2]) <= 2.0  # about the same height


def test_swarm_large_layout() -> None:
    s = swarm_large(2)
    assert s.bounds.max == (160.0, 160.0, 30.0) and s.clearance == 0.3
    assert _obstacle_kinds(s) == (100, 100)
    for o in s.obstacles:
        assert isinstance(o, Cylinder | Sphere)
        low, high = (0.5, 2.0) if isinstance(o, Cylinder) else (1.0, 3.0)
        assert low <= o.radius <= high
        assert o.center[0] - o.radius > 25.0 and o.center[0] + o.radius < 135.0
    for m in s.moving_obstacles:
        assert 0.8 <= m.radius <= 1.5 and 0.5 <= m.speed <= 1.5
        assert 25.0 < m.center[0] < 135.0
    starts = np.array([u.start for u in s.uavs])
    goals = np.array([u.goal for u in s.uavs])
    assert np.all(starts[:, 0] <= 10) and np.all(goals[:, 0] >= 150)
    assert np.allclose(goals - starts, goals[0] - starts[0])  # parallel paths
    assert s.separation is not None
    assert (s.separation.d_min, s.separation.d_max) == (3.0, 15.0)
    assert s.sensing is not None and s.sensing.range == 15.0
    assert s.comms is not None and s.comms.range == 80.0 and s.comms.rate_hz == 10.0
    assert s.planner == {"rho0": 1.5, "max_turn_rate": 6.0}


@pytest.mark.parametrize("name", sorted(SWARMS))
def test_swarm_bad_seed(name: str) -> None:
    with pytest.raises(ValueError, match="seed"):
        SWARMS[name](-1)
