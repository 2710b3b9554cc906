"""Seeded scenario generators, shared by tests and benchmarks.

Every generator draws from ``numpy.random.default_rng(seed)`` only, so the same
arguments always give the same scenario. :data:`GENERATED_BUILTINS` lists the
generated scenarios that :func:`apfplan.schema.load_scenario` knows by name.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import cast

import numpy as np

from apfplan.geometry import FloatArray, Obstacle, Sphere
from apfplan.scenario import Scenario
from apfplan.world import Bounds

#: free margin kept between each sphere's surface and the start/goal, on top of the clearance, m
_KEEP_OUT = 1.0
#: give up after this many rejected draws per requested sphere (a map too small to fit them)
_MAX_TRIES_PER_SPHERE = 1000


def forest(
    n_spheres: int,
    seed: int,
    size: float = 20.0,
    clearance: float = 0.1,
    radius_range: tuple[float, float] = (0.4, 1.2),
) -> Scenario:
    """A cube of side ``size`` (m) filled with ``n_spheres`` random spheres.

    Start is ``[1, 1, 1] * size / 20`` and goal ``[19, 19, 19] * size / 20`` (m).
    Sphere centres are uniform in the cube and radii uniform in ``radius_range`` (m);
    a sphere whose surface comes within 1 m + ``clearance`` (m) of start or goal is
    rejected and drawn again, so start and goal are always free. Spheres may overlap
    each other and stick out of the bounds. A free route is *not* guaranteed.

    The scenario is named ``forest-{n}-s{seed}``, uses ``seed`` as its default seed,
    and ``meta`` holds the arguments, so ``forest(**meta minus "generator")`` rebuilds it.

    >>> forest(5, seed=1) == forest(5, seed=1)
    True
    >>> len(forest(5, seed=1).obstacles)
    5
    """
    low, high = radius_range
    if n_spheres < 0 or seed < 0:
        raise ValueError("n_spheres and seed must be >= 0")
    if not (size > 0 and clearance >= 0 and 0 < low <= high):
        raise ValueError("need size > 0, clearance >= 0 and 0 < radius_range[0] <= radius_range[1]")
    size, clearance = float(size), float(clearance)
    low, high = float(low), float(high)
    rng = np.random.default_rng(seed)
    start = np.full(3, size / 20.0)
    goal = np.full(3, 19.0 * size / 20.0)
    spheres: list[Sphere] = []
    for _ in range(_MAX_TRIES_PER_SPHERE * n_spheres):
        if len(spheres) == n_spheres:
            break
        center = rng.uniform(0.0, size, 3)
        radius = float(rng.uniform(low, high))
        gap = min(np.linalg.norm(center - start), np.linalg.norm(center - goal)) - radius
        if gap > _KEEP_OUT + clearance:
            spheres.append(Sphere(_point(center), radius))
    if len(spheres) < n_spheres:
        raise ValueError(f"could not place {n_spheres} spheres in a {size:g} m cube")
    return Scenario(
        name=f"forest-{n_spheres}-s{seed}",
        bounds=Bounds((0.0, 0.0, 0.0), (size, size, size)),
        start=_point(start),
        goal=_point(goal),
        clearance=clearance,
        # cast: Obstacle declares `kind` settable, the frozen shapes have it read-only
        obstacles=cast(tuple[Obstacle, ...], tuple(spheres)),
        seed=seed,
        meta={
            "generator": "forest",
            "n_spheres": n_spheres,
            "seed": seed,
            "size": size,
            "clearance": clearance,
            "radius_range": [low, high],
        },
        source=f"generator:forest-{n_spheres}-s{seed}",
    )


def _point(p: FloatArray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


#: built-in name -> generator call (resolved by :func:`apfplan.schema.load_scenario`)
GENERATED_BUILTINS: dict[str, Callable[[], Scenario]] = {
    f"forest-{n}": partial(forest, n, 0) for n in (20, 60, 150)
}
