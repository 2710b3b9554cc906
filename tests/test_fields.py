"""Potential fields, equation by equation (paper eqs 1-10)."""

from __future__ import annotations

import numpy as np
import pytest
import reference_maths as ref
from hypothesis import given
from hypothesis import strategies as st

from apfplan.core import fields as F

K_ATT, K_REP, RHO0, FLOOR = 5.0, 3.0, 0.5, 0.025


def test_eq1_eq2_attraction_hand_values() -> None:
    # U = k d_g^2 = 5 * 25; F = 2 k (X_g - X_u)
    assert F.attractive_potential([3, 4, 0], [0, 0, 0], K_ATT) == pytest.approx(125.0)
    assert F.attractive_force([3, 4, 0], [0, 0, 0], K_ATT).tolist() == [-30.0, -40.0, 0.0]


def test_eq3_eq4_repulsion_hand_values() -> None:
    # d = 0.25: U = 3 (4 - 2)^2 = 12; |F| = 2*3*(4-2)/0.0625 = 192
    assert F.repulsive_potential(0.25, K_REP, RHO0) == pytest.approx(12.0)
    assert F.repulsive_magnitude(0.25, K_REP, RHO0, FLOOR) == pytest.approx(192.0)
    assert F.repulsive_potential(0.6, K_REP, RHO0) == 0.0
    assert F.repulsive_magnitude(0.5, K_REP, RHO0, FLOOR) == 0.0


def test_eq8_eta_and_eq10_lambda_hand_values() -> None:
    # sine transition: eta(rho0/2) = 1/2 [sin(0) + 1]; eta(rho0/4) = 1/2 [sin(-pi/4) + 1]
    assert F.eta(0.25, RHO0) == pytest.approx(0.5)
    assert F.eta(0.125, RHO0) == pytest.approx(0.5 * (1 - np.sqrt(0.5)))
    assert F.eta(-0.01, RHO0) == 0.0 and F.eta(0.7, RHO0) == 1.0
    # cosine transition on [rho0, 2 rho0]
    assert F.lam(0.75, RHO0) == pytest.approx(0.5)
    assert F.lam(0.625, RHO0) == pytest.approx(0.5 * (np.cos(np.pi / 4) + 1))
    assert F.lam(0.3, RHO0) == 1.0 and F.lam(1.01, RHO0) == 0.0


def test_eq9_improved_repulsion_hand_values() -> None:
    # base k (1/d - 1/rho1)^2 with rho1 = 1: d = 0.5 -> 3; |F| at 0.75 = lam * 2k(4/3 - 1)/0.5625
    assert F.improved_repulsive_potential(0.5, K_REP, RHO0) == pytest.approx(3.0)
    expect = 0.5 * 2 * K_REP * (1 / 0.75 - 1.0) / 0.75**2
    assert F.improved_repulsive_magnitude(0.75, K_REP, RHO0, FLOOR) == pytest.approx(expect)


@given(st.floats(0.03, 0.49))
def test_repulsion_is_minus_derivative_of_potential(d: float) -> None:
    h = 1e-7
    fd = -(F.repulsive_potential(d + h, K_REP, RHO0) - F.repulsive_potential(d - h, K_REP, RHO0))
    assert F.repulsive_magnitude(d, K_REP, RHO0, FLOOR) == pytest.approx(fd / (2 * h), rel=1e-5)
    fd1 = -(
        F.improved_repulsive_potential(d + h, K_REP, RHO0)
        - F.improved_repulsive_potential(d - h, K_REP, RHO0)
    ) / (2 * h)
    # the improved force is lambda times the base force (lambda = 1 below rho0)
    assert F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR) == pytest.approx(fd1, rel=1e-5)


@given(st.lists(st.floats(-5, 5), min_size=6, max_size=6))
def test_attraction_is_minus_gradient_of_potential(v: list[float]) -> None:
    p, g = np.array(v[:3]), np.array(v[3:])
    h = 1e-6
    fd = np.array(
        [
            -(
                F.attractive_potential(p + h * e, g, K_ATT)
                - F.attractive_potential(p - h * e, g, K_ATT)
            )
            / (2 * h)
            for e in np.eye(3)
        ]
    )
    assert np.allclose(F.attractive_force(p, g, K_ATT), fd, atol=1e-4)


@pytest.mark.parametrize(
    "fn, at",
    [
        (lambda d: F.eta(d, RHO0), 0.0),
        (lambda d: F.eta(d, RHO0), RHO0),
        (lambda d: F.lam(d, RHO0), RHO0),
        (lambda d: F.lam(d, RHO0), 2 * RHO0),
        (lambda d: F.repulsive_magnitude(d, K_REP, RHO0, FLOOR), RHO0),
        (lambda d: F.repulsive_magnitude(d, K_REP, RHO0, FLOOR), FLOOR),
        (lambda d: F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR), RHO0),
        (lambda d: F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR), 2 * RHO0),
        (lambda d: F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR), FLOOR),
        (lambda d: F.goal_shield(d, 1.0), 1.0),
    ],
)
def test_continuous_at_zone_boundaries(fn: object, at: float) -> None:
    eps = 1e-9
    left, right = float(fn(at - eps)), float(fn(at + eps))  # type: ignore[operator]
    assert left == pytest.approx(right, abs=1e-5 * max(1.0, abs(left)))


@given(st.floats(-1.0, 3.0))
def test_improved_repulsion_pushes_away_and_vanishes_beyond_rho1(d: float) -> None:
    m = float(F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR))
    assert m >= 0.0 and np.isfinite(m)
    if d >= 2 * RHO0:
        assert m == 0.0
    cap = float(F.improved_repulsive_magnitude(FLOOR, K_REP, RHO0, FLOOR))
    assert m <= cap


@given(st.floats(0.0, 0.999), st.floats(0.001, 0.5))
def test_improved_repulsion_monotone(d: float, dd: float) -> None:
    a = F.improved_repulsive_magnitude(d, K_REP, RHO0, FLOOR)
    b = F.improved_repulsive_magnitude(d + dd, K_REP, RHO0, FLOOR)
    assert b <= a + 1e-12


def test_no_attraction_inside_obstacle_zone() -> None:
    f = F.improved_force(
        np.zeros(3),
        np.array([5.0, 0, 0]),
        np.array([5.0, 0, 0]),
        np.array([-0.01]),
        np.array([[0.0, 0, 1]]),
        K_ATT,
        K_REP,
        RHO0,
        FLOOR,
        1.0,
    )
    assert f[0] == 0.0 and f[2] > 0.0


def test_goal_shield_removes_repulsion_at_goal() -> None:
    goal = np.array([0.0, 0, 0])
    f = F.improved_force(
        goal,
        goal,
        goal,
        np.array([0.1]),
        np.array([[0.0, 0, 1]]),
        K_ATT,
        K_REP,
        RHO0,
        FLOOR,
        1.0,
    )
    assert np.allclose(f, 0.0)


unit = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: float(np.linalg.norm(v)) > 0.1
)


@given(st.floats(-0.5, 3.0), unit, unit)
def test_approach_factor_is_full_head_on_and_none_along_a_far_surface(
    d: float, n: tuple[float, float, float], u: tuple[float, float, float]
) -> None:
    normal = np.asarray(n) / np.linalg.norm(n)
    heading = np.asarray(u) / np.linalg.norm(u)
    a = float(F.approach_factor([d], [normal], heading, RHO0)[0])
    assert 0.0 <= a <= 1.0
    # head-on: full; along or away beyond rho0: none
    assert float(F.approach_factor([d], [normal], -normal, RHO0)[0]) == pytest.approx(1.0)
    if d >= RHO0 and heading @ normal >= 0:
        assert a == 0.0
    # the floor near the surface: at least 1 - d / rho0, full on or inside it
    assert a >= min(1.0, 1.0 - d / RHO0) - 1e-12
    # scaling the repulsion never makes it larger
    full = F.improved_force(
        np.zeros(3), np.ones(3), np.full(3, 9.0), np.array([d]), normal[None], K_ATT, K_REP,
        RHO0, FLOOR, 1.0,
    )  # fmt: skip
    scaled = F.improved_force(
        np.zeros(3), np.ones(3), np.full(3, 9.0), np.array([d]), normal[None], K_ATT, K_REP,
        RHO0, FLOOR, 1.0, None, np.array([a]),
    )  # fmt: skip
    att = F.eta(d, RHO0) * K_ATT * np.ones(3)
    assert np.linalg.norm(scaled - att) <= np.linalg.norm(full - att) + 1e-9


# ------------------------------------------- the engine against the numpy references
# apfplan.core.fields computes eta, lambda, the repulsion and the approach factor with
# the roll-out's own scalar helpers (apfplan._engine); reference_maths.py keeps the
# numpy implementations they replaced, as the oracle.

rho = st.floats(0.05, 3.0)


@st.composite
def distances(draw: st.DrawFn, rho0: float) -> np.ndarray:
    """Distances (K,), m: random ones and every zone boundary of eqs 4, 8-10."""
    edges = [0.0, -0.0, rho0, 2.0 * rho0, FLOOR, -1.0]
    free = draw(st.lists(st.floats(-1.0, 3.0 * rho0), min_size=0, max_size=8))
    return np.array(edges + free)


@given(rho, st.data())
def test_coefficients_agree_with_the_numpy_references(rho0: float, data: st.DataObject) -> None:
    d = data.draw(distances(rho0))
    floor = FLOOR * rho0
    for engine, oracle in (
        (F.eta(d, rho0), ref.eta(d, rho0)),
        (F.lam(d, rho0), ref.lam(d, rho0)),
        (
            F.repulsive_magnitude(d, K_REP, rho0, floor),
            ref.repulsive_magnitude(d, K_REP, rho0, floor),
        ),
        (
            F.improved_repulsive_magnitude(d, K_REP, rho0, floor),
            ref.improved_repulsive_magnitude(d, K_REP, rho0, floor),
        ),
    ):
        assert engine.shape == oracle.shape
        np.testing.assert_allclose(engine, oracle, rtol=1e-12, atol=1e-12)
    # scalars in, scalars out, as numpy's
    assert F.eta(float(d[-1]), rho0).shape == ()


vec3 = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2)).map(np.array)


@given(rho, st.data(), vec3, vec3, vec3, st.booleans())
def test_resultant_forces_agree_with_the_numpy_references(
    rho0: float, data: st.DataObject, p: np.ndarray, att: np.ndarray, u: np.ndarray, walls: bool
) -> None:
    d = data.draw(distances(rho0))
    k = len(d)
    normals = np.array(data.draw(st.lists(vec3, min_size=k, max_size=k))).reshape(k, 3)
    nn = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(nn > 1e-3, normals / np.maximum(nn, 1e-3), np.array([0.0, 0, 1]))
    heading = u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-3 else np.array([1.0, 0, 0])
    floor = FLOOR * rho0
    np.testing.assert_allclose(
        F.approach_factor(d, normals, heading, rho0),
        ref.approach_factor(d, normals, heading, rho0),
        rtol=1e-12, atol=1e-12,
    )  # fmt: skip
    lo, hi = np.full(3, -2.5), np.full(3, 2.5)
    w1 = F.wall_force(p, lo, hi, K_REP, rho0, floor) if walls else None
    w2 = ref.wall_force(p, lo, hi, K_REP, rho0, floor) if walls else None
    if walls:
        np.testing.assert_allclose(w1, w2, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        F.traditional_force(p, att, d, normals, K_ATT, K_REP, rho0, floor, w1),
        ref.traditional_force(p, att, d, normals, K_ATT, K_REP, rho0, floor, w2),
        rtol=1e-12, atol=1e-9,
    )  # fmt: skip
    goal = att + 0.5
    a1 = F.approach_factor(d, normals, heading, rho0)
    a2 = ref.approach_factor(d, normals, heading, rho0)
    for shield in (None, 1.0):
        np.testing.assert_allclose(
            F.improved_force(p, att, goal, d, normals, K_ATT, K_REP, rho0, floor, shield, w1, a1),
            ref.improved_force(p, att, goal, d, normals, K_ATT, K_REP, rho0, floor, shield, w2, a2),
            rtol=1e-12, atol=1e-9,
        )  # fmt: skip


@given(
    st.lists(st.floats(-50, 50), min_size=6, max_size=6),
    st.floats(0.1, 20.0),
    st.lists(st.floats(0.0, 30.0), min_size=1, max_size=8),
)
def test_attraction_and_goal_shield_agree_with_their_references(
    xyz: list[float], radius: float, d_g: list[float]
) -> None:
    p, g = np.array(xyz[:3]), np.array(xyz[3:])
    assert np.allclose(F.attractive_force(p, g, K_ATT), ref.attractive_force(p, g, K_ATT))
    pts = np.stack([p, g, p + g])
    assert np.allclose(F.attractive_force(pts, g, K_ATT), ref.attractive_force(pts, g, K_ATT))
    assert np.allclose(F.goal_shield(d_g, radius), ref.goal_shield(d_g, radius))


@given(st.integers(1, 6), st.integers(0, 4), st.integers(0, 2**32 - 1))
def test_the_field_s_force_is_the_reference_resultant_at_each_point(
    n: int, m: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-2, 2, (n, 3))
    goal = rng.uniform(-2, 2, 3)
    sd = rng.uniform(-0.2, 1.5, (n, m))
    normals = rng.normal(size=(n, m, 3))
    normals /= np.maximum(np.linalg.norm(normals, axis=2, keepdims=True), 1e-9)
    _, f = F.traditional_field(pts, goal, sd, normals, K_ATT, K_REP, RHO0, FLOOR)
    for i in range(n):
        want = ref.traditional_force(pts[i], goal, sd[i], normals[i], K_ATT, K_REP, RHO0, FLOOR)
        np.testing.assert_allclose(f[i], want, rtol=1e-12, atol=1e-9)
