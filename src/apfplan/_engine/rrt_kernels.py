"""The compiled (numba) RRT-Connect pre-planner and path shortcut.

Private: called by :mod:`apfplan.planning.rrt`. The pure-Python reference of the same steps is
in ``tests/reference.py``; ``tests/test_rrt.py`` checks the two agree.
Edges are tested exactly: every shape whose bounding sphere comes within the clearance
of the segment is measured with the exact segment distance (``_kernels``).

A world is packed once (``world.packed_shapes``, with ``kernels.build_grid``) into

* ``geo`` (M, 9): per shape its centre (0-2), half extents (3-5), rounding (6),
  bounding radius (7) and radial flag (8, 1.0 for vertical cylinders), m;
* ``fpar``: bounds ``lo`` (0-2) and ``hi`` (3-5), clearance (6), grid cell size per
  axis (7-9), the grid's safety pad (10) and the quick test's (11), m;
* ``ipar``: grid cells per axis (0-2);
* ``cstart`` / ``citems``: the shapes registered in each grid cell (CSR layout).

The grid only narrows which shapes an edge test looks at: each shape is registered in
every cell its bounding box, grown by the clearance (plus a pad far above rounding
error), overlaps, and an edge visits every cell along it, so each shape that can come
within the clearance of the edge is examined, with the same arithmetic as a scan over
all shapes. An edge is free when every examined shape is farther than the clearance, a
verdict that does not depend on the order of examination: results are the same bits.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from apfplan._engine.kernels import (
    REACHED,
    _edge_free,
    _hint_blocks,
    _leaf,
    edge_free,
    rollout,
    scratch,
)

# _grow() outcome codes
CONTINUE, CONNECTED, FULL = 0, 1, 2
# connect() outcome codes
NEED, FOUND, FAILED = 0, 1, 2
# connect() state slots
S_STAGE, S_N0, S_N1, S_TURN, S_LINK0, S_LINK1, S_DRAWN, S_MAX, S_SHORTCUT, S_REFINE = range(10)
STATE_SIZE = 10
# corner cutting: the fractions 1, 1/2, ... 1/16 of the way to the neighbours
CUT_TRIES = 5


@_leaf
def _nearest(nodes, n, q):
    best = np.inf
    out = 0
    for j in range(n):
        e0 = q[0] - nodes[j, 0]
        e1 = q[1] - nodes[j, 1]
        e2 = q[2] - nodes[j, 2]
        dd = e0 * e0 + e1 * e1 + e2 * e2
        if dd < best:
            best = dd
            out = j
    return out


@_leaf
def _steer(a, q, step, out):
    """Write into ``out`` the point one ``step`` from ``a`` towards ``q`` (``q`` itself
    if closer); True when that is ``q``."""
    d0, d1, d2 = q[0] - a[0], q[1] - a[1], q[2] - a[2]
    dist = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if dist <= step:
        out[0], out[1], out[2] = q[0], q[1], q[2]
        return True
    f = step / dist
    out[0], out[1], out[2] = a[0] + d0 * f, a[1] + d1 * f, a[2] + d2 * f
    return False


@_leaf
def _grow(samples, nodes, parents, state, step, geo, fpar, ipar, cstart, citems, mark, work, pts):
    """Process ``samples`` (S, 3) with RRT-Connect; the trees persist across calls.

    ``nodes`` (2, C, 3) / ``parents`` (2, C) hold tree 0 (rooted at the start) and tree 1
    (rooted at the goal); ``state`` their sizes (``S_N0``, ``S_N1``) and the tree to
    extend next (``S_TURN``). Per sample: EXTEND that tree one ``step`` towards the
    sample; if the edge is free, CONNECT the other tree towards the new node in steps
    until blocked or joined; then swap. Returns ``(code, used)``: code CONNECTED
    (``state[S_LINK0]``, ``state[S_LINK1]``: the nodes of trees 0 and 1 that meet), FULL
    (node arrays exhausted) or CONTINUE; ``used`` samples consumed. ``pts`` (2, 3):
    scratch for the new points (a leaf kernel, ``_kernels._leaf``, allocates nothing).
    """
    cap = nodes.shape[1]
    new = pts[0]
    nxt = pts[1]
    for s in range(samples.shape[0]):
        a = state[S_TURN]
        b = 1 - a
        q = samples[s]
        na = state[S_N0 + a]
        near = _nearest(nodes[a], na, q)
        _steer(nodes[a, near], q, step, new)
        if _edge_free(nodes[a, near], new, geo, fpar, ipar, cstart, citems, mark, work):
            if na >= cap:
                return FULL, s + 1
            for c in range(3):
                nodes[a, na, c] = new[c]
            parents[a, na] = near
            state[S_N0 + a] = na + 1
            cur = _nearest(nodes[b], state[S_N0 + b], new)
            while True:
                arrived = _steer(nodes[b, cur], new, step, nxt)
                if not _edge_free(nodes[b, cur], nxt, geo, fpar, ipar, cstart, citems, mark, work):
                    break
                nb = state[S_N0 + b]
                if nb >= cap:
                    return FULL, s + 1
                for c in range(3):
                    nodes[b, nb, c] = nxt[c]
                parents[b, nb] = cur
                state[S_N0 + b] = nb + 1
                cur = nb
                if arrived:
                    state[S_LINK0 + a] = na
                    state[S_LINK0 + b] = nb
                    state[S_TURN] = b
                    return CONNECTED, s + 1
        state[S_TURN] = b
    return CONTINUE, samples.shape[0]


@_leaf
def _farthest_free(p, i, geo, fpar, ipar, cstart, citems, mark, work):
    """The farthest vertex after ``i`` that vertex ``i`` sees with a free edge (``i + 1``
    when none farther does): the greedy shortcut's inner loop, a leaf kernel
    (``_kernels._leaf``)."""
    j = p.shape[0] - 1
    while j > i + 1:
        # the last blocker first, with scalars (the edge test would examine it first)
        if not _hint_blocks(p[i], p[j], geo, mark[geo.shape[0] + 1], fpar[6]) and _edge_free(
            p[i], p[j], geo, fpar, ipar, cstart, citems, mark, work
        ):
            break
        j -= 1
    return j


@njit(cache=True)
def _greedy_shortcut(p, geo, fpar, ipar, cstart, citems, mark, work):
    """Indices kept by the greedy shortcut: from each kept vertex, the farthest later
    vertex it sees with a free edge (the next one always: an edge of the path)."""
    n = p.shape[0]
    keep = np.empty(n, dtype=np.intp)
    keep[0] = 0
    k = 1
    i = np.int64(0)  # not the literal 0: that compiled _farthest_free once more
    while i < n - 1:
        j = _farthest_free(p, i, geo, fpar, ipar, cstart, citems, mark, work)
        keep[k] = j
        k += 1
        i = j
    return keep[:k].copy()


@_leaf
def polyline_length(p):
    """Length of the polyline ``p`` (N, 3), m (summed in order)."""
    total = 0.0
    for i in range(p.shape[0] - 1):
        d0, d1, d2 = p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1], p[i + 1, 2] - p[i, 2]
        total += np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return total


@njit(cache=True)
def densify(p, spacing):
    """The polyline with points inserted so that no edge is longer than ``spacing``."""
    n = p.shape[0]
    counts = np.empty(n - 1, dtype=np.intp)
    total = 1
    for i in range(n - 1):
        d = p[i + 1] - p[i]
        length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        counts[i] = max(1, int(np.ceil(length / spacing)))
        total += counts[i]
    out = np.empty((total, 3))
    out[0] = p[0]
    k = 1
    for i in range(n - 1):
        m = counts[i]
        for t in range(1, m + 1):
            out[k] = p[i] + (t / m) * (p[i + 1] - p[i])
            k += 1
    return out


@njit(cache=True)
def _shortcut(p, refine, spacing, geo, fpar, ipar, cstart, citems, mark, work):
    q = p[_greedy_shortcut(p, geo, fpar, ipar, cstart, citems, mark, work)]
    for _ in range(refine):
        if q.shape[0] <= 2 or not spacing > 0:
            break
        dense = densify(q, spacing)
        r = dense[_greedy_shortcut(dense, geo, fpar, ipar, cstart, citems, mark, work)]
        lr, lq = polyline_length(r), polyline_length(q)
        if lr > (1.0 - 1e-3) * lq:
            if lr < lq:
                q = r
            break
        q = r
    return q


@njit(cache=True)
def shortcut(p, refine, spacing, geo, fpar, ipar, cstart, citems):
    """Greedy shortcut, then up to ``refine`` densify-and-shortcut rounds (behind
    ``rrt.shortcut_path``)."""
    mark, work = scratch(geo.shape[0])
    return _shortcut(p, refine, spacing, geo, fpar, ipar, cstart, citems, mark, work)


@njit(cache=True)
def _corner_cut(q, geo, fpar, ipar, cstart, citems, mark, work):
    """One corner-cutting pass over the free polyline ``q``: each interior vertex ``v``
    (between the last vertex kept, ``a``, and the next one, ``c``) is dropped when ``a
    -> c`` is free, else replaced by the two points a fraction 1/2, 1/4, 1/8 or 1/16 of
    the way from ``v`` to ``a`` and to ``c`` when the edge between them is free, else
    kept. The new points lie on free edges, so every edge of the result is free.
    The reference is ``corner_cut`` of ``tests/reference.py``."""
    n = q.shape[0]
    out = np.empty((2 * n, 3))
    out[0] = q[0]
    m = 1
    x = np.empty(3)
    y = np.empty(3)
    for i in range(1, n - 1):
        t = 1.0
        kept = True
        for _ in range(CUT_TRIES):
            for k in range(3):
                x[k] = q[i, k] + t * (out[m - 1, k] - q[i, k])
                y[k] = q[i, k] + t * (q[i + 1, k] - q[i, k])
            if _edge_free(x, y, geo, fpar, ipar, cstart, citems, mark, work):
                if t < 1.0:
                    out[m] = x
                    out[m + 1] = y
                    m += 2
                kept = False
                break
            t *= 0.5
        if kept:
            out[m] = q[i]
            m += 1
    out[m] = q[n - 1]
    return out[: m + 1]


@njit(cache=True)
def _taut(p, rounds, geo, fpar, ipar, cstart, citems, mark, work):
    """The free polyline ``p`` pulled taut by up to ``rounds`` rounds of corner cutting
    (:func:`_corner_cut`) and greedy shortcut, stopping once a round shortens it by
    less than 0.1 %, and its length (m)."""
    q = p
    length = polyline_length(q)
    for _ in range(rounds):
        if q.shape[0] <= 2:
            break
        cut = _corner_cut(q, geo, fpar, ipar, cstart, citems, mark, work)
        q = cut[_greedy_shortcut(cut, geo, fpar, ipar, cstart, citems, mark, work)]
        before = length
        length = polyline_length(q)
        if length > (1.0 - 1e-3) * before:
            break
    return q, length


@njit(cache=True)
def taut_length(p, rounds, geo, fpar, ipar, cstart, citems):
    """Length (m) of the free polyline ``p`` pulled taut (:func:`_taut`): a gauge of the
    shortest path in its homotopy class, which the pre-plan's trees are compared by.
    Behind ``rrt.taut_length``."""
    mark, work = scratch(geo.shape[0])
    return _taut(p, rounds, geo, fpar, ipar, cstart, citems, mark, work)[1]


@njit(cache=True)
def taut_path(p, rounds, geo, fpar, ipar, cstart, citems):
    """The free polyline ``p`` pulled taut (:func:`_taut`), and its length (m):
    behind ``rrt.taut_path``."""
    mark, work = scratch(geo.shape[0])
    return _taut(p, rounds, geo, fpar, ipar, cstart, citems, mark, work)


@njit(cache=True)
def cut_waypoints(p, spacing):
    """Points every ``spacing`` of arc length along ``p``, ending at its last point (behind
    ``rrt.cut_waypoints``)."""
    n = p.shape[0]
    cum = np.zeros(n)
    for i in range(n - 1):
        d = p[i + 1] - p[i]
        cum[i + 1] = cum[i] + np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    total = cum[n - 1]
    s = np.arange(spacing, total - 1e-9 * max(total, 1.0), spacing)
    out = np.empty((s.shape[0] + 1, 3))
    for k in range(3):
        out[: s.shape[0], k] = np.interp(s, cum, p[:, k])
    out[s.shape[0]] = p[n - 1]
    return out


@njit(cache=True)
def _trees(nodes, parents, state):
    """Both trees as one node list: tree 1's indices shifted after tree 0's."""
    n0, n1 = state[S_N0], state[S_N1]
    out = np.empty((n0 + n1, 3))
    par = np.empty(n0 + n1, dtype=np.intp)
    for i in range(n0):
        out[i] = nodes[0, i]
        par[i] = parents[0, i]
    for i in range(n1):
        out[n0 + i] = nodes[1, i]
        par[n0 + i] = parents[1, i] + n0 if parents[1, i] >= 0 else -1
    return out, par


@njit(cache=True)
def straight_free(p0, pg, geo, fpar, ipar, cstart, citems):
    """True when ``p0`` is in the bounds and the segment ``p0 -> pg`` is free."""
    for k in range(3):
        if p0[k] < fpar[k] or p0[k] > fpar[3 + k]:
            return False
    return edge_free(p0, pg, geo, fpar, ipar, cstart, citems)


@njit(cache=True)
def straight_result(p0, pg, spacing):
    """Tree nodes and parents, raw path, path, waypoints and length (m) of the straight
    pre-plan."""
    straight = np.empty((2, 3))
    straight[0] = p0
    straight[1] = pg
    par = np.empty(2, dtype=np.intp)
    par[0], par[1] = -1, 0
    wps = cut_waypoints(straight, spacing)
    return straight.copy(), par, straight, straight.copy(), wps, polyline_length(straight)


@njit(cache=True)
def connect(u, p0, pg, nodes, parents, state, step, spacing, geo, fpar, ipar, cstart, citems):
    """The compiled RRT-Connect pre-plan (after the straight test), fed with samples by
    the caller, one call per chunk.

    The first call (``state[S_STAGE]`` 0) roots the trees at ``p0`` and ``pg`` (m).
    Each call scales its ``u`` (S, 3) uniform [0, 1) draws into the bounds and grows the
    trees (:func:`_grow`); on connection the path is backtracked, shortcut
    (``state[S_SHORTCUT]``, ``state[S_REFINE]`` rounds with ``step`` as their spacing)
    and cut into waypoints every ``spacing`` (m). Returns ``(code, tree nodes, tree
    parents, raw path, path, waypoints, the path's length in m)``: code NEED (call again
    with more samples; the arrays are empty), FOUND or FAILED (``state[S_DRAWN]``
    reached ``state[S_MAX]`` or the trees filled up).
    """
    empty = np.empty((0, 3))
    mark, work = scratch(geo.shape[0])
    if state[S_STAGE] == 0:
        state[S_STAGE] = 1
        nodes[0, 0] = p0
        nodes[1, 0] = pg
        parents[0, 0] = -1
        parents[1, 0] = -1
        state[S_N0], state[S_N1], state[S_TURN] = 1, 1, 0
    samples = np.empty(u.shape)
    for i in range(u.shape[0]):
        for k in range(3):
            # as Generator.uniform(lo, hi) computes it from the same draws
            samples[i, k] = fpar[k] + (fpar[3 + k] - fpar[k]) * u[i, k]
    code, used = _grow(
        samples, nodes, parents, state, step, geo, fpar, ipar, cstart, citems, mark, work,
        np.empty((2, 3)),
    )  # fmt: skip
    state[S_DRAWN] += used
    if code == CONTINUE and state[S_DRAWN] < state[S_MAX]:
        return NEED, empty, np.empty(0, dtype=np.intp), empty, empty, empty, 0.0
    tn, tp = _trees(nodes, parents, state)
    if code != CONNECTED:
        return FAILED, tn, tp, empty, empty, empty, 0.0
    # tree 0 runs start -> meeting node, tree 1 meeting node -> goal; the node is in both
    c0 = 0
    i = state[S_LINK0]
    while i >= 0:
        c0 += 1
        i = parents[0, i]
    c1 = 0
    i = state[S_LINK1]
    while i >= 0:
        c1 += 1
        i = parents[1, i]
    raw = np.empty((c0 + c1 - 1, 3))
    i = state[S_LINK0]
    for k in range(c0 - 1, -1, -1):
        raw[k] = nodes[0, i]
        i = parents[0, i]
    i = parents[1, state[S_LINK1]]
    for k in range(c0, c0 + c1 - 1):
        raw[k] = nodes[1, i]
        i = parents[1, i]
    path = raw
    if state[S_SHORTCUT] != 0:
        if raw.shape[0] > 2:
            path = _shortcut(
                raw, state[S_REFINE], step, geo, fpar, ipar, cstart, citems, mark, work
            )
        else:
            path = raw.copy()
    wps = cut_waypoints(path, spacing) if path.shape[0] >= 2 else path.copy()
    return FOUND, tn, tp, raw, path, wps, polyline_length(path)


@njit(cache=True)
def straight_flown(p0, pg, spacing, geo, fpar, ipar, cstart, citems, prm, max_steps):
    """:func:`straight_result`, then the roll-out of its waypoints
    (``_kernels.rollout`` with the kernel parameters ``prm`` and ``max_steps``) in the
    same call: a compiled call less per plan. Returns straight_result's outputs and
    ``(status code, positions, velocities)``."""
    nodes, parents, raw, path, wps, length = straight_result(p0, pg, spacing)
    st, pos, vel = rollout(p0, pg, wps, geo, fpar, ipar, cstart, citems, prm, max_steps)
    return nodes, parents, raw, path, wps, length, st, pos, vel


@njit(cache=True)
def connect_flown(
    u, p0, pg, nodes, parents, state, step, spacing, geo, fpar, ipar, cstart, citems, limit,
    prm, max_steps,
):  # fmt: skip
    """:func:`connect`, then, when it finds a route no longer than ``limit`` (m), the
    roll-out of its waypoints (``_kernels.rollout`` with ``prm`` and ``max_steps``) in
    the same call. Returns connect's outputs and ``(status code, positions,
    velocities)``: code -1 and empty arrays when nothing was flown."""
    code, tn, tp, raw, path, wps, length = connect(
        u, p0, pg, nodes, parents, state, step, spacing, geo, fpar, ipar, cstart, citems
    )
    if code == FOUND and length <= limit:
        st, pos, vel = rollout(p0, pg, wps, geo, fpar, ipar, cstart, citems, prm, max_steps)
        return code, tn, tp, raw, path, wps, length, st, pos, vel
    none = np.empty((0, 3))
    return code, tn, tp, raw, path, wps, length, -1, none, none.copy()


@njit(cache=True)
def probe_flown(
    p0, pg, spacing, geo, fpar, ipar, cstart, citems, probe_prm, probe_steps, limit, prm,
    max_steps,
):  # fmt: skip
    """The APF probe (``planners._probe``, Reading 23): the roll-out from ``p0`` to ``pg``
    (m) with ``probe_prm`` and no waypoints, for at most ``probe_steps`` steps. When it
    reaches and its end joins the goal with a free edge, that trajectory plus the goal
    is greedily shortcut into a route and cut into waypoints every ``spacing`` (m); when
    the route is no longer than ``limit`` (m) and ``max_steps`` > 0, the roll-out of
    those waypoints with ``prm`` follows in the same call.

    Returns ``(found, trajectory, route, waypoints, route length in m, status code,
    positions, velocities)``: code -1 and empty arrays when nothing was flown; an empty
    route when not found. The trajectory's steps were each checked by the roll-out, so
    the shortcut takes them as free edges."""
    none = np.empty((0, 3))
    st, traj, _ = rollout(p0, pg, none, geo, fpar, ipar, cstart, citems, probe_prm, probe_steps)
    mark, work = scratch(geo.shape[0])
    n = traj.shape[0]
    end = traj[n - 1]
    joins = st == REACHED and _edge_free(end, pg, geo, fpar, ipar, cstart, citems, mark, work)
    if not joins:
        return False, traj, none, none.copy(), 0.0, -1, none.copy(), none.copy()
    line = np.empty((n + 1, 3))
    line[:n] = traj
    line[n] = pg
    route = line[_greedy_shortcut(line, geo, fpar, ipar, cstart, citems, mark, work)]
    wps = cut_waypoints(route, spacing)
    length = polyline_length(route)
    if length <= limit and max_steps > 0:
        code, pos, vel = rollout(p0, pg, wps, geo, fpar, ipar, cstart, citems, prm, max_steps)
        return True, traj, route, wps, length, code, pos, vel
    return True, traj, route, wps, length, -1, none.copy(), none.copy()


@njit(cache=True)
def overflight_flown(
    p0, pg, level, rounds, spacing, geo, fpar, ipar, cstart, citems, limit, prm, max_steps
):  # fmt: skip
    """The overflight (``planners._overflight``, Reading 24): straight up from ``p0`` to
    the altitude ``level`` (m), level to above ``pg``, straight down onto it. When its
    three edges are free, that route is pulled taut (:func:`_taut`, ``rounds``) and cut
    into waypoints every ``spacing`` (m); when the pulled route is no longer than
    ``limit`` (m) and ``max_steps`` > 0, the roll-out of those waypoints with ``prm``
    follows in the same call.

    Returns ``(found, route, waypoints, route length in m, status code, positions,
    velocities)``: code -1 and empty arrays when nothing was flown; an empty route when
    an edge is blocked."""
    none = np.empty((0, 3))
    line = np.empty((4, 3))
    line[0] = p0
    line[1] = p0
    line[1, 2] = level
    line[2] = pg
    line[2, 2] = level
    line[3] = pg
    mark, work = scratch(geo.shape[0])
    for k in range(3):
        if line[0, k] < fpar[k] or line[0, k] > fpar[3 + k]:
            return False, none, none.copy(), 0.0, -1, none.copy(), none.copy()
    for i in range(3):
        if not _edge_free(line[i], line[i + 1], geo, fpar, ipar, cstart, citems, mark, work):
            return False, none, none.copy(), 0.0, -1, none.copy(), none.copy()
    route, length = _taut(line, rounds, geo, fpar, ipar, cstart, citems, mark, work)
    wps = cut_waypoints(route, spacing)
    if length <= limit and max_steps > 0:
        code, pos, vel = rollout(p0, pg, wps, geo, fpar, ipar, cstart, citems, prm, max_steps)
        return True, route, wps, length, code, pos, vel
    return True, route, wps, length, -1, none.copy(), none.copy()
