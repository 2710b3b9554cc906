"""Figures of merit of a trajectory (polyline of samples)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from apfplan.core.geometry import FloatArray
from apfplan.core.result import Metrics
from apfplan.core.world import World, edge_grid

TURN_THRESHOLD_DEG = 15.0


def turn_angles(positions: ArrayLike) -> FloatArray:
    """Heading change (rad) at each interior vertex of a polyline, zero-length steps skipped.

    >>> turn_angles([[0, 0, 0], [1, 0, 0], [1, 1, 0]]).round(6).tolist()
    [1.570796]
    """
    p = np.asarray(positions, dtype=np.float64)
    seg = np.diff(p, axis=0)
    seg = seg[np.linalg.norm(seg, axis=1) > 1e-12]
    if len(seg) < 2:
        return np.zeros(0)
    a, b = seg[:-1], seg[1:]
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.asarray(np.arccos(np.clip(cos, -1.0, 1.0)))


def max_curvature(positions: ArrayLike) -> float:
    """Largest discrete curvature, 1/m: turn angle over the longer adjacent segment.

    For a constant-speed trajectory sampled every ``v dt`` this is the turn rate over
    the speed; a partial last step does not inflate it.

    >>> round(max_curvature([[0, 0, 0], [1, 0, 0], [1, 2, 0]]), 6)
    0.785398
    """
    p = np.asarray(positions, dtype=np.float64)
    seg = np.diff(p, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    keep = lengths > 1e-12
    lengths = lengths[keep]
    angles = turn_angles(p)
    if len(angles) == 0:
        return 0.0
    longer = np.maximum(lengths[:-1], lengths[1:])
    return float(np.max(angles / longer))


def min_clearance(world: World, positions: ArrayLike) -> float:
    """Smallest exact distance (m) from the trajectory's segments to a real obstacle.

    The sampled minimum is an upper bound, so only obstacles within it are examined.
    """
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    if len(world.shapes) == 0:
        return float("inf")
    if len(p) >= 2:
        # on the world's grid: the cost follows the shapes near the path (a 2,000-building
        # city took 24 ms by brute force); a path that touches a shape goes on below,
        # where a depth inside it shows as a negative distance
        from apfplan._engine import kernels as _kernels

        fast = float(_kernels.path_min_distance(p, world.geo, *edge_grid(world)))
        if fast > 0.0:
            return fast
    sampled = float(np.min(world.signed_distance(p)[0]))
    if len(p) < 2 or sampled <= 0.0:
        return sampled
    extra = sampled - world.clearance + 1e-9
    exact = world.segment_distances(p[:-1], p[1:], extra=max(extra, 0.0))
    return float(min(sampled, float(np.min(exact))))


def compute_metrics(
    world: World, positions: ArrayLike, planning_time: float, jit_time: float = 0.0
) -> Metrics:
    """All :class:`~apfplan.core.result.Metrics` of a trajectory; ``planning_time`` and
    ``jit_time`` (s) as the planner measured them."""
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) if len(p) > 1 else 0.0
    angles = turn_angles(p)
    return Metrics(
        length=length,
        min_clearance=min_clearance(world, p),
        turns=int(np.sum(angles > np.radians(TURN_THRESHOLD_DEG))),
        max_curvature=max_curvature(p),
        planning_time=planning_time,
        steps=max(len(p) - 1, 0),
        jit_time=jit_time,
    )
