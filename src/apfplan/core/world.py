"""The world: flight bounds, static obstacles and the queries planners need.

Every query treats obstacles as *inflated* by ``clearance`` (the UAV's required free
margin, m) unless stated otherwise: a point is free when its distance to every real
obstacle surface is greater than ``clearance``.

Nearest-obstacle queries scale with a k-d tree (``scipy.spatial.cKDTree``) over the
obstacles' bounding-sphere centres: only obstacles whose bounding sphere can lie within
the asked radius are evaluated exactly. The exact distances come from the compiled
kernels (:mod:`apfplan._engine.kernels`), the one engine behind every query.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeAlias, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfplan.core.geometry import (
    FloatArray,
    Obstacle,
    ShapeArrays,
    pack,
    paired_signed_distance_and_gradient,
    segment_distance,
)

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

#: up to this many obstacles a brute-force scan beats a k-d tree query
_BRUTE_FORCE_MAX = 2048
_T = TypeVar("_T")


@dataclass(frozen=True)
class Bounds:
    """Axis-aligned flight volume from ``min`` to ``max`` (m)."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo = tuple(float(v) for v in self.min)
        hi = tuple(float(v) for v in self.max)
        if len(lo) != 3 or len(hi) != 3:
            raise ValueError("bounds need 3 numbers each")
        if any(a >= b for a, b in zip(lo, hi, strict=True)):
            raise ValueError("bounds min must be < max on every axis")
        object.__setattr__(self, "min", lo)
        object.__setattr__(self, "max", hi)

    @property
    def lo(self) -> FloatArray:
        """Lower corner as an array, m."""
        return np.array(self.min)

    @property
    def hi(self) -> FloatArray:
        """Upper corner as an array, m."""
        return np.array(self.max)

    @property
    def extent(self) -> float:
        """Largest side length, m."""
        return float(np.max(self.hi - self.lo))

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """(N,) True where points lie inside the closed volume."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return np.asarray(np.all((p >= self.lo) & (p <= self.hi), axis=1))


@dataclass(frozen=True)
class World:
    """Bounds, obstacles and clearance, with vectorised free-space queries.

    Parameters
    ----------
    bounds : flight volume.
    obstacles : static obstacles (any objects following :class:`~apfplan.core.geometry.Obstacle`).
    clearance : free margin required around the UAV, m (>= 0).

    >>> from apfplan.core.geometry import Sphere
    >>> w = World(Bounds((0, 0, 0), (10, 10, 10)), (Sphere((5, 5, 5), 1.0),), clearance=0.5)
    >>> w.points_free([[5, 5, 6.4], [5, 5, 6.6]]).tolist()
    [False, True]
    >>> w.segments_free([[1, 5, 5]], [[9, 5, 5]]).tolist()
    [False]
    """

    bounds: Bounds
    obstacles: tuple[Obstacle, ...] = ()
    clearance: float = 0.0
    shapes: ShapeArrays = field(init=False, repr=False, compare=False)
    _radius: FloatArray = field(init=False, repr=False, compare=False)
    _tree: cKDTree | None = field(init=False, repr=False, compare=False)
    _derived: dict[str, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.clearance) and self.clearance >= 0):
            raise ValueError("clearance must be a finite number >= 0")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        shapes = pack(self.obstacles)
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "_radius", np.ascontiguousarray(shapes.bounding_radius))
        tree: cKDTree | None = None
        if len(shapes) > _BRUTE_FORCE_MAX:
            from scipy.spatial import cKDTree  # scipy only for maps this large

            tree = cKDTree(shapes.center)
        object.__setattr__(self, "_tree", tree)
        object.__setattr__(self, "_derived", {})

    def derived(self, key: str, build: Callable[[World], _T]) -> _T:
        """``build(self)``, computed once and kept with this world (which never changes):
        for data a planner derives from the map, e.g. the RRT kernels' obstacle grid."""
        if key not in self._derived:
            self._derived[key] = build(self)
        value: _T = self._derived[key]
        return value

    @property
    def bounding_radius(self) -> FloatArray:
        """(M,) radius of each obstacle's bounding sphere about its centre, m (cached)."""
        return self._radius

    @property
    def geo(self) -> FloatArray:
        """(M, 9) the shapes packed for the compiled kernels: centre (0-2), half extents
        (3-5), rounding (6), bounding radius (7), radial flag (8: 1.0 for vertical
        cylinders), m (built once)."""
        return self.derived("geo", _pack_geo)

    @property
    def scene_size(self) -> float:
        """The largest coordinate magnitude of the scene (bounds, clearance, obstacles'
        bounding spheres), m: the scale of the rounding error of its geometry."""
        return self.derived("scene_size", _scene_size)

    @property
    def max_bounding_radius(self) -> float:
        """Largest obstacle bounding-sphere radius, m (0 without obstacles)."""
        return float(self._radius.max()) if len(self._radius) else 0.0

    def obstacles_near(self, point: ArrayLike, radius: float) -> NDArray[np.intp]:
        """Indices of obstacles whose bounding sphere comes within ``radius`` of ``point``.

        A superset of the obstacles whose surface lies within ``radius`` (m); sorted.
        """
        p = np.asarray(point, dtype=np.float64).reshape(3)
        if self._tree is None:
            return _near_point(p, self.shapes, self._radius, radius)
        cand = np.asarray(
            self._tree.query_ball_point(p, radius + self.max_bounding_radius), dtype=np.intp
        )
        cand.sort()
        if len(cand) == 0:
            return cand
        gap = np.linalg.norm(self.shapes.center[cand] - p, axis=1) - self._radius[cand]
        return np.asarray(cand[gap <= radius], dtype=np.intp)

    def signed_distance(self, points: ArrayLike) -> tuple[FloatArray, NDArray[np.intp]]:
        """Signed distance (N,) to the nearest *real* obstacle surface and its index (N,).

        Metres, negative inside; ``inf`` and index -1 where there are no obstacles.
        Subtract ``clearance`` for the distance to the inflated surface.
        """
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        n, m = len(p), len(self.shapes)
        if m == 0:
            return np.full(n, np.inf), np.full(n, -1, dtype=np.intp)
        if self._tree is None:
            return _nearest_shape(p, self.shapes)
        # upper bound from the few nearest centres, then every obstacle that may beat it
        k = min(4, m)
        _, near = self._tree.query(p, k=k)
        near = np.asarray(near).reshape(n, k)
        sd_near = _pointwise_sd(p, self.shapes, near)
        upper = np.min(sd_near, axis=1)
        out_d = np.empty(n)
        out_i = np.empty(n, dtype=np.intp)
        lists = self._tree.query_ball_point(p, np.maximum(upper, 0.0) + self.max_bounding_radius)
        for i, cand in enumerate(lists):
            c = np.asarray(cand, dtype=np.intp) if cand else near[i]
            d = _pointwise_sd(p[i : i + 1], self.shapes, c[None, :])[0]
            j = int(np.argmin(d))
            out_d[i], out_i[i] = d[j], c[j]
        return out_d, out_i

    def points_free(self, points: ArrayLike) -> NDArray[np.bool_]:
        """(N,) True where points are in bounds and farther than ``clearance`` from all."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        d, _ = self.signed_distance(p)
        return self.bounds.contains(p) & (d > self.clearance)

    def segment_distances(self, a: ArrayLike, b: ArrayLike, extra: float = 0.0) -> FloatArray:
        """(K,) exact distance from each segment to the nearest real obstacle, m.

        Only obstacles whose bounding sphere comes within ``clearance + extra`` (m) of
        the segment are examined, so the value is exact whenever it is <= that margin;
        otherwise it is only guaranteed to exceed it (``inf`` when none was examined).
        """
        a2 = np.atleast_2d(np.asarray(a, dtype=np.float64))
        b2 = np.atleast_2d(np.asarray(b, dtype=np.float64))
        margin = self.clearance + extra
        if self._tree is None:
            return _segments_min_distance(a2, b2, self.shapes, self._radius, margin)
        pairs_seg, pairs_obs = self._segment_candidates(a2, b2, margin)
        out = np.full(len(a2), np.inf)
        if len(pairs_seg):
            d = segment_distance(a2[pairs_seg], b2[pairs_seg], self.shapes.take(pairs_obs))
            np.minimum.at(out, pairs_seg, d)
        return out

    def segments_free(self, a: ArrayLike, b: ArrayLike, extra: float = 0.0) -> NDArray[np.bool_]:
        """(K,) True where segment ``a[k] -> b[k]`` stays in bounds and clear (exact).

        Clear means farther than ``clearance + extra`` (m) from every real obstacle
        surface. The bounds are convex, so a segment is inside when both ends are.
        """
        a2 = np.atleast_2d(np.asarray(a, dtype=np.float64))
        b2 = np.atleast_2d(np.asarray(b, dtype=np.float64))
        inside = self.bounds.contains(a2) & self.bounds.contains(b2)
        margin = self.clearance + extra
        return inside & (self.segment_distances(a2, b2, extra) > margin)

    def path_free(self, path: ArrayLike) -> bool:
        """True when every segment of the polyline ``path`` (N, 3) is free (exact)."""
        p = np.atleast_2d(np.asarray(path, dtype=np.float64))
        if len(p) == 1:
            return bool(self.points_free(p)[0])
        if len(self.shapes) > 0:
            # the same exact distances as segments_free, on the planners' grid (the cost
            # follows the shapes near the path): free when the least exceeds the clearance
            from apfplan._engine import kernels as _kernels

            if not np.all(self.bounds.contains(p)):
                return False
            least = float(_kernels.path_min_distance(p, self.geo, *edge_grid(self)))
            return least > self.clearance
        return bool(np.all(self.segments_free(p[:-1], p[1:])))

    def _segment_candidates(
        self, a: FloatArray, b: FloatArray, margin: float
    ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """(segment, obstacle) pairs whose bounding sphere is within ``margin`` of the segment."""
        assert self._tree is not None
        if len(a) == 0:
            empty = np.zeros(0, dtype=np.intp)
            return empty, empty
        mid = 0.5 * (a + b)
        half = 0.5 * np.linalg.norm(b - a, axis=1)
        lists = self._tree.query_ball_point(mid, half + margin + self.max_bounding_radius)
        counts = np.fromiter((len(x) for x in lists), dtype=np.intp, count=len(lists))
        seg = np.repeat(np.arange(len(a)), counts)
        obs = (
            np.concatenate([np.asarray(x, dtype=np.intp) for x in lists if x])
            if counts.sum()
            else np.zeros(0, dtype=np.intp)
        )
        # exact segment-to-bounding-sphere distance filter
        c = self.shapes.center[obs]
        ab = b[seg] - a[seg]
        ac = c - a[seg]
        den = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
        t = np.clip(np.sum(ac * ab, axis=1) / den, 0.0, 1.0)
        gap = np.linalg.norm(a[seg] + t[:, None] * ab - c, axis=1) - self._radius[obs]
        keep = gap <= margin
        return seg[keep], obs[keep]


def _pointwise_sd(p: FloatArray, shapes: ShapeArrays, idx: NDArray[np.intp]) -> FloatArray:
    """Signed distance of point i to obstacles ``idx[i, :]`` (N, K)."""
    n, k = idx.shape
    sd, _ = paired_signed_distance_and_gradient(
        np.repeat(p, k, axis=0), shapes.take(idx.reshape(-1))
    )
    return sd.reshape(n, k)


# the compiled queries on packed shapes (apfplan._engine.kernels) behind the brute-force scans


def _near_point(
    p: FloatArray, shapes: ShapeArrays, brad: FloatArray, radius: float
) -> NDArray[np.intp]:
    """Indices of shapes whose bounding sphere is within ``radius`` (m) of ``p``."""
    from apfplan._engine import kernels as _kernels

    out: NDArray[np.intp] = _kernels.obstacles_near_point(p, shapes.center, brad, float(radius))
    return out


def _nearest_shape(points: FloatArray, shapes: ShapeArrays) -> tuple[FloatArray, NDArray[np.intp]]:
    """Signed distance (N,) to the nearest shape and its index (N,)."""
    from apfplan._engine import kernels as _kernels

    d, i = _kernels.points_min_sd(
        np.ascontiguousarray(points), shapes.center, shapes.half, shapes.rounding, shapes.radial
    )
    return d, i


def _segments_min_distance(
    a: FloatArray, b: FloatArray, shapes: ShapeArrays, brad: FloatArray, margin: float
) -> FloatArray:
    """Exact distance (S,) to the nearest shape within ``margin`` of each segment, m."""
    from apfplan._engine import kernels as _kernels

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


def _pack_geo(world: World) -> FloatArray:
    s = world.shapes
    geo = np.empty((len(s), 9))
    geo[:, 0:3], geo[:, 3:6] = s.center, s.half
    geo[:, 6], geo[:, 7], geo[:, 8] = s.rounding, world.bounding_radius, s.radial
    return geo


def _scene_size(world: World) -> float:
    lo, hi = world.bounds.lo, world.bounds.hi
    size = max(float(np.max(np.abs(np.concatenate([lo, hi])))), float(world.clearance))
    if len(world.shapes):
        reach = np.abs(world.shapes.center) + world.bounding_radius[:, None]
        size = max(size, float(np.max(np.where(np.isfinite(reach), reach, 0.0))))
    return size


#: packed obstacles and edge-test grid of a world (see ``_rrt_kernels``): geo, fpar,
#: ipar, cstart, citems
Packed: TypeAlias = tuple[
    FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]
]

#: from this many obstacles on, compiled edge tests look them up in a uniform grid (below,
#: in one cell)
_GRID_MIN_SHAPES = 32
#: most grid cells per axis
_GRID_MAX_CELLS = 64


def edge_grid(
    world: World,
) -> tuple[FloatArray, NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The edge-test grid of ``world``'s shapes for the compiled kernels: ``fpar``,
    ``ipar``, ``cstart``, ``citems`` (layouts in ``_rrt_kernels``), built once."""
    _, fpar, ipar, cstart, citems = packed_shapes(world)
    return fpar, ipar, cstart, citems


def packed_shapes(world: World) -> Packed:
    """The arrays the compiled kernels test edges with (``geo`` then the edge grid),
    built once per world and kept with it."""
    return world.derived("edge_grid", _pack)


def _pack(world: World) -> Packed:
    from apfplan._engine import kernels as K

    s = world.shapes
    m = len(s)
    geo = world.geo
    lo, hi = world.bounds.lo, world.bounds.hi
    clearance = float(world.clearance)
    ext = hi - lo
    if m >= _GRID_MIN_SHAPES:
        # about one cell per obstacle
        width = float(np.prod(ext) / m) ** (1.0 / 3.0)
        dims = np.clip(np.ceil(ext / width), 1, _GRID_MAX_CELLS).astype(np.int64)
    else:
        dims = np.ones(3, dtype=np.int64)
    # far above the rounding error of any coordinate of the scene
    size = world.scene_size
    pad, qpad = 1e-9 * (1.0 + size), 1e-5 * (1.0 + size)
    cell = ext / dims
    cstart, citems = K.build_grid(geo, lo, hi, cell, dims, clearance, pad)
    fpar = np.concatenate([lo, hi, [clearance], cell, [pad, qpad]])
    ipar = np.asarray(dims, dtype=np.int64)
    return geo, fpar, ipar, cstart, citems
