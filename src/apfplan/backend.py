"""Backend choice for the hot paths: compiled (numba) or pure numpy.

Both backends implement the same functions with the same maths; the compiled one is
used when numba imports and the environment variable ``APFPLAN_BACKEND`` is not
``numpy``. The choice is made once, at import, and reported by :data:`NAME`.
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

from apfplan.geometry import (
    FloatArray,
    ShapeArrays,
    segment_distance,
    signed_distance_and_gradient,
)


def _numba_wanted() -> bool:
    if os.environ.get("APFPLAN_BACKEND", "").lower() == "numpy":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _segment_gap(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """(S, M) distance from segments to points ``c`` (M, 3)."""
    ab = (b - a)[:, None, :]
    ac = c[None, :, :] - a[:, None, :]
    den = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum(ac * ab, axis=-1) / den, 0.0, 1.0)
    e = ac - t[..., None] * ab
    return np.asarray(np.sqrt(np.sum(e * e, axis=-1)))


class NumpyBackend:
    """Reference implementation on numpy arrays."""

    name = "numpy"

    @staticmethod
    def sd_grad_point(p: FloatArray, shapes: ShapeArrays) -> tuple[FloatArray, FloatArray]:
        """Signed distance (K,) and gradient (K, 3) of one point to K shapes, m."""
        d, g = signed_distance_and_gradient(p[None], shapes)
        return d[0], g[0]

    @staticmethod
    def segment_distance_pairs(a: FloatArray, b: FloatArray, shapes: ShapeArrays) -> FloatArray:
        """Exact distance (K,) from segment k to shape k, m."""
        return segment_distance(a, b, shapes)

    @staticmethod
    def segments_min_distance(
        a: FloatArray, b: FloatArray, shapes: ShapeArrays, brad: FloatArray, margin: float
    ) -> FloatArray:
        """Exact distance (S,) to the nearest shape within ``margin`` of each segment, m."""
        out = np.full(len(a), np.inf)
        if len(shapes) == 0 or len(a) == 0:
            return out
        gap = _segment_gap(a, b, shapes.center) - brad[None, :]
        seg, obs = np.nonzero(gap <= margin)
        if len(seg):
            d = segment_distance(a[seg], b[seg], shapes.take(obs))
            np.minimum.at(out, seg, d)
        return out

    @staticmethod
    def near_point(
        p: FloatArray, shapes: ShapeArrays, brad: FloatArray, radius: float
    ) -> NDArray[np.intp]:
        """Indices of shapes whose bounding sphere is within ``radius`` (m) of ``p``."""
        gap = np.linalg.norm(shapes.center - p, axis=1) - brad
        return np.flatnonzero(gap <= radius).astype(np.intp)

    @staticmethod
    def nearest_shape(
        points: FloatArray, shapes: ShapeArrays
    ) -> tuple[FloatArray, NDArray[np.intp]]:
        """Signed distance (N,) to the nearest shape and its index (N,)."""
        sd, _ = signed_distance_and_gradient(points, shapes)
        idx = np.argmin(sd, axis=1)
        return sd[np.arange(len(points)), idx], idx.astype(np.intp)

    @staticmethod
    def nearest_nodes(samples: FloatArray, nodes: FloatArray, n: int) -> NDArray[np.intp]:
        """Index of the nearest of ``nodes[:n]`` (N, 3) for each sample."""
        diff = samples[:, None, :] - nodes[None, :n, :]
        d2 = np.einsum("ijk,ijk->ij", diff, diff)
        return np.asarray(np.argmin(d2, axis=1), dtype=np.intp)


class NumbaBackend:
    """Compiled implementation (see :mod:`apfplan._kernels`)."""

    name = "numba"

    @staticmethod
    def sd_grad_point(p: FloatArray, shapes: ShapeArrays) -> tuple[FloatArray, FloatArray]:
        """Signed distance (K,) and gradient (K, 3) of one point to K shapes, m."""
        from apfplan import _kernels

        d, g = _kernels.sd_grad_point(p, shapes.center, shapes.half, shapes.rounding, shapes.radial)
        return d, g

    @staticmethod
    def segment_distance_pairs(a: FloatArray, b: FloatArray, shapes: ShapeArrays) -> FloatArray:
        """Exact distance (K,) from segment k to shape k, m."""
        from apfplan import _kernels

        out: FloatArray = _kernels.segment_distance_pairs(
            np.ascontiguousarray(a),
            np.ascontiguousarray(b),
            shapes.center,
            shapes.half,
            shapes.rounding,
            shapes.radial,
        )
        return out

    @staticmethod
    def segments_min_distance(
        a: FloatArray, b: FloatArray, shapes: ShapeArrays, brad: FloatArray, margin: float
    ) -> FloatArray:
        """Exact distance (S,) to the nearest shape within ``margin`` of each segment, m."""
        from apfplan import _kernels

        out: FloatArray = _kernels.segments_min_distance(
            np.ascontiguousarray(a),
            np.ascontiguousarray(b),
            shapes.center,
            shapes.half,
            shapes.rounding,
            shapes.radial,
            brad,
            float(margin),
        )
        return out

    @staticmethod
    def near_point(
        p: FloatArray, shapes: ShapeArrays, brad: FloatArray, radius: float
    ) -> NDArray[np.intp]:
        """Indices of shapes whose bounding sphere is within ``radius`` (m) of ``p``."""
        from apfplan import _kernels

        out: NDArray[np.intp] = _kernels.obstacles_near_point(p, shapes.center, brad, float(radius))
        return out

    @staticmethod
    def nearest_shape(
        points: FloatArray, shapes: ShapeArrays
    ) -> tuple[FloatArray, NDArray[np.intp]]:
        """Signed distance (N,) to the nearest shape and its index (N,)."""
        from apfplan import _kernels

        d, i = _kernels.points_min_sd(
            np.ascontiguousarray(points), shapes.center, shapes.half, shapes.rounding, shapes.radial
        )
        return d, i

    @staticmethod
    def nearest_nodes(samples: FloatArray, nodes: FloatArray, n: int) -> NDArray[np.intp]:
        """Index of the nearest of ``nodes[:n]`` (N, 3) for each sample."""
        from apfplan import _kernels

        out: NDArray[np.intp] = _kernels.nearest_nodes(samples, nodes, n)
        return out


Backend = type[NumpyBackend] | type[NumbaBackend]

#: the backend in use
ACTIVE: Backend = NumbaBackend if _numba_wanted() else NumpyBackend
NAME: str = ACTIVE.name
