"""The typed scenario: what a scenario file describes, after validation.

Files are read and checked by :mod:`apfplan.schema` (the one place the file format is
defined); this module holds the resulting immutable value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfplan.fleet import Comms, MovingObstacleSpec, Sensing, Separation, UAVSpec
from apfplan.geometry import FloatArray, Obstacle
from apfplan.params import PlannerParams
from apfplan.world import Bounds, World


@dataclass(frozen=True)
class Scenario:
    """A single-UAV planning problem.

    Attributes
    ----------
    name : scenario name.
    bounds : flight volume, m.
    start, goal : positions, m.
    clearance : free margin required around the UAV, m.
    obstacles : static obstacles.
    seed : default random seed (None: the caller's).
    planner : planner parameter overrides given by the scenario.
    meta : free-form data, kept as is.
    source : where the scenario came from (file path or ``builtin:NAME``).
    uavs : the fleet (empty for a single-UAV scenario). A fleet file gives ``uavs``
        instead of ``start``/``goal``; ``start`` and ``goal`` then hold the first UAV's.
    separation : safe distance interval between UAVs (fleets).
    moving_obstacles : obstacles that move during a fleet simulation.
    sensing : how far a UAV perceives moving obstacles.
    comms : state sharing between UAVs (None: every UAV reads the others' true state).
    """

    name: str
    bounds: Bounds
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    clearance: float = 0.0
    obstacles: tuple[Obstacle, ...] = ()
    seed: int | None = None
    planner: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    source: str = field(default="<memory>", compare=False)
    uavs: tuple[UAVSpec, ...] = ()
    separation: Separation | None = None
    moving_obstacles: tuple[MovingObstacleSpec, ...] = ()
    sensing: Sensing | None = None
    comms: Comms | None = None

    @property
    def is_fleet(self) -> bool:
        """True when the scenario describes a fleet (``uavs``)."""
        return bool(self.uavs)

    @property
    def fleet(self) -> tuple[UAVSpec, ...]:
        """The UAVs: ``uavs``, or the single start/goal as a fleet of one."""
        return self.uavs if self.uavs else (UAVSpec(self.start, self.goal),)

    @property
    def world(self) -> World:
        """The scenario's :class:`~apfplan.world.World` (built once, cached)."""
        cached = self.__dict__.get("_world")
        if cached is None:
            cached = World(self.bounds, self.obstacles, self.clearance)
            object.__setattr__(self, "_world", cached)
        return cached

    @property
    def start_array(self) -> FloatArray:
        """Start as an array, m."""
        return np.array(self.start, dtype=np.float64)

    @property
    def goal_array(self) -> FloatArray:
        """Goal as an array, m."""
        return np.array(self.goal, dtype=np.float64)

    def planner_params(self, **overrides: Any) -> PlannerParams:
        """The scenario's planner parameters with ``overrides`` applied on top (unresolved)."""
        return PlannerParams.from_mapping({**self.planner, **overrides})

    def to_dict(self) -> dict[str, Any]:
        """Scenario-file representation (loadable again)."""
        out: dict[str, Any] = {
            "name": self.name,
            "bounds": {"min": list(self.bounds.min), "max": list(self.bounds.max)},
            "start": list(self.start),
            "goal": list(self.goal),
            "clearance": self.clearance,
            "obstacles": [o.to_dict() for o in self.obstacles],
        }
        if self.seed is not None:
            out["seed"] = self.seed
        if self.planner:
            out["planner"] = dict(self.planner)
        if self.meta:
            out["meta"] = dict(self.meta)
        return out
