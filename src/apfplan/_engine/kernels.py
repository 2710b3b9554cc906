"""Compiled hot loops (numba): the maths of :mod:`apfplan.core.geometry` and the fields.

The one engine of the hot paths: the world's queries (:mod:`apfplan.core.world`), the
roll-outs and the fleet step call these, and :mod:`apfplan._engine.fieldmath` applies
their scalar helpers to arrays for the public functions of :mod:`apfplan.core`. Their
numpy references (``tests/reference.py``, ``tests/reference_maths.py``) are tested
against them (``tests/test_kernels.py``, ``test_geometry.py``, ``test_fields.py``).

All arrays are float64; shapes use the packed records of
:class:`~apfplan.core.geometry.ShapeArrays` (centre, half extents, rounding, radial flag).
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numba import njit

_EPS = 1e-12

# Leaf kernels: functions that take arrays but neither allocate nor return one. numba
# increfs every array argument (and every view made) on entry and decrefs it on exit
# (NRT reference counting, atomic instructions), even for a call that returns on its
# first line; these calls run per shape and per edge, where that cost outweighed their
# arithmetic. ``_nrt=False`` compiles them without it: safe, since the caller holds
# every array for the call's duration and nothing is allocated (numba refuses an
# allocation without NRT). ``_nrt`` is a numba-internal option: should a numba release
# drop it, compilation fails loudly, and the fix is to make ``_leaf`` a plain
# ``njit(cache=True)`` (same results, only slower). Callees that do not set ``_nrt``
# inherit the caller's setting, so a leaf must call only leaves or scalar functions.
# (uav_fly qualifies too: it calls only leaves and helpers inlined into it.)
_leaf = njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # not in numba's stubs


@njit(cache=True)
def sd_grad_point(p, center, half, rounding, radial):
    """Signed distance (K,) and outward gradient (K, 3) of one point to K shapes, m."""
    return sd_grad_idx(p, center, half, rounding, radial, np.arange(center.shape[0]))


@njit(cache=True, inline="always")
def _sd_grad_one(p0, p1, p2, c0, c1, c2, h0, h1, h2, rnd, radial):
    """Signed distance (m) and outward unit gradient of the point (p0, p1, p2) to the
    shape with centre ``c``, half extents ``h``, rounding ``rnd`` (radial: a vertical
    cylinder), as scalars: no arrays, so a call costs no reference counting."""
    ux = p0 - c0
    uy = p1 - c1
    uz = p2 - c2
    dirx, diry = 1.0, 0.0
    if radial:
        rho = math.sqrt(ux * ux + uy * uy)
        if rho > _EPS:
            dirx, diry = ux / rho, uy / rho
        f0, f1 = rho, 0.0
    else:
        f0, f1 = ux, uy
    f2 = uz
    s0 = 1.0 if f0 >= 0.0 else -1.0
    s1 = 1.0 if f1 >= 0.0 else -1.0
    s2 = 1.0 if f2 >= 0.0 else -1.0
    q0 = abs(f0) - h0
    q1 = abs(f1) - h1
    q2 = abs(f2) - h2
    a0, a1, a2 = max(q0, 0.0), max(q1, 0.0), max(q2, 0.0)
    outside = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    qmax = max(q0, max(q1, q2))
    d = outside + min(qmax, 0.0) - rnd
    if outside > _EPS:
        g0, g1, g2 = a0 / outside, a1 / outside, a2 / outside
    else:
        # argmax with the first index winning ties, as numpy's argmax
        g0, g1, g2 = 0.0, 0.0, 0.0
        if q0 >= q1 and q0 >= q2:
            g0 = 1.0
        elif q1 >= q2:
            g1 = 1.0
        else:
            g2 = 1.0
    g0 *= s0
    g1 *= s1
    g2 *= s2
    if radial:
        return d, g0 * dirx, g0 * diry, g2
    return d, g0, g1, g2


@njit(cache=True)
def sd_grad_idx(p, center, half, rounding, radial, idx):
    """Signed distance and gradient of one point to the shapes ``idx`` (K,), m."""
    k = idx.shape[0]
    d = np.empty(k)
    g = np.empty((k, 3))
    for ii in range(k):
        i = idx[ii]
        d[ii], g[ii, 0], g[ii, 1], g[ii, 2] = _sd_grad_one(
            p[0], p[1], p[2], center[i, 0], center[i, 1], center[i, 2],
            half[i, 0], half[i, 1], half[i, 2], rounding[i], radial[i],
        )  # fmt: skip
    return d, g


@njit(cache=True)
def _quad_min(qa, qb, qc, t0, t1):
    best = min(qa * t0 * t0 + qb * t0 + qc, qa * t1 * t1 + qb * t1 + qc)
    if qa > _EPS:
        ts = -qb / (2.0 * qa)
        if t0 < ts < t1:
            best = min(best, qa * ts * ts + qb * ts + qc)
    return best


@_leaf
def _sort_small(x, n):
    for i in range(1, n):
        v = x[i]
        j = i - 1
        while j >= 0 and x[j] > v:
            x[j + 1] = x[j]
            j -= 1
        x[j + 1] = v


@njit(cache=True)
def _box_sqdist(a, b, c, h):
    """Squared distance from segment a->b to the un-rounded box (c, h)."""
    return _box_pieces(a, b, c, h, np.empty(16), 0.0, 0.0, False)


@njit(cache=True, inline="always")
def _box_pieces(a, b, c, h, work, rounding, margin, verdict):
    """The squared distance from segment a->b to the box (c, h): the least over the
    pieces of the segment between the parameters where it crosses a face plane, each a
    quadratic. ``work``: 14 floats of scratch. With ``verdict``, returns at the first
    piece whose value fails ``_clear(value, rounding, margin)`` (that value: the
    verdict of the least is the same, ``_clear`` being monotone)."""
    ts = work[0:8]
    u0 = work[8:11]
    du = work[11:14]
    for j in range(3):
        u0[j] = a[j] - c[j]
        du[j] = b[j] - a[j]
    n = 0
    ts[n] = 0.0
    n += 1
    ts[n] = 1.0
    n += 1
    for j in range(3):
        if abs(du[j]) > _EPS:
            for sgn in (1.0, -1.0):
                t = (sgn * h[j] - u0[j]) / du[j]
                ts[n] = min(max(t, 0.0), 1.0)
                n += 1
    _sort_small(ts, n)
    best = np.inf
    for m in range(n - 1):
        t0, t1 = ts[m], ts[m + 1]
        tm = 0.5 * (t0 + t1)
        qa = qb = qc = 0.0
        for j in range(3):
            um = u0[j] + tm * du[j]
            if um > h[j]:
                side = 1.0
            elif um < -h[j]:
                side = -1.0
            else:
                continue
            lin = side * du[j]
            cst = side * u0[j] - h[j]
            qa += lin * lin
            qb += 2.0 * lin * cst
            qc += cst * cst
        val = _quad_min(qa, qb, qc, t0, t1)
        best = min(best, val)
        if verdict:
            if not _clear(val, rounding, margin):
                return val
        elif best <= 0.0:
            return 0.0
    return best


@njit(cache=True)
def _rim_min(qa, qb, qc, radius, w0, dz, t0, t1):
    """Min of (sqrt(q(t)) - R)^2 + w(t)^2 over [t0, t1]: convex, so bisect its slope."""

    def f(t):
        rho = math.sqrt(max(qa * t * t + qb * t + qc, 0.0))
        w = w0 + dz * t
        e = max(rho - radius, 0.0)
        return e * e + w * w

    def slope(t):
        rho = math.sqrt(max(qa * t * t + qb * t + qc, 0.0))
        dq = 2.0 * qa * t + qb
        w = w0 + dz * t
        return (1.0 - radius / max(rho, _EPS)) * dq + 2.0 * w * dz

    lo, hi = t0, t1
    if slope(lo) >= 0.0:
        return f(lo)
    if slope(hi) <= 0.0:
        return f(hi)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if slope(mid) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-15:
            break
    return min(f(lo), f(hi))


@njit(cache=True)
def _cylinder_sqdist(a, b, c, radius, hz):
    """Squared distance from segment a->b to the vertical cylinder (c, radius, hz)."""
    return _cylinder_pieces(a, b, c, radius, hz, np.empty(16), 0.0, 0.0, False)


@njit(cache=True, inline="always")
def _cylinder_pieces(a, b, c, radius, hz, work, rounding, margin, verdict):
    """The squared distance from segment a->b to the vertical cylinder (c, radius, hz),
    the least over the pieces between the parameters where it crosses the caps' planes
    or the side; ``work``: 6 floats of scratch; ``verdict``: as :func:`_box_pieces`."""
    px, py = a[0] - c[0], a[1] - c[1]
    dx, dy = b[0] - a[0], b[1] - a[1]
    z0 = a[2] - c[2]
    dz = b[2] - a[2]
    qa = dx * dx + dy * dy
    qb = 2.0 * (px * dx + py * dy)
    qc = px * px + py * py
    ts = work[0:6]
    n = 0
    ts[n] = 0.0
    n += 1
    ts[n] = 1.0
    n += 1
    if abs(dz) > _EPS:
        for zc in (hz, -hz):
            ts[n] = min(max((zc - z0) / dz, 0.0), 1.0)
            n += 1
    disc = qb * qb - 4.0 * qa * (qc - radius * radius)
    if qa > _EPS and disc >= 0.0:
        sq = math.sqrt(disc)
        for sgn in (-1.0, 1.0):
            ts[n] = min(max((-qb + sgn * sq) / (2.0 * qa), 0.0), 1.0)
            n += 1
    _sort_small(ts, n)
    r2 = radius * radius
    best = np.inf
    for m in range(n - 1):
        t0, t1 = ts[m], ts[m + 1]
        tm = 0.5 * (t0 + t1)
        rho2 = qa * tm * tm + qb * tm + qc
        zm = z0 + dz * tm
        in_disk = rho2 <= r2
        if -hz <= zm <= hz:
            if in_disk:
                return 0.0
            val = math.sqrt(max(_quad_min(qa, qb, qc, t0, t1), 0.0)) - radius
            val = val * val
        else:
            cap = hz if zm > hz else -hz
            if in_disk:
                w0 = z0 + dz * t0 - cap
                w1 = z0 + dz * t1 - cap
                val = min(w0 * w0, w1 * w1)
            else:
                val = _rim_min(qa, qb, qc, radius, z0 - cap, dz, t0, t1)
        best = min(best, val)
        if verdict and not _clear(val, rounding, margin):
            return val
    return best


# ---------------------------------------------------------------- exact segment verdicts
# ``_clear(sq, rounding, margin)`` of the exact squared distances of :func:`_box_pieces`
# and :func:`_cylinder_pieces`, with the scratch passed in (``work``: 16 floats) and
# leaving as soon as one piece of the segment comes within ``margin``: the squared
# distance is the least of its pieces', and ``_clear`` is monotone, so that piece
# decides the verdict. tests/test_rrt.py checks the verdicts against the distances.
# ``geo``: the packed shapes (``World.geo``).


@njit(cache=True)
def _clear(sq, rounding, margin):
    """True when a shape at squared distance ``sq`` (m^2) from the segment, before its
    ``rounding`` (m), is farther than ``margin`` (m): the final step of
    the segment tests."""
    return max(math.sqrt(max(sq, 0.0)) - rounding, 0.0) > margin


@_leaf
def _box_clear(a, b, c, h, rounding, margin, work):
    """The verdict of the squared distance from segment a->b to the box (c, h)."""
    return _clear(_box_pieces(a, b, c, h, work, rounding, margin, True), rounding, margin)


@_leaf
def _cylinder_clear(a, b, c, radius, hz, rounding, margin, work):
    """The verdict of the squared distance from segment a->b to the vertical cylinder
    (c, radius, hz)."""
    val = _cylinder_pieces(a, b, c, radius, hz, work, rounding, margin, True)
    return _clear(val, rounding, margin)


@_leaf
def _near(a0, a1, a2, ab0, ab1, ab2, den, geo, j, margin):
    """True when the bounding sphere of shape ``j`` comes within ``margin`` of the
    segment from ``a`` along ``ab`` (``den`` = |ab|^2): the prefilter of
    the segment tests, the same operations."""
    ac0, ac1, ac2 = geo[j, 0] - a0, geo[j, 1] - a1, geo[j, 2] - a2
    t = min(max((ac0 * ab0 + ac1 * ab1 + ac2 * ab2) / den, 0.0), 1.0)
    e0, e1, e2 = ac0 - t * ab0, ac1 - t * ab1, ac2 - t * ab2
    return not math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - geo[j, 7] > margin


@njit(cache=True, inline="always")
def _slab(a, d, lo, hi, t0, t1):
    """The parameters ``[t0, t1]`` of the segment ``a + t d`` (one coordinate) clipped to
    the slab ``lo <= x <= hi``; empty (``t0 > t1``) when it misses it."""
    if d == 0.0:
        if a < lo or a > hi:
            return 1.0, 0.0
        return t0, t1
    ta, tb = (lo - a) / d, (hi - a) / d
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


@_leaf
def _exact_clear(a, b, geo, j, margin, qpad, work):
    """True when shape ``j`` is farther than ``margin`` from segment a -> b (exact).

    Quick accepts, before the exact distance: the segment misses the shape's bounding
    box (a cylinder's: its radius across) grown by ``R`` = ``margin`` + rounding +
    ``qpad`` (m) on every side (slab test); for a cylinder, also when its part within
    that box's height stays farther than radius + ``R`` from the axis. The grown box
    (and the grown cylinder) contains every point within ``margin`` of the shape, so a
    miss means clear; the exact distance says the same: its pieces are quadratics in
    the segment parameter whose coefficients come from coordinates of at most ``S``
    (the scene's extent from the origin), evaluated with an error of some 1e-13 S^2 at
    most, far below the ``qpad``^2 = 1e-10 (1 + S)^2 it would take to bring a shape
    that far (for certain) within ``margin``; the slab parameters err by some 1e-16
    relative, a displacement far below ``qpad`` too. Callers pass ``qpad`` = inf when
    the segment's start is out of the bounds (its coordinates may exceed ``S``).
    """
    c0, c1, c2 = geo[j, 0], geo[j, 1], geo[j, 2]
    radial = geo[j, 8] != 0.0
    e0, e2 = geo[j, 3], geo[j, 5]
    e1 = e0 if radial else geo[j, 4]
    grow = margin + geo[j, 6] + qpad
    if grow < np.inf:
        t0, t1 = 0.0, 1.0
        for ax in range(3):
            c = c0 if ax == 0 else (c1 if ax == 1 else c2)
            e = e0 if ax == 0 else (e1 if ax == 1 else e2)
            t0, t1 = _slab(a[ax], b[ax] - a[ax], c - e - grow, c + e + grow, t0, t1)
            if t0 > t1:
                return True
        if radial:
            # the part [t0, t1] inside the grown box: its least squared distance from the
            # axis (a convex quadratic in t) against (radius + R)^2 (a nearly vertical
            # segment goes to the exact test)
            px, py = a[0] - c0, a[1] - c1
            dx, dy = b[0] - a[0], b[1] - a[1]
            qa = dx * dx + dy * dy
            qb = 2.0 * (px * dx + py * dy)
            qc = px * px + py * py
            if qa > _EPS and _quad_min(qa, qb, qc, t0, t1) > (e0 + grow) * (e0 + grow):
                return True
    if radial:
        return _cylinder_clear(a, b, geo[j, 0:3], e0, e2, geo[j, 6], margin, work)
    return _box_clear(a, b, geo[j, 0:3], geo[j, 3:6], geo[j, 6], margin, work)


@njit(cache=True)
def segment_distance_pairs(a, b, center, half, rounding, radial):
    """Exact distance (K,) from segment ``a[k] -> b[k]`` to shape ``k``, m (0 if hit)."""
    k = a.shape[0]
    out = np.empty(k)
    for i in range(k):
        if radial[i]:
            sq = _cylinder_sqdist(a[i], b[i], center[i], half[i, 0], half[i, 2])
        else:
            sq = _box_sqdist(a[i], b[i], center[i], half[i])
        out[i] = max(math.sqrt(max(sq, 0.0)) - rounding[i], 0.0)
    return out


@njit(cache=True)
def segments_min_distance(a, b, center, half, rounding, radial, brad, margin):
    """Per segment (S,), the exact distance to the nearest shape within ``margin`` (m).

    Shapes whose bounding sphere (radius ``brad``) stays farther than ``margin`` from a
    segment are skipped; ``inf`` when every shape is.
    """
    s = a.shape[0]
    m = center.shape[0]
    out = np.full(s, np.inf)
    for i in range(s):
        ab0, ab1, ab2 = b[i, 0] - a[i, 0], b[i, 1] - a[i, 1], b[i, 2] - a[i, 2]
        den = max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-300)
        for j in range(m):
            ac0 = center[j, 0] - a[i, 0]
            ac1 = center[j, 1] - a[i, 1]
            ac2 = center[j, 2] - a[i, 2]
            t = min(max((ac0 * ab0 + ac1 * ab1 + ac2 * ab2) / den, 0.0), 1.0)
            e0, e1, e2 = ac0 - t * ab0, ac1 - t * ab1, ac2 - t * ab2
            if math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - brad[j] > margin:
                continue
            if radial[j]:
                sq = _cylinder_sqdist(a[i], b[i], center[j], half[j, 0], half[j, 2])
            else:
                sq = _box_sqdist(a[i], b[i], center[j], half[j])
            dist = max(math.sqrt(max(sq, 0.0)) - rounding[j], 0.0)
            if dist < out[i]:
                out[i] = dist
    return out


@_leaf
def _segment_shape_distance(a, b, geo, j, work):
    """Exact distance (m) from segment a -> b to the surface of shape ``j`` (0 if it meets
    it): the box or cylinder distance, less the rounding; ``work``: 16 floats."""
    if geo[j, 8] != 0.0:
        sq = _cylinder_pieces(a, b, geo[j, 0:3], geo[j, 3], geo[j, 5], work, 0.0, 0.0, False)
    else:
        sq = _box_pieces(a, b, geo[j, 0:3], geo[j, 3:6], work, 0.0, 0.0, False)
    return max(math.sqrt(max(sq, 0.0)) - geo[j, 6], 0.0)


@njit(cache=True)
def path_min_distance(p, geo, fpar, ipar, cstart, citems):
    """Exact least distance (m) from the polyline ``p`` (N >= 2, 3) to the shapes ``geo``
    (``inf`` without shapes), on their grid (``world.packed_shapes``).

    The first segment is measured against every shape; each later one only against the
    shapes the grid finds within the least distance so far plus the segment's half length
    of its midpoint (every shape closer to the segment than that least distance has a
    point in that ball), so the cost follows the shapes near the path."""
    m = geo.shape[0]
    best = np.inf
    if m == 0:
        return best
    mark, work = scratch(m)
    for j in range(m):
        best = min(best, _segment_shape_distance(p[0], p[1], geo, j, work))
    out = np.empty(m, dtype=np.int64)
    c = np.empty(3)
    for i in range(1, p.shape[0] - 1):
        if best <= 0.0:
            return 0.0
        a, b = p[i], p[i + 1]
        h = 0.5 * _dist(a, b)
        for k in range(3):
            c[k] = 0.5 * (a[k] + b[k])
        n = _near_grid_into(out, c, geo, best + h, fpar, ipar, cstart, citems, mark)
        for q in range(n):
            best = min(best, _segment_shape_distance(a, b, geo, out[q], work))
    return best


@njit(cache=True)
def obstacles_near_point(p, center, brad, radius):
    """Indices of shapes whose bounding sphere comes within ``radius`` of ``p`` (brute force)."""
    m = center.shape[0]
    keep = np.empty(m, dtype=np.intp)
    n = 0
    for j in range(m):
        e0 = p[0] - center[j, 0]
        e1 = p[1] - center[j, 1]
        e2 = p[2] - center[j, 2]
        if math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - brad[j] <= radius:
            keep[n] = j
            n += 1
    return keep[:n]


@njit(cache=True, inline="always")
def _eta(d, rho0):
    if d < 0.0:
        return 0.0
    if d < rho0:
        return 0.5 * (math.sin(math.pi * d / rho0 - math.pi / 2.0) + 1.0)
    return 1.0


@njit(cache=True, inline="always")
def _lam(d, rho0):
    if d < rho0:
        return 1.0
    if d <= 2.0 * rho0:
        return 0.5 * (math.cos(math.pi * (d - rho0) / rho0) + 1.0)
    return 0.0


@njit(cache=True, inline="always")
def _rep_mag(d, k_rep, radius, floor):
    de = max(d, floor)
    if de < radius:
        return 2.0 * k_rep * (1.0 / de - 1.0 / radius) / (de * de)
    return 0.0


@njit(cache=True, inline="always")
def _attraction(k_att, a, p):
    """Eq 2's attraction ``2 k_att (X_a - X_u)`` along one axis (``fields.attractive_force``):
    attractor coordinate ``a``, UAV coordinate ``p``, m."""
    return 2.0 * k_att * (a - p)


@njit(cache=True, inline="always")
def _rep_weight(d, improved, k_rep, rho0, floor):
    """One obstacle's repulsion magnitude at the distance ``d`` (m) to its inflated
    surface: traditional |F_rep| (eq 4) within rho0, or improved lambda(d) |F_rep| (eqs
    9-10) within rho1 = 2 rho0 (``fields.repulsive_magnitude``,
    ``fields.improved_repulsive_magnitude``)."""
    if improved:
        return _lam(d, rho0) * _rep_mag(d, k_rep, 2.0 * rho0, floor)
    return _rep_mag(d, k_rep, rho0, floor)


@njit(cache=True, inline="always")
def _resultant(improved, sensed, k_att, e, rr, a, p, r, wall):
    """One axis of the resultant force (``fields.traditional_force``, eq 5;
    ``fields.improved_force``): attractor coordinate ``a`` and UAV coordinate ``p`` (m),
    summed repulsion ``r`` of the sensed obstacles (none: ``sensed`` False) and the
    walls' ``wall``. Traditional: eq 2's attraction plus both. Improved: eta ``e`` times
    k_att (X_a - X_u) (eqs 7-8) plus both scaled by the goal shield's ``rr``."""
    if improved:
        if sensed:
            return e * k_att * (a - p) + rr * (r + wall)
        return e * k_att * (a - p) + rr * wall
    if sensed:
        return _attraction(k_att, a, p) + r + wall
    return _attraction(k_att, a, p) + wall


@njit(cache=True, inline="always")
def _goal_shield(d_g, radius):
    """The goal shield's repulsion scale ``min(1, d_g / radius)^2`` (``fields.goal_shield``)
    at the distance ``d_g`` (m) to the goal."""
    r = min(d_g / radius, 1.0)
    return r * r


@njit(cache=True, inline="always")
def _wall_force(p0, p1, p2, lo, hi, k_rep, reach, floor):
    """The repulsion of the bounds' six faces at ``p`` (``fields.wall_force``): eq 4's
    shape at the distance to each face (m), within ``reach`` (m) of it."""
    wall0 = 0.0 + _rep_mag(p0 - lo[0], k_rep, reach, floor)
    wall0 += -1.0 * _rep_mag(hi[0] - p0, k_rep, reach, floor)
    wall1 = 0.0 + _rep_mag(p1 - lo[1], k_rep, reach, floor)
    wall1 += -1.0 * _rep_mag(hi[1] - p1, k_rep, reach, floor)
    wall2 = 0.0 + _rep_mag(p2 - lo[2], k_rep, reach, floor)
    wall2 += -1.0 * _rep_mag(hi[2] - p2, k_rep, reach, floor)
    return wall0, wall1, wall2


@njit(cache=True, inline="always")
def _force_direction(h0, h1, h2, f0, f1, f2):
    """The gradient kinematics' new heading (``vehicle.gradient_step``): the force's
    direction; a (near) zero force keeps the heading ``h``."""
    fn = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if fn > 1e-12:
        return f0 / fn, f1 / fn, f2 / fn
    return h0, h1, h2


@njit(cache=True, inline="always")
def _approach(d, n0, n1, n2, u0, u1, u2, rho0):
    """Reading 18's factor (``fields.approach_factor``) of one shape: normal ``n``,
    heading ``u``, distance ``d``."""
    facing = -(n0 * u0 + n1 * u1 + n2 * u2)
    return min(1.0, max(max(facing, 1.0 - d / rho0), 0.0))


@njit(cache=True, inline="always")
def _dist(a, b):
    """|a - b| for 3-vectors, without allocating a temporary."""
    e0, e1, e2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)


@njit(cache=True, inline="always")
def _homes(att, goal, dmin, influence):
    """Reading 19's test (``vehicle.homing``): the heading kinematics home on the goal at
    the full rate when it is the attractor ``att`` and no obstacle lies within
    ``influence`` (m; ``dmin``, m, the nearest one's distance)."""
    return _dist(att, goal) == 0.0 and dmin > influence


@njit(cache=True, inline="always")
def _dist_row(rows, r, b):
    """|rows[r] - b| for a 3-vector ``b``: :func:`_dist` without a view of the row."""
    e0, e1, e2 = rows[r, 0] - b[0], rows[r, 1] - b[1], rows[r, 2] - b[2]
    return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)


@njit(cache=True, inline="always")
def _norm3(x):
    return math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])


@njit(cache=True, inline="always")
def _perpendicular(u0, u1, u2):
    c0, c1, c2 = u1, -u0, 0.0  # u x e_z
    if c0 * c0 + c1 * c1 + c2 * c2 < 1e-6:
        c0, c1, c2 = 0.0, u2, -u1  # u x e_x
    n = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    return c0 / n, c1 / n, c2 / n


@njit(cache=True, inline="always")
def _heading_turn(h0, h1, h2, f0, f1, f2, speed, dt, max_turn, full_rate, backward=True):
    # scalar arithmetic, no arrays: the same operations, element by element, as
    # vehicle.heading_step; returns the new unit heading. ``backward``: Reading 9's
    # rules for a force with a backward component (vehicle.heading_step's backward_turn)
    along = f0 * h0 + f1 * h1 + f2 * h2
    p0, p1, p2 = f0 - along * h0, f1 - along * h1, f2 - along * h2
    n_perp = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    fmag = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if n_perp <= 1e-9 * max(fmag, 1e-12):
        if along >= 0.0 or fmag <= 1e-12 or not backward:
            return h0, h1, h2
        e0, e1, e2 = _perpendicular(h0, h1, h2)
        target = math.pi
        rate = max_turn
    else:
        e0, e1, e2 = p0 / n_perp, p1 / n_perp, p2 / n_perp
        target = math.atan2(n_perp, along)
        fast = (along < 0.0 and backward) or full_rate
        rate = max_turn if fast else min(n_perp / speed, max_turn)
    theta = min(rate * dt, target)
    c, s = math.cos(theta), math.sin(theta)
    u0, u1, u2 = c * h0 + s * e0, c * h1 + s * e1, c * h2 + s * e2
    n = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    return u0 / n, u1 / n, u2 / n


@njit(cache=True)
def points_min_sd(points, center, half, rounding, radial):
    """Per point (N,), the signed distance to the nearest shape and its index."""
    n = points.shape[0]
    dist = np.full(n, np.inf)
    idx = np.full(n, -1, dtype=np.intp)
    for i in range(n):
        d, _ = sd_grad_point(points[i], center, half, rounding, radial)
        for j in range(d.shape[0]):
            if d[j] < dist[i]:
                dist[i] = d[j]
                idx[i] = j
    return dist, idx


@njit(cache=True)
def nearest_nodes(samples, nodes, n):
    """Index of the nearest of ``nodes[:n]`` for each sample (brute force)."""
    out = np.empty(samples.shape[0], dtype=np.intp)
    for i in range(samples.shape[0]):
        best = np.inf
        for j in range(n):
            e0 = samples[i, 0] - nodes[j, 0]
            e1 = samples[i, 1] - nodes[j, 1]
            e2 = samples[i, 2] - nodes[j, 2]
            dd = e0 * e0 + e1 * e1 + e2 * e2
            if dd < best:
                best = dd
                out[i] = j
    return out


# ---------------------------------------------------------------- edge tests on a grid
# A world's shapes registered in a uniform grid (``world.packed_shapes``: ``fpar``, ``ipar``,
# ``cstart``, ``citems``; layouts in ``_rrt_kernels``' docstring), for exact segment
# tests that only look at the shapes along the segment.


@njit(cache=True)
def _cell(x, lo, h, n):
    """Grid cell (0 .. n-1, clamped) of coordinate ``x``; monotone in ``x``."""
    v = (x - lo) / h
    if v >= n:
        return n - 1
    if v > 0.0:
        return int(v)
    return 0


@njit(cache=True, inline="always")
def _cell_box(l0, l1, l2, h0, h1, h2, pad, fpar, ipar):
    """First and last grid cell per axis (x0, x1, y0, y1, z0, z1) of the box from ``l``
    to ``h`` (m) grown by ``pad``."""
    x0 = _cell(l0 - pad, fpar[0], fpar[7], ipar[0])
    x1 = _cell(h0 + pad, fpar[0], fpar[7], ipar[0])
    y0 = _cell(l1 - pad, fpar[1], fpar[8], ipar[1])
    y1 = _cell(h1 + pad, fpar[1], fpar[8], ipar[1])
    z0 = _cell(l2 - pad, fpar[2], fpar[9], ipar[2])
    z1 = _cell(h2 + pad, fpar[2], fpar[9], ipar[2])
    return x0, x1, y0, y1, z0, z1


@njit(cache=True)
def build_grid(geo, lo, hi, cell, dims, clearance, pad):
    """Register each shape in the cells (``cell`` (3,) m wide, ``dims`` (3,) per axis,
    from ``lo``) that its bounding box (centre +- half extents + rounding; a cylinder's
    radius across x and y), grown by ``clearance`` + ``pad`` (m), overlaps: every point
    within the clearance of the shape is in one of them. (The box is tighter than the
    bounding sphere for long buildings and walls.)

    Returns ``(cstart, citems)``: the shapes of cell ``(ix * ny + iy) * nz + iz`` are
    ``citems[cstart[c] : cstart[c + 1]]``, in increasing order. Every shape is
    registered (one beyond the bounds in the cells at their edge), so that queries with
    any radius -- the roll-out's neighbour list as well as the edge tests -- find it.
    """
    m = geo.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    box = np.empty((m, 6), dtype=np.int64)
    cstart = np.zeros(nx * ny * nz + 1, dtype=np.int64)
    for j in range(m):
        for k in range(3):
            c = geo[j, k]
            h = geo[j, 3] if geo[j, 8] != 0.0 and k == 1 else geo[j, 3 + k]
            r = min(h + geo[j, 6], geo[j, 7]) + clearance + pad
            if not (r < np.inf and abs(c) < np.inf):
                box[j, 2 * k] = 0
                box[j, 2 * k + 1] = dims[k] - 1
                continue
            box[j, 2 * k] = _cell(c - r, lo[k], cell[k], dims[k])
            box[j, 2 * k + 1] = _cell(c + r, lo[k], cell[k], dims[k])
        for ix in range(box[j, 0], box[j, 1] + 1):
            for iy in range(box[j, 2], box[j, 3] + 1):
                for iz in range(box[j, 4], box[j, 5] + 1):
                    cstart[(ix * ny + iy) * nz + iz + 1] += 1
    for c in range(nx * ny * nz):
        cstart[c + 1] += cstart[c]
    citems = np.empty(cstart[-1], dtype=np.int64)
    fill = cstart[:-1].copy()
    for j in range(m):
        for ix in range(box[j, 0], box[j, 1] + 1):
            for iy in range(box[j, 2], box[j, 3] + 1):
                for iz in range(box[j, 4], box[j, 5] + 1):
                    c = (ix * ny + iy) * nz + iz
                    citems[fill[c]] = j
                    fill[c] += 1
    return cstart, citems


@njit(cache=True)
def scratch(m):
    """Scratch of the edge tests on ``m`` shapes: ``mark`` (m + 2,) int (per shape the
    last edge that examined it, then the edge counter and the last blocking shape) and
    ``work`` (16,) float."""
    mark = np.zeros(m + 2, dtype=np.int64)
    mark[m + 1] = -1
    return mark, np.empty(16)


@_leaf
def _edge_free(a, b, geo, fpar, ipar, cstart, citems, mark, work):
    """True when segment a -> b stays in the bounds (``a`` is inside) and farther than
    the clearance from every shape (exact); ``mark``, ``work``: :func:`scratch`.

    The shape that blocked the previous edge is examined first (edges tested one after
    the other tend to hit the same obstacle), then the shapes in the grid cells along
    the edge, each once (every shape, when ``a`` is not in the bounds)."""
    for k in range(3):
        if b[k] < fpar[k] or b[k] > fpar[3 + k]:
            return False
    margin = fpar[6]
    a0, a1, a2 = a[0], a[1], a[2]
    ab0, ab1, ab2 = b[0] - a0, b[1] - a1, b[2] - a2
    den = max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-300)
    m = geo.shape[0]
    mark[m] += 1
    s = mark[m]
    inside = True
    for k in range(3):
        if a[k] < fpar[k] or a[k] > fpar[3 + k]:
            inside = False
    qpad = fpar[11] if inside else np.inf
    last = mark[m + 1]
    if last >= 0:
        mark[last] = s
        if _near(a0, a1, a2, ab0, ab1, ab2, den, geo, last, margin) and (
            _surely_blocks(a0, a1, a2, ab0, ab1, ab2, geo, last, margin)
            or not _exact_clear(a, b, geo, last, margin, qpad, work)
        ):
            return False
    nx, ny, nz = ipar[0], ipar[1], ipar[2]
    hx, hy, hz = fpar[7], fpar[8], fpar[9]
    span = max(abs(ab0) / hx, max(abs(ab1) / hy, abs(ab2) / hz))
    if not (inside and span <= nx + ny + nz):
        # a segment not in the bounds (or not finite): the grid may miss shapes
        for j in range(m):
            if (
                j != last
                and _near(a0, a1, a2, ab0, ab1, ab2, den, geo, j, margin)
                and (
                    _surely_blocks(a0, a1, a2, ab0, ab1, ab2, geo, j, margin)
                    or not _exact_clear(a, b, geo, j, margin, qpad, work)
                )
            ):
                mark[m + 1] = j
                return False
        return True
    # pieces short enough to span at most two cells per axis; the cells overlapping each
    # piece's box (padded) hold every shape whose inflated sphere the piece touches
    pad = fpar[10]
    pieces = 1 + int(span)
    p0, p1, p2 = a0, a1, a2
    for p in range(pieces):
        t = (p + 1) / pieces
        q0, q1, q2 = a0 + t * ab0, a1 + t * ab1, a2 + t * ab2
        x0, x1, y0, y1, z0, z1 = _cell_box(
            min(p0, q0), min(p1, q1), min(p2, q2), max(p0, q0), max(p1, q1), max(p2, q2),
            pad, fpar, ipar,
        )  # fmt: skip
        for ix in range(x0, x1 + 1):
            for iy in range(y0, y1 + 1):
                c0 = (ix * ny + iy) * nz
                for q in range(cstart[c0 + z0], cstart[c0 + z1 + 1]):
                    j = citems[q]
                    if mark[j] == s:
                        continue
                    mark[j] = s
                    if _near(a0, a1, a2, ab0, ab1, ab2, den, geo, j, margin) and (
                        _surely_blocks(a0, a1, a2, ab0, ab1, ab2, geo, j, margin)
                        or not _exact_clear(a, b, geo, j, margin, qpad, work)
                    ):
                        mark[m + 1] = j
                        return False
        p0, p1, p2 = q0, q1, q2
    return True


@njit(cache=True)
def edge_free(a, b, geo, fpar, ipar, cstart, citems):
    """:func:`_edge_free` with its own scratch (one call, one edge)."""
    mark, work = scratch(geo.shape[0])
    return _edge_free(a, b, geo, fpar, ipar, cstart, citems, mark, work)


# ---------------------------------------------------------------- one UAV, one step
# Every array argument of a compiled call costs reference counting (some 6-12 ns each,
# measured), which at a few hundred steps per plan weighed more than a step's
# arithmetic: so the per-UAV state travels in three packed arrays, the small helpers
# are inlined (numba IR), and one call of uav_fly flies a whole single-UAV roll-out.
# Parameter vector layout shared by the single roll-out and the fleet step: declared
# once, slot by slot in order; ``planners.kernel_params`` fills it by name (pack_params).


class _Slots:
    """Consecutive slots of a packed float vector, each declared once with its width."""

    def __init__(self) -> None:
        self.size = 0
        self.slots: dict[str, tuple[int, int]] = {}

    def __call__(self, name: str, width: int = 1) -> int:
        start = self.size
        self.slots[name] = (start, width)
        self.size += width
        return start


_P = _Slots()
P_K_ATT = _P("k_att")
P_K_REP = _P("k_rep")
P_RHO0 = _P("rho0")
#: the force floor, m: force_floor * rho0
P_FLOOR = _P("floor")
P_SHIELD = _P("shield")
P_SPEED = _P("speed")
P_DT = _P("dt")
P_TURN = _P("turn")
P_GOAL_TOL = _P("goal_tol")
#: the stuck window in steps
P_WINDOW = _P("window")
P_PROGRESS = _P("progress")
#: a waypoint is reached within this distance, m (half the spacing)
P_REACH_WP = _P("reach_wp")
P_IMPROVED = _P("improved")
P_GUIDED = _P("guided")
P_HEADING = _P("heading")
P_ESCAPE = _P("escape")
P_FOLLOW = _P("follow")
#: the world: bounds lo (3) and hi (3), clearance, quick-test pad (``_exact_clear``)
P_LO = _P("lo", 3)
P_HI = _P("hi", 3)
P_CLEAR = _P("clear")
P_QPAD = _P("qpad")
#: the vehicle's scale L: how far the bounds' faces repel
P_SCALE = _P("scale")
#: 1: the improved repulsion of static shapes scaled by the approach factor (Reading 18)
P_APPROACH = _P("approach")
#: 1: homing on the goal at the full rate, with the turning circle's margin (Reading 19)
P_HOMING = _P("homing")
# 1: free-flight steps take the short path (exact; 0 only to test that it is)
P_CRUISE = _P("cruise")
#: 1: a UAV following its waypoints from take-off heads for the first one (Reading 21)
P_TAKEOFF = _P("takeoff")
#: 1: the bounds' faces repel (Reading 12); 0: no walls, as in the paper
P_WALLS = _P("walls")
#: 1: the improved repulsion fades within the goal shield (P_SHIELD); 0: it does not
P_SHIELDING = _P("shielding")
#: 1: heading kinematics fly straight while the goal is inside the turning circle
#: (Reading 15); 0: they always turn by the force
P_CAPTURE = _P("capture")
#: 1: a force with a backward component turns the heading at the full rate, an
#: opposed one towards a fixed perpendicular (Reading 9); 0: the normal component alone
P_BACKWARD = _P("backward")
N_PARAMS = _P.size
#: slot name -> (start, width) in the parameter vector
PARAM_SLOTS = dict(_P.slots)


def pack_params(
    values: Mapping[str, float | Sequence[float]],
) -> np.ndarray[Any, np.dtype[np.float64]]:
    """The kernels' parameter vector (N_PARAMS floats) from one value per slot name of
    :data:`PARAM_SLOTS` (a sequence for a slot wider than one); ValueError when a name
    is missing or unknown."""
    if values.keys() != PARAM_SLOTS.keys():
        missing = sorted(PARAM_SLOTS.keys() - values.keys())
        extra = sorted(values.keys() - PARAM_SLOTS.keys())
        raise ValueError(f"parameter slots: missing {missing}, unknown {extra}")
    out = np.empty(N_PARAMS)
    for name, (start, width) in PARAM_SLOTS.items():
        if width == 1:
            out[start] = values[name]
        else:
            out[start : start + width] = values[name]
    return out


# Per-UAV float state ``F`` (n, F_HIST + window + 1): position, heading, attractor, the
# step's end point and new heading (written by the step), goal, an extra force (other
# UAVs), two shape lists' reference point and radius, then the ring of attractor
# distances the shock test looks back on.
F_P, F_H, F_ATT, F_PN, F_HN, F_GOAL, F_EXTRA, F_CACHE = 0, 3, 6, 9, 12, 15, 18, 21
F_HIST = F_CACHE + 8
# Per-UAV int state ``Z`` (n, N_Z): following the waypoints (0/1), waypoint index, step
# of the last attractor switch, escapes so far, lengths of the two shape lists, flying
# straight out of the turning circle (0/1, Reading 19)
Z_FOLLOW, Z_WP, Z_LAST, Z_ESC, Z_NC = 0, 1, 2, 3, 4
Z_OUT = 6
N_Z = 7

# steps between string-pulls (and goal-line tests) of a UAV following its waypoints
PULL_EVERY = 5

# status codes (-1: still flying)
FLYING, REACHED, STUCK, COLLIDED, OUT_OF_BOUNDS, TIMEOUT, NO_PREPLAN = -1, 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def goal_in_turn_circle(
    p, heading, goal, attractor, dmin, influence, speed, max_turn, lo, hi, margin
):
    """True when a constant-speed UAV aiming at its goal should fly straight this step.

    The goal lies inside the turning circle on its own side (radius ``v / max_turn``),
    or within ``margin`` (m) outside it: turning towards it at full rate only orbits it.
    Flying straight takes it out of the circle, after which the turn towards it meets
    it. Applies only with the goal as the attractor, no obstacle within the influence
    radius, and two turning radii of straight flight left inside the bounds (each at
    least ``influence`` from a face).
    """
    if _dist(attractor, goal) > 0.0 or not dmin > influence:
        return False
    radius = speed / max_turn
    g0, g1, g2 = goal[0] - p[0], goal[1] - p[1], goal[2] - p[2]
    along = g0 * heading[0] + g1 * heading[1] + g2 * heading[2]
    gg = g0 * g0 + g1 * g1 + g2 * g2
    perp = math.sqrt(max(gg - along * along, 0.0))
    # |goal - centre| < radius + margin, the centre a radius off the heading, goal side
    if not gg < 2.0 * radius * perp + (2.0 * radius + margin) * margin:
        return False
    for a in range(3):
        x = p[a] + 2.0 * radius * heading[a]
        if x < lo[a] + influence or x > hi[a] - influence:
            return False
    return True


@_leaf
def _near_grid_into(out, p, geo, radius, fpar, ipar, cstart, citems, mark):
    """The shapes whose bounding sphere comes within ``radius`` of ``p`` and whose grown
    bounding box (:func:`build_grid`) meets the box of that ball: the cells the latter
    overlaps are visited, each shape once (``mark``: :func:`scratch`). Every shape that
    comes within ``radius`` of ``p`` is among them (a point of it within ``radius`` lies
    in a visited cell, where the shape is registered), in increasing order as a scan
    over all shapes gives them; returns their count."""
    m = geo.shape[0]
    mark[m] += 1
    s = mark[m]
    ny, nz = ipar[1], ipar[2]
    pad = fpar[10]
    x0, x1, y0, y1, z0, z1 = _cell_box(
        p[0] - radius, p[1] - radius, p[2] - radius, p[0] + radius, p[1] + radius,
        p[2] + radius, pad, fpar, ipar,
    )  # fmt: skip
    n = 0
    for ix in range(x0, x1 + 1):
        for iy in range(y0, y1 + 1):
            c0 = (ix * ny + iy) * nz
            for q in range(cstart[c0 + z0], cstart[c0 + z1 + 1]):
                j = citems[q]
                if mark[j] == s:
                    continue
                mark[j] = s
                e0, e1, e2 = p[0] - geo[j, 0], p[1] - geo[j, 1], p[2] - geo[j, 2]
                if math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - geo[j, 7] <= radius:
                    # insert in order (lists are short)
                    k = n
                    while k > 0 and out[k - 1] > j:
                        out[k] = out[k - 1]
                        k -= 1
                    out[k] = j
                    n += 1
    return n


@_leaf
def _near_grid_min(out, p, geo, radius, clearance, fpar, ipar, cstart, citems, mark):
    """A lower bound of the distance (m) from ``p`` to every shape's surface less the
    clearance: exact for the shapes whose bounding sphere comes within ``radius`` of
    ``p`` (:func:`_near_grid_into`, into ``out``), ``radius - clearance`` for the
    others, which are farther than ``radius`` from ``p``."""
    n = _near_grid_into(out, p, geo, radius, fpar, ipar, cstart, citems, mark)
    low = radius - clearance
    for jj in range(n):
        j = out[jj]
        sd, _, _, _ = _sd_grad_one(
            p[0], p[1], p[2], geo[j, 0], geo[j, 1], geo[j, 2],
            geo[j, 3], geo[j, 4], geo[j, 5], geo[j, 6], geo[j, 8] != 0.0,
        )  # fmt: skip
        low = min(low, sd - clearance)
    return low


@_leaf
def _near_segment_into(out, a, b, geo, margin):
    """Write into ``out`` the shapes whose bounding sphere comes within ``margin`` of
    segment a -> b; returns their count. A superset of what the prefilter of the exact
    tests (:func:`_near`) keeps, in index order: the same test in squared distances,
    with a relative slack far above their rounding, without its division and square
    root (this scan runs over every shape each time the goal-line list is rebuilt)."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    den = max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-300)
    inv = 1.0 / den
    n = 0
    for j in range(geo.shape[0]):
        ac0, ac1, ac2 = geo[j, 0] - a[0], geo[j, 1] - a[1], geo[j, 2] - a[2]
        t = min(max((ac0 * ab0 + ac1 * ab1 + ac2 * ab2) * inv, 0.0), 1.0)
        e0, e1, e2 = ac0 - t * ab0, ac1 - t * ab1, ac2 - t * ab2
        reach = geo[j, 7] + margin
        if e0 * e0 + e1 * e1 + e2 * e2 <= reach * reach * (1.0 + 1e-9) + 1e-300:
            out[n] = j
            n += 1
    return n


@_leaf
def _segment_clear(a, b, geo, idx, n_idx, margin, qpad, work, to_front=False):
    """True when segment a -> b stays farther than ``margin`` from every shape of
    ``idx[:n_idx]`` (of all shapes when ``n_idx`` < 0): the exact test, leaving at the
    first shape that close. ``a`` must be in the scene's bounds (``qpad``:
    :func:`_exact_clear`); ``work``: 16 floats of scratch.

    ``to_front`` (with a list): that shape moves to the front of ``idx``. The goal-line
    test asks about a segment that moves little between calls, so it tends to decide
    the next call at once; the verdict does not depend on the order, and the list's
    users must not either."""
    a0, a1, a2 = a[0], a[1], a[2]
    ab0, ab1, ab2 = b[0] - a0, b[1] - a1, b[2] - a2
    den = max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-300)
    total = geo.shape[0] if n_idx < 0 else n_idx
    for jj in range(total):
        j = jj if n_idx < 0 else idx[jj]
        if _near(a0, a1, a2, ab0, ab1, ab2, den, geo, j, margin) and (
            _surely_blocks(a0, a1, a2, ab0, ab1, ab2, geo, j, margin)
            or not _exact_clear(a, b, geo, j, margin, qpad, work)
        ):
            if to_front and n_idx >= 0:
                idx[jj] = idx[0]
                idx[0] = j
            return False
    return True


@_leaf
def _hint_blocks(a, b, geo, j, margin):
    """True when shape ``j`` (-1: none) certainly comes within ``margin`` of segment
    a -> b (:func:`_near`, then :func:`_surely_blocks`); False: undecided.

    For a shape that blocked a similar segment before (the last edge test's, kept in
    :func:`scratch`'s ``mark``, or the one that hid a waypoint at the last string-pull):
    loops that test edge after edge (string-pulling, shortcuts) often meet the same
    obstacle again, and these scalar tests then decide without the edge test's call
    (whose verdict would be the same)."""
    if j < 0:
        return False
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    den = max(ab0 * ab0 + ab1 * ab1 + ab2 * ab2, 1e-300)
    return _near(a[0], a[1], a[2], ab0, ab1, ab2, den, geo, j, margin) and _surely_blocks(
        a[0], a[1], a[2], ab0, ab1, ab2, geo, j, margin
    )


@_leaf
def _surely_blocks(a0, a1, a2, ab0, ab1, ab2, geo, j, margin):
    """For a shape ``j`` that passed :func:`_near`: True when it certainly comes within
    ``margin`` (> 0 for a box or cylinder) of the segment from ``a`` along ``ab`` -- a
    sphere (the prefilter's distance is its exact one), or a box or cylinder the segment
    passes through (slab test; for a cylinder, the part between the caps against the
    radius: distance 0, up to rounding errors far below any clearance). False:
    undecided, :func:`_exact_clear` decides.

    The segment tests run ``_near``, then this, in their own loops with scalars, and
    call the exact test (array arguments) only for the shapes these leave undecided: a
    call with array arguments pays reference counting on each (some tens of ns in
    all) whether or not it does any work, more than these tests, which decide most
    shapes."""
    radial = geo[j, 8] != 0.0
    if not radial and geo[j, 3] == 0.0 and geo[j, 4] == 0.0 and geo[j, 5] == 0.0:
        return True
    if not margin > 0.0:
        return False
    if radial:
        # the part of the segment within the caps' planes, against the radius
        t0, t1 = _slab(a2, ab2, geo[j, 2] - geo[j, 5], geo[j, 2] + geo[j, 5], 0.0, 1.0)
        if t0 > t1:
            return False
        px, py = a0 - geo[j, 0], a1 - geo[j, 1]
        qa = ab0 * ab0 + ab1 * ab1
        qb = 2.0 * (px * ab0 + py * ab1)
        qc = px * px + py * py
        return _quad_min(qa, qb, qc, t0, t1) <= geo[j, 3] * geo[j, 3]
    t0, t1 = 0.0, 1.0
    for ax in range(3):
        a = a0 if ax == 0 else (a1 if ax == 1 else a2)
        d = ab0 if ax == 0 else (ab1 if ax == 1 else ab2)
        t0, t1 = _slab(a, d, geo[j, ax] - geo[j, 3 + ax], geo[j, ax] + geo[j, 3 + ax], t0, t1)
        if t0 > t1:
            return False
    return True


@njit(cache=True, inline="always")
def _goal_out_of_reach(p, goal, reach2):
    """True when ``goal`` is farther than ``sqrt(reach2)`` (m) from ``p``: then no point
    of a step from ``p`` comes within the goal tolerance (``reach2`` being the squared
    tolerance plus a step, with a relative pad far above rounding), and the goal test,
    a division and a square root, can be skipped with the same verdict."""
    e0, e1, e2 = goal[0] - p[0], goal[1] - p[1], goal[2] - p[2]
    return e0 * e0 + e1 * e1 + e2 * e2 > reach2


@njit(cache=True, inline="always")
def _goal_on_step(p, e0, e1, e2, goal, tol, reach2):
    """The fraction ``t`` in [0, 1] of the step from ``p`` to ``e`` at its closest
    point to ``goal`` when that point is within ``tol`` (m) of it, else -1: the goal
    test of a step, skipped while the goal is out of reach (:func:`_goal_out_of_reach`,
    ``reach2``)."""
    if _goal_out_of_reach(p, goal, reach2):
        return -1.0
    p0, p1, p2 = p[0], p[1], p[2]
    s0, s1, s2 = e0 - p0, e1 - p1, e2 - p2
    gs = (goal[0] - p0) * s0 + (goal[1] - p1) * s1 + (goal[2] - p2) * s2
    t = min(max(gs / (s0 * s0 + s1 * s1 + s2 * s2), 0.0), 1.0)
    d0, d1, d2 = goal[0] - (p0 + t * s0), goal[1] - (p1 + t * s1), goal[2] - (p2 + t * s2)
    return t if math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) <= tol else -1.0


# The constants of one flight, read once from the parameter vector (:func:`_flight`):
# the helpers of :func:`uav_fly` take them as one argument. Distances in m, times in s.
_Flight = namedtuple(
    "_Flight",
    [
        # the fields (eqs 1-10): gains, rho0, the force floor, the goal shield's radius
        "k_att", "k_rep", "rho0", "floor", "shield",
        # the vehicle: speed, time step, turn rate (rad/s), step length v dt
        "speed", "dt", "max_turn", "step_len",
        # the goal tolerance and its squared reach from a step's start (_goal_out_of_reach)
        "goal_tol", "goal_reach2",
        # the shock test: window (steps), progress fraction; the waypoints' reach,
        # string-pull look-ahead (waypoints), escape reach (waypoints)
        "window", "progress", "reach_wp", "follow", "escape",
        # the world: bounds, clearance, exact tests' pad, the walls' reach (the scale L)
        "lo", "hi", "clearance", "qpad", "wall_reach",
        # the switches
        "improved", "guided", "heading", "by_approach", "homing", "walls", "shielding",
        "capture", "backward",
        # radii: influence (rho0, or rho1 = 2 rho0 improved), the goal line's skin, the
        # force list's skin; free flight's step (with a pad) and look ahead
        "influence", "skin", "skin0", "cruise_step", "cruise_look",
    ],
)  # fmt: skip


@njit(cache=True, inline="always")
def _flight(prm):
    """The constants of a flight (:data:`_Flight`) from the parameter vector ``prm``
    (``P_*``)."""
    speed, dt = prm[P_SPEED], prm[P_DT]
    step_len = speed * dt
    improved = prm[P_IMPROVED] > 0.5
    rho0 = prm[P_RHO0]
    influence = 2.0 * rho0 if improved else rho0
    return _Flight(
        k_att=prm[P_K_ATT], k_rep=prm[P_K_REP], rho0=rho0, floor=prm[P_FLOOR],
        shield=prm[P_SHIELD], speed=speed, dt=dt, max_turn=prm[P_TURN], step_len=step_len,
        goal_tol=prm[P_GOAL_TOL],
        # a step from p cannot end its flight at the goal from farther than this
        goal_reach2=((prm[P_GOAL_TOL] + step_len) * (1.0 + 1e-9)) ** 2,
        window=int(prm[P_WINDOW]), progress=prm[P_PROGRESS], reach_wp=prm[P_REACH_WP],
        follow=int(prm[P_FOLLOW]), escape=int(prm[P_ESCAPE]),
        lo=prm[P_LO : P_LO + 3], hi=prm[P_HI : P_HI + 3], clearance=prm[P_CLEAR],
        qpad=prm[P_QPAD], wall_reach=prm[P_SCALE],
        improved=improved, guided=prm[P_GUIDED] > 0.5, heading=prm[P_HEADING] > 0.5,
        # read in the improved branch only (kernel_params sets it for improved fields only)
        by_approach=prm[P_APPROACH] > 0.5, homing=prm[P_HOMING] > 0.5,
        walls=prm[P_WALLS] > 0.5, shielding=prm[P_SHIELDING] > 0.5,
        capture=prm[P_CAPTURE] > 0.5, backward=prm[P_BACKWARD] > 0.5,
        influence=influence, skin=max(influence, 10.0 * step_len),
        # the force's neighbour list comes from the grid, so it can be refreshed often
        # and kept small: a skin of a quarter of the influence radius
        skin0=max(0.25 * influence, 2.0 * step_len),
        cruise_step=step_len * (1.0 + 1e-9), cruise_look=20.0 * step_len,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _cruise_step(i, k1, F, Z, wps, w0, nwp, hs, c, p, heading, att, goal, pn, rec):
    """Step ``k1`` of :func:`uav_fly` in free flight, when its caller knows that no shape
    is within the influence radius and no face within the walls' reach here (so every
    repulsion term is exactly zero) and that ``k1`` is no string-pull step: the full
    step's own arithmetic for the force and the turn, without the shape lists, the
    repulsion and the walls. Taken, and True returned, only when the heading stays as
    it is and the step ends in none of the events the full step handles (leaving the
    bounds, the goal, a waypoint reached or switched, a shock): then it writes what the
    full step would, bit for bit. Otherwise False, with nothing written."""
    positions, velocities = rec
    lo, hi = c.lo, c.hi
    step_len = c.step_len
    p0, p1, p2 = p[0], p[1], p[2]
    u0, u1, u2 = heading[0], heading[1], heading[2]
    # the full step's force with zero repulsion and walls (e = 1 beyond rho0)
    ek = c.k_att if c.improved else 2.0 * c.k_att
    f0 = ek * (att[0] - p0) + 0.0 + F[i, F_EXTRA]
    f1 = ek * (att[1] - p1) + 0.0 + F[i, F_EXTRA + 1]
    f2 = ek * (att[2] - p2) + 0.0 + F[i, F_EXTRA + 2]
    # _heading_turn's test for a heading it leaves unchanged
    along = f0 * u0 + f1 * u1 + f2 * u2
    q0, q1, q2 = f0 - along * u0, f1 - along * u1, f2 - along * u2
    n_perp = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
    fmag = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if not (n_perp <= 1e-9 * max(fmag, 1e-12) and (along >= 0.0 or fmag <= 1e-12)):
        return False
    if _dist(att, goal) == 0.0 and goal_in_turn_circle(
        p, heading, goal, att, np.inf, c.influence, c.speed, c.max_turn, lo, hi, 0.0
    ):
        return False
    e0, e1, e2 = p0 + step_len * u0, p1 + step_len * u1, p2 + step_len * u2
    if e0 < lo[0] or e0 > hi[0] or e1 < lo[1] or e1 > hi[1] or e2 < lo[2] or e2 > hi[2]:
        return False
    if _goal_on_step(p, e0, e1, e2, goal, c.goal_tol, c.goal_reach2) >= 0.0:
        return False
    pn[0], pn[1], pn[2] = e0, e1, e2
    wp = Z[i, Z_WP]
    if (c.guided and Z[i, Z_FOLLOW] != 0) and (
        wp == nwp - 1 or _dist_row(wps, w0 + wp, pn) < c.reach_wp
    ):
        return False
    slot = F_HIST + k1 % hs
    d_att = _dist(att, pn)
    window = c.window
    if k1 - Z[i, Z_LAST] >= window:
        back = slot - window
        while back < F_HIST:
            back += hs
        if F[i, back] - d_att < c.progress * window * step_len:
            return False
    F[i, slot] = d_att
    for a in range(3):
        F[i, F_HN + a] = heading[a]
        velocities[k1, a] = c.speed * heading[a]
        positions[k1, a] = pn[a]
        F[i, F_P + a] = pn[a]
    return True


@njit(cache=True, inline="always")
def _perceive(i, free, p, cache0, cand0, Z, world, mark, c):
    """Perceive: UAV ``i``'s force neighbour list ``cand0`` (``Z[i, Z_NC]`` long), the
    shapes within the influence radius plus the skin ``c.skin0`` of its centre
    ``cache0``, rebuilt from the grid (:func:`_near_grid_into`) once ``p`` has drifted
    farther than the skin from there. ``free`` (a free-flight margin left): no shape is
    within the influence radius, the list is neither needed nor refreshed. Returns
    ``(drift, nc)``: ``p``'s distance from the list's centre (0 when ``free``) and the
    number of shapes to sense (0 when ``free``)."""
    drift = 0.0 if free else _dist(p, cache0)  # from the force list's centre
    if drift > c.skin0:
        geo, fpar, ipar, cstart, citems = world
        for a in range(3):
            cache0[a] = p[a]
        drift = 0.0
        Z[i, Z_NC] = _near_grid_into(
            cand0, p, geo, c.influence + c.clearance + c.skin0, fpar, ipar, cstart, citems, mark
        )
    nc = 0 if free else Z[i, Z_NC]
    return drift, nc


@njit(cache=True, inline="always")
def _repulsion(p0, p1, p2, u0, u1, u2, geo, cand0, nc, moving, ne, c):
    """The summed repulsion at ``p`` of the listed static shapes ``cand0[:nc]`` (signed
    distance less the clearance, outward gradient) and of the perceived moving obstacles
    ``moving[:ne]``: traditional |F_rep| (eq 4) within rho0, or improved lambda(d)
    |F_rep| (eqs 9-10) within rho1 = 2 rho0, for static shapes scaled by Reading 18's
    approach factor (heading ``u``) when ``c.by_approach``. Returns ``(r0, r1, r2, dmin,
    dmin_static)``: the force and the least distance to the inflated surface of every
    sensed obstacle and of the static ones (inf: none)."""
    k_rep, rho0, floor = c.k_rep, c.rho0, c.floor
    improved, by_approach, clearance = c.improved, c.by_approach, c.clearance
    dmin = np.inf
    dmin_static = np.inf
    r0 = r1 = r2 = 0.0
    for j in range(nc):
        s = cand0[j]
        sd, g0, g1, g2 = _sd_grad_one(
            p0, p1, p2, geo[s, 0], geo[s, 1], geo[s, 2],
            geo[s, 3], geo[s, 4], geo[s, 5], geo[s, 6], geo[s, 8] != 0.0,
        )  # fmt: skip
        dj = sd - clearance
        dmin = min(dmin, dj)
        dmin_static = min(dmin_static, dj)
        w = _rep_weight(dj, improved, k_rep, rho0, floor)
        if improved and by_approach:
            w = w * _approach(dj, g0, g1, g2, u0, u1, u2, rho0)
        r0 += w * g0
        r1 += w * g1
        r2 += w * g2
    for j in range(ne):
        dj = moving[j, 0]
        dmin = min(dmin, dj)
        w = _rep_weight(dj, improved, k_rep, rho0, floor)
        r0 += w * moving[j, 1]
        r1 += w * moving[j, 2]
        r2 += w * moving[j, 3]
    return r0, r1, r2, dmin, dmin_static


@njit(cache=True, inline="always")
def _walls(p0, p1, p2, c):
    """The repulsion of the bounds' six faces at ``p`` (``fields.wall_force``): eq 4's
    shape at the distance to each face, within the walls' reach ``c.wall_reach``; zero
    without walls (``c.walls`` off, as in the paper)."""
    if c.walls:
        return _wall_force(p0, p1, p2, c.lo, c.hi, c.k_rep, c.wall_reach, c.floor)
    return 0.0, 0.0, 0.0


@njit(cache=True, inline="always")
def _force(i, F, p, p0, p1, p2, u0, u1, u2, att, goal, geo, cand0, nc, moving, ne, c):
    """Force: the resultant on UAV ``i`` at ``p`` towards the attractor ``att``.

    Traditional (eq 5): the attraction 2 k_att (X_a - X_u) (eq 2) plus the repulsion
    (:func:`_repulsion`, eq 4) and the walls (:func:`_walls`). Improved: eta(d_min)
    k_att (X_a - X_u) (eqs 7-8; eta 1 with nothing sensed) plus the repulsion (eqs 9-10)
    and the walls, both faded by the goal shield's r^2 (``c.shielding``). Then the extra
    force of ``F[i, F_EXTRA:]`` (other UAVs). Component by component, in the numpy
    reference's order of operations. Returns ``(f0, f1, f2, dmin, dmin_static)``
    (:func:`_repulsion`). ``p0``-``p2``, ``u0``-``u2``: ``p`` and the heading, read once
    by the caller."""
    r0, r1, r2, dmin, dmin_static = _repulsion(
        p0, p1, p2, u0, u1, u2, geo, cand0, nc, moving, ne, c
    )
    # the bounds' faces repel like obstacle surfaces (not part of eta)
    wall0, wall1, wall2 = _walls(p0, p1, p2, c)
    sensed = nc + ne > 0
    e = rr = 1.0
    if c.improved:
        e = _eta(dmin, c.rho0) if sensed else 1.0
        rr = _goal_shield(_dist(p, goal), c.shield) if c.shielding else 1.0
    f0 = _resultant(c.improved, sensed, c.k_att, e, rr, att[0], p0, r0, wall0)
    f1 = _resultant(c.improved, sensed, c.k_att, e, rr, att[1], p1, r1, wall1)
    f2 = _resultant(c.improved, sensed, c.k_att, e, rr, att[2], p2, r2, wall2)
    f0 = f0 + F[i, F_EXTRA]
    f1 = f1 + F[i, F_EXTRA + 1]
    f2 = f2 + F[i, F_EXTRA + 2]
    return f0, f1, f2, dmin, dmin_static


@njit(cache=True, inline="always")
def _steer(i, Z, p, heading, u0, u1, u2, att, goal, f0, f1, f2, dmin, c):
    """Steer: UAV ``i``'s new unit heading under the force ``f``.

    Heading kinematics (paper 3.2, last paragraph; ``vehicle.heading_step``): the force's
    normal component turns the heading at most ``max_turn`` (:func:`_heading_turn`,
    with Reading 9's backward rules when ``c.backward``); Reading 15 (``c.capture``):
    straight on while the goal is inside the turning circle (``Z[i, Z_OUT]`` set, kept
    until the goal is a step outside it with Reading 19's homing, which also turns at
    the full rate towards the goal in free space). Gradient kinematics: the force's
    direction (a zero force keeps the heading)."""
    h0, h1, h2 = u0, u1, u2  # the heading (``heading``), read once by the caller
    if c.heading:
        # Reading 19: once flying out of the turning circle, out until the goal is a
        # step outside it, so the turn that follows meets the goal
        margin = c.step_len if c.homing and Z[i, Z_OUT] != 0 else 0.0
        if c.capture and goal_in_turn_circle(
            p, heading, goal, att, dmin, c.influence, c.speed, c.max_turn, c.lo, c.hi, margin
        ):
            Z[i, Z_OUT] = 1
        else:
            Z[i, Z_OUT] = 0
            # and homing on the goal in free space turns at the full rate
            homing = c.homing and _homes(att, goal, dmin, c.influence)
            h0, h1, h2 = _heading_turn(
                h0, h1, h2, f0, f1, f2, c.speed, c.dt, c.max_turn, homing, c.backward
            )
    else:
        h0, h1, h2 = _force_direction(h0, h1, h2, f0, f1, f2)
    return h0, h1, h2


@njit(cache=True, inline="always")
def _free_margin(cruise, k, look_at, free, drift, dmin_static, straight, p, cand2, world, mark, c):
    """Perceive, for free flight: the free-flight margin left after this step (m), how
    far the UAV at ``p`` can still fly in a straight line with no shape within the
    influence radius and no face within the walls' reach (a lower bound), and the step
    of the next look ahead. ``cruise``: the margin before the step; ``free``: the step
    sensed no shapes (a margin was left); ``drift`` and ``dmin_static``: the force
    list's drift and the least static distance (:func:`_perceive`, :func:`_repulsion`);
    ``straight``: the heading did not turn. Returns ``(cruise, look_at)``.

    The margin from ``p``: what is left of the earlier one or, after a step that
    measured its shapes, the listed ones by their distance and the unlisted ones
    (beyond the list's radius from its centre) by the skin left, whichever is larger;
    on a straight course with little of it, one look farther out (:func:`_near_grid_min`
    into ``cand2``; about as dear as a step, and it buys tens); then the faces by the
    walls' reach."""
    qpad, influence, cruise_look = c.qpad, c.influence, c.cruise_look
    room = cruise + qpad
    if not free:
        room = max(room, min(dmin_static - influence, c.skin0 - drift))
    if room < 0.25 * cruise_look and k >= look_at and straight:
        geo, fpar, ipar, cstart, citems = world
        far = _near_grid_min(
            cand2, p, geo, influence + c.clearance + cruise_look, c.clearance, fpar, ipar,
            cstart, citems, mark,
        ) - influence  # fmt: skip
        room = max(room, far)
        # where a look finds little (among many shapes), fewer of them
        look_at = k + (10 if room >= 0.25 * cruise_look else 50)
    for a in range(3):
        room = min(room, p[a] - c.lo[a] - c.wall_reach, c.hi[a] - p[a] - c.wall_reach)
    # less this step and a pad for rounding
    return room - c.cruise_step - qpad, look_at


@njit(cache=True, inline="always")
def _step_end(p, p0, p1, p2, h0, h1, h2, pn, goal, geo, cand0, nc, dmin_static, work, c):
    """The step from ``p`` along the heading ``h``: its end point into ``pn`` and its
    code: OUT_OF_BOUNDS past the bounds, COLLIDED when it comes within the clearance of
    a listed shape (exact segment test, asked only with a shape within a step), REACHED
    when it passes within the goal tolerance (``pn`` then the step's closest point to
    the goal), else FLYING. ``p0``-``p2``: ``p``, read once by the caller."""
    step_len = c.step_len
    pn[0], pn[1], pn[2] = p0 + step_len * h0, p1 + step_len * h1, p2 + step_len * h2
    code = FLYING
    for j in range(3):
        if pn[j] < c.lo[j] or pn[j] > c.hi[j]:
            code = OUT_OF_BOUNDS
    if (
        code == FLYING
        and nc > 0
        and dmin_static <= step_len
        and not _segment_clear(p, pn, geo, cand0, nc, c.clearance, c.qpad, work)
    ):
        code = COLLIDED
    if code == FLYING:
        t = _goal_on_step(p, pn[0], pn[1], pn[2], goal, c.goal_tol, c.goal_reach2)
        if t >= 0.0:
            s0, s1, s2 = pn[0] - p0, pn[1] - p1, pn[2] - p2
            pn[0], pn[1], pn[2] = p0 + t * s0, p1 + t * s1, p2 + t * s2
            code = REACHED
    return code


@njit(cache=True, inline="always")
def _string_pull(k1, pn, wp, last, wps, wblock, w0, nwp, world, mark, work, c):
    """The farthest of the next ``c.follow`` waypoints after ``wp`` in plain sight from
    ``pn`` (exact test with the clearance; the grid's edge test looks only at the shapes
    along each segment), so the flight cuts the corners of the waypoint chain where it
    can. ``wblock``: the shape that hid each waypoint at the last pull, updated. Returns
    ``(wp, last)``, ``last`` set to ``k1`` on a switch."""
    geo, fpar, ipar, cstart, citems = world
    clearance = c.clearance
    top = min(nwp - 1, wp + c.follow)
    for j in range(top, wp, -1):
        # first, with scalars, the shape that hid this waypoint at the last pull and the
        # one that blocked the last edge test: the sight lines move little between
        # pulls, and most pass through the obstacle being rounded
        wj = w0 + j
        if _hint_blocks(pn, wps[wj], geo, wblock[wj], clearance):
            continue
        last_blocker = mark[geo.shape[0] + 1]
        if last_blocker != wblock[wj] and _hint_blocks(pn, wps[wj], geo, last_blocker, clearance):
            wblock[wj] = last_blocker
            continue
        if _edge_free(pn, wps[wj], geo, fpar, ipar, cstart, citems, mark, work):
            return j, k1
        wblock[wj] = mark[geo.shape[0] + 1]
    return wp, last


@njit(cache=True, inline="always")
def _goal_line_clear(i, Z, pn, goal, cache1, cand1, geo, work, c):
    """True when the segment from ``pn`` to the goal stays clear by the clearance plus
    the influence radius (along it no repulsion acts at all). Tested against UAV
    ``i``'s list [1] ``cand1`` (``Z[i, Z_NC + 1]`` long): the shapes whose bounding
    sphere comes within that margin plus the skin ``c.skin`` of the segment from its
    centre ``cache1`` to the goal, rebuilt when ``pn`` is farther than the skin from
    there (from any point within ``skin`` of there, the segment to the goal is within
    ``skin`` of that one); its front (the last blocker) first, with scalars."""
    margin = c.clearance + c.influence
    if _dist(pn, cache1) > c.skin:
        for a in range(3):
            cache1[a] = pn[a]
        Z[i, Z_NC + 1] = _near_segment_into(cand1, pn, goal, geo, margin + c.skin)
    n1 = Z[i, Z_NC + 1]
    return not (n1 > 0 and _hint_blocks(pn, goal, geo, cand1[0], margin)) and (
        _segment_clear(pn, goal, geo, cand1, n1, margin, c.qpad, work, True)
    )


@njit(cache=True, inline="always")
def _follow(i, k1, Z, pn, att, goal, cache1, cand1, route, w0, nwp, world, mark, work, c):
    """The attractor at the step's end ``pn`` for a guided UAV following its waypoints:
    waypoints closer than ``c.reach_wp`` passed, every PULL_EVERY steps the string-pull
    (:func:`_string_pull`) and the goal line (:func:`_goal_line_clear`, which gives the
    goal back as the attractor), and the goal once the last waypoint is current. Writes
    ``att``; returns ``(following, wp, last)``: still following, the waypoint index and
    the step of the last attractor switch (the state of ``Z[i]`` to be written)."""
    following = Z[i, Z_FOLLOW] != 0
    wp = Z[i, Z_WP]
    last = Z[i, Z_LAST]
    if c.guided and following:
        wps, wblock, _ = route
        while wp < nwp - 1 and _dist_row(wps, w0 + wp, pn) < c.reach_wp:
            wp += 1
            last = k1
        if k1 % PULL_EVERY == 0 and c.follow > 0:
            wp, last = _string_pull(k1, pn, wp, last, wps, wblock, w0, nwp, world, mark, work, c)
        for a in range(3):
            att[a] = wps[w0 + wp, a]
        if k1 % PULL_EVERY == 0:
            if _goal_line_clear(i, Z, pn, goal, cache1, cand1, world[0], work, c):
                following = False
                for a in range(3):
                    att[a] = goal[a]
                last = k1
            elif wp == nwp - 1:
                following = False
                for a in range(3):
                    att[a] = goal[a]
        elif wp == nwp - 1:
            following = False
            for a in range(3):
                att[a] = goal[a]
    return following, wp, last


@njit(cache=True, inline="always")
def _escape_waypoint(pn, wp, following, wps, w0, nwp, geo, cand0, work, c):
    """The waypoint a shocked guided UAV at ``pn`` turns to (docs/model.md, Shock): the
    one after the nearest (while following, the next one), unless a farther waypoint
    within ``c.escape`` of it either side is in plain sight: then the farthest such.
    One behind a wall pulls the UAV into that wall (a cup trap), so it never aims past
    what it can see. Returns ``(wp, True)``: the new index, following."""
    if following:
        wp = min(wp + 1, nwp - 1)
    else:
        best = 0
        bestd = np.inf
        for j in range(nwp):
            dd = _dist_row(wps, w0 + j, pn)
            if dd < bestd:
                bestd = dd
                best = j
        wp = min(best + 1, nwp - 1)
        following = True
    top = min(nwp - 1, wp + c.escape)
    bottom = max(0, wp - c.escape)
    for j in range(top, bottom - 1, -1):
        if _segment_clear(pn, wps[w0 + j], geo, cand0, -1, c.clearance, c.qpad, work):
            wp = j
            break
    return wp, following


@njit(cache=True, inline="always")
def _stuck_escape(i, k1, F, Z, pn, att, hs, following, wp, last, wps, w0, nwp, geo, cand0, work, c):
    """Stuck/escape: the shock test (docs/model.md, Shock) of UAV ``i`` at the step's end
    ``pn``, and the escape. Records the attractor distance in the ring ``F[i, F_HIST:]``
    (``hs`` long); once ``c.window`` steps have passed since the last attractor switch,
    a shock is progress towards the attractor of less than ``c.progress`` of the
    distance flown over the window. A shock ends an unguided flight STUCK, as it does a
    guided one after ``nwp + 3`` escapes; otherwise the attractor becomes the waypoint
    of :func:`_escape_waypoint` (``att`` written). Returns ``(code, following, wp,
    last)``: STUCK or FLYING, and the following state."""
    # the ring's slots of steps k1 and k1 - window: one integer division a step, not
    # three (a 64-bit division costs tens of cycles)
    window = c.window
    slot = F_HIST + k1 % hs
    F[i, slot] = _dist(att, pn)
    if k1 - last >= window:
        back = slot - window
        while back < F_HIST:
            back += hs
        progress = F[i, back] - F[i, slot]
        if progress < c.progress * window * c.step_len:
            if (not c.guided) or Z[i, Z_ESC] >= nwp + 3 or nwp == 0:
                return STUCK, following, wp, last
            Z[i, Z_ESC] += 1
            wp, following = _escape_waypoint(pn, wp, following, wps, w0, nwp, geo, cand0, work, c)
            for a in range(3):
                att[a] = wps[w0 + wp, a]
            last = k1
            F[i, slot] = _dist(att, pn)
    return FLYING, following, wp, last


@_leaf
def uav_fly(i, k, k_end, commit, state, route, world, scr, moving, ne, prm, rec):
    """Fly UAV ``i`` from step ``k``; the planner logic of every roll-out. Returns ``(code,
    k)``: the last step's code (FLYING or a final status) and the step reached.

    ``commit`` False (a fleet): one step; its end point goes to ``F[i, F_PN:]`` and the new
    heading to ``F[i, F_HN:]`` (position and heading stay); on REACHED the end point is
    the closest point of the step to the goal. ``commit`` True (one UAV): steps until a
    final status or step ``k_end``, each taken (position and heading updated) and
    recorded as row k of ``rec = (positions, velocities)`` (row 0: the first heading).
    One call flies the whole roll-out: each array argument of a compiled call costs
    reference counting, which per step weighed more than the step's arithmetic.

    ``state = (F, Z, CAND)``: the per-UAV state (layouts above, :func:`new_uav_state`);
    ``route = (wps, wblock, wp_off)``: every UAV's waypoints, UAV i's are
    ``wps[wp_off[i]:wp_off[i + 1]]``, and ``wblock`` (int, one per waypoint, -1 at
    first) the shape that hid each waypoint at the last string-pull (a hint only,
    checked before use); ``world = (geo, fpar, ipar, cstart, citems)``: the static
    shapes (``World.geo``) and their edge test grid (``world.packed_shapes``); ``scr = (mark,
    work)``: its scratch (:func:`scratch`); ``moving[:ne]`` (E, 4): distance to the
    inflated surface and normal of the extra (moving) obstacles the UAV perceives;
    ``prm``: parameters (``P_*``). The extra force (other UAVs) is read from ``F[i,
    F_EXTRA:]``.

    Each step: perceive (:func:`_perceive`), force (:func:`_force`), steer
    (:func:`_steer`), the step's end (:func:`_step_end`), the attractor
    (:func:`_follow`) and stuck/escape (:func:`_stuck_escape`). The helpers are
    inlined (numba's ``inline="always"``) into this one compiled function, a leaf (no
    reference counting, so an inlined helper's array arguments cost nothing), and take
    ``p`` and the heading as scalars read once a step: a roll-out step as fast as before
    the split (paired runs of ``benchmarks/rollout_speed.py``'s cases, the ten default
    sets within -3 % to +1.3 % per step, best of five runs), the compilation about 10-13 %
    more CPU time (``warm_up`` from an empty cache). As separate compiled calls the
    helpers compiled in about 17 % less CPU time, but the roll-out took 1.7-1.9 times as
    long per step on the forest-150, urban and trap sets.

    One UAV in heading kinematics tracks a free-flight margin (:func:`_free_margin`: no
    shape within the influence radius, no face within the walls' reach); while it lasts,
    steps skip the shape lists and the repulsion, and most take :func:`_cruise_step`,
    with the same results to the last bit (``prm[P_CRUISE]`` 0 turns this off;
    docs/model.md).

    Per-UAV shape lists in ``CAND[i]`` (``Z[i, Z_NC + l]`` long, built around ``F[i,
    F_CACHE + 4 l:]``): [0] the shapes within the influence radius plus a skin (the
    force), [1] those near the straight line to the goal. Each list is a superset of
    what its query would find by brute force, so the result is the same. [2] is the
    scratch of free flight's look ahead.
    """
    F, Z, CAND = state
    wps, _, wp_off = route
    geo = world[0]
    mark, work = scr
    c = _flight(prm)
    p = F[i, F_P : F_P + 3]
    goal = F[i, F_GOAL : F_GOAL + 3]
    att = F[i, F_ATT : F_ATT + 3]
    # every view made once, here: making one costs reference counting, per step
    heading = F[i, F_H : F_H + 3]
    pn = F[i, F_PN : F_PN + 3]
    cache0 = F[i, F_CACHE : F_CACHE + 3]
    cache1 = F[i, F_CACHE + 4 : F_CACHE + 7]
    cand0 = CAND[i, 0]
    cand1 = CAND[i, 1]
    cand2 = CAND[i, 2]  # free flight's look ahead
    w0, w1 = wp_off[i], wp_off[i + 1]
    nwp = w1 - w0
    # free flight (one UAV, heading kinematics): the distance the UAV can still fly in
    # a straight line with no shape within the influence radius and no face within the
    # walls' reach (a lower bound, set by each full step); while it lasts, a step whose
    # heading the force would leave unchanged takes the short path (_cruise_step)
    can_cruise = (
        commit and ne == 0 and c.heading and c.influence > c.step_len and prm[P_CRUISE] > 0.5
    )
    cruise = -1.0
    look_at = 0
    hs = F.shape[1] - F_HIST
    while True:
        k1 = k + 1
        if (cruise > 0.0 and k1 % PULL_EVERY != 0 and Z[i, Z_OUT] == 0) and _cruise_step(
            i, k1, F, Z, wps, w0, nwp, hs, c, p, heading, att, goal, pn, rec
        ):
            cruise -= c.cruise_step
            k = k1
            if k >= k_end:
                return FLYING, k
            continue
        # with a free-flight margin left no shape is within the influence radius: every
        # repulsion term is zero, and the shape list is neither needed nor refreshed
        free = cruise > 0.0
        # p and the heading read once a step, into registers: the stores between the
        # helpers (F, Z) would make each helper read them again
        p0, p1, p2 = p[0], p[1], p[2]
        u0, u1, u2 = heading[0], heading[1], heading[2]
        drift, nc = _perceive(i, free, p, cache0, cand0, Z, world, mark, c)
        f0, f1, f2, dmin, dmin_static = _force(
            i, F, p, p0, p1, p2, u0, u1, u2, att, goal, geo, cand0, nc, moving, ne, c
        )
        h0, h1, h2 = _steer(i, Z, p, heading, u0, u1, u2, att, goal, f0, f1, f2, dmin, c)
        F[i, F_HN], F[i, F_HN + 1], F[i, F_HN + 2] = h0, h1, h2
        if can_cruise:
            straight = h0 == u0 and h1 == u1 and h2 == u2
            cruise, look_at = _free_margin(
                cruise, k, look_at, free, drift, dmin_static, straight, p, cand2, world, mark, c
            )
        code = _step_end(p, p0, p1, p2, h0, h1, h2, pn, goal, geo, cand0, nc, dmin_static, work, c)
        if code == FLYING:
            # from here on the UAV is at the step's end
            following, wp, last = _follow(
                i, k1, Z, pn, att, goal, cache1, cand1, route, w0, nwp, world, mark, work, c
            )
            code, following, wp, last = _stuck_escape(
                i, k1, F, Z, pn, att, hs, following, wp, last, wps, w0, nwp, geo, cand0, work, c
            )
            Z[i, Z_FOLLOW] = 1 if following else 0
            Z[i, Z_WP] = wp
            Z[i, Z_LAST] = last
        if not commit:
            return code, k
        positions, velocities = rec
        if k == 0:
            for a in range(3):
                velocities[0, a] = c.speed * F[i, F_HN + a]
        if code in (OUT_OF_BOUNDS, COLLIDED):
            return code, k
        k = k1
        for a in range(3):
            velocities[k, a] = c.speed * F[i, F_HN + a]
            positions[k, a] = F[i, F_PN + a]
            F[i, F_H + a] = F[i, F_HN + a]
            F[i, F_P + a] = F[i, F_PN + a]
        if code != FLYING or k >= k_end:
            return code, k


@njit(cache=True)
def new_uav_state(starts, goals, n_shapes, window):
    """Initial planner state ``(F, Z, CAND)`` of N UAVs (layouts above): heading and
    attractor towards each goal, no shape list built yet."""
    n = starts.shape[0]
    F = np.zeros((n, F_HIST + window + 1))
    for i in range(n):
        h0, h1, h2 = (
            goals[i, 0] - starts[i, 0],
            goals[i, 1] - starts[i, 1],
            goals[i, 2] - starts[i, 2],
        )
        hn = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
        if not hn > 0:
            h0, h1, h2, hn = 1.0, 0.0, 0.0, 1.0
        for a in range(3):
            F[i, F_P + a] = starts[i, a]
            F[i, F_ATT + a] = goals[i, a]
            F[i, F_GOAL + a] = goals[i, a]
        F[i, F_H], F[i, F_H + 1], F[i, F_H + 2] = h0 / hn, h1 / hn, h2 / hn
        for c in range(2):
            for a in range(3):
                F[i, F_CACHE + 4 * c + a] = np.inf
            F[i, F_CACHE + 4 * c + 3] = -1.0  # no radius yet: the first query builds it
        F[i, F_HIST] = _dist(goals[i], starts[i])
    Z = np.zeros((n, N_Z), dtype=np.intp)
    CAND = np.zeros((n, 3, max(n_shapes, 1)), dtype=np.intp)
    return F, Z, CAND


@njit(cache=True)
def start_following(F, Z, wps, wp_off, prm):
    """With ``prm[P_FOLLOW]`` > 0 (the look-ahead, in waypoints): every UAV with
    waypoints follows them from take-off, and with ``prm[P_TAKEOFF]`` takes off heading
    for the first one."""
    if prm[P_FOLLOW] < 0.5:
        return
    for i in range(F.shape[0]):
        if wp_off[i + 1] > wp_off[i]:
            Z[i, Z_FOLLOW] = 1
            for a in range(3):
                F[i, F_ATT + a] = wps[wp_off[i], a]
            far = _dist(F[i, F_ATT : F_ATT + 3], F[i, F_P : F_P + 3])
            F[i, F_HIST] = far
            if prm[P_TAKEOFF] > 0.5 and far > 0.0:
                for a in range(3):
                    F[i, F_H + a] = (F[i, F_ATT + a] - F[i, F_P + a]) / far


@njit(cache=True)
def rollout(start, goal, waypoints, geo, fpar, ipar, cstart, citems, prm, max_steps):
    """Single-UAV roll-out on the shapes ``geo`` and their edge-test grid
    (``world.packed_shapes``); its numpy reference is ``rollout_numpy`` of ``tests/reference.py``.

    Returns ``(status_code, positions, velocities)``.
    """
    starts = start.reshape(1, 3).copy()
    goals = goal.reshape(1, 3).copy()
    window = int(prm[P_WINDOW])
    F, Z, CAND = new_uav_state(starts, goals, geo.shape[0], window)
    wp_off = np.array([0, waypoints.shape[0]])
    start_following(F, Z, waypoints, wp_off, prm)
    positions = np.empty((max_steps + 2, 3))
    velocities = np.empty((max_steps + 2, 3))
    positions[0] = starts[0]
    moving = np.empty((0, 4))
    mark, work = scratch(geo.shape[0])
    wblock = np.full(waypoints.shape[0], -1, dtype=np.int64)
    status, k = TIMEOUT, 0
    if max_steps > 0:
        code, k = uav_fly(
            0, 0, max_steps, True, (F, Z, CAND), (waypoints, wblock, wp_off),
            (geo, fpar, ipar, cstart, citems), (mark, work), moving, 0, prm,
            (positions, velocities),
        )  # fmt: skip
        status = TIMEOUT if code == FLYING else code
    n = k + 1
    return status, positions[:n].copy(), velocities[:n].copy()


# ---------------------------------------------------------------- fleets (paper section 5)
S_DMIN, S_DMAX, S_DCOL, S_KREP, S_KATT, S_CAP, S_FLOOR, S_SENSE, S_SWIRL = range(9)
N_SEP = 9


@njit(cache=True)
def rng_edge(i, j, p, others, valid, fly, d_ij):
    """True when (i, j) is an edge of the relative neighbourhood graph of the flying UAVs
    as i sees them: no flying k is closer than ``d_ij`` to both ``p`` and ``others[j]``."""
    n = others.shape[0]
    dist = np.empty(n)
    for k in range(n):
        dist[k] = _dist(p, others[k])
    return _rng_edge_sorted(i, j, others, valid, fly, d_ij, dist, np.argsort(dist))


@njit(cache=True)
def rng_edges_row(i, p, others, valid, fly, d_max):
    """(N,) the RNG neighbours of UAV ``i`` (at ``p``) among the flying UAVs it believes
    in, restricted to those farther than ``d_max`` (the only ones that can pull)."""
    n = others.shape[0]
    dist = np.empty(n)
    for k in range(n):
        dist[k] = _dist(p, others[k])
    order = np.argsort(dist)
    row = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        if j != i and valid[j] and fly[j] and dist[j] > d_max:
            row[j] = _rng_edge_sorted(i, j, others, valid, fly, dist[j], dist, order)
    return row


@njit(cache=True)
def _rng_edge_sorted(i, j, others, valid, fly, d_ij, dist, order):
    """:func:`rng_edge` with i's distances ``dist`` to the others and their ``order``:
    witnesses must be closer to i than j is, so the scan stops there."""
    for kk in range(order.shape[0]):
        k = order[kk]
        if dist[k] >= d_ij:
            return True
        if k in (i, j) or not (valid[k] and fly[k]):
            continue
        if _dist(others[j], others[k]) < d_ij:
            return False
    return True


@njit(cache=True)
def interval_force(i, p, goal, others, valid, fly, edges, sep):
    """Inter-UAV force (3,) on UAV ``i`` at ``p`` from its beliefs ``others`` (N, 3).

    Repulsion below d_min (plus ``swirl`` times as much turning about the vertical, so
    that both UAVs of a pair circle the same way and head-on or crossing pairs pass);
    attraction beyond d_max towards the relative-neighbourhood-graph neighbours
    ``edges`` (from :func:`rng_edges_row`) still flying (``fly``), capped and faded
    within d_max of the own goal. Zero inside [d_min, d_max].
    """
    d_min, d_max, d_col = sep[S_DMIN], sep[S_DMAX], sep[S_DCOL]
    g_full = d_min - d_col
    swirl = sep[S_SWIRL]
    # the pull fades within d_max of the own goal: with the cap at k_att d_max / 2 the
    # goal's attraction k_att d_g then always exceeds it, so no UAV is held off its goal
    r = min(_dist(p, goal) / d_max, 1.0)
    out = np.zeros(3)
    for j in range(others.shape[0]):
        if j == i or not valid[j]:
            continue
        rx, ry, rz = p[0] - others[j, 0], p[1] - others[j, 1], p[2] - others[j, 2]
        dist = math.sqrt(rx * rx + ry * ry + rz * rz)
        if dist <= 1e-12:
            continue
        if dist < d_min:
            g = max(dist - d_col, sep[S_FLOOR])
            mag = 2.0 * sep[S_KREP] * (1.0 / g - 1.0 / g_full) / (g * g) / dist
            out[0] += mag * (rx - swirl * ry)
            out[1] += mag * (ry + swirl * rx)
            out[2] += mag * rz
        elif edges[j] and fly[j] and dist > d_max:
            mag = min(sep[S_KATT] * (dist - d_max), sep[S_CAP]) * r * r / dist
            out[0] -= mag * rx
            out[1] -= mag * ry
            out[2] -= mag * rz
    return out


@njit(cache=True, inline="always")
def _moving_reach(mc0, mc1, m_half, m_round):
    """Per moving obstacle (boxes): its radial flag (none is a cylinder), its bounding
    radius and how far it moves over the step (from ``mc0`` to ``mc1``), m."""
    nm = mc0.shape[0]
    m_radial = np.zeros(nm, dtype=np.bool_)
    m_brad = np.empty(nm)
    m_moved = np.empty(nm)
    for m in range(nm):
        m_brad[m] = _norm3(m_half[m]) + m_round[m]
        m_moved[m] = _dist(mc1[m], mc0[m])
    return m_radial, m_brad, m_moved


@_leaf
def _beliefs(i, F, flying, central, alive, t, BT, BPOS, BVEL, BFLY, stale, others, valid, fly):
    """Perceive the other UAVs: what UAV ``i`` believes of each, into ``others`` (N, 3),
    ``valid`` (believed in) and ``fly`` (believed flying). With ``central`` the true
    positions of the ``alive`` others; otherwise row i of the tables ``[receiver,
    sender]`` extrapolated at constant velocity to ``t``, dropped when older than
    ``stale`` (s)."""
    for j in range(F.shape[0]):
        if central:
            valid[j] = alive[j] and j != i
            fly[j] = valid[j] and flying[j]
            for c in range(3):
                others[j, c] = F[j, F_P + c]
        else:
            age = t - BT[i, j]
            valid[j] = age <= stale
            fly[j] = valid[j] and BFLY[i, j]
            for c in range(3):
                others[j, c] = BPOS[i, j, c] + BVEL[i, j, c] * age if valid[j] else 0.0


@_leaf
def _sense_moving(p, mc0, m_half, m_round, m_radial, sense, clearance, moving):
    """Perceive the moving obstacles (their state ``mc0`` at the start of the step)
    within the sensing range ``sense`` of ``p``: their distance to the inflated surface
    and outward normal (:func:`sd_grad_point`'s, one obstacle at a time) into the rows
    of ``moving`` (E, 4); returns their count."""
    ne = np.int64(0)
    for m in range(mc0.shape[0]):
        dm, g0, g1, g2 = _sd_grad_one(
            p[0], p[1], p[2], mc0[m, 0], mc0[m, 1], mc0[m, 2],
            m_half[m, 0], m_half[m, 1], m_half[m, 2], m_round[m], m_radial[m],
        )  # fmt: skip
        if dm <= sense:
            moving[ne, 0] = dm - clearance
            moving[ne, 1] = g0
            moving[ne, 2] = g1
            moving[ne, 3] = g2
            ne += 1
    return ne


@_leaf
def _hits_moving(
    p, p_new, mc0, mc1, m_half, m_round, m_brad, m_moved, clearance, step_len, zero, ab, work
):  # fmt: skip
    """True when the step ``p`` -> ``p_new`` comes within the clearance of a moving
    obstacle moving from ``mc0`` to ``mc1`` over it: in the obstacle's frame the UAV's
    relative motion is a segment (into ``ab``, (2, 3)), tested exactly
    (:func:`_box_sqdist`'s test, with the scratch ``work``: 16 floats) against the
    obstacles whose bounding sphere it can reach (``zero``: the origin, (3,))."""
    for m in range(mc0.shape[0]):
        if _dist(p, mc0[m]) - m_brad[m] > clearance + step_len + m_moved[m]:
            continue
        for c in range(3):
            ab[0, c] = p[c] - mc0[m, c]
            ab[1, c] = p_new[c] - mc1[m, c]
        sq = _box_pieces(ab[0], ab[1], zero, m_half[m], work, 0.0, 0.0, False)
        if not math.sqrt(max(sq, 0.0)) - m_round[m] > clearance:
            return True
    return False


@njit(cache=True)
def fleet_step(
    k, F, Z, CAND, flying, wps, wblock, wp_off, geo, fpar, ipar, cstart, citems, prm,
    mc0, mc1, m_half, m_round, t, central, alive, BT, BPOS, BVEL, BFLY, stale, EDGES,
    refresh, sep,
):  # fmt: skip
    """One step of every flying UAV; returns (codes (N,), P_new (N, 3), H_new, hit_moving).

    Each UAV perceives the moving obstacles within the sensing range (their state at the
    start of the step, ``mc0``; :func:`_sense_moving`), feels the inter-UAV interval
    forces from its *beliefs* of the others (:func:`_beliefs`; pulling along its RNG
    edges ``EDGES``, re-chosen when ``refresh``), and runs :func:`uav_fly` for one step
    (``wblock``: its string-pull hints, kept across steps). Its step is then checked
    against every moving obstacle continuously (:func:`_hits_moving`). ``F`` / ``Z`` /
    ``CAND``: the fleet's state (:func:`new_uav_state`); positions and headings are not
    updated here.

    Beliefs: with ``central`` every UAV reads the true position of the ``alive`` others;
    otherwise row i of the tables ``[receiver, sender]`` (time sent ``BT``, position,
    velocity, flying) extrapolated at constant velocity to ``t``, dropped when older
    than ``stale`` (s).

    The per-UAV helpers are leaves (:data:`_leaf`), not inlined: this function
    allocates, so it counts references, and an inlined helper's array arguments were
    increfed and decrefed on every call, once per UAV (a fleet step 2-3 % slower,
    measured); a leaf call passes them without. ``_sense_moving`` and ``_hits_moving``
    allocate nothing (:func:`sd_grad_point`'s and :func:`_box_sqdist`'s arithmetic, one
    obstacle at a time, on scratch): a fleet step about 4 % faster than before the
    split (paired runs).
    """
    n = F.shape[0]
    clearance = prm[P_CLEAR]
    codes = np.full(n, FLYING)
    for i in range(n):
        for a in range(3):  # a UAV not flying stays where it is
            F[i, F_PN + a] = F[i, F_P + a]
            F[i, F_HN + a] = F[i, F_H + a]
    hit_moving = np.zeros(n, dtype=np.bool_)
    m_radial, m_brad, m_moved = _moving_reach(mc0, mc1, m_half, m_round)
    step_len = prm[P_SPEED] * prm[P_DT]
    others = np.empty((n, 3))
    valid = np.zeros(n, dtype=np.bool_)
    fly = np.zeros(n, dtype=np.bool_)
    moving = np.empty((mc0.shape[0], 4))
    origin = np.zeros(3)
    ab = np.empty((2, 3))  # a step relative to a moving obstacle, and its test's scratch
    box_work = np.empty(16)
    none = np.empty((0, 3))  # no recording: the fleet loop commits the steps
    rec = (none, none)
    state, route = (F, Z, CAND), (wps, wblock, wp_off)
    world, scr = (geo, fpar, ipar, cstart, citems), scratch(geo.shape[0])
    for i in range(n):
        if not flying[i]:
            continue
        p = F[i, F_P : F_P + 3]
        _beliefs(i, F, flying, central, alive, t, BT, BPOS, BVEL, BFLY, stale, others, valid, fly)
        ne = _sense_moving(p, mc0, m_half, m_round, m_radial, sep[S_SENSE], clearance, moving)
        # the safe interval, from what i believes of the others
        if refresh:
            EDGES[i] = rng_edges_row(i, p, others, valid, fly, sep[S_DMAX])
        goal = F[i, F_GOAL : F_GOAL + 3]
        extra = interval_force(i, p, goal, others, valid, fly, EDGES[i], sep)
        for c in range(3):
            F[i, F_EXTRA + c] = extra[c]
        code, _ = uav_fly(i, k, k + 1, False, state, route, world, scr, moving, ne, prm, rec)
        p_new = F[i, F_PN : F_PN + 3]
        if code in (FLYING, REACHED, STUCK) and _hits_moving(
            p, p_new, mc0, mc1, m_half, m_round, m_brad, m_moved, clearance, step_len, origin,
            ab, box_work,
        ):  # fmt: skip
            code = COLLIDED
            hit_moving[i] = True
        codes[i] = code
    return codes, F[:, F_PN : F_PN + 3].copy(), F[:, F_HN : F_HN + 3].copy(), hit_moving


@njit(cache=True)
def pair_separation(P0, P1, present, d_min, d_col):
    """Continuous closest approach of every pair of present UAVs over one step.

    Returns (minimum distance, pairs below d_min, pairs below d_col, colliding flags (N,),
    distance to the nearest other present UAV at the end of the step (N,)).
    """
    n = P0.shape[0]
    dmin = np.inf
    below = 0
    hits = 0
    hit = np.zeros(n, dtype=np.bool_)
    nearest = np.full(n, np.inf)
    for i in range(n):
        if not present[i]:
            continue
        for j in range(i + 1, n):
            if not present[j]:
                continue
            r0x, r0y, r0z = P0[i, 0] - P0[j, 0], P0[i, 1] - P0[j, 1], P0[i, 2] - P0[j, 2]
            drx = P1[i, 0] - P1[j, 0] - r0x
            dry = P1[i, 1] - P1[j, 1] - r0y
            drz = P1[i, 2] - P1[j, 2] - r0z
            den = drx * drx + dry * dry + drz * drz
            t = 0.0
            if den > 1e-300:
                t = min(max(-(r0x * drx + r0y * dry + r0z * drz) / den, 0.0), 1.0)
            ex, ey, ez = r0x + t * drx, r0y + t * dry, r0z + t * drz
            dist = math.sqrt(ex * ex + ey * ey + ez * ez)
            dmin = min(dmin, dist)
            d_end = _dist(P1[i], P1[j])
            nearest[i] = min(nearest[i], d_end)
            nearest[j] = min(nearest[j], d_end)
            if dist < d_min:
                below += 1
            if dist < d_col:
                hits += 1
                hit[i] = True
                hit[j] = True
    return dmin, below, hits, hit, nearest


# ---------------------------------------------------------------- communication
@njit(cache=True)
def comms_send(
    s,
    t,
    deliver_at,
    P,
    V,
    fly,
    alive,
    kept,
    reach_m,
    s_deliver,
    s_sent,
    s_reach,
    s_pos,
    s_vel,
    s_fly,
):
    """Write a broadcast of every UAV's state at time ``t`` into slot ``s``."""
    n = P.shape[0]
    s_deliver[s] = deliver_at
    s_sent[s] = t
    for j in range(n):
        s_pos[s, j] = P[j]
        s_vel[s, j] = V[j]
        s_fly[s, j] = fly[j]
    for r in range(n):
        for j in range(n):
            s_reach[s, r, j] = (
                r != j and alive[r] and alive[j] and kept[r, j] and _dist(P[r], P[j]) <= reach_m
            )


@njit(cache=True)
def comms_deliver(s, s_sent, s_reach, s_pos, s_vel, s_fly, time, pos, vel, flying):
    """Apply slot ``s`` to the belief tables ``[receiver, sender]`` where it is newer."""
    n = pos.shape[0]
    sent = s_sent[s]
    for r in range(n):
        for j in range(n):
            if s_reach[s, r, j] and sent > time[r, j]:
                time[r, j] = sent
                for c in range(3):  # element-wise: slice copies cost more here
                    pos[r, j, c] = s_pos[s, j, c]
                    vel[r, j, c] = s_vel[s, j, c]
                flying[r, j] = s_fly[s, j]


@njit(cache=True)
def comms_beliefs(t, stale, time, pos, vel, flying):
    """Beliefs extrapolated at constant velocity to ``t``; stale ones marked invalid."""
    n = pos.shape[0]
    out = np.empty((n, n, 3))
    valid = np.zeros((n, n), dtype=np.bool_)
    fly = np.zeros((n, n), dtype=np.bool_)
    for r in range(n):
        for j in range(n):
            age = t - time[r, j]
            if age <= stale:
                valid[r, j] = True
                fly[r, j] = flying[r, j]
                for c in range(3):
                    out[r, j, c] = pos[r, j, c] + vel[r, j, c] * age
            else:
                for c in range(3):
                    out[r, j, c] = pos[r, j, c]
    return out, valid, fly


# ---------------------------------------------------------------- moving obstacles
@njit(cache=True)
def moving_step(
    center, velocity, half, rounding, random, turn_p, speed, turn_draw, new_dir, lo, hi, dt
):
    """Random turns and free flight with reflection off the bounds (see ``moving.advance``)."""
    m = center.shape[0]
    c_out = np.empty((m, 3))
    v_out = velocity.copy()
    for i in range(m):
        norm = _norm3(new_dir[i])
        if random[i] and turn_draw[i] < turn_p[i] and norm > 1e-12:
            for a in range(3):
                v_out[i, a] = speed[i] / norm * new_dir[i, a]
        for a in range(3):
            ext = half[i, a] + rounding[i]
            low, high = lo[a] + ext, hi[a] - ext
            x = center[i, a] + dt * v_out[i, a]
            if x < low:
                x = min(max(2.0 * low - x, low), high)
                v_out[i, a] = -v_out[i, a]
            elif x > high:
                x = min(max(2.0 * high - x, low), high)
                v_out[i, a] = -v_out[i, a]
            c_out[i, a] = x
    return c_out, v_out
