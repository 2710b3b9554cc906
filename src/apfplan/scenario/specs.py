"""Value types of a fleet scenario (paper section 5): UAVs, separation, moving obstacles,
sensing and communication. Validated on creation; read from files by :mod:`apfplan.scenario.schema`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from apfplan.core.geometry import FloatArray

Motion = Literal["random", "linear", "path"]
MOTIONS: tuple[str, ...] = ("random", "linear", "path")


def _vec3(x: tuple[float, ...] | list[float], name: str) -> tuple[float, float, float]:
    v = tuple(float(a) for a in x)
    if len(v) != 3 or not all(math.isfinite(a) for a in v):
        raise ValueError(f"{name} must be 3 finite numbers")
    return (v[0], v[1], v[2])


@dataclass(frozen=True)
class UAVSpec:
    """One UAV of the fleet: start and goal positions, m."""

    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vec3(self.start, "start"))
        object.__setattr__(self, "goal", _vec3(self.goal, "goal"))


@dataclass(frozen=True)
class Separation:
    """Safe distance interval between UAV centres (paper 5.2) and its force gains.

    Attributes
    ----------
    d_min : below this distance UAVs repel each other, m (> 0).
    d_max : beyond this distance (on the pairs that keep the fleet connected) UAVs
        attract each other, m (> d_min).
    collision : hard collision distance between UAV centres, m (0 < collision < d_min);
        None: twice the scenario's clearance (two UAVs that each need that margin touch),
        or d_min / 2 when that is not below d_min.
    k_rep : inter-UAV repulsion gain (like eq 3 with radius d_min); None: derived.
    k_att : inter-UAV attraction gain (spring beyond d_max), 1/s^2; None: derived.
    """

    d_min: float
    d_max: float
    collision: float | None = None
    k_rep: float | None = None
    k_att: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.d_min) and self.d_min > 0):
            raise ValueError("d_min must be > 0")
        if not (math.isfinite(self.d_max) and self.d_max > self.d_min):
            raise ValueError("d_max must be > d_min")
        if self.collision is not None and not (0 < self.collision < self.d_min):
            raise ValueError("collision must be > 0 and < d_min")
        for name in ("k_rep", "k_att"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0")

    def collision_distance(self, clearance: float) -> float:
        """Hard collision distance for a scenario with this ``clearance`` (m)."""
        if self.collision is not None:
            return self.collision
        return 2.0 * clearance if 0.0 < 2.0 * clearance < self.d_min else 0.5 * self.d_min


@dataclass(frozen=True)
class MovingObstacleSpec:
    """An obstacle that moves: a sphere (``radius``) or a box (``half`` extents).

    Attributes
    ----------
    kind : "sphere" or "box".
    center : initial centre, m.
    velocity : initial velocity, m/s; its norm is the obstacle's speed.
    radius : sphere radius, m (spheres).
    half : box half extents, m (boxes).
    motion : "random" (seeded random changes of direction at mean interval
        ``turn_interval``, reflecting off the bounds), "linear" (constant velocity,
        reflecting off the bounds) or "path" (along ``path`` and back at constant speed).
    turn_interval : mean time between random direction changes, s.
    path : waypoints of a scripted path, m (the first is the start; ``center`` is
        ignored for "path").
    """

    kind: Literal["sphere", "box"]
    center: tuple[float, float, float]
    velocity: tuple[float, float, float]
    radius: float = 0.0
    half: tuple[float, float, float] = (0.0, 0.0, 0.0)
    motion: Motion = "random"
    turn_interval: float = 2.0
    path: tuple[tuple[float, float, float], ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.center, "center"))
        object.__setattr__(self, "velocity", _vec3(self.velocity, "velocity"))
        object.__setattr__(self, "half", _vec3(self.half, "half"))
        object.__setattr__(self, "path", tuple(_vec3(p, "path") for p in self.path))
        if self.kind == "sphere" and not self.radius > 0:
            raise ValueError("radius must be > 0")
        if self.kind == "box" and not all(h > 0 for h in self.half):
            raise ValueError("box extents must be > 0")
        if self.kind not in ("sphere", "box"):
            raise ValueError("kind must be sphere or box")
        if self.motion not in MOTIONS:
            raise ValueError(f"motion must be one of {', '.join(MOTIONS)}")
        if not (math.isfinite(self.turn_interval) and self.turn_interval > 0):
            raise ValueError("turn_interval must be > 0")
        if self.motion == "path" and len(self.path) < 2:
            raise ValueError("a path needs at least 2 points")

    @property
    def speed(self) -> float:
        """Speed, m/s."""
        return float(np.linalg.norm(self.velocity))

    @property
    def initial_center(self) -> FloatArray:
        """Centre at t = 0, m."""
        return np.array(self.path[0] if self.motion == "path" else self.center)


@dataclass(frozen=True)
class Sensing:
    """What a UAV perceives of moving obstacles: those within ``range`` (m) of it."""

    range: float = math.inf

    def __post_init__(self) -> None:
        if not self.range > 0:
            raise ValueError("range must be > 0")


@dataclass(frozen=True)
class Comms:
    """State sharing between UAVs.

    Attributes
    ----------
    rate_hz : broadcasts per second; None: every simulation step.
    latency_s : delay from send to receipt, s (>= 0).
    loss : probability that a message is lost, in [0, 1].
    range : messages only reach UAVs within this distance at send time, m.
    """

    rate_hz: float | None = None
    latency_s: float = 0.0
    loss: float = 0.0
    range: float = math.inf

    def __post_init__(self) -> None:
        if self.rate_hz is not None and not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError("rate_hz must be > 0")
        if not (math.isfinite(self.latency_s) and self.latency_s >= 0):
            raise ValueError("latency_s must be >= 0")
        if not (0.0 <= self.loss <= 1.0):
            raise ValueError("loss must be in [0, 1]")
        if not self.range > 0:
            raise ValueError("range must be > 0")

    @property
    def perfect(self) -> bool:
        """Every step, no latency, no loss, unlimited range."""
        return (
            self.rate_hz is None
            and self.latency_s == 0
            and self.loss == 0
            and math.isinf(self.range)
        )
