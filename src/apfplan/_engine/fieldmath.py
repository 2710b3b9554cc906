"""The engine behind the public maths of :mod:`apfplan.core` (fields, vehicle, geometry).

The roll-outs and the fleet step compute with the scalar helpers of
:mod:`apfplan._engine.kernels` (``_eta``, ``_lam``, ``_rep_mag``, ``_approach``,
``_heading_turn``, ``_perpendicular``, ``_sd_grad_one``). This module applies the same
helpers to arrays for :mod:`apfplan.core.fields`, :mod:`apfplan.core.vehicle` and
:mod:`apfplan.core.geometry`, so that the package has one implementation of each
formula: the public functions keep their docstrings (equations, units) and delegate
here, or to the kernels' ``goal_in_turn_circle`` and ``segment_distance_pairs``
directly. Their independent numpy references are in ``tests/reference_maths.py``.

Each function loops over flat float64 arrays (the core functions ravel and reshape), so
that with ``NUMBA_DISABLE_JIT=1`` they run as plain Python like the rest of the engine;
the core modules import this module only when a function is called, so ``import
apfplan`` stays free of numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from apfplan._engine.kernels import (
    _approach,
    _attraction,
    _dist,
    _eta,
    _force_direction,
    _goal_shield,
    _heading_turn,
    _homes,
    _lam,
    _perpendicular,
    _rep_mag,
    _rep_weight,
    _resultant,
    _sd_grad_one,
    _wall_force,
)


@njit(cache=True)
def eta(d, rho0):
    """``fields.eta`` (eq 8) of each of the distances ``d`` (N,), m: ``kernels._eta``."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = _eta(d[i], rho0)
    return out


@njit(cache=True)
def attraction(p, goal, k_att):
    """``fields.attractive_force`` (eq 2) at each of the points ``p`` (N, 3), m, towards
    ``goal`` (3,): ``kernels._attraction`` per axis."""
    out = np.empty((p.shape[0], 3))
    for i in range(p.shape[0]):
        for k in range(3):
            out[i, k] = _attraction(k_att, goal[k], p[i, k])
    return out


@njit(cache=True)
def goal_shield(d_g, radius):
    """``fields.goal_shield`` of each of the goal distances ``d_g`` (N,), m:
    ``kernels._goal_shield``."""
    out = np.empty(d_g.shape[0])
    for i in range(d_g.shape[0]):
        out[i] = _goal_shield(d_g[i], radius)
    return out


@njit(cache=True)
def wall_force(p, lo, hi, k_rep, reach, floor):
    """``fields.wall_force`` (3,) at ``p`` (3,), m: ``kernels._wall_force``."""
    out = np.empty(3)
    out[0], out[1], out[2] = _wall_force(p[0], p[1], p[2], lo, hi, k_rep, reach, floor)
    return out


@njit(cache=True)
def force_direction(h, f):
    """``vehicle.gradient_step``'s new unit heading (3,): ``kernels._force_direction``."""
    out = np.empty(3)
    out[0], out[1], out[2] = _force_direction(h[0], h[1], h[2], f[0], f[1], f[2])
    return out


@njit(cache=True)
def homing(att, goal, dmin, influence):
    """``vehicle.homing``: ``kernels._homes``."""
    return _homes(att, goal, dmin, influence)


@njit(cache=True)
def lam(d, rho0):
    """``fields.lam`` (eq 10) of each of the distances ``d`` (N,), m: ``kernels._lam``."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = _lam(d[i], rho0)
    return out


@njit(cache=True)
def rep_mag(d, k_rep, radius, floor):
    """``fields.repulsive_magnitude`` (eq 4) of each of the distances ``d`` (N,), m:
    ``kernels._rep_mag``."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = _rep_mag(d[i], k_rep, radius, floor)
    return out


@njit(cache=True)
def rep_weight(d, improved, k_rep, rho0, floor):
    """``fields.improved_repulsive_magnitude`` (eqs 9-10; ``improved`` False: eq 4's
    within rho0) of each of the distances ``d`` (N,), m: ``kernels._rep_weight``."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = _rep_weight(d[i], improved, k_rep, rho0, floor)
    return out


@njit(cache=True)
def approach(d, n, u, rho0):
    """``fields.approach_factor`` (Reading 18) of each shape: distances ``d`` (K,), m,
    normals ``n`` (K, 3), unit heading ``u`` (3,): ``kernels._approach``."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = _approach(d[i], n[i, 0], n[i, 1], n[i, 2], u[0], u[1], u[2], rho0)
    return out


@njit(cache=True)
def perpendicular(u):
    """``vehicle.perpendicular``: ``kernels._perpendicular`` of the 3-vector ``u``."""
    out = np.empty(3)
    out[0], out[1], out[2] = _perpendicular(u[0], u[1], u[2])
    return out


@njit(cache=True)
def heading_turn(h, f, speed, dt, max_turn, full_rate, backward):
    """``vehicle.heading_step``'s new unit heading (3,): ``kernels._heading_turn``."""
    out = np.empty(3)
    out[0], out[1], out[2] = _heading_turn(
        h[0], h[1], h[2], f[0], f[1], f[2], speed, dt, max_turn, full_rate, backward
    )
    return out


@njit(cache=True)
def sd_grad_all(points, center, half, rounding, radial):
    """Signed distance (N, M) and outward gradient (N, M, 3) of every point to every
    shape, m: ``kernels._sd_grad_one`` of each pair."""
    n = points.shape[0]
    m = center.shape[0]
    d = np.empty((n, m))
    g = np.empty((n, m, 3))
    for i in range(n):
        for j in range(m):
            d[i, j], g[i, j, 0], g[i, j, 1], g[i, j, 2] = _sd_grad_one(
                points[i, 0], points[i, 1], points[i, 2], center[j, 0], center[j, 1],
                center[j, 2], half[j, 0], half[j, 1], half[j, 2], rounding[j], radial[j],
            )  # fmt: skip
    return d, g


@njit(cache=True)
def sd_grad_pairs(points, center, half, rounding, radial):
    """Signed distance (K,) and outward gradient (K, 3) of point ``k`` to shape ``k``, m:
    ``kernels._sd_grad_one`` of each pair."""
    k = points.shape[0]
    d = np.empty(k)
    g = np.empty((k, 3))
    for i in range(k):
        d[i], g[i, 0], g[i, 1], g[i, 2] = _sd_grad_one(
            points[i, 0], points[i, 1], points[i, 2], center[i, 0], center[i, 1],
            center[i, 2], half[i, 0], half[i, 1], half[i, 2], rounding[i], radial[i],
        )  # fmt: skip
    return d, g


@njit(cache=True)
def resultant(improved, p, att, goal, d, n, k_att, k_rep, rho0, floor, shield, walls, approach):
    """``fields.traditional_force`` (eq 5) or, ``improved``, ``fields.improved_force``
    (3,) at ``p`` (3,), m, towards the attractor ``att``: :func:`_resultant_into`."""
    out = np.empty(3)
    _resultant_into(
        out, improved, p, att, goal, d, n, k_att, k_rep, rho0, floor, shield, walls, approach
    )
    return out


@njit(cache=True)
def traditional_forces(points, goal, sd, n, k_att, k_rep, rho0, floor):
    """``fields.traditional_field``'s force (N, 3) at the points (N, 3), m: the
    distances ``sd`` (N, M), m, and normals ``n`` (N, M, 3) of every point to every
    obstacle, :func:`_resultant_into` at each point (no walls)."""
    out = np.empty((points.shape[0], 3))
    walls = np.zeros(3)
    ones = np.ones(sd.shape[1])
    for i in range(points.shape[0]):
        _resultant_into(
            out[i], False, points[i], goal, goal, sd[i], n[i], k_att, k_rep, rho0, floor,
            -1.0, walls, ones,
        )  # fmt: skip
    return out


@njit(cache=True)
def _resultant_into(
    out, improved, p, att, goal, d, n, k_att, k_rep, rho0, floor, shield, walls, approach
):  # fmt: skip
    """The resultant force at ``p`` (3,), m, towards the attractor ``att``, into ``out``
    (3,): the obstacles' distances ``d`` (K,), m, and outward normals ``n`` (K, 3),
    weighted by ``kernels._rep_weight`` (and, ``improved``, by the approach factors
    ``approach`` (K,)), summed shape by shape as the flight's ``_force`` sums them, plus
    the walls' force ``walls`` (3,), composed by ``kernels._resultant``; ``shield`` <= 0:
    no goal shield."""
    r0 = r1 = r2 = 0.0
    dmin = np.inf
    for j in range(d.shape[0]):
        dmin = min(dmin, d[j])
        w = _rep_weight(d[j], improved, k_rep, rho0, floor)
        if improved:
            w = w * approach[j]
        r0 += w * n[j, 0]
        r1 += w * n[j, 1]
        r2 += w * n[j, 2]
    sensed = d.shape[0] > 0
    e = rr = 1.0
    if improved:
        e = _eta(dmin, rho0) if sensed else 1.0
        rr = _goal_shield(_dist(p, goal), shield) if shield > 0.0 else 1.0
    out[0] = _resultant(improved, sensed, k_att, e, rr, att[0], p[0], r0, walls[0])
    out[1] = _resultant(improved, sensed, k_att, e, rr, att[1], p[1], r1, walls[1])
    out[2] = _resultant(improved, sensed, k_att, e, rr, att[2], p[2], r2, walls[2])
