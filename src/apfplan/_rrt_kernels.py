"""Compiled (numba) twins of the RRT-Connect pre-planner and the path shortcut.

Private: called by :mod:`apfplan.rrt`, which holds the pure-Python reference of the
same steps (``APFPLAN_BACKEND=numpy``); ``tests/test_rrt.py`` checks the two agree.
Edges are tested exactly: every shape whose bounding sphere comes within the clearance
of the segment is measured with the exact segment distance (``_kernels``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from apfplan._kernels import _segment_min_dist_one

# grow() outcome codes
CONTINUE, CONNECTED, FULL = 0, 1, 2


@njit(cache=True)
def edge_free(a, b, center, half, rounding, radial, brad, every, clearance, lo, hi):
    """True when segment a -> b stays in the bounds (``a`` is inside) and farther than
    ``clearance`` from every shape (exact)."""
    for j in range(3):
        if b[j] < lo[j] or b[j] > hi[j]:
            return False
    return _segment_min_dist_one(a, b, center, half, rounding, radial, brad, every, clearance) > (
        clearance
    )


@njit(cache=True)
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


@njit(cache=True)
def _steer(a, q, step):
    d = q - a
    dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if dist <= step:
        return q.copy(), True
    return a + d * (step / dist), False


@njit(cache=True)
def grow(
    samples,
    nodes,
    parents,
    counts,
    link,
    step,
    center,
    half,
    rounding,
    radial,
    brad,
    clearance,
    lo,
    hi,
):
    """Process ``samples`` (S, 3) with RRT-Connect; the trees persist across calls.

    ``nodes`` (2, C, 3) / ``parents`` (2, C) hold tree 0 (rooted at the start) and tree 1
    (rooted at the goal), ``counts`` (3,) their sizes and the tree to extend next. Per
    sample: EXTEND that tree one ``step`` towards the sample; if the edge is free, CONNECT
    the other tree towards the new node in steps until blocked or joined; then swap.
    Returns ``(code, used)``: code CONNECTED (``link`` = [node in tree 0, node in tree
    1] that meet), FULL (node arrays exhausted) or CONTINUE; ``used`` samples consumed.
    """
    every = np.arange(center.shape[0])
    cap = nodes.shape[1]
    for s in range(samples.shape[0]):
        a = counts[2]
        b = 1 - a
        q = samples[s]
        na = counts[a]
        near = _nearest(nodes[a], na, q)
        new, _ = _steer(nodes[a, near], q, step)
        if edge_free(
            nodes[a, near], new, center, half, rounding, radial, brad, every, clearance, lo, hi
        ):
            if na >= cap:
                return FULL, s + 1
            nodes[a, na] = new
            parents[a, na] = near
            counts[a] = na + 1
            cur = _nearest(nodes[b], counts[b], new)
            while True:
                nxt, arrived = _steer(nodes[b, cur], new, step)
                if not edge_free(
                    nodes[b, cur],
                    nxt,
                    center,
                    half,
                    rounding,
                    radial,
                    brad,
                    every,
                    clearance,
                    lo,
                    hi,
                ):
                    break
                nb = counts[b]
                if nb >= cap:
                    return FULL, s + 1
                nodes[b, nb] = nxt
                parents[b, nb] = cur
                counts[b] = nb + 1
                cur = nb
                if arrived:
                    link[a] = na
                    link[b] = nb
                    counts[2] = b
                    return CONNECTED, s + 1
        counts[2] = b
    return CONTINUE, samples.shape[0]


@njit(cache=True)
def greedy_shortcut(p, center, half, rounding, radial, brad, clearance, lo, hi):
    """Indices kept by the greedy shortcut: from each kept vertex, the farthest later
    vertex it sees with a free edge (the next one always: an edge of the path)."""
    every = np.arange(center.shape[0])
    n = p.shape[0]
    keep = np.empty(n, dtype=np.intp)
    keep[0] = 0
    k = 1
    i = 0
    while i < n - 1:
        j = n - 1
        while j > i + 1:
            if edge_free(
                p[i], p[j], center, half, rounding, radial, brad, every, clearance, lo, hi
            ):
                break
            j -= 1
        keep[k] = j
        k += 1
        i = j
    return keep[:k].copy()


@njit(cache=True)
def _length(p):
    total = 0.0
    for i in range(p.shape[0] - 1):
        d = p[i + 1] - p[i]
        total += np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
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
def shortcut(p, refine, spacing, center, half, rounding, radial, brad, clearance, lo, hi):
    """Greedy shortcut, then up to ``refine`` densify-and-shortcut rounds (the compiled
    twin of ``rrt.shortcut_path``)."""
    q = p[greedy_shortcut(p, center, half, rounding, radial, brad, clearance, lo, hi)]
    for _ in range(refine):
        if q.shape[0] <= 2 or not spacing > 0:
            break
        dense = densify(q, spacing)
        r = dense[greedy_shortcut(dense, center, half, rounding, radial, brad, clearance, lo, hi)]
        lr, lq = _length(r), _length(q)
        if lr > (1.0 - 1e-3) * lq:
            if lr < lq:
                q = r
            break
        q = r
    return q


@njit(cache=True)
def cut_waypoints(p, spacing):
    """Points every ``spacing`` of arc length along ``p``, ending at its last point (the
    compiled twin of ``rrt.cut_waypoints``)."""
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
