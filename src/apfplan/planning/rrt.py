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

from typing import TYPE_CHECKING, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfplan.core.geometry import FloatArray
from apfplan.core.result import RRTResult
from apfplan.core.world import World, packed_shapes

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

#: below this many nodes a brute-force scan beats a k-d tree query
_KDTREE_MIN_NODES = 4096


class _NearestIndex:
    """Nearest-node search over a growing node array."""

    def __init__(self, nodes: FloatArray) -> None:
        self.nodes = nodes
        self.tree: cKDTree | None = None
        self.indexed = 0

    def query(self, points: FloatArray, n: int) -> NDArray[np.intp]:
        if n >= _KDTREE_MIN_NODES and n >= 2 * self.indexed:
            from scipy.spatial import cKDTree  # scipy only for trees this large

            self.tree = cKDTree(self.nodes[:n])
            self.indexed = n
        if self.tree is None:
            from apfplan._engine import kernels as _kernels

            near: NDArray[np.intp] = _kernels.nearest_nodes(points, self.nodes, n)
            return near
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

    >>> from apfplan.core.world import Bounds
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


#: samples drawn from the generator per call of the RRT-Connect growth step
_CHUNK = 64


def rrt_connect(
    world: World,
    start: ArrayLike,
    goal: ArrayLike,
    rng: np.random.Generator,
    *,
    step: float,
    max_iter: int = 5000,
    spacing: float | None = None,
    shortcut: bool = True,
    refine: int = 0,
) -> RRTResult:
    """Bidirectional RRT (RRT-Connect, Kuffner and LaValle 2000) from ``start`` to ``goal``.

    Two trees, rooted at the start and at the goal. Each uniform sample EXTENDs one
    tree by one ``step`` (m) towards it; when that edge is free, the other tree CONNECTs
    towards the new node in steps until it is blocked or the trees meet; then the
    trees swap roles. Every edge passes the exact segment test with the clearance.
    When the straight segment start-goal is free it is the path, without sampling.
    Samples come from ``rng`` in chunks of 64 (uniform in the bounds), as the Python
    reference (``tests/reference.py``) draws them, so both grow the same trees.
    ``max_iter`` bounds the samples drawn; ``shortcut``, ``refine`` and ``spacing`` as
    in :func:`rrt`.

    >>> from apfplan.core.world import Bounds
    >>> w = World(Bounds((0, 0, 0), (10, 10, 10)))
    >>> r = rrt_connect(w, [1, 1, 1], [9, 9, 9], np.random.default_rng(0), step=2.0)
    >>> r.success, r.path.tolist(), r.iterations
    (True, [[1.0, 1.0, 1.0], [9.0, 9.0, 9.0]], 0)
    """
    found, _ = rrt_connect_measured(
        world, start, goal, rng, step, max_iter, spacing, shortcut, refine
    )
    return found


def rrt_connect_measured(
    world: World,
    start: ArrayLike,
    goal: ArrayLike,
    rng: np.random.Generator,
    step: float,
    max_iter: int = 5000,
    spacing: float | None = None,
    shortcut: bool = True,
    refine: int = 0,
) -> tuple[RRTResult, float]:
    """:func:`rrt_connect` and the length of its path (m, 0 without one), measured by
    the compiled growth in the same call (a call saved per tree)."""
    p0 = np.asarray(start, dtype=np.float64).reshape(3)
    pg = np.asarray(goal, dtype=np.float64).reshape(3)
    spacing = spacing if spacing is not None else step
    found, length, _ = connect_flown(world, p0, pg, rng, step, max_iter, spacing, shortcut, refine)
    return found, length


def straight_free(world: World, p0: FloatArray, pg: FloatArray) -> bool:
    """Whether the straight segment ``p0 -> pg`` (m) is the pre-plan: in the bounds and
    free (the exact test with the clearance), the test RRT-Connect makes first."""
    from apfplan._engine import rrt_kernels as RK

    return bool(RK.straight_free(p0, pg, *packed_shapes(world)))


def prepare(world: World) -> None:
    """Build the pre-planner's map indices of ``world`` (packed shapes, edge-test grid)
    now rather than in the first plan: they are kept with the world, so a planning time
    measured afterwards excludes this one-off preprocessing (as OMPL's excludes its
    setup), and so does importing the pre-planner's kernels (their module's first
    import makes its dispatchers, some 15 ms)."""
    from apfplan._engine import rrt_kernels  # noqa: F401

    packed_shapes(world)


#: a roll-out for :func:`connect_flown` to fly: (longest route flown, m; the kernel
#: parameters, ``planners.kernel_params``; the step budget)
FlyArgs: TypeAlias = tuple[float, FloatArray, int]
#: a roll-out's status code, positions and velocities (``_kernels.rollout``)
Flight: TypeAlias = tuple[int, FloatArray, FloatArray]


def connect_flown(
    world: World,
    p0: FloatArray,
    pg: FloatArray,
    rng: np.random.Generator,
    step: float,
    max_iter: int,
    spacing: float,
    shortcut: bool,
    refine: int,
    fly: FlyArgs | None = None,
) -> tuple[RRTResult, float, Flight | None]:
    """The compiled RRT-Connect, one compiled call per chunk of samples
    (``_rrt_kernels``; the kernel scales ``rng.random`` draws into the bounds as
    ``rng.uniform(lo, hi)`` would, the same bits, so the Python reference of
    ``tests/reference.py`` sees the same samples). Returns the result, its path's
    length (m) and, with ``fly``, the roll-out of its waypoints when the route is no
    longer than ``fly[0]``, flown in the growth's last compiled call (None otherwise):
    the improved planner's pre-plan and flight in as few calls as there are chunks of
    samples."""
    from apfplan._engine import rrt_kernels as RK

    packed = packed_shapes(world)
    flight: Flight | None = None
    if RK.straight_free(p0, pg, *packed):
        if fly is None:
            nodes, parents, raw, path, wps, length = RK.straight_result(p0, pg, float(spacing))
        else:
            nodes, parents, raw, path, wps, length, st, pos, vel = RK.straight_flown(
                p0, pg, float(spacing), *packed, fly[1], fly[2]
            )
            flight = (int(st), pos, vel)
        return RRTResult(True, nodes, parents, raw, path, wps, 0), length, flight
    cap = 2 * max_iter + 2
    nodes = np.empty((2, cap, 3))
    parents = np.empty((2, cap), dtype=np.intp)
    state = np.zeros(RK.STATE_SIZE, dtype=np.intp)
    state[RK.S_MAX], state[RK.S_SHORTCUT], state[RK.S_REFINE] = max_iter, shortcut, refine
    step, spacing = float(step), float(spacing)
    drawn = 0
    while True:
        u = rng.random((min(_CHUNK, max_iter - drawn), 3)) if drawn < max_iter else _NO_SAMPLES
        if fly is None:
            code, tree_nodes, tree_parents, raw, path, wps, length = RK.connect(
                u, p0, pg, nodes, parents, state, step, spacing, *packed
            )
        else:
            code, tree_nodes, tree_parents, raw, path, wps, length, st, pos, vel = (
                RK.connect_flown(
                    u, p0, pg, nodes, parents, state, step, spacing, *packed, *fly
                )
            )  # fmt: skip
            if st >= 0:
                flight = (int(st), pos, vel)
        drawn = int(state[RK.S_DRAWN])
        if code != RK.NEED:
            break
    found = RRTResult(code == RK.FOUND, tree_nodes, tree_parents, raw, path, wps, drawn)
    return found, length, flight


_NO_SAMPLES = np.zeros((0, 3))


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
    p = np.asarray(path, dtype=np.float64)
    if len(p) <= 2:
        return p.copy()
    from apfplan._engine import rrt_kernels as RK

    return np.asarray(
        RK.shortcut(
            np.ascontiguousarray(p), int(refine), float(spacing or 0.0), *packed_shapes(world)
        )
    )


def taut_length(world: World, path: ArrayLike, rounds: int) -> float:
    """Length (m) of the free polyline ``path`` pulled taut: up to ``rounds`` rounds of
    corner cutting (each interior vertex dropped, or its corner cut between points 1/2
    ... 1/16 of the way to its neighbours, where the new edge is free) and greedy
    shortcut, stopping once a round shortens it by less than 0.1 %.

    The gauge the pre-plan's trees are compared by after a hard first tree
    (``PlannerParams.rrt_hard_taut``): the flight string-pulls a route towards the
    shortest path of its homotopy class, so the taut length tells which route flies
    shorter better than the refined length, whose slack varies from tree to tree. Never
    longer than ``path``.
    """
    from apfplan._engine import rrt_kernels as RK

    p = np.asarray(path, dtype=np.float64)
    return float(RK.taut_length(np.ascontiguousarray(p), int(rounds), *packed_shapes(world)))


def taut_path(world: World, path: ArrayLike, rounds: int) -> tuple[FloatArray, float]:
    """The free polyline ``path`` pulled taut as :func:`taut_length` pulls it, and its
    length (m); every edge of the result is free and it is never longer than ``path``."""
    from apfplan._engine import rrt_kernels as RK

    p = np.asarray(path, dtype=np.float64)
    q, length = RK.taut_path(np.ascontiguousarray(p), int(rounds), *packed_shapes(world))
    return np.asarray(q), float(length)


def path_length(path: ArrayLike) -> float:
    """Length of a polyline (N, 3), m.

    >>> path_length([[0, 0, 0], [3, 4, 0], [3, 4, 1]])
    6.0
    """
    p = np.asarray(path, dtype=np.float64)
    if len(p) <= 1:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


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
    from apfplan._engine import rrt_kernels as RK

    return np.asarray(RK.cut_waypoints(np.ascontiguousarray(p), float(spacing)))
