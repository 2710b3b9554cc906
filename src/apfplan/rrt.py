"""RRT pre-planner (paper 3.1, Steps 1-8), shortcutting and waypoint cutting.

Steps as implemented (one *batch* of ``batch`` samples at a time, so that the nearest
node search and the exact edge checks are vectorised):

1. the tree's root is the start;                     2. the map is the :class:`World`;
3. draw ``p_rand`` uniformly in the bounds (the goal itself with probability
   ``goal_bias``);                                    4. ``p_near``: nearest tree node;
5. ``p_new``: one step ``Delta`` from ``p_near`` towards ``p_rand`` (``p_rand`` itself
   if closer);                                        6. reject when the edge
   ``p_near -> p_new`` is not free (exact test, inflated obstacles);
7. add ``p_new``;                                     8. stop when ``p_new`` is within
   the goal range and the edge ``p_new -> goal`` is free; backtrack to the root.

Within a batch, nearest nodes are searched in the tree as it was at the batch's start:
a batch of one is the textbook algorithm. Nearest-neighbour search is vectorised brute
force on small trees and a ``cKDTree`` (rebuilt as the tree doubles, plus brute force
over the nodes added since) on large ones. Failure is a result, not an exception.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from apfplan import backend
from apfplan.geometry import FloatArray
from apfplan.result import RRTResult
from apfplan.world import World

#: below this many nodes a brute-force scan beats a k-d tree query
_KDTREE_MIN_NODES = 4096 if backend.NAME == "numba" else 512


class _NearestIndex:
    """Nearest-node search over a growing node array."""

    def __init__(self, nodes: FloatArray) -> None:
        self.nodes = nodes
        self.tree: cKDTree | None = None
        self.indexed = 0

    def query(self, points: FloatArray, n: int) -> NDArray[np.intp]:
        if n >= _KDTREE_MIN_NODES and n >= 2 * self.indexed:
            self.tree = cKDTree(self.nodes[:n])
            self.indexed = n
        if self.tree is None:
            return backend.ACTIVE.nearest_nodes(points, self.nodes, n)
        dist, idx = self.tree.query(points)
        tail = self.nodes[self.indexed : n]
        if len(tail):
            diff = points[:, None, :] - tail[None, :, :]
            d2 = np.einsum("ijk,ijk->ij", diff, diff)
            j = np.argmin(d2, axis=1)
            better = d2[np.arange(len(points)), j] < dist * dist
            idx = np.where(better, j + self.indexed, idx)
        return np.asarray(idx, dtype=np.intp)


def rrt(
    world: World,
    start: ArrayLike,
    goal: ArrayLike,
    rng: np.random.Generator,
    *,
    step: float,
    goal_bias: float = 0.05,
    goal_range: float | None = None,
    max_iter: int = 5000,
    batch: int = 16,
    spacing: float | None = None,
    shortcut: bool = True,
    refine: int = 0,
) -> RRTResult:
    """Grow an RRT from ``start`` to ``goal`` and return its (shortcut) path.

    Parameters
    ----------
    world : map; edges must be free of obstacles inflated by its clearance.
    start, goal : (3,) positions, m.
    rng : the only source of randomness.
    step : extension step Delta, m.
    goal_bias : probability of sampling the goal.
    goal_range : stop when a new node is this close to the goal, m (default: ``step``).
    max_iter : samples drawn before giving up.
    batch : samples per vectorised batch.
    spacing : waypoint spacing, m (default: ``step``).
    shortcut : shortcut the backtracked path.
    refine : densify-and-shortcut rounds after the shortcut (:func:`shortcut_path`).

    >>> from apfplan.world import Bounds
    >>> w = World(Bounds((0, 0, 0), (10, 10, 10)))
    >>> r = rrt(w, [1, 1, 1], [9, 9, 9], np.random.default_rng(0), step=1.0)
    >>> r.success, r.path.tolist()
    (True, [[1.0, 1.0, 1.0], [9.0, 9.0, 9.0]])
    """
    p0 = np.asarray(start, dtype=np.float64).reshape(3)
    pg = np.asarray(goal, dtype=np.float64).reshape(3)
    goal_range = step if goal_range is None else goal_range
    lo, hi = world.bounds.lo, world.bounds.hi
    nodes = np.empty((max_iter + 1, 3))
    parents = np.empty(max_iter + 1, dtype=np.intp)
    nodes[0], parents[0] = p0, -1
    n = 1
    index = _NearestIndex(nodes)
    drawn = 0
    end_node = -1
    if np.linalg.norm(pg - p0) <= goal_range and world.segments_free(p0, pg)[0]:
        end_node = 0
    while end_node < 0 and drawn < max_iter:
        b = min(batch, max_iter - drawn)
        drawn += b
        samples = rng.uniform(lo, hi, size=(b, 3))
        samples[rng.random(b) < goal_bias] = pg
        near = index.query(samples, n)
        p_near = nodes[near]
        delta = samples - p_near
        dist = np.linalg.norm(delta, axis=1)
        moving = dist > 1e-9
        scale = np.where(dist > step, step / np.where(moving, dist, 1.0), 1.0)
        p_new = p_near + delta * scale[:, None]
        ok = moving & world.segments_free(p_near, p_new)
        if not np.any(ok):
            continue
        added = p_new[ok]
        k = len(added)
        nodes[n : n + k] = added
        parents[n : n + k] = near[ok]
        close = np.flatnonzero(np.linalg.norm(added - pg, axis=1) <= goal_range)
        if len(close):
            reach = world.segments_free(added[close], np.broadcast_to(pg, (len(close), 3)))
            if np.any(reach):
                end_node = n + int(close[np.argmax(reach)])
        n += k
    tree_nodes, tree_parents = nodes[:n].copy(), parents[:n].copy()
    if end_node < 0:
        empty = np.zeros((0, 3))
        return RRTResult(False, tree_nodes, tree_parents, empty, empty, empty, drawn)
    chain = []
    i = end_node
    while i >= 0:
        chain.append(i)
        i = int(parents[i])
    raw = np.vstack([nodes[chain[::-1]], pg[None]])
    if np.allclose(raw[-2], pg):
        raw = raw[:-1]
    path = shortcut_path(world, raw, refine=refine, spacing=step) if shortcut else raw
    wps = cut_waypoints(path, spacing if spacing is not None else step)
    return RRTResult(True, tree_nodes, tree_parents, raw, path, wps, drawn)


def shortcut_path(
    world: World, path: ArrayLike, refine: int = 0, spacing: float | None = None
) -> FloatArray:
    """Greedy shortcut: from each kept vertex jump to the farthest vertex it sees.

    ``refine`` > 0 then repeats, up to that many rounds, a densify-and-shortcut pass:
    points are inserted every ``spacing`` (m) along the path and the greedy shortcut
    runs again, so corners can be cut between vertices; this pulls the path towards the
    shortest one of its homotopy class. Rounds stop early once the length stops falling
    (by less than 0.1 %). Every new edge passes the exact free test, so the result is
    collision-free, and by the triangle inequality it is never longer than ``path``.
    """
    p = _greedy_shortcut(world, np.asarray(path, dtype=np.float64))
    for _ in range(refine):
        if len(p) <= 2 or spacing is None or not spacing > 0:
            break
        dense = _densify(p, spacing)
        q = _greedy_shortcut(world, dense)
        if path_length(q) > (1.0 - 1e-3) * path_length(p):
            if path_length(q) < path_length(p):
                p = q
            break
        p = q
    return p


def _greedy_shortcut(world: World, p: FloatArray) -> FloatArray:
    if len(p) <= 2:
        return p.copy()
    keep = [0]
    i = 0
    while i < len(p) - 1:
        later = np.arange(i + 1, len(p))
        free = world.segments_free(np.broadcast_to(p[i], (len(later), 3)), p[later])
        free[0] = True  # an edge of the input path: free by construction
        i = int(later[np.flatnonzero(free)[-1]])
        keep.append(i)
    return p[keep]


def _densify(p: FloatArray, spacing: float) -> FloatArray:
    """The polyline with points inserted so that no edge is longer than ``spacing``."""
    out = [p[:1]]
    for a, b in itertools.pairwise(p):
        n = max(1, int(np.ceil(float(np.linalg.norm(b - a)) / spacing)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def path_length(path: ArrayLike) -> float:
    """Length of a polyline (N, 3), m.

    >>> path_length([[0, 0, 0], [3, 4, 0], [3, 4, 1]])
    6.0
    """
    p = np.asarray(path, dtype=np.float64)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) if len(p) > 1 else 0.0


def cut_waypoints(path: ArrayLike, spacing: float) -> FloatArray:
    """Points every ``spacing`` (m) of arc length along ``path``, ending at its last point.

    The paper's "continuous particles": they lie on the (free) path; the start itself is
    not a waypoint.

    >>> cut_waypoints([[0, 0, 0], [2.5, 0, 0]], 1.0).tolist()
    [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.5, 0.0, 0.0]]
    """
    p = np.asarray(path, dtype=np.float64)
    if len(p) < 2:
        return p.copy()
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    s = np.arange(spacing, total - 1e-9 * max(total, 1.0), spacing)
    pts = np.column_stack([np.interp(s, cum, p[:, k]) for k in range(3)])
    return np.vstack([pts, p[-1:]])
