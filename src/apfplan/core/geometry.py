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

so one formula serves every obstacle type and the planners never branch on type.
All lengths are metres.

The segment test is exact (no sampling): along a segment the squared
distance to an un-rounded box is piecewise quadratic in the segment parameter, with
breakpoints where a coordinate crosses a face plane, so its minimum is found piece by
piece. For the vertical cylinder the pieces are bounded by the cap planes and the
radius crossings; on the pieces near the rim the distance is convex, and its minimum is
found by bisecting the sign of its slope.

The distances are computed by the compiled engine (``apfplan._engine.kernels``:
``_sd_grad_one`` and ``segment_distance_pairs``, the roll-outs' own), imported on the
first call; their numpy references are in ``tests/reference_maths.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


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
    from apfplan._engine import fieldmath

    p = _as_points(points)
    d, g = fieldmath.sd_grad_all(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)
    return d, g


def paired_signed_distance_and_gradient(
    points: ArrayLike, shapes: ShapeArrays
) -> tuple[FloatArray, FloatArray]:
    """Signed distance (K,) and gradient (K, 3) of point ``k`` to shape ``k`` (paired), m."""
    from apfplan._engine import fieldmath

    p = _as_points(points)
    d, g = fieldmath.sd_grad_pairs(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)
    return d, g


def segment_distance(a: ArrayLike, b: ArrayLike, shapes: ShapeArrays) -> FloatArray:
    """Exact distance (K,) from segments ``a[k] -> b[k]`` to shapes ``k`` (paired), m.

    The distance is 0 when the segment touches or enters the obstacle. No sampling:
    piecewise-quadratic minimisation for boxes and spheres, and for cylinders the same
    plus, on the rim pieces, a bisection of the (convex) distance's slope to 1e-15.

    >>> s = Sphere((0, 0, 0), 1.0).shapes()
    >>> float(segment_distance([[-2.0, 2.0, 0]], [[2.0, 2.0, 0]], s)[0])
    1.0
    """
    from apfplan._engine import kernels

    out: FloatArray = kernels.segment_distance_pairs(
        np.ascontiguousarray(_as_points(a)),
        np.ascontiguousarray(_as_points(b)),
        shapes.center,
        shapes.half,
        shapes.rounding,
        shapes.radial,
    )
    return out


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
    """Shared protocol implementation on top of the packed records."""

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
