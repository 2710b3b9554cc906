"""The typed scenario: what a scenario file describes, after validation.

Files are read and checked by :mod:`apfplan.scenario.schema` (the one place the file format is
defined); this module holds the resulting immutable value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from apfplan.core.geometry import FloatArray, Obstacle
from apfplan.core.params import PlannerParams
from apfplan.core.world import Bounds, World
from apfplan.scenario.specs import Comms, MovingObstacleSpec, Sensing, Separation, UAVSpec


@dataclass(frozen=True)
class Scenario:
    """A planning problem: one UAV (``start``/``goal``) or a fleet (``uavs``).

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
    origin : geodetic origin of the local frame (lat, lon in degrees, alt in m AMSL):
        x = east, y = north, z = up (ENU); used by mission export.
    geofence : keep-in fence for exported missions: a circle
        ``{center_lat, center_lon, radius}`` (degrees, m) or a polygon of (lat, lon).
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
    origin: tuple[float, float, float] | None = None
    geofence: dict[str, float] | tuple[tuple[float, float], ...] | None = None

    @property
    def source_ref(self) -> str:
        """``source`` with file paths made absolute (for result files)."""
        if self.source.startswith("builtin:") or self.source.startswith("<"):
            return self.source
        return str(Path(self.source).resolve())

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
        """The scenario's :class:`~apfplan.core.world.World` (built once, cached)."""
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
        """Scenario-file representation (loadable again, and equal when loaded back).

        A fleet writes ``uavs`` instead of ``start``/``goal``; fleet keys left at their
        defaults (no moving obstacles, no sensing or comms) are left out.
        """
        out: dict[str, Any] = {
            "name": self.name,
            "bounds": {"min": list(self.bounds.min), "max": list(self.bounds.max)},
        }
        if self.uavs:
            out["uavs"] = [{"start": list(u.start), "goal": list(u.goal)} for u in self.uavs]
        else:
            out["start"] = list(self.start)
            out["goal"] = list(self.goal)
        out["clearance"] = self.clearance
        out["obstacles"] = [o.to_dict() for o in self.obstacles]
        if self.separation is not None:
            out["separation"] = _separation_dict(self.separation)
        if self.moving_obstacles:
            out["moving_obstacles"] = [_moving_dict(m) for m in self.moving_obstacles]
        if self.sensing is not None:
            out["sensing"] = _finite_range({}, self.sensing.range)
        if self.comms is not None:
            c = self.comms
            comms = {"rate_hz": c.rate_hz, "latency_s": c.latency_s, "loss": c.loss}
            out["comms"] = _finite_range(comms, c.range)
        if self.origin is not None:
            out["origin"] = dict(zip(("lat", "lon", "alt"), self.origin, strict=True))
        if self.geofence is not None:
            g = self.geofence
            out["geofence"] = (
                {"circle": dict(g)} if isinstance(g, dict) else {"polygon": [list(p) for p in g]}
            )
        if self.seed is not None:
            out["seed"] = self.seed
        if self.planner:
            out["planner"] = dict(self.planner)
        if self.meta:
            out["meta"] = dict(self.meta)
        return out


def _finite_range(out: dict[str, Any], value: float) -> dict[str, Any]:
    """``out`` plus ``range`` unless it is unlimited (files cannot hold inf; omitted = inf)."""
    if math.isfinite(value):
        out["range"] = value
    return out


def _separation_dict(sep: Separation) -> dict[str, Any]:
    out: dict[str, Any] = {"d_min": sep.d_min, "d_max": sep.d_max}
    for key in ("collision", "k_rep", "k_att"):
        if getattr(sep, key) is not None:
            out[key] = getattr(sep, key)
    return out


def _moving_dict(m: MovingObstacleSpec) -> dict[str, Any]:
    """File form of a moving obstacle. The centre is left out when a path gives it; a box
    is written by its corners when they give back exactly its centre and half extents,
    else by ``center`` and ``half``."""
    out: dict[str, Any] = {"type": m.kind}
    implied = m.motion == "path" and m.center == m.path[0]
    if m.kind == "sphere":
        if not implied:
            out["center"] = list(m.center)
        out["radius"] = m.radius
    else:
        lo = [c - h for c, h in zip(m.center, m.half, strict=True)]
        hi = [c + h for c, h in zip(m.center, m.half, strict=True)]
        exact = all(
            (a + b) / 2 == c and (b - a) / 2 == h
            for a, b, c, h in zip(lo, hi, m.center, m.half, strict=True)
        )
        if exact and not implied:
            out["min"], out["max"] = lo, hi
        else:
            if not implied:
                out["center"] = list(m.center)
            out["half"] = list(m.half)
    out["velocity"] = list(m.velocity)
    out["motion"] = m.motion
    if m.motion == "random" or m.turn_interval != _DEFAULT_TURN_INTERVAL:
        out["turn_interval"] = m.turn_interval
    if m.motion == "path":
        out["path"] = [list(p) for p in m.path]
    return out


_DEFAULT_TURN_INTERVAL = next(
    f.default for f in fields(MovingObstacleSpec) if f.name == "turn_interval"
)
