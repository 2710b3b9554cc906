"""Planning results: values with a status, never exceptions for expected failures."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfplan.core.geometry import FloatArray
from apfplan.core.params import ResolvedParams


def plain_fields(obj: object) -> dict[str, Any]:
    """An immutable result's fields as plain data: non-finite floats become None (valid
    JSON), tuples become lists."""
    out: dict[str, Any] = {}
    for k, v in vars(obj).items():
        if isinstance(v, float) and not np.isfinite(v):
            v = None
        out[k] = list(v) if isinstance(v, tuple) else v
    return out


class Status(enum.StrEnum):
    """How a planning run ended."""

    REACHED = "reached"
    STUCK = "stuck"
    COLLIDED = "collided"
    OUT_OF_BOUNDS = "out_of_bounds"
    TIMEOUT = "timeout"
    NO_PREPLAN = "no_preplan"


@dataclass(frozen=True)
class Metrics:
    """Scalar figures of a trajectory.

    Attributes
    ----------
    length : flown path length, m.
    min_clearance : smallest distance from the trajectory (every segment, exact) to a
        real obstacle surface, m (``inf`` without obstacles).
    turns : number of heading changes over 15 degrees between consecutive segments.
    max_curvature : largest discrete curvature (turn angle / mean segment length), 1/m.
    planning_time : wall time of the whole plan (RRT and roll-out), s, less ``jit_time``.
    steps : number of simulation steps.
    jit_time : wall time numba spent in that window compiling kernels or loading them
        from its cache, s (0 once every kernel the plan calls is in memory; the first
        call of a process pays it).
    """

    length: float
    min_clearance: float
    turns: int
    max_curvature: float
    planning_time: float
    steps: int
    jit_time: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form; infinities become None so that JSON stays valid."""
        return plain_fields(self)


@dataclass(frozen=True)
class RRTResult:
    """Outcome of the RRT pre-planner.

    Attributes
    ----------
    success : a path from start to goal was found.
    nodes : (T, 3) tree nodes, m; ``parents`` (T,) index of each node's parent (-1: root).
    raw_path : (P, 3) backtracked path, m (empty on failure).
    path : (Q, 3) shortcut path, m (empty on failure).
    waypoints : (W, 3) waypoints cut from ``path`` at the spacing; the last is the goal.
    iterations : samples drawn.
    source : where the route kept comes from: "rrt" (a tree, or the free straight
        segment), "apf-probe" (``PlannerParams.apf_probe``: ``nodes`` and ``raw_path``
        are the probe's trajectory) or "overflight" (``PlannerParams.overflight``:
        ``raw_path`` is the climb, level leg and descent before pulling taut); those two
        draw no sample: ``iterations`` is 0 and no tree was grown. "rrt+apf-probe": a
        tree's route finished by the probe (``PlannerParams.apf_probe``).
    """

    success: bool
    nodes: FloatArray
    parents: np.ndarray[Any, np.dtype[np.intp]]
    raw_path: FloatArray
    path: FloatArray
    waypoints: FloatArray
    iterations: int
    source: str = "rrt"


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one planning run.

    Attributes
    ----------
    status : how the run ended.
    planner : planner name.
    times : (N,) time of each sample, s.
    positions : (N, 3) UAV positions, m.
    velocities : (N, 3) UAV velocities, m/s (speed exactly ``params.vehicle.speed``).
    rrt : the pre-planner's outcome (None for planners that use none).
    metrics : scalar figures.
    params : the resolved parameters used.
    seed : the seed used.
    scenario : scenario name.
    scenario_source : where the scenario came from (``builtin:NAME``, an absolute file
        path, or ``<memory>``), so that result files can be traced back to it.
    """

    status: Status
    planner: str
    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    rrt: RRTResult | None
    metrics: Metrics
    params: ResolvedParams
    seed: int
    scenario: str
    notes: tuple[str, ...] = field(default=())
    scenario_source: str = ""

    @property
    def reached(self) -> bool:
        """True when the goal was reached."""
        return self.status is Status.REACHED

    @property
    def waypoints(self) -> FloatArray:
        """(W, 3) waypoints of the pre-plan (empty without one), m."""
        return self.rrt.waypoints if self.rrt is not None else np.zeros((0, 3))

    @property
    def rrt_path(self) -> FloatArray:
        """(Q, 3) shortcut RRT path (empty without one), m."""
        return self.rrt.path if self.rrt is not None else np.zeros((0, 3))
