"""World queries: nearest obstacle, free points and segments, spatial index."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import obstacles
from hypothesis import given
from hypothesis import strategies as st

from apfplan.core.geometry import Obstacle, Sphere
from apfplan.core.world import Bounds, World

B = Bounds((-4, -4, -4), (4, 4, 4))


@given(st.lists(obstacles(), min_size=1, max_size=8), st.integers(0, 2**31))
def test_nearest_obstacle_is_the_minimum_over_all(obs: list[Obstacle], seed: int) -> None:
    w = World(B, tuple(obs), clearance=0.1)
    p = np.random.default_rng(seed).uniform(-4, 4, (20, 3))
    d, i = w.signed_distance(p)
    every = np.stack([o.signed_distance(p) for o in obs], axis=1)
    assert np.allclose(d, every.min(axis=1))
    assert np.allclose(every[np.arange(len(p)), i], d)
    assert np.array_equal(w.points_free(p), d > 0.1)


def test_spatial_index_path_agrees_with_brute_force() -> None:
    rng = np.random.default_rng(3)
    centers = rng.uniform(0, 100, (3000, 3))
    obs = tuple(
        Sphere(tuple(c), r) for c, r in zip(centers, rng.uniform(0.2, 1.5, 3000), strict=True)
    )
    w = World(Bounds((0, 0, 0), (100, 100, 100)), obs, clearance=0.2)
    assert w._tree is not None  # more obstacles than the brute-force limit
    p = rng.uniform(0, 100, (50, 3))
    d, _ = w.signed_distance(p)
    brute = np.min(np.linalg.norm(p[:, None] - centers[None], axis=2) - [o.radius for o in obs], 1)
    assert np.allclose(d, brute)
    a, b = rng.uniform(0, 100, (40, 3)), rng.uniform(0, 100, (40, 3))
    b = a + (b - a) * 0.05
    free = w.segments_free(a, b)
    exact = np.array(
        [min(o.segment_distance(a[k : k + 1], b[k : k + 1])[0] for o in obs) for k in range(40)]
    )
    assert np.array_equal(free, exact > 0.2)
    near = set(w.obstacles_near(p[0], 3.0).tolist())
    truth = {j for j, o in enumerate(obs) if o.signed_distance(p[0])[0] <= 3.0}
    assert truth <= near


def test_segment_free_respects_bounds_and_clearance() -> None:
    w = World(B, (Sphere((0, 0, 0), 1.0),), clearance=0.5)
    assert not w.segments_free([[-3, 1.4, 0]], [[3, 1.4, 0]])[0]
    assert w.segments_free([[-3, 1.6, 0]], [[3, 1.6, 0]])[0]
    assert not w.segments_free([[-3, 3, 0]], [[5, 3, 0]])[0]  # leaves the bounds
    assert w.path_free([[-3, 3, 0], [3, 3, 0], [3, -3, 0]])


def test_invalid_world_raises() -> None:
    with pytest.raises(ValueError):
        World(B, (), clearance=-1.0)
    with pytest.raises(ValueError):
        Bounds((0, 0, 0), (1, 0, 1))


def test_derived_data_is_built_once_and_travels_with_the_world() -> None:
    import pickle

    w = World(Bounds((0, 0, 0), (10, 10, 10)), (Sphere((5, 5, 5), 1.0),), clearance=0.5)
    calls: list[int] = []

    def build(world: World) -> list[int]:
        calls.append(1)
        return [len(world.shapes)]

    first = w.derived("test.count", build)
    assert w.derived("test.count", build) is first and len(calls) == 1
    copy = pickle.loads(pickle.dumps(w))
    assert copy == w  # derived data is not part of the world's value
    assert copy.derived("test.count", build) == [1] and len(calls) == 1
    # the packed shapes the compiled kernels read
    geo = w.geo
    assert geo.shape == (1, 9)
    assert np.array_equal(geo[:, 0:3], w.shapes.center)
    assert np.array_equal(geo[:, 7], w.bounding_radius)
    assert w.scene_size >= 10.0
