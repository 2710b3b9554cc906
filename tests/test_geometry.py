"""Obstacle protocol: signed distance, gradient and the exact segment test."""

from __future__ import annotations

import numpy as np
import pytest
import reference_maths as ref
from conftest import inside, obstacles, points, surface_samples
from hypothesis import given
from hypothesis import strategies as st

from apfplan.core.geometry import (
    Box,
    Cylinder,
    Obstacle,
    Sphere,
    pack,
    paired_signed_distance_and_gradient,
    segment_distance,
    signed_distance_and_gradient,
)


def test_hand_values() -> None:
    s = Sphere((0, 0, 0), 1.0)
    b = Box((0, 0, 0), (2, 2, 2))
    c = Cylinder((0, 0), 1.0, 0.0, 2.0)
    assert s.signed_distance([[3, 0, 0], [0, 0, 0]]).tolist() == [2.0, -1.0]
    assert b.signed_distance([[3, 1, 1], [1, 1, 1], [3, 3, 2]]).tolist() == pytest.approx(
        [1.0, -1.0, np.sqrt(2)]
    )
    assert c.signed_distance([[2, 0, 1], [0, 0, 1], [0, 0, 3], [2, 0, 3]]).tolist() == (
        pytest.approx([1.0, -1.0, 1.0, np.sqrt(2)])
    )
    assert isinstance(s, Obstacle)


@pytest.mark.parametrize(
    "bad",
    [
        lambda: Sphere((0, 0, 0), 0.0),
        lambda: Box((0, 0, 0), (1, 0, 1)),
        lambda: Cylinder((0, 0), 1.0, 2.0, 1.0),
        lambda: Sphere((0, 0), 1.0),
    ],
)
def test_invalid_shapes_raise(bad: object) -> None:
    with pytest.raises(ValueError):
        bad()  # type: ignore[operator]


@given(obstacles(), points)
def test_sign_matches_membership(o: Obstacle, p: np.ndarray) -> None:
    d = o.signed_distance(p)[0]
    if abs(d) > 1e-9:
        assert (d < 0) == bool(inside(o, p)[0])


@given(obstacles(), points)
def test_distance_agrees_with_dense_surface_sampling(o: Obstacle, p: np.ndarray) -> None:
    surf = surface_samples(o)
    sampled = np.min(np.linalg.norm(surf - p, axis=1))
    d = abs(o.signed_distance(p)[0])
    # the sampled surface distance is an upper bound within the sampling resolution
    assert d <= sampled + 1e-9
    assert sampled - d < 0.08


@given(obstacles(), st.integers(0, 10_000))
def test_zero_on_surface(o: Obstacle, seed: int) -> None:
    surf = surface_samples(o, n=12)
    pick = surf[np.random.default_rng(seed).integers(len(surf), size=20)]
    assert np.allclose(o.signed_distance(pick), 0.0, atol=1e-9)


@given(obstacles(), points)
def test_gradient_matches_finite_differences(o: Obstacle, p: np.ndarray) -> None:
    g = o.gradient(p)[0]
    assert np.isclose(np.linalg.norm(g), 1.0)
    h = 1e-6
    fd = np.array(
        [
            (o.signed_distance(p + h * e)[0] - o.signed_distance(p - h * e)[0]) / (2 * h)
            for e in np.eye(3)
        ]
    )
    # away from kinks (medial surfaces, edges) the gradient is the derivative
    if np.isclose(np.linalg.norm(fd), 1.0, atol=1e-4):
        assert np.allclose(g, fd, atol=1e-4)


@given(obstacles(), points, points, st.floats(0.0, 0.5))
def test_exact_segment_test_never_disagrees_with_fine_sampling(
    o: Obstacle, a: np.ndarray, b: np.ndarray, clearance: float
) -> None:
    exact = o.segment_distance(a[None], b[None])[0]
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    sampled = np.maximum(o.signed_distance(a + t * (b - a)), 0.0).min()
    # exact is the infimum: never above any sample, and within sampling resolution
    assert exact <= sampled + 1e-9
    step = np.linalg.norm(b - a) / 2000
    assert sampled - exact <= step + 1e-9
    if o.segment_clear(a[None], b[None], clearance)[0]:
        assert sampled > clearance


def test_segment_through_cylinder_rim() -> None:
    c = Cylinder((0, 0), 1.0, 0.0, 1.0)
    # passes diagonally over the rim: closest approach is to the rim circle
    d = c.segment_distance([[2.0, 0.0, 3.0]], [[0.0, 0.0 + 1e-3, 1.0 + 3.0]])[0]
    t = np.linspace(0, 1, 200001)[:, None]
    a, b = np.array([2.0, 0.0, 3.0]), np.array([0.0, 1e-3, 4.0])
    assert d == pytest.approx(np.maximum(c.signed_distance(a + t * (b - a)), 0).min(), abs=1e-6)


def test_rim_distance_at_a_double_root_of_the_quartic() -> None:
    # a segment over the cap, passing the rim: the minimum sits where the rim quartic
    # has a double root, which the eigenvalue solver returns as a complex pair (found by
    # the sampling test above; a "real roots only" filter put the distance 6e-7 m high)
    o = Cylinder(center=(0.0011699146753301193, 0.5), radius=0.25, z_min=-0.5, z_max=0.5)
    a, b = np.array([[1.0, 0.0, 1.0]]), np.array([[0.0, 0.0, 1.0]])
    assert abs(o.segment_distance(a, b)[0] - np.hypot(0.25, 0.5)) < 1e-12


@given(st.lists(obstacles(), min_size=1, max_size=5), st.integers(0, 2**31))
def test_distances_agree_with_the_numpy_references(obs: list[Obstacle], seed: int) -> None:
    """The public distances (the engine's ``_sd_grad_one`` and ``segment_distance_pairs``)
    against the numpy implementations they replaced (``tests/reference_maths.py``: a
    broadcast formula, and a quartic on the cylinders' rim pieces)."""
    shapes = pack(obs)
    rng = np.random.default_rng(seed)
    # random points, the shapes' centres (medial points) and points on their axes
    pts = np.concatenate([rng.uniform(-3, 3, (12, 3)), shapes.center, shapes.center + 0.3])
    d1, g1 = signed_distance_and_gradient(pts, shapes)
    d2, g2 = ref.signed_distance_and_gradient(pts, shapes)
    assert d1.shape == d2.shape and g1.shape == g2.shape
    np.testing.assert_allclose(d1, d2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g1, g2, rtol=0, atol=1e-12)
    k = len(shapes)
    q = rng.uniform(-3, 3, (k, 3))
    for engine, oracle in zip(
        paired_signed_distance_and_gradient(q, shapes),
        ref.paired_signed_distance_and_gradient(q, shapes),
        strict=True,
    ):
        np.testing.assert_allclose(engine, oracle, rtol=0, atol=1e-12)
    a, b = rng.uniform(-3, 3, (k, 3)), rng.uniform(-3, 3, (k, 3))
    b[0] = a[0]  # a point
    np.testing.assert_allclose(
        segment_distance(a, b, shapes), ref.segment_distance(a, b, shapes), rtol=0, atol=1e-9
    )
