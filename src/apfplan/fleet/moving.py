"""Moving obstacles: state and motion (random, linear or along a scripted path).

The state is a small value object advanced by the pure function :func:`advance`; every
random choice comes from the generator passed in. Obstacles reflect off the bounds
(their bounding box stays inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from apfplan._engine import kernels as K
from apfplan.core.geometry import FloatArray
from apfplan.core.world import Bounds
from apfplan.scenario.specs import MovingObstacleSpec


@dataclass(frozen=True)
class MovingState:
    """Moving obstacles at one instant (M obstacles).

    Attributes
    ----------
    center : (M, 3) centres, m.
    velocity : (M, 3) velocities, m/s.
    half : (M, 3) box half extents (0 for spheres), m.
    rounding : (M,) sphere radii (0 for boxes), m.
    arc : (M,) signed arc length along the scripted path (path motion), m.
    """

    center: FloatArray
    velocity: FloatArray
    half: FloatArray
    rounding: FloatArray
    arc: FloatArray


@dataclass(frozen=True)
class MovingModel:
    """What does not change during a run: per-obstacle motion kind, speed, turn interval.

    Built once by :func:`model_of`, so each step works on arrays only.
    """

    specs: tuple[MovingObstacleSpec, ...]
    random: NDArray[np.bool_]
    scripted: NDArray[np.intp]
    speed: FloatArray
    turn_probability: FloatArray  # per step of ``dt``
    paths: tuple[FloatArray, ...]
    dt: float


def model_of(specs: tuple[MovingObstacleSpec, ...], dt: float) -> MovingModel:
    """The :class:`MovingModel` of ``specs`` for time step ``dt`` (s)."""
    motion = np.array([s.motion for s in specs], dtype=object)
    interval = np.array([s.turn_interval for s in specs], dtype=np.float64)
    return MovingModel(
        specs=specs,
        random=np.asarray(motion == "random", dtype=bool).reshape(len(specs)),
        scripted=np.flatnonzero(motion == "path").astype(np.intp),
        speed=np.array([s.speed for s in specs], dtype=np.float64),
        turn_probability=-np.expm1(-dt / interval) if len(specs) else np.zeros(0),
        paths=tuple(np.array(s.path, dtype=np.float64) for s in specs),
        dt=dt,
    )


def initial_state(specs: tuple[MovingObstacleSpec, ...]) -> MovingState:
    """State at t = 0."""
    m = len(specs)
    center = np.array([s.initial_center for s in specs]).reshape(m, 3)
    velocity = np.array([s.velocity for s in specs], dtype=np.float64).reshape(m, 3)
    half = np.array([s.half if s.kind == "box" else (0, 0, 0) for s in specs], dtype=np.float64)
    rounding = np.array([s.radius if s.kind == "sphere" else 0.0 for s in specs], dtype=np.float64)
    return MovingState(center, velocity, half.reshape(m, 3), rounding, np.zeros(m))


def _along_path(path: FloatArray, arc: float) -> tuple[FloatArray, FloatArray]:
    """Point and unit direction at ``arc`` (m) along ``path`` travelled back and forth."""
    seg = np.diff(path, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    total = float(lengths.sum())
    s = arc % (2.0 * total)
    sign = 1.0
    if s > total:
        s, sign = 2.0 * total - s, -1.0
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    k = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
    u = seg[k] / lengths[k]
    return path[k] + (s - cum[k]) * u, sign * u


def advance(
    state: MovingState, model: MovingModel, bounds: Bounds, rng: np.random.Generator
) -> MovingState:
    """The state ``model.dt`` seconds later.

    ``random`` obstacles pick a new uniformly random direction (same speed) with
    probability ``1 - exp(-dt / turn_interval)`` per step (a Poisson process of turns);
    ``random`` and ``linear`` ones reflect off the bounds; ``path`` ones move along their
    path and back at constant speed. One uniform and one normal triple are drawn per
    obstacle per step whatever happens, so the draws never depend on the geometry.
    """
    m = len(model.specs)
    if m == 0:
        return state
    dt = model.dt
    turn_draw = rng.random(m)
    new_dir = rng.normal(size=(m, 3))
    # random turns, then free flight reflecting off the walls (bounding box stays inside)
    c, velocity = K.moving_step(
        state.center, state.velocity, state.half, state.rounding, model.random,
        model.turn_probability, model.speed, turn_draw, new_dir, bounds.lo, bounds.hi, dt,
    )  # fmt: skip
    arc = state.arc
    if len(model.scripted):
        arc = arc.copy()
        for i in model.scripted:
            arc[i] += model.speed[i] * dt
            c[i], u = _along_path(model.paths[i], arc[i])
            velocity[i] = model.speed[i] * u
    return MovingState(c, velocity, state.half, state.rounding, arc)
