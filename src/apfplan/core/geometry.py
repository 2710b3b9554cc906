"""Obstacle geometry: signed distance, outward gradient and exact segment tests.

Every obstacle is convex and is described by one *shape record*
``(center, half_extents, rounding, radial)``:

* ``sphere``   -- half extents 0, rounding = radius;
* ``box``      -- half extents = (max - min) / 2, rounding 0;
* ``cylinder`` -- vertical: the xy offset is replaced by its norm (``radial``),
  half extents (radius, inf, (z_max - z_min) / 2), rounding 0.

With ``u`` the offset from the centre (xy folded into its norm for radial shapes)
and ``q = |u| - h`` the signed distance is (Quilez's box formula)::

    sd = ||max(q, 0)|| + min(max_i q_i, 0) - rounding

so one vectorised kernel serves every obstacle type and the planners never branch
on type. All lengths are metres.

The segment test is exact (closed form, no sampling): along a segment the squared
distance to an un-rounded box is piecewise quadratic in the segment parameter, with
breakpoints where a coordinate crosses a face plane, so its minimum is found piece by
piece. For the vertical cylinder the pieces are bounded by the cap planes and the
radius crossings; on the pieces near the rim the stationarity condition is a quartic,
solved through the eigenvalues of its companion matrix.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

_EPS = 1e-12


@dataclass(frozen=True)
class ShapeArrays:
    """Packed shape records of M obstacles (see module docstring).

    Attributes
    ----------
    center : (M, 3) centre of each obstacle, m.
    half : (M, 3) half extents, m (``inf`` in y for radial shapes).
    rounding : (M,) rounding radius, m.
    radial : (M,) True for vertical cylinders (xy folded into its norm).
    """

    center: FloatArray
    half: FloatArray
    rounding: FloatArray
    radial: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.center.shape[0])

    def take(self, index: NDArray[np.intp]) -> ShapeArrays:
        """Sub-set of the records at ``index``."""
        return ShapeArrays(
            self.center[index], self.half[index], self.rounding[index], self.radial[index]
        )

    @property
    def bounding_radius(self) -> FloatArray:
        """(M,) radius of a sphere about ``center`` enclosing each obstacle, m."""
        h = np.where(np.isinf(self.half), 0.0, self.half)
        return np.asarray(np.sqrt(np.sum(h * h, axis=-1)) + self.rounding)

    @staticmethod
    def concat(parts: list[ShapeArrays]) -> ShapeArrays:
        """Concatenate packed records."""
        if not parts:
            return ShapeArrays(
                np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=bool)
            )
        return ShapeArrays(
            np.concatenate([p.center for p in parts]),
            np.concatenate([p.half for p in parts]),
            np.concatenate([p.rounding for p in parts]),
            np.concatenate([p.radial for p in parts]),
        )


def _as_points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    return p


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
    """Signed distance (N, M) and outward unit gradient (N, M, 3) of points to shapes.

    Distances are in metres, negative inside. The gradient is the outward normal of
    the nearest surface point (for points inside: of the nearest face); on medial
    points a deterministic choice is made, never NaN.

    >>> s = Sphere((0, 0, 0), 1.0).shapes()
    >>> d, g = signed_distance_and_gradient([[2.0, 0, 0]], s)
    >>> float(d[0, 0]), g[0, 0].tolist()
    (1.0, [1.0, 0.0, 0.0])
    """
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
    """Signed distance (K,) and gradient (K, 3) of point ``k`` to shape ``k`` (paired), m."""
    p = _as_points(points)
    return _sd_grad_kernel(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)


def segment_distance(a: ArrayLike, b: ArrayLike, shapes: ShapeArrays) -> FloatArray:
    """Exact distance (K,) from segments ``a[k] -> b[k]`` to shapes ``k`` (paired), m.

    The distance is 0 when the segment touches or enters the obstacle. Closed form:
    piecewise-quadratic minimisation for boxes and spheres, and for cylinders the same
    plus a quartic root solve on the rim pieces.

    >>> s = Sphere((0, 0, 0), 1.0).shapes()
    >>> float(segment_distance([[-2.0, 2.0, 0]], [[2.0, 2.0, 0]], s)[0])
    1.0
    """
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


@runtime_checkable
class Obstacle(Protocol):
    """What every obstacle answers, vectorised over an (N, 3) array of points (m)."""

    @property
    def kind(self) -> str:
        """Obstacle type name as in scenario files ("sphere", "box", "cylinder")."""
        ...

    def shapes(self) -> ShapeArrays:
        """The obstacle's packed shape record (one row)."""
        ...

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        """(N,) signed distance to the surface, m; negative inside."""
        ...

    def gradient(self, points: ArrayLike) -> FloatArray:
        """(N, 3) outward unit gradient of the signed distance."""
        ...

    def segment_clear(
        self, a: ArrayLike, b: ArrayLike, clearance: float = 0.0
    ) -> NDArray[np.bool_]:
        """(K,) True where segment ``a -> b`` stays farther than ``clearance`` (m)."""
        ...

    def to_dict(self) -> dict[str, object]:
        """Scenario-file representation."""
        ...


class _ObstacleBase:
    """Shared protocol implementation on top of the packed kernel."""

    kind: str = ""

    def shapes(self) -> ShapeArrays:
        raise NotImplementedError

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        return signed_distance_and_gradient(points, self.shapes())[0][:, 0]

    def gradient(self, points: ArrayLike) -> FloatArray:
        return signed_distance_and_gradient(points, self.shapes())[1][:, 0, :]

    def segment_distance(self, a: ArrayLike, b: ArrayLike) -> FloatArray:
        """(K,) exact distance from segments ``a -> b`` to this obstacle, m (0 if hit)."""
        a2 = _as_points(a)
        s = self.shapes().take(np.zeros(len(a2), dtype=np.intp))
        return segment_distance(a2, b, s)

    def segment_clear(
        self, a: ArrayLike, b: ArrayLike, clearance: float = 0.0
    ) -> NDArray[np.bool_]:
        return self.segment_distance(a, b) > clearance


def _vec(x: ArrayLike, n: int) -> tuple[float, ...]:
    arr = np.asarray(x, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"expected {n} numbers, got {arr.shape[0]}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Sphere(_ObstacleBase):
    """Sphere of ``radius`` (m) about ``center`` (m)."""

    center: tuple[float, float, float]
    radius: float
    kind: str = field(default="sphere", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center, 3))
        object.__setattr__(self, "radius", float(self.radius))
        if not self.radius > 0:
            raise ValueError("sphere radius must be > 0")

    def shapes(self) -> ShapeArrays:
        return ShapeArrays(
            np.array([self.center]), np.zeros((1, 3)), np.array([self.radius]), np.array([False])
        )

    def to_dict(self) -> dict[str, object]:
        return {"type": "sphere", "center": list(self.center), "radius": self.radius}


@dataclass(frozen=True)
class Box(_ObstacleBase):
    """Axis-aligned box from corner ``min`` to corner ``max`` (m)."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]
    kind: str = field(default="box", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "min", _vec(self.min, 3))
        object.__setattr__(self, "max", _vec(self.max, 3))
        if any(lo >= hi for lo, hi in zip(self.min, self.max, strict=True)):
            raise ValueError("box min must be < max on every axis")

    def shapes(self) -> ShapeArrays:
        lo, hi = np.array(self.min), np.array(self.max)
        return ShapeArrays(
            ((lo + hi) / 2)[None], ((hi - lo) / 2)[None], np.zeros(1), np.array([False])
        )

    def to_dict(self) -> dict[str, object]:
        return {"type": "box", "min": list(self.min), "max": list(self.max)}


@dataclass(frozen=True)
class Cylinder(_ObstacleBase):
    """Vertical cylinder: axis through ``center`` (x, y), ``radius``, from z_min to z_max (m)."""

    center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float
    kind: str = field(default="cylinder", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center, 2))
        for name in ("radius", "z_min", "z_max"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if not self.radius > 0:
            raise ValueError("cylinder radius must be > 0")
        if not self.z_min < self.z_max:
            raise ValueError("cylinder z_min must be < z_max")

    def shapes(self) -> ShapeArrays:
        cz = 0.5 * (self.z_min + self.z_max)
        hz = 0.5 * (self.z_max - self.z_min)
        return ShapeArrays(
            np.array([[self.center[0], self.center[1], cz]]),
            np.array([[self.radius, np.inf, hz]]),
            np.zeros(1),
            np.array([True]),
        )

    def to_dict(self) -> dict[str, object]:
        return {
            "type": "cylinder",
            "center": list(self.center),
            "radius": self.radius,
            "z_min": self.z_min,
            "z_max": self.z_max,
        }


def pack(obstacles: tuple[Obstacle, ...] | list[Obstacle]) -> ShapeArrays:
    """Packed shape records of a sequence of obstacles, in order."""
    return ShapeArrays.concat([o.shapes() for o in obstacles])
