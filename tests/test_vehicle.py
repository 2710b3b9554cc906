"""Constant-speed kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_maths as ref
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.core.vehicle import gradient_step, heading_step, homing, perpendicular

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


unit3 = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: float(np.linalg.norm(v)) > 0.1
)
point3 = st.lists(st.floats(-5, 5), min_size=3, max_size=3)


@given(
    unit3,
    point3,
    st.floats(0.2, 5.0),
    st.floats(0.5, 8.0),
    st.floats(0.0, 50.0),
    st.sampled_from([0.0, 0.0, 0.1, 1.0]),
)
@settings(max_examples=200, deadline=None)
def test_goal_in_turn_circle_means_inside_the_full_rate_circle(
    heading: list[float],
    goal: list[float],
    speed: float,
    turn: float,
    dmin: float,
    margin: float,
) -> None:
    from apfplan.core.vehicle import goal_in_turn_circle

    h = np.asarray(heading) / np.linalg.norm(heading)
    p, g = np.zeros(3), np.asarray(goal, dtype=np.float64)
    lo, hi = np.full(3, -100.0), np.full(3, 100.0)
    args = (p, h, g, g, dmin, 1.0, speed, turn, lo, hi, margin)
    inside = goal_in_turn_circle(*args)
    assert inside == ref.goal_in_turn_circle(*args)  # the engine and its numpy reference
    if not dmin > 1.0:
        assert not inside  # never with an obstacle inside the influence radius
    radius = speed / turn
    rel = g - p
    perp = rel - (rel @ h) * h
    if float(np.linalg.norm(perp)) > 1e-9:
        centre = p + radius * perp / np.linalg.norm(perp)
        gap = float(np.linalg.norm(g - centre)) - (radius + margin)
        if abs(gap) > 1e-9:
            assert inside == (gap < 0.0 and dmin > 1.0)
    # aiming elsewhere (following a waypoint) never triggers it
    assert not goal_in_turn_circle(p, h, g, g + 1.0, dmin, 1.0, speed, turn, lo, hi, margin)


@given(vec, vec, st.floats(0.1, 10), st.floats(0.01, 0.5), st.floats(0.1, 10))
def test_full_rate_turns_by_the_limit_or_onto_the_force(
    h: np.ndarray, f: np.ndarray, v: float, dt: float, rate: float
) -> None:
    """Reading 19: with ``full_rate`` the heading turns by exactly min(rate dt, the angle
    to the force), whatever the force's size."""
    u = unit(h)
    fn = float(np.linalg.norm(f))
    if fn < 1e-3:
        return
    a_f = math.acos(max(-1.0, min(1.0, float(u @ f) / fn)))
    if a_f < 1e-4 or a_f > math.pi - 1e-4:
        return  # aligned or opposed: the deterministic cases of the test above
    p1, u1 = heading_step(np.zeros(3), u, f, v, dt, rate, True)
    assert math.isclose(np.linalg.norm(u1), 1.0, abs_tol=1e-12)
    assert math.isclose(np.linalg.norm(p1), v * dt, rel_tol=1e-12)
    angle = math.acos(max(-1.0, min(1.0, float(u @ u1))))
    assert math.isclose(angle, min(rate * dt, a_f), abs_tol=1e-6)
    # the turn stays in the plane of the heading and the force
    assert abs(float(np.cross(u, f) @ u1)) <= 1e-9 * fn


def _first_capture(r0: float, homing_on: bool) -> int | None:
    """Fly the planners' terminal law in a spring attraction k (g - p): straight while
    the goal is in the turning circle (Reading 15, with Reading 19's margin of a step
    while flying out), else the heading turn (at the full rate when homing). The start
    is ``r0`` (m) from the goal, heading normal to it. Returns the first step whose
    segment passes within the default goal tolerance (0.2 m), or None in 2,000."""
    from apfplan.core.vehicle import goal_in_turn_circle

    v, k, dt, rate = 2.0, 5.0, 0.05, 4.0  # the defaults' vehicle for L = 1 m
    goal, lo, hi = np.zeros(3), np.full(3, -50.0), np.full(3, 50.0)
    p, u = np.array([r0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    out = False
    for step in range(2000):
        q = p
        margin = v * dt if out and homing_on else 0.0
        out = goal_in_turn_circle(p, u, goal, goal, np.inf, 1.0, v, rate, lo, hi, margin)
        if out:
            p = p + v * dt * u
        else:
            p, u = heading_step(p, u, k * (goal - p), v, dt, rate, homing_on)
        s = p - q
        t = min(max(float((goal - q) @ s) / float(s @ s), 0.0), 1.0)
        if float(np.linalg.norm(q + t * s - goal)) <= 0.2:
            return step
    return None


@pytest.mark.parametrize("r0", [0.3, 0.5, 0.7, 0.89, 1.0])
def test_proportional_turn_orbits_the_goal_and_homing_meets_it(r0: float) -> None:
    """Reading 19: with the proportional turn |F_perp| / v (and Reading 15 alone) a UAV
    passing its goal within two turning radii (1 m here) orbits it for good; homing at
    the full rate with the margin meets it within 2 s of flight."""
    assert _first_capture(r0, homing_on=False) is None
    hit = _first_capture(r0, homing_on=True)
    assert hit is not None and hit < 40


def test_homing_needs_the_goal_as_attractor_and_free_space() -> None:
    g = np.array([1.0, 2.0, 3.0])
    assert homing(g.copy(), g, math.inf, 0.5)
    assert not homing(g + 1e-9, g, math.inf, 0.5)
    assert not homing(g.copy(), g, 0.5, 0.5)  # an obstacle at the influence radius


@given(vec, vec, st.floats(0.1, 10), st.floats(0.01, 0.5), st.floats(0.1, 10))
@settings(max_examples=200)
def test_heading_step_agrees_with_the_numpy_reference(
    h: np.ndarray, f: np.ndarray, v: float, dt: float, rate: float
) -> None:
    """The engine's turn (``kernels._heading_turn``, behind :func:`heading_step`) and the
    numpy implementation it replaced, on every branch: aligned, opposed (the
    deterministic perpendicular), proportional, full rate, the paper's law."""
    u = unit(h)
    p = np.array([1.0, -2.0, 0.5])
    for force in (f, -3.0 * u, 2.0 * u, np.zeros(3)):
        for full, backward in ((False, True), (True, True), (False, False)):
            p1, u1 = heading_step(p, u, force, v, dt, rate, full, backward)
            p2, u2 = ref.heading_step(p, u, force, v, dt, rate, full, backward)
            np.testing.assert_allclose(u1, u2, rtol=0, atol=1e-12)
            np.testing.assert_allclose(p1, p2, rtol=0, atol=1e-11)
    # and the fall-back axis of a (nearly) vertical heading
    for w in (u, np.array([0.0, 0, 1]), np.array([0.0, 0, -1]), unit(np.array([3e-4, -2e-4, 1]))):
        np.testing.assert_allclose(perpendicular(w), ref.perpendicular(w), rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            heading_step(p, w, -w, v, dt, rate)[1], ref.heading_step(p, w, -w, v, dt, rate)[1],
            rtol=0, atol=1e-12,
        )  # fmt: skip
    assert perpendicular(np.array([0.0, 0, 1])).tolist() == [0.0, 1.0, 0.0]


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    st.sampled_from([0.0, 1e-13, 1.0]),
)
def test_gradient_step_agrees_with_its_reference(
    heading: list[float], force: list[float], scale: float
) -> None:
    # the engine's direction of the force (a near-zero force keeps the heading)
    u = np.array(heading)
    f = scale * np.array(force)
    p0 = np.array([1.0, 2.0, 3.0])
    got = gradient_step(p0, u, f, 2.0, 0.05)
    want = ref.gradient_step(p0, u, f, 2.0, 0.05)
    assert np.allclose(got[0], want[0], rtol=1e-12, atol=1e-12)
    assert np.allclose(got[1], want[1], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("att", "dmin", "influence"),
    [([1.0, 2.0, 3.0], np.inf, 0.5), ([1.0, 2.0, 3.5], np.inf, 0.5), ([1.0, 2.0, 3.0], 0.5, 0.5)],
)
def test_homing_agrees_with_its_reference(att: list[float], dmin: float, influence: float) -> None:
    goal = np.array([1.0, 2.0, 3.0])
    a = np.array(att)
    assert homing(a, goal, dmin, influence) is ref.homing(a, goal, dmin, influence)
