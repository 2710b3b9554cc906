"""Shared test fixtures, hypothesis strategies and helpers."""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from apfplan.core.geometry import Box, Cylinder, Obstacle, Sphere
from apfplan.core.params import PlannerParams
from apfplan.scenario.types import Scenario

# `make test` (and CI) draws the same examples on every run, so a run's verdict does not
# depend on luck; `HYPOTHESIS_PROFILE=explore make test` searches ten times as many,
# new ones each run (how the numpy rim-distance bug of d5e8cfc was found)
settings.register_profile(
    "default",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    max_examples=60,
    derandomize=True,
)
settings.register_profile(
    "explore", deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=600
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

coord = st.floats(-3.0, 3.0, allow_nan=False)
size = st.floats(0.2, 2.0, allow_nan=False)


@st.composite
def obstacles(draw: st.DrawFn) -> Obstacle:
    """A random sphere, box or cylinder near the origin."""
    kind = draw(st.sampled_from(["sphere", "box", "cylinder"]))
    c = np.array([draw(coord), draw(coord), draw(coord)]) / 2
    if kind == "sphere":
        return Sphere(tuple(c), draw(size))
    if kind == "box":
        h = np.array([draw(size), draw(size), draw(size)]) / 2
        return Box(tuple(c - h), tuple(c + h))
    hz = draw(size) / 2
    return Cylinder((c[0], c[1]), draw(size) / 2, c[2] - hz, c[2] + hz)


points = st.tuples(coord, coord, coord).map(np.array)


def inside(o: Obstacle, p: np.ndarray) -> np.ndarray:
    """Analytic membership test, independent of the signed-distance kernel."""
    p = np.atleast_2d(p)
    if isinstance(o, Sphere):
        return np.linalg.norm(p - np.array(o.center), axis=1) < o.radius
    if isinstance(o, Box):
        return np.all((p > np.array(o.min)) & (p < np.array(o.max)), axis=1)
    assert isinstance(o, Cylinder)
    r = np.hypot(p[:, 0] - o.center[0], p[:, 1] - o.center[1])
    return (r < o.radius) & (p[:, 2] > o.z_min) & (p[:, 2] < o.z_max)


def surface_samples(o: Obstacle, n: int = 60) -> np.ndarray:
    """Dense points on the obstacle's surface (for distance checks by sampling)."""
    if isinstance(o, Sphere):
        th, ph = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n))
        v = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
        return np.array(o.center) + o.radius * v.reshape(-1, 3)
    if isinstance(o, Box):
        lo, hi = np.array(o.min), np.array(o.max)
        g = np.linspace(0, 1, n)
        u, v = np.meshgrid(g, g)
        faces = []
        for ax in range(3):
            for side in (0.0, 1.0):
                f = np.zeros((u.size, 3))
                others = [a for a in range(3) if a != ax]
                f[:, ax] = side
                f[:, others[0]] = u.ravel()
                f[:, others[1]] = v.ravel()
                faces.append(lo + f * (hi - lo))
        return np.vstack(faces)
    assert isinstance(o, Cylinder)
    ph = np.linspace(0, 2 * np.pi, 2 * n)
    z = np.linspace(o.z_min, o.z_max, n)
    P, Z = np.meshgrid(ph, z)
    side = np.stack(
        [o.center[0] + o.radius * np.cos(P), o.center[1] + o.radius * np.sin(P), Z], -1
    ).reshape(-1, 3)
    rr = np.linspace(0, o.radius, n)
    R, P2 = np.meshgrid(rr, ph)
    caps = []
    for zc in (o.z_min, o.z_max):
        caps.append(
            np.stack(
                [
                    o.center[0] + R * np.cos(P2),
                    o.center[1] + R * np.sin(P2),
                    np.full_like(R, zc),
                ],
                -1,
            ).reshape(-1, 3)
        )
    return np.vstack([side, *caps])


def trees_by_hand(
    sc: Scenario, params: PlannerParams, seed: int, budget: int, taut: int
) -> tuple[list[float], list[int], np.random.Generator]:
    """What the pre-plan should do, by hand: RRT-Connect trees one by one from one
    generator, up to ``budget``, stopping once one is within the detour limit; returns
    each tree's gauge (pulled taut with ``taut`` rounds, or refined when 0), its sample
    count, and the generator where the last tree left it."""
    from apfplan.planning.rrt import path_length, rrt_connect, taut_length

    start, goal = sc.start_array, sc.goal_array
    rng = np.random.default_rng(seed)
    limit = (1 + params.preplan.rrt_detour) * float(np.linalg.norm(goal - start))
    lengths: list[float] = []
    samples: list[int] = []
    while len(lengths) < budget:
        r = rrt_connect(
            sc.world, start, goal, rng, step=float(params.preplan.rrt_step or 0),
            max_iter=params.budget.rrt_max_iter, spacing=params.guidance.waypoint_spacing,
            refine=params.preplan.rrt_refine,
        )  # fmt: skip
        assert r.success
        samples.append(r.iterations)
        lengths.append(taut_length(sc.world, r.path, taut) if taut else path_length(r.path))
        if min(lengths) <= limit:
            break
    return lengths, samples, rng
