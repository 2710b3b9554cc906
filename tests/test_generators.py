"""Seeded scenario generators: deterministic, valid, start and goal clear."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.generators import GENERATED_BUILTINS, forest
from apfplan.geometry import Sphere
from apfplan.schema import load_scenario, parse_scenario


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


@pytest.mark.parametrize("name", sorted(GENERATED_BUILTINS))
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
