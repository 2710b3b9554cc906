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
from numpy.typing import ArrayLike, NDArray

from apfplan.core.geometry import FloatArray, ShapeArrays, _as_points

# ------------------------------------------------------------ fields (eqs 2, 4, 8-10)


def attractive_force(p: ArrayLike, goal: ArrayLike, k_att: float) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.attractive_force`."""
    diff = np.asarray(goal, dtype=np.float64) - np.asarray(p, dtype=np.float64)
    return 2.0 * k_att * diff


def goal_shield(d_g: ArrayLike, radius: float) -> FloatArray:
    """numpy reference of :func:`apfplan.core.fields.goal_shield`."""
    r = np.minimum(np.asarray(d_g, dtype=np.float64) / radius, 1.0)
    return np.asarray(r * r)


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


def gradient_step(
    p: FloatArray, heading: FloatArray, force: FloatArray, speed: float, dt: float
) -> tuple[FloatArray, FloatArray]:
    """numpy reference of :func:`apfplan.core.vehicle.gradient_step`."""
    norm = math.sqrt(float(force @ force))
    u = force / norm if norm > 1e-12 else heading
    return p + (speed * dt) * u, u


def homing(attractor: FloatArray, goal: FloatArray, dmin: float, influence: float) -> bool:
    """numpy reference of :func:`apfplan.core.vehicle.homing`."""
    return float(np.linalg.norm(attractor - goal)) == 0.0 and dmin > influence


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


# ----------------------------------------------------------------- geometry

_EPS = 1e-12


def _sd_grad_kernel(
    p: FloatArray,
    center: FloatArray,
    half: FloatArray,
    rounding: FloatArray,
    radial: NDArray[np.bool_],
) -> tuple[FloatArray, FloatArray]:
    """Broadcasting kernel: ``p``/``center``/``half`` (..., 3), ``rounding``/``radial`` (...)."""
    u = p - center
    rho = np.hypot(u[..., 0], u[..., 1])
    safe = rho > _EPS
    # unit horizontal direction from the axis; (1, 0) on the axis so gradients stay defined
    dir_xy = np.where(
        safe[..., None], u[..., :2] / np.where(safe, rho, 1.0)[..., None], np.array([1.0, 0.0])
    )
    folded = np.stack(
        [np.where(radial, rho, u[..., 0]), np.where(radial, 0.0, u[..., 1]), u[..., 2]], axis=-1
    )
    sgn = np.where(folded >= 0.0, 1.0, -1.0)
    q = np.abs(folded) - half
    qpos = np.maximum(q, 0.0)
    outside = np.sqrt(np.sum(qpos * qpos, axis=-1))
    qmax = np.max(q, axis=-1)
    sd = outside + np.minimum(qmax, 0.0) - rounding

    # gradient in folded coordinates: outside -> normalised qpos; inside -> nearest face
    k = np.argmax(q, axis=-1)
    face = (np.arange(3) == k[..., None]).astype(np.float64)
    is_out = outside > _EPS
    gf = np.where(is_out[..., None], qpos / np.where(is_out, outside, 1.0)[..., None], face)
    gf = gf * sgn
    # unfold: radial shapes carry the x component along the horizontal direction
    gxy = np.where(radial[..., None], gf[..., :1] * dir_xy, gf[..., :2])
    grad = np.concatenate([gxy, gf[..., 2:]], axis=-1)
    return sd, grad


def signed_distance_and_gradient(
    points: ArrayLike, shapes: ShapeArrays
) -> tuple[FloatArray, FloatArray]:
    """numpy reference of :func:`apfplan.core.geometry.signed_distance_and_gradient`."""
    p = _as_points(points)
    return _sd_grad_kernel(
        p[:, None, :],
        shapes.center[None],
        shapes.half[None],
        shapes.rounding[None],
        shapes.radial[None],
    )


def paired_signed_distance_and_gradient(
    points: ArrayLike, shapes: ShapeArrays
) -> tuple[FloatArray, FloatArray]:
    """numpy reference of :func:`apfplan.core.geometry.paired_signed_distance_and_gradient`."""
    p = _as_points(points)
    return _sd_grad_kernel(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)


def segment_distance(a: ArrayLike, b: ArrayLike, shapes: ShapeArrays) -> FloatArray:
    """numpy reference of :func:`apfplan.core.geometry.segment_distance`."""
    a = _as_points(a)
    b = _as_points(b)
    n = a.shape[0]
    out = np.empty(n)
    radial = shapes.radial
    if np.any(~radial):
        idx = np.flatnonzero(~radial)
        out[idx] = _segment_sqdist_box(a[idx], b[idx], shapes.take(idx))
    if np.any(radial):
        idx = np.flatnonzero(radial)
        out[idx] = _segment_sqdist_cylinder(a[idx], b[idx], shapes.take(idx))
    return np.maximum(np.sqrt(np.maximum(out, 0.0)) - shapes.rounding, 0.0)


def _quadratic_min(
    qa: FloatArray, qb: FloatArray, qc: FloatArray, t0: FloatArray, t1: FloatArray
) -> FloatArray:
    """Minimum of ``qa t^2 + qb t + qc`` (qa >= 0) over ``[t0, t1]``, elementwise."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.where(qa > _EPS, -qb / (2.0 * np.where(qa > _EPS, qa, 1.0)), t0)
    ts = np.clip(ts, t0, t1)
    vals = [qa * t * t + qb * t + qc for t in (t0, t1, ts)]
    return np.minimum(np.minimum(vals[0], vals[1]), vals[2])


def _segment_sqdist_box(a: FloatArray, b: FloatArray, s: ShapeArrays) -> FloatArray:
    """Squared distance from segments to un-rounded boxes (paired), piece by piece."""
    u0 = a - s.center
    du = b - a
    h = s.half
    # breakpoints where u_i(t) = +-h_i
    with np.errstate(divide="ignore", invalid="ignore"):
        safe = np.abs(du) > _EPS
        den = np.where(safe, du, 1.0)
        tb = np.concatenate([(h - u0) / den, (-h - u0) / den], axis=1)
        tb = np.where(np.concatenate([safe, safe], axis=1), tb, 0.0)
    tb = np.clip(tb, 0.0, 1.0)
    ts = np.sort(np.concatenate([np.zeros((len(a), 1)), tb, np.ones((len(a), 1))], axis=1), axis=1)
    t0 = ts[:, :-1]
    t1 = ts[:, 1:]
    tm = 0.5 * (t0 + t1)
    # classify each axis on each piece at the piece midpoint: -1 below, 0 inside, +1 above
    um = u0[:, None, :] + tm[..., None] * du[:, None, :]
    side = np.where(um > h[:, None, :], 1.0, np.where(um < -h[:, None, :], -1.0, 0.0))
    # active term (side*u - h)^2 = (side*du t + side*u0 - h)^2
    lin = side * du[:, None, :]
    cst = side * u0[:, None, :] - np.abs(side) * h[:, None, :]
    qa = np.sum(lin * lin, axis=-1)
    qb = np.sum(2.0 * lin * cst, axis=-1)
    qc = np.sum(cst * cst, axis=-1)
    best = _quadratic_min(qa, qb, qc, t0, t1)
    return np.asarray(np.min(best, axis=1))


def _real_roots_quartic(coef: FloatArray) -> FloatArray:
    """Real parts of the roots (K, 4) of quartics ``coef`` (K, 5), highest degree first.

    Roots of degenerate (lower-degree) polynomials are padded with NaN. Every root's
    real part is returned, complex ones included: the caller only uses them as
    candidate points of a minimisation (a candidate too many costs nothing), and a
    double real root -- where the minimum sits when the quartic touches zero -- comes
    out of the eigenvalue solver as a complex pair with an imaginary part of some
    sqrt(eps), which a "real only" filter dropped (an error of 6e-7 m in a rim distance,
    found by tests/test_geometry.py).
    """
    k = coef.shape[0]
    roots = np.full((k, 4), np.nan)
    lead = coef[:, 0]
    scale = np.max(np.abs(coef), axis=1)
    ok = np.abs(lead) > 1e-12 * np.maximum(scale, 1e-300)
    if np.any(ok):
        c = coef[ok] / lead[ok, None]
        comp = np.zeros((c.shape[0], 4, 4))
        comp[:, 0, :] = -c[:, 1:]
        comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
        roots[ok] = np.linalg.eigvals(comp).real
    # lower-degree fall-back (rare): treat as cubic/quadratic via np.roots
    for i in np.flatnonzero(~ok):
        r = np.roots(np.trim_zeros(coef[i], "f")).real if np.any(coef[i]) else np.array([])
        roots[i, : len(r)] = r[:4]
    return roots


def _segment_sqdist_cylinder(a: FloatArray, b: FloatArray, s: ShapeArrays) -> FloatArray:
    """Squared distance from segments to vertical cylinders (paired), closed form."""
    k = len(a)
    c = s.center
    radius = s.half[:, 0]
    hz = s.half[:, 2]
    pxy = a[:, :2] - c[:, :2]
    dxy = b[:, :2] - a[:, :2]
    z0 = a[:, 2] - c[:, 2]
    dz = b[:, 2] - a[:, 2]
    # rho(t)^2 = A t^2 + B t + C
    qa = np.sum(dxy * dxy, axis=1)
    qb = 2.0 * np.sum(pxy * dxy, axis=1)
    qc = np.sum(pxy * pxy, axis=1)
    breaks = [np.zeros(k), np.ones(k)]
    with np.errstate(divide="ignore", invalid="ignore"):
        zsafe = np.abs(dz) > _EPS
        for zc in (hz, -hz):
            breaks.append(np.where(zsafe, (zc - z0) / np.where(zsafe, dz, 1.0), 0.0))
        disc = qb * qb - 4.0 * qa * (qc - radius * radius)
        rsafe = (qa > _EPS) & (disc >= 0.0)
        sq = np.sqrt(np.where(rsafe, disc, 0.0))
        den = np.where(rsafe, 2.0 * qa, 1.0)
        breaks.append(np.where(rsafe, (-qb - sq) / den, 0.0))
        breaks.append(np.where(rsafe, (-qb + sq) / den, 0.0))
    ts = np.sort(np.clip(np.stack(breaks, axis=1), 0.0, 1.0), axis=1)
    t0 = ts[:, :-1]
    t1 = ts[:, 1:]
    tm = 0.5 * (t0 + t1)
    npc = t0.shape[1]
    rad2 = (radius * radius)[:, None]
    rho2_m = qa[:, None] * tm * tm + qb[:, None] * tm + qc[:, None]
    zm = z0[:, None] + dz[:, None] * tm
    hzc = hz[:, None]
    above = zm > hzc
    below = zm < -hzc
    in_slab = ~(above | below)
    in_disk = rho2_m <= rad2
    best = np.full((k, npc), np.inf)
    # inside the solid: distance 0
    best = np.where(in_slab & in_disk, 0.0, best)
    # in slab, outside radius: (sqrt(min rho^2) - R)^2
    rmin2 = _quadratic_min(
        np.broadcast_to(qa[:, None], t0.shape),
        np.broadcast_to(qb[:, None], t0.shape),
        np.broadcast_to(qc[:, None], t0.shape),
        t0,
        t1,
    )
    side_val = (np.sqrt(np.maximum(rmin2, 0.0)) - radius[:, None]) ** 2
    best = np.where(in_slab & ~in_disk, side_val, best)
    # beyond a cap, within radius: squared height over the cap plane (linear -> endpoints)
    cap = np.where(above, hzc, -hzc)
    w0 = z0[:, None] + dz[:, None] * t0 - cap
    w1 = z0[:, None] + dz[:, None] * t1 - cap
    cap_val = np.minimum(w0 * w0, w1 * w1)
    best = np.where(~in_slab & in_disk, cap_val, best)
    # beyond a cap, outside radius: distance to the rim circle
    rim = ~in_slab & ~in_disk
    if np.any(rim):
        ii, jj = np.nonzero(rim)
        best[ii, jj] = _rim_sqdist(
            qa[ii], qb[ii], qc[ii], radius[ii], z0[ii] - cap[ii, jj], dz[ii], t0[ii, jj], t1[ii, jj]
        )
    return np.asarray(np.min(best, axis=1))


def _rim_sqdist(
    qa: FloatArray,
    qb: FloatArray,
    qc: FloatArray,
    radius: FloatArray,
    w0: FloatArray,
    dz: FloatArray,
    t0: FloatArray,
    t1: FloatArray,
) -> FloatArray:
    """Min over [t0, t1] of (sqrt(q(t)) - R)^2 + w(t)^2, q quadratic, w = w0 + dz t.

    Stationary points satisfy q (s + m)^2 = R^2 s^2 with s = q'/2 and m = w w', a
    quartic; its real roots in the piece plus the end points are the candidates. Extra
    roots introduced by squaring are harmless: they are real points on the segment.
    """
    # s = qa t + qb/2 ; m = dz (dz t + w0) = dz^2 t + dz w0
    s1, s0 = qa, 0.5 * qb
    m1, m0 = dz * dz, dz * w0
    l1, l0 = s1 + m1, s0 + m0
    # (l1 t + l0)^2
    p2 = np.stack([l1 * l1, 2 * l1 * l0, l0 * l0], axis=1)
    qpoly = np.stack([qa, qb, qc], axis=1)
    quart = np.zeros((len(qa), 5))
    for i in range(3):
        for j in range(3):
            quart[:, i + j] += qpoly[:, i] * p2[:, j]
    r2 = radius * radius
    quart[:, 2] -= r2 * s1 * s1
    quart[:, 3] -= r2 * 2 * s1 * s0
    quart[:, 4] -= r2 * s0 * s0
    roots = _real_roots_quartic(quart)
    cand = np.concatenate([t0[:, None], t1[:, None], roots], axis=1)
    inside = (cand >= t0[:, None]) & (cand <= t1[:, None])
    cand = np.where(inside, cand, t0[:, None])
    rho = np.sqrt(np.maximum(qa[:, None] * cand**2 + qb[:, None] * cand + qc[:, None], 0.0))
    w = w0[:, None] + dz[:, None] * cand
    val = np.maximum(rho - radius[:, None], 0.0) ** 2 + w * w
    return np.asarray(np.min(val, axis=1))
