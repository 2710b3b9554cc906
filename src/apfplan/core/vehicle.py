"""Vehicle kinematics at constant speed: the paper's two ways to follow a force.

* ``gradient`` (classic APF): each step moves ``v dt`` along the resultant force.
* ``heading`` (paper 3.2, last paragraph): the force component normal to the velocity
  turns the heading, at most ``max_turn_rate``; the speed never changes.

Both are pure functions of the state; speed is exactly ``v`` after every step.

:func:`heading_step`, :func:`perpendicular` and :func:`goal_in_turn_circle` are
computed by the roll-out's own compiled helpers (``apfplan._engine.kernels``:
``_heading_turn``, ``_perpendicular``, ``goal_in_turn_circle``), and so are
:func:`gradient_step`'s direction (``_force_direction``) and :func:`homing`
(``_homes``); their numpy references are in ``tests/reference_maths.py``.
"""

from __future__ import annotations

import numpy as np

from apfplan.core.geometry import FloatArray


def gradient_step(
    p: FloatArray, heading: FloatArray, force: FloatArray, speed: float, dt: float
) -> tuple[FloatArray, FloatArray]:
    """One ``gradient`` step: move ``speed * dt`` (m) along the force direction.

    Returns ``(new_position, new_heading)``. A zero force keeps the previous heading.

    >>> p, u = gradient_step(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 2.0, 0]), 1.0, 0.5)
    >>> p.tolist(), u.tolist()
    ([0.0, 0.5, 0.0], [0.0, 1.0, 0.0])
    """
    from apfplan._engine import fieldmath

    u: FloatArray = fieldmath.force_direction(
        np.ascontiguousarray(heading, dtype=np.float64),
        np.ascontiguousarray(force, dtype=np.float64),
    )
    return p + (speed * dt) * u, u


def perpendicular(u: FloatArray) -> FloatArray:
    """A deterministic unit vector normal to unit ``u`` (horizontal when possible).

    >>> perpendicular(np.array([1.0, 0, 0])).tolist()
    [0.0, -1.0, 0.0]
    """
    from apfplan._engine import fieldmath

    out: FloatArray = fieldmath.perpendicular(np.asarray(u, dtype=np.float64))
    return out


def heading_step(
    p: FloatArray,
    heading: FloatArray,
    force: FloatArray,
    speed: float,
    dt: float,
    max_turn_rate: float,
    full_rate: bool = False,
    backward_turn: bool = True,
) -> tuple[FloatArray, FloatArray]:
    """One ``heading`` step: turn by the force's normal component, then fly ``speed * dt``.

    The turn rate is ``|F_perp| / v`` (unit mass: normal acceleration over speed),
    capped at ``max_turn_rate`` (rad/s) and never past the force direction. A force
    with a backward component cannot be absorbed at constant speed, so it turns at the
    full rate; an exactly opposed force turns towards :func:`perpendicular`, so the
    collinear trap gives a deterministic turn, never NaN. ``full_rate``: turn at
    ``max_turn_rate`` (still never past the force direction) whatever the force's size
    (homing on the goal, :func:`homing`). ``backward_turn`` False: the two rules for a
    backward force are off, and only the normal component turns the heading, at
    ``|F_perp| / v`` (the paper's law; an exactly opposed force leaves it as it is).

    >>> p, u = heading_step(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]),
    ...                     1.0, 0.1, np.pi)
    >>> round(float(np.degrees(np.arctan2(u[1], u[0]))), 6)
    5.729578
    """
    from apfplan._engine import fieldmath

    u: FloatArray = fieldmath.heading_turn(
        np.asarray(heading, dtype=np.float64),
        np.asarray(force, dtype=np.float64),
        float(speed),
        float(dt),
        float(max_turn_rate),
        bool(full_rate),
        bool(backward_turn),
    )
    return p + (speed * dt) * u, u


def goal_in_turn_circle(
    p: FloatArray,
    heading: FloatArray,
    goal: FloatArray,
    attractor: FloatArray,
    dmin: float,
    influence: float,
    speed: float,
    max_turn_rate: float,
    lo: FloatArray,
    hi: FloatArray,
    margin: float = 0.0,
) -> bool:
    """True when a constant-speed UAV aiming at its goal should fly straight this step.

    The goal lies inside the turning circle on its own side (radius ``speed /
    max_turn_rate``, m), or within ``margin`` (m) outside it: turning towards it at
    full rate only orbits it (a constant-speed vehicle cannot reach a point inside its
    turning circle). Flying straight takes it out of the circle, after which the turn
    towards it meets it; the planners pass one step's length as ``margin`` while the
    UAV flies out, so that turn starts clear of the circle (docs/model.md, Reading 19).
    Applies only with the goal as the attractor, no obstacle within ``influence`` (m)
    and two turning radii of straight flight left inside the bounds ``lo``/``hi``, each
    at least ``influence`` from a face. Computed by the roll-out's own test,
    ``kernels.goal_in_turn_circle``.

    >>> z = np.zeros(3)
    >>> lo, hi = np.full(3, -10.0), np.full(3, 10.0)
    >>> args = (np.inf, 1.0, 1.0, 1.0, lo, hi)  # turning radius 1 m
    >>> goal_in_turn_circle(z, np.array([1.0, 0, 0]), np.array([0, 0.5, 0]),
    ...                     np.array([0, 0.5, 0]), *args)
    True
    >>> goal_in_turn_circle(z, np.array([1.0, 0, 0]), np.array([0, 3.0, 0]),
    ...                     np.array([0, 3.0, 0]), *args)
    False
    """
    from apfplan._engine import kernels

    f = np.float64
    return bool(
        kernels.goal_in_turn_circle(
            np.asarray(p, dtype=f), np.asarray(heading, dtype=f), np.asarray(goal, dtype=f),
            np.asarray(attractor, dtype=f), float(dmin), float(influence), float(speed),
            float(max_turn_rate), np.asarray(lo, dtype=f), np.asarray(hi, dtype=f),
            float(margin),
        )
    )  # fmt: skip


def homing(attractor: FloatArray, goal: FloatArray, dmin: float, influence: float) -> bool:
    """True when the heading kinematics home on the goal: the goal is the attractor and
    no obstacle lies within ``influence`` (m; ``dmin``, m, the nearest one's distance).

    Homing turns at the full rate (:func:`heading_step`'s ``full_rate``): the
    proportional rate ``|F_perp| / v`` of a spring attraction ``k r`` only balances the
    centripetal ``v^2 / r`` at ``r = v / sqrt(k)``, so a UAV that passes its goal
    closer than that cannot turn onto it and circles it (docs/model.md, Reading 19).

    >>> g = np.array([1.0, 2.0, 3.0])
    >>> homing(g.copy(), g, np.inf, 0.5), homing(g + 1.0, g, np.inf, 0.5), homing(g, g, 0.2, 0.5)
    (True, False, False)
    """
    from apfplan._engine import fieldmath

    return bool(
        fieldmath.homing(
            np.ascontiguousarray(attractor, dtype=np.float64),
            np.ascontiguousarray(goal, dtype=np.float64),
            float(dmin),
            float(influence),
        )
    )
