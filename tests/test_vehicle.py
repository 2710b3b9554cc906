"""Constant-speed kinematics."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from apfplan.vehicle import gradient_step, heading_step

vec = st.tuples(*[st.floats(-100, 100)] * 3).map(np.array)


def unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 1e-6 else np.array([1.0, 0, 0])


@given(vec, vec, st.floats(0.1, 10), st.floats(0.01, 0.5), st.floats(0.1, 10))
def test_speed_is_exactly_v_and_turn_is_limited(
    h: np.ndarray, f: np.ndarray, v: float, dt: float, rate: float
) -> None:
    u = unit(h)
    p = np.zeros(3)
    p1, u1 = heading_step(p, u, f, v, dt, rate)
    assert math.isclose(np.linalg.norm(u1), 1.0, abs_tol=1e-12)
    assert math.isclose(np.linalg.norm(p1 - p), v * dt, rel_tol=1e-12)
    angle = math.acos(max(-1.0, min(1.0, float(u @ u1))))
    assert angle <= rate * dt + 1e-9
    # never turns past the force direction
    if np.linalg.norm(f) > 1e-9:
        a_f = math.acos(max(-1.0, min(1.0, float(u @ f) / np.linalg.norm(f))))
        assert angle <= a_f + 1e-7  # acos resolves angles to ~1e-8 near 0
    p2, _u2 = gradient_step(p, u, f, v, dt)
    assert math.isclose(np.linalg.norm(p2 - p), v * dt, rel_tol=1e-12)


def test_opposed_force_turns_deterministically() -> None:
    u = np.array([1.0, 1.0, 1.0]) / math.sqrt(3)
    f = -10 * u
    _, u1 = heading_step(np.zeros(3), u, f, 1.0, 0.1, 2.0)
    _, u2 = heading_step(np.zeros(3), u, f, 1.0, 0.1, 2.0)
    assert np.all(np.isfinite(u1)) and np.array_equal(u1, u2)
    assert math.isclose(math.acos(float(u @ u1)), 0.2, rel_tol=1e-9)


def test_gradient_follows_force_and_keeps_heading_on_zero_force() -> None:
    p, u = gradient_step(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 3.0]), 2.0, 0.5)
    assert p.tolist() == [0.0, 0.0, 1.0] and u.tolist() == [0.0, 0.0, 1.0]
    p, u = gradient_step(np.zeros(3), np.array([1.0, 0, 0]), np.zeros(3), 2.0, 0.5)
    assert p.tolist() == [1.0, 0.0, 0.0]
