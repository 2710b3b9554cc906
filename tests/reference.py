"""The numpy and Python references of the compiled engine, for the agreement tests.

The package computes with one engine, the numba kernels (``apfplan._engine.kernels``,
``apfplan._engine.rrt_kernels``). Each function here takes the same steps in numpy or plain
Python (the package's own twins until issue 17), and the tests compare the two on
built-in and random worlds: to rounding for the distances and the roll-out, bit for
bit for the trees. A reference's world queries (``World.segments_free``,
``World.obstacles_near``) are the world's own, as they were for the twins; the shape
queries below, on the numpy distances of ``reference_maths.py``, are their references,
and the roll-out's fields, turns, gradient step and homing test are
``reference_maths.py``'s too.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from reference_maths import (
    approach_factor,
    goal_in_turn_circle,
    gradient_step,
    heading_step,
    homing,
    improved_force,
    segment_distance,
    signed_distance_and_gradient,
    traditional_force,
    wall_force,
)

from apfplan.core.geometry import FloatArray, ShapeArrays
from apfplan.core.params import ResolvedParams
from apfplan.core.result import RRTResult, Status
from apfplan.core.world import World
from apfplan.planning.planners import (
    Strategy,
    approach_active,
    follows_from_start,
)
from apfplan.planning.rrt import _CHUNK, path_length

# ------------------------------------------------- shape queries (apfplan.core.world's)


def segment_gap(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """(S, M) distance from segments to points ``c`` (M, 3)."""
    ab = (b - a)[:, None, :]
    ac = c[None, :, :] - a[:, None, :]
    den = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum(ac * ab, axis=-1) / den, 0.0, 1.0)
    e = ac - t[..., None] * ab
    return np.asarray(np.sqrt(np.sum(e * e, axis=-1)))


def sd_grad_point(p: FloatArray, shapes: ShapeArrays) -> tuple[FloatArray, FloatArray]:
    """Signed distance (K,) and gradient (K, 3) of one point to K shapes, m."""
    d, g = signed_distance_and_gradient(p[None], shapes)
    return d[0], g[0]


def segment_distance_pairs(a: FloatArray, b: FloatArray, shapes: ShapeArrays) -> FloatArray:
    """Exact distance (K,) from segment k to shape k, m."""
    return segment_distance(a, b, shapes)


def segments_min_distance(
    a: FloatArray, b: FloatArray, shapes: ShapeArrays, brad: FloatArray, margin: float
) -> FloatArray:
    """Exact distance (S,) to the nearest shape within ``margin`` of each segment, m."""
    out = np.full(len(a), np.inf)
    if len(shapes) == 0 or len(a) == 0:
        return out
    gap = segment_gap(a, b, shapes.center) - brad[None, :]
    seg, obs = np.nonzero(gap <= margin)
    if len(seg):
        d = segment_distance(a[seg], b[seg], shapes.take(obs))
        np.minimum.at(out, seg, d)
    return out


def near_point(
    p: FloatArray, shapes: ShapeArrays, brad: FloatArray, radius: float
) -> NDArray[np.intp]:
    """Indices of shapes whose bounding sphere is within ``radius`` (m) of ``p``."""
    gap = np.linalg.norm(shapes.center - p, axis=1) - brad
    return np.flatnonzero(gap <= radius).astype(np.intp)


def nearest_shape(points: FloatArray, shapes: ShapeArrays) -> tuple[FloatArray, NDArray[np.intp]]:
    """Signed distance (N,) to the nearest shape and its index (N,)."""
    sd, _ = signed_distance_and_gradient(points, shapes)
    idx = np.argmin(sd, axis=1)
    return sd[np.arange(len(points)), idx], idx.astype(np.intp)


def nearest_nodes(samples: FloatArray, nodes: FloatArray, n: int) -> NDArray[np.intp]:
    """Index of the nearest of ``nodes[:n]`` (N, 3) for each sample."""
    diff = samples[:, None, :] - nodes[None, :n, :]
    d2 = np.einsum("ijk,ijk->ij", diff, diff)
    return np.asarray(np.argmin(d2, axis=1), dtype=np.intp)


# ----------------------------------------------------------- roll-out (planners)


def rollout_numpy(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    waypoints: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
) -> tuple[Status, FloatArray, FloatArray]:
    """:func:`apfplan.planning.planners.rollout` in numpy, step by step: the same outcome,
    positions and velocities as the compiled roll-out (``_kernels.rollout``) to
    rounding."""
    v, dt = params.vehicle.speed, params.vehicle.dt
    rho0 = params.field.rho0
    step_len = v * dt
    floor = params.field.force_floor * rho0
    influence = 2.0 * rho0 if strategy.improved_fields else rho0
    shield = params.field.goal_shield if params.field.goal_shielding else None
    clearance = world.clearance
    max_steps = params.budget.max_steps
    window = max(2, math.ceil(params.stuck.stuck_window / step_len))
    reach_wp = 0.5 * params.guidance.waypoint_spacing
    use_heading = params.vehicle.kinematics == "heading"
    by_approach = approach_active(params, strategy)
    max_turn = params.vehicle.max_turn_rate
    lo, hi = world.bounds.lo, world.bounds.hi

    # neighbour list: obstacles within influence + skin of the last query point
    skin = max(influence, 10.0 * step_len)
    cache_at = np.full(3, np.inf)
    cand = world.shapes.take(np.zeros(0, dtype=np.intp))

    positions = np.empty((max_steps + 2, 3))
    velocities = np.empty((max_steps + 2, 3))
    att_dist = np.empty(max_steps + 2)
    p = start.copy()
    # attracting to waypoints instead of the goal
    pulls = follows_from_start(params, strategy)
    following = pulls and len(waypoints) > 0
    wp = 0
    attractor = waypoints[0] if following else goal
    # Reading 21: along the route when following it from take-off
    heading = (attractor if following and params.guidance.takeoff_along_route else goal) - p
    hn = float(np.linalg.norm(heading))
    if not hn > 0:
        heading, hn = goal - p, float(np.linalg.norm(goal - p))
    heading = heading / hn if hn > 0 else np.array([1.0, 0.0, 0.0])
    positions[0] = p
    att_dist[0] = float(np.linalg.norm(attractor - p))
    last_switch = 0
    escapes = 0
    flying_out = False
    max_escapes = len(waypoints) + 3
    status = Status.TIMEOUT
    first_velocity: FloatArray | None = None
    k = 0
    while k < max_steps:
        if float(np.linalg.norm(p - cache_at)) > skin:
            cache_at = p.copy()
            cand = world.shapes.take(world.obstacles_near(p, influence + clearance + skin))
        if len(cand):
            sd, normals = sd_grad_point(p, cand)
            d = sd - clearance
        else:
            d, normals = np.zeros(0), np.zeros((0, 3))
        walls = (
            wall_force(p, lo, hi, params.field.k_rep, params.vehicle.scale, floor)
            if params.field.bounds_repulsion
            else None
        )
        if strategy.improved_fields:
            approach = approach_factor(d, normals, heading, rho0) if by_approach else None
            force = improved_force(
                p, attractor, goal, d, normals, params.field.k_att, params.field.k_rep, rho0, floor,
                shield, walls, approach,
            )  # fmt: skip
        else:
            force = traditional_force(
                p, attractor, d, normals, params.field.k_att, params.field.k_rep, rho0, floor, walls
            )
        if use_heading:
            dmin = float(np.min(d)) if len(d) else math.inf
            # Reading 19: out of the turning circle until the goal is a step outside it
            margin = step_len if flying_out and params.vehicle.goal_homing else 0.0
            flying_out = params.vehicle.goal_capture and goal_in_turn_circle(
                p, heading, goal, attractor, dmin, influence, v, max_turn, lo, hi, margin
            )
            if flying_out:
                p_new = p + (v * dt) * heading
            else:
                full = params.vehicle.goal_homing and homing(attractor, goal, dmin, influence)
                p_new, heading = heading_step(
                    p, heading, force, v, dt, max_turn, full, params.vehicle.backward_turn
                )
        else:
            p_new, heading = gradient_step(p, heading, force, v, dt)
        if first_velocity is None:
            first_velocity = v * heading
        # exact check only when an obstacle could be within one step (distance is 1-Lipschitz)
        near = len(d) > 0 and float(np.min(d)) <= step_len
        if not world.bounds.contains(p_new)[0]:
            status = Status.OUT_OF_BOUNDS
            break
        if near and not world.segments_free(p, p_new)[0]:
            status = Status.COLLIDED
            break
        k += 1
        velocities[k] = v * heading
        # reached: the step passes within tolerance of the goal -> end at the closest point
        seg = p_new - p
        t = float(np.clip((goal - p) @ seg / (seg @ seg), 0.0, 1.0))
        closest = p + t * seg
        if float(np.linalg.norm(goal - closest)) <= params.guidance.goal_tolerance:
            positions[k] = closest
            status = Status.REACHED
            break
        p = p_new
        positions[k] = p
        if strategy.guided and following:
            while wp < len(waypoints) - 1 and np.linalg.norm(waypoints[wp] - p) < reach_wp:
                wp += 1
                last_switch = k
            if k % 5 == 0 and pulls:
                # string-pull: the farthest of the next few waypoints in plain sight
                # (exact test with the clearance)
                lookahead = params.guidance.follow_lookahead
                ahead = waypoints[wp + 1 : min(len(waypoints), wp + 1 + lookahead)]
                if len(ahead):
                    seen = world.segments_free(np.broadcast_to(p, (len(ahead), 3)), ahead)
                    if seen.any():
                        wp = wp + 1 + int(np.flatnonzero(seen)[-1])
                        last_switch = k
            attractor = waypoints[wp]
            # back to the goal once the straight line to it feels no repulsion at all
            if k % 5 == 0 and world.segments_free(p, goal, extra=influence)[0]:
                following, attractor, last_switch = False, goal, k
            elif wp == len(waypoints) - 1:
                following, attractor = False, goal
        att_dist[k] = float(np.linalg.norm(attractor - p))
        if k - last_switch >= window:
            progress = att_dist[k - window] - att_dist[k]
            if progress < params.stuck.stuck_progress * window * step_len:
                if not strategy.guided or escapes >= max_escapes or len(waypoints) == 0:
                    status = Status.STUCK
                    break
                escapes += 1
                if following:
                    wp = min(wp + 1, len(waypoints) - 1)
                else:
                    nearest = int(np.argmin(np.linalg.norm(waypoints - p, axis=1)))
                    wp = min(nearest + 1, len(waypoints) - 1)
                    following = True
                # prefer the farthest waypoint in plain sight: one behind a wall pulls the
                # UAV into that wall (a cup trap), so never aim past what it can see
                reach = params.stuck.escape_reach  # ALL_WAYPOINTS: more than any path
                lo_j, hi_j = max(0, wp - reach), min(len(waypoints) - 1, wp + reach)
                span = waypoints[lo_j : hi_j + 1]
                seen = world.segments_free(np.broadcast_to(p, (len(span), 3)), span)
                if seen.any():
                    wp = lo_j + int(np.flatnonzero(seen)[-1])
                attractor = waypoints[wp]
                last_switch = k
                att_dist[k] = float(np.linalg.norm(attractor - p))
    velocities[0] = first_velocity if first_velocity is not None else v * heading
    n = k + 1
    return status, positions[:n].copy(), velocities[:n].copy()


# ------------------------------------------- pre-plan (rrt: RRT-Connect, paths)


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
    """``rrt.rrt_connect`` in Python and numpy: :func:`connect` on its arguments."""
    p0 = np.asarray(start, dtype=np.float64).reshape(3)
    pg = np.asarray(goal, dtype=np.float64).reshape(3)
    spacing = spacing if spacing is not None else step
    return connect(world, p0, pg, rng, step, max_iter, spacing, shortcut, refine)


def connect(
    world: World,
    p0: FloatArray,
    pg: FloatArray,
    rng: np.random.Generator,
    step: float,
    max_iter: int,
    spacing: float,
    shortcut: bool,
    refine: int,
) -> RRTResult:
    """The RRT-Connect growth, shortcut and waypoints of ``rrt.connect_flown`` in
    Python and numpy, from ``p0`` to ``pg`` (m): the same trees from the same ``rng``."""
    if world.segments_free(p0, pg)[0]:
        straight = np.vstack([p0, pg])
        nodes = straight.copy()
        return RRTResult(
            True, nodes, np.array([-1, 0], dtype=np.intp), straight, straight.copy(),
            cut_waypoints(straight, spacing), 0,
        )  # fmt: skip
    lo, hi = world.bounds.lo, world.bounds.hi
    cap = 2 * max_iter + 2
    nodes = np.empty((2, cap, 3))
    parents = np.empty((2, cap), dtype=np.intp)
    nodes[0, 0], nodes[1, 0] = p0, pg
    parents[:, 0] = -1
    counts = np.array([1, 1, 0], dtype=np.intp)
    link = np.full(2, -1, dtype=np.intp)
    drawn, code = 0, 0
    while drawn < max_iter:
        samples = rng.uniform(lo, hi, size=(min(_CHUNK, max_iter - drawn), 3))
        code, used = grow(world, samples, nodes, parents, counts, link, step)
        drawn += used
        if code != 0:
            break
    n0, n1 = int(counts[0]), int(counts[1])
    tree_nodes = np.vstack([nodes[0, :n0], nodes[1, :n1]])
    tree_parents = np.concatenate(
        [parents[0, :n0], np.where(parents[1, :n1] >= 0, parents[1, :n1] + n0, -1)]
    )
    if code != 1:
        empty = np.zeros((0, 3))
        return RRTResult(False, tree_nodes, tree_parents, empty, empty, empty, drawn)
    halves = []
    for t in (0, 1):
        chain, i = [], int(link[t])
        while i >= 0:
            chain.append(nodes[t, i])
            i = int(parents[t, i])
        halves.append(np.array(chain))
    # tree 0 runs start -> meeting node, tree 1 meeting node -> goal; the node is in both
    raw = np.vstack([halves[0][::-1], halves[1][1:]])
    path = shortcut_path(world, raw, refine=refine, spacing=step) if shortcut else raw
    wps = cut_waypoints(path, spacing)
    return RRTResult(True, tree_nodes, tree_parents, raw, path, wps, drawn)


def grow(
    world: World,
    samples: FloatArray,
    nodes: FloatArray,
    parents: NDArray[np.intp],
    counts: NDArray[np.intp],
    link: NDArray[np.intp],
    step: float,
) -> tuple[int, int]:
    """``_rrt_kernels._grow`` in Python: the samples, in order, extend and connect the
    trees (one edge test per call). Returns (code: 0 samples used up, 1 met, 2 full;
    samples used)."""
    cap = nodes.shape[1]

    def nearest(t: int, q: FloatArray) -> int:
        d = nodes[t, : counts[t]] - q
        return int(np.argmin(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]))

    def steer(a: FloatArray, q: FloatArray) -> tuple[FloatArray, bool]:
        d = q - a
        dist = float(np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
        return (q.copy(), True) if dist <= step else (a + d * (step / dist), False)

    def free(a: FloatArray, b: FloatArray) -> bool:
        return bool(world.segments_free(a, b)[0])

    for s in range(len(samples)):
        a = int(counts[2])
        b = 1 - a
        near = nearest(a, samples[s])
        new, _ = steer(nodes[a, near], samples[s])
        if free(nodes[a, near], new):
            na = int(counts[a])
            if na >= cap:
                return 2, s + 1
            nodes[a, na], parents[a, na], counts[a] = new, near, na + 1
            cur = nearest(b, new)
            while True:
                nxt, arrived = steer(nodes[b, cur], new)
                if not free(nodes[b, cur], nxt):
                    break
                nb = int(counts[b])
                if nb >= cap:
                    return 2, s + 1
                nodes[b, nb], parents[b, nb], counts[b] = nxt, cur, nb + 1
                cur = nb
                if arrived:
                    link[a], link[b], counts[2] = na, nb, b
                    return 1, s + 1
        counts[2] = b
    return 0, len(samples)


def shortcut_path(
    world: World, path: ArrayLike, refine: int = 0, spacing: float | None = None
) -> FloatArray:
    """``rrt.shortcut_path``: greedy shortcut, then up to ``refine`` densify-and-shortcut
    rounds (points every ``spacing`` m), stopping once a round shortens the path by
    less than 0.1 %."""
    p = greedy_shortcut(world, np.asarray(path, dtype=np.float64))
    for _ in range(refine):
        if len(p) <= 2 or spacing is None or not spacing > 0:
            break
        dense = densify(p, spacing)
        q = greedy_shortcut(world, dense)
        if path_length(q) > (1.0 - 1e-3) * path_length(p):
            if path_length(q) < path_length(p):
                p = q
            break
        p = q
    return p


def greedy_shortcut(world: World, p: FloatArray) -> FloatArray:
    """From each kept vertex of ``p`` jump to the farthest vertex it sees."""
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


def densify(p: FloatArray, spacing: float) -> FloatArray:
    """The polyline with points inserted so that no edge is longer than ``spacing``."""
    out = [p[:1]]
    for a, b in itertools.pairwise(p):
        n = max(1, int(np.ceil(float(np.linalg.norm(b - a)) / spacing)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def taut_length(world: World, path: ArrayLike, rounds: int) -> float:
    """``rrt.taut_length``: the length (m) of :func:`taut_path`'s path."""
    return taut_path(world, np.asarray(path, dtype=np.float64), rounds)[1]


#: corner cutting moves a vertex 1, 1/2, ... 1/16 of the way to its neighbours
CUT_FRACTIONS = (1.0, 0.5, 0.25, 0.125, 0.0625)


def taut_path(world: World, p: FloatArray, rounds: int) -> tuple[FloatArray, float]:
    """``rrt.taut_path``: ``rounds`` rounds of corner cutting and greedy shortcut,
    stopping once a round shortens ``p`` by less than 0.1 %; the path and its length."""
    length = path_length(p)
    for _ in range(rounds):
        if len(p) <= 2:
            break
        p = greedy_shortcut(world, corner_cut(world, p))
        before, length = length, path_length(p)
        if length > (1.0 - 1e-3) * before:
            break
    return p, length


def corner_cut(world: World, q: FloatArray) -> FloatArray:
    """One corner-cutting pass (:func:`taut_path`); every edge of the result is free."""
    out = [q[0]]
    for i in range(1, len(q) - 1):
        v, c = q[i], q[i + 1]
        for t in CUT_FRACTIONS:
            x, y = v + t * (out[-1] - v), v + t * (c - v)
            if world.segments_free(x, y)[0]:
                if t < 1.0:
                    out += [x, y]
                break
        else:
            out.append(v)
    out.append(q[-1])
    return np.array(out)


def cut_waypoints(path: ArrayLike, spacing: float) -> FloatArray:
    """``rrt.cut_waypoints``: points every ``spacing`` (m) of arc length along ``path``,
    ending at its last point."""
    p = np.asarray(path, dtype=np.float64)
    if len(p) < 2:
        return p.copy()
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    s = np.arange(spacing, total - 1e-9 * max(total, 1.0), spacing)
    pts = np.column_stack([np.interp(s, cum, p[:, k]) for k in range(3)])
    return np.vstack([pts, p[-1:]])


def path_free(world: World, path: ArrayLike) -> bool:
    """``World.path_free``: every segment of the polyline passes the exact test."""
    p = np.atleast_2d(np.asarray(path, dtype=np.float64))
    if len(p) == 1:
        return bool(world.points_free(p)[0])
    return bool(np.all(world.segments_free(p[:-1], p[1:])))


# ------------------------------------ the probe and the overflight (Readings 23-24)


def probe(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
    pp: ResolvedParams,
) -> tuple[RRTResult | None, float]:
    """``planners._probe`` without a flight: ``strategy``'s field flown goal first with
    the probe's parameters ``pp`` (:func:`rollout_numpy`); where it reaches and its end
    sees the goal, its trajectory plus the goal, greedily shortcut and cut into
    waypoints, and that route's length (m). (None, 0.0) where it fails."""
    status, traj, _ = rollout_numpy(world, start, goal, np.zeros((0, 3)), pp, strategy)
    if not (status is Status.REACHED and bool(world.segments_free(traj[-1], goal)[0])):
        return None, 0.0
    route = shortcut_path(world, np.vstack([traj, goal]))
    wps = cut_waypoints(route, params.guidance.waypoint_spacing)
    parents = np.arange(-1, len(traj) - 1, dtype=np.intp)
    found = RRTResult(True, traj, parents, traj, route, wps, 0, "apf-probe")
    return found, path_length(route)


def overflight(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
) -> tuple[RRTResult | None, float]:
    """``planners._overflight`` without a flight: up to the transit altitude, level,
    down onto the goal; where free, pulled taut and cut into waypoints, and its pulled
    length (m). (None, 0.0) where blocked or an end is at or above that altitude."""
    reach = params.field.rho0 * (2.0 if strategy.improved_fields else 1.0)
    level = world.bounds.hi[2] - reach
    if level <= max(start[2], goal[2]):
        return None, 0.0
    line = np.array([start, [start[0], start[1], level], [goal[0], goal[1], level], goal])
    if not path_free(world, line):
        return None, 0.0
    route, length = taut_path(world, line, params.preplan.overflight_taut)
    wps = cut_waypoints(route, params.guidance.waypoint_spacing)
    parents = np.arange(-1, len(line) - 1, dtype=np.intp)
    return RRTResult(True, line, parents, line, route, wps, 0, "overflight"), float(length)
