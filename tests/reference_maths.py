"""The numpy references of the maths of ``apfplan.core``'s fields, vehicle and geometry.

The package computes these with the engine's scalar helpers (``apfplan._engine.kernels``,
applied to arrays by ``apfplan._engine.fieldmath``); the functions here are the numpy
implementations the core modules had until issue 17, kept as the independent oracle:
``tests/test_fields.py``, ``test_vehicle.py``, ``test_geometry.py`` and
``test_kernels.py`` compare the two to rounding, and ``tests/reference.py``'s roll-out
is built on them. The cylinder's rim distance here solves a quartic (companion matrix
eigenvalues) where the engine bisects its slope.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from apfplan.core.fields import attractive_force, goal_shield
from apfplan.core.geometry import FloatArray

# ------------------------------------------------------------ fields (eqs 4, 8-10)


def repulsive_magnitude(d: ArrayLike, k_rep: float, rho0: float, floor: float) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.repulsive_magnitude`."""
    de = np.maximum(np.asarray(d, dtype=np.float64), floor)
    mag = 2.0 * k_rep * (1.0 / de - 1.0 / rho0) / (de * de)
    return np.where(de < rho0, mag, 0.0)


def eta(d: ArrayLike, rho0: float) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.eta`."""
    d = np.asarray(d, dtype=np.float64)
    trans = 0.5 * (np.sin(np.pi * d / rho0 - np.pi / 2.0) + 1.0)
    return np.where(d < 0.0, 0.0, np.where(d < rho0, trans, 1.0))


def lam(d: ArrayLike, rho0: float) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.lam`."""
    d = np.asarray(d, dtype=np.float64)
    trans = 0.5 * (np.cos(np.pi * (d - rho0) / rho0) + 1.0)
    return np.where(d < rho0, 1.0, np.where(d <= 2.0 * rho0, trans, 0.0))


def improved_repulsive_magnitude(
    d: ArrayLike, k_rep: float, rho0: float, floor: float
) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.improved_repulsive_magnitude`."""
    return lam(d, rho0) * repulsive_magnitude(d, k_rep, 2.0 * rho0, floor)


def approach_factor(
    d: ArrayLike, normals: ArrayLike, heading: ArrayLike, rho0: float
) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.approach_factor`."""
    dist = np.asarray(d, dtype=np.float64)
    facing = -(np.asarray(normals, dtype=np.float64) @ np.asarray(heading, dtype=np.float64))
    near = 1.0 - dist / rho0
    return np.minimum(1.0, np.maximum(np.maximum(facing, near), 0.0))


def wall_force(
    p: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    k_rep: float,
    radius: float,
    floor: float,
) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.wall_force`."""
    out = np.zeros(3)
    for side, dist in ((1.0, p - lo), (-1.0, hi - p)):
        out = out + side * repulsive_magnitude(dist, k_rep, radius, floor)
    return out


def traditional_force(
    p: FloatArray,
    attractor: FloatArray,
    d: FloatArray,
    normals: FloatArray,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
    walls: FloatArray | None = None,
) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.traditional_force`."""
    f = attractive_force(p, attractor, k_att)
    if len(d):
        f = f + repulsive_magnitude(d, k_rep, rho0, floor) @ normals
    if walls is not None:
        f = f + walls
    return f


def improved_force(
    p: FloatArray,
    attractor: FloatArray,
    goal: FloatArray,
    d: FloatArray,
    normals: FloatArray,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
    shield: float | None,
    walls: FloatArray | None = None,
    approach: FloatArray | None = None,
) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.improved_force`."""
    e = float(eta(np.min(d), rho0)) if len(d) else 1.0
    f = (e * k_att) * (attractor - p)
    rep = None
    if len(d):
        mag = improved_repulsive_magnitude(d, k_rep, rho0, floor)
        rep = (mag if approach is None else mag * approach) @ normals
    if walls is not None:
        rep = walls if rep is None else rep + walls
    if rep is not None:
        dg = float(np.linalg.norm(p - goal))
        f = f + (1.0 if shield is None else float(goal_shield(dg, shield))) * rep
    return f


# ------------------------------------------------------------------ vehicle

_TINY = 1e-12


def _unit(v: FloatArray) -> FloatArray:
    return v / math.sqrt(float(v @ v))


def perpendicular(u: FloatArray) -> FloatArray:
    """numpy reference of :func:`apfplan.core.vehicle.perpendicular`."""
    c = np.cross(u, np.array([0.0, 0.0, 1.0]))
    if float(c @ c) < 1e-6:
        c = np.cross(u, np.array([1.0, 0.0, 0.0]))
    return _unit(c)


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
    """numpy reference of :func:`apfplan.core.vehicle.heading_step`."""
    along = float(force @ heading)
    f_perp = force - along * heading
    n_perp = math.sqrt(float(f_perp @ f_perp))
    fmag = math.sqrt(float(force @ force))
    if n_perp <= 1e-9 * max(fmag, _TINY):
        if along >= 0.0 or fmag <= _TINY or not backward_turn:
            return p + (speed * dt) * heading, heading
        e_perp = perpendicular(heading)
        target = math.pi
        rate = max_turn_rate
    else:
        e_perp = f_perp / n_perp
        target = math.atan2(n_perp, along)
        fast = (along < 0.0 and backward_turn) or full_rate
        rate = max_turn_rate if fast else min(n_perp / speed, max_turn_rate)
    theta = min(rate * dt, target)
    u = _unit(math.cos(theta) * heading + math.sin(theta) * e_perp)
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
    """numpy reference of :func:`apfplan.core.vehicle.goal_in_turn_circle`."""
    if float(np.linalg.norm(attractor - goal)) > 0.0 or not dmin > influence:
        return False
    radius = speed / max_turn_rate
    g = goal - p
    along = float(g @ heading)
    gg = float(g @ g)
    perp = math.sqrt(max(gg - along * along, 0.0))
    # |goal - centre| < radius + margin, the centre a radius off the heading, goal side
    if not gg < 2.0 * radius * perp + (2.0 * radius + margin) * margin:
        return False
    ahead = p + 2.0 * radius * heading
    return bool(np.all(ahead >= lo + influence) and np.all(ahead <= hi - influence))
