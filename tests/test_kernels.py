"""The compiled backend agrees with the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import obstacles
from hypothesis import given
from hypothesis import strategies as st

from apfplan import backend
from apfplan.geometry import Obstacle, pack
from apfplan.planners import PLANNERS, plan, rollout
from apfplan.schema import load_scenario

pytest.importorskip("numba")
NB, NP = backend.NumbaBackend, backend.NumpyBackend


@given(st.lists(obstacles(), min_size=1, max_size=6), st.integers(0, 2**31))
def test_point_and_segment_kernels_agree(obs: list[Obstacle], seed: int) -> None:
    shapes = pack(obs)
    rng = np.random.default_rng(seed)
    p = rng.uniform(-3, 3, 3)
    d1, g1 = NB.sd_grad_point(p, shapes)
    d2, g2 = NP.sd_grad_point(p, shapes)
    assert np.allclose(d1, d2, atol=1e-12) and np.allclose(g1, g2, atol=1e-12)
    k = len(shapes)
    a, b = rng.uniform(-3, 3, (k, 3)), rng.uniform(-3, 3, (k, 3))
    assert np.allclose(
        NB.segment_distance_pairs(a, b, shapes), NP.segment_distance_pairs(a, b, shapes), atol=1e-9
    )
    brad = shapes.bounding_radius
    a, b = rng.uniform(-3, 3, (5, 3)), rng.uniform(-3, 3, (5, 3))
    m1 = NB.segments_min_distance(a, b, shapes, brad, 0.3)
    m2 = NP.segments_min_distance(a, b, shapes, brad, 0.3)
    assert np.array_equal(np.isinf(m1), np.isinf(m2))
    assert np.allclose(m1[np.isfinite(m1)], m2[np.isfinite(m2)], atol=1e-9)
    assert set(NB.near_point(p, shapes, brad, 0.5)) == set(NP.near_point(p, shapes, brad, 0.5))


@pytest.mark.parametrize("name", ["paper", "forest-60"])
@pytest.mark.parametrize("planner", list(PLANNERS))
def test_compiled_rollout_matches_numpy(name: str, planner: str) -> None:
    sc = load_scenario(name)
    ref = plan(sc, planner, seed=1)
    args = (sc.world, sc.start_array, sc.goal_array, ref.waypoints, ref.params, PLANNERS[planner])
    s1, p1, v1 = rollout(*args, compiled=True)
    s2, p2, v2 = rollout(*args, compiled=False)
    assert s1 == s2
    assert p1.shape == p2.shape
    assert np.allclose(p1, p2, atol=1e-9) and np.allclose(v1, v2, atol=1e-9)
