"""Seeded scenario generators, shared by tests and benchmarks.

Every generator draws from ``numpy.random.default_rng(seed)`` only, so the same
arguments always give the same scenario. :data:`GENERATED_BUILTINS` lists the
generated scenarios that :func:`apfplan.scenario.schema.load_scenario` knows by name.

:func:`forest` makes single-UAV problems; :func:`swarm_demo` and :func:`swarm_large`
make fleet problems (paper section 5) with moving obstacles, sensing and comms.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import cast

import numpy as np

from apfplan.core.geometry import Cylinder, FloatArray, Obstacle, Sphere
from apfplan.core.world import Bounds, World
from apfplan.scenario.specs import Comms, MovingObstacleSpec, Sensing, Separation, UAVSpec
from apfplan.scenario.types import Scenario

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


def swarm_demo(seed: int = 0) -> Scenario:
    """Six UAVs crossing a forest with four moving spheres (built-in ``swarm-demo``).

    Bounds 40 x 40 x 12 m, clearance 0.2 m. Four UAVs fly west to east (x 2 -> 38 m at
    y = 14, 18, 22, 26 m) and two south to north (y 2 -> 38 m at x = 17, 23 m), all at
    heights 5 to 7 m (drawn), so their straight lines cross in the middle after 12 to
    24 m each: crossing traffic arriving at about the same time. Starts and goals are
    >= 4 m apart. 40 static obstacles in 7 < x, y < 33 m, alternately a vertical
    cylinder (radius 0.4 to 1.0 m, full height) and a sphere (radius 0.5 to 1.5 m),
    surfaces >= 2.5 m from every start and goal. Four moving spheres (radius 0.6 to
    1.0 m, horizontal speed 0.5 to 1.0 m/s, random motion) start in the same region,
    clear of the static obstacles and of each other and >= 4 m from every start and
    goal. Separation d_min 1.5 m, d_max 10 m; sensing range 8 m; comms at 10 Hz with
    0.1 s latency, 5 % loss and 60 m range.

    >>> swarm_demo(1) == swarm_demo(1)
    True
    >>> len(swarm_demo().uavs), len(swarm_demo().obstacles), len(swarm_demo().moving_obstacles)
    (6, 40, 4)
    """
    _check_seed(seed)
    rng = np.random.default_rng(seed)
    height = 12.0
    starts: list[tuple[float, float, float]] = []
    goals: list[tuple[float, float, float]] = []
    for y in (14.0, 18.0, 22.0, 26.0):  # west -> east
        z0, z1 = rng.uniform(5.0, 7.0, 2)
        starts.append((2.0, y, float(z0)))
        goals.append((38.0, y, float(z1)))
    for x in (17.0, 23.0):  # south -> north
        z0, z1 = rng.uniform(5.0, 7.0, 2)
        starts.append((x, 2.0, float(z0)))
        goals.append((x, 38.0, float(z1)))
    ends = np.array(starts + goals)
    static = _place_static(
        rng,
        n=40,
        xy_low=(7.0, 7.0),
        xy_high=(33.0, 33.0),
        height=height,
        cylinder_radius=(0.4, 1.0),
        sphere_radius=(0.5, 1.5),
        ends=ends,
        keep_out=2.5,
    )
    moving = _place_moving(
        rng,
        n=4,
        low=(7.0, 7.0, 2.0),
        high=(33.0, 33.0, 10.0),
        radius=(0.6, 1.0),
        speed=(0.5, 1.0),
        static=static,
        ends=ends,
        keep_out=4.0,
    )
    return _fleet_scenario(
        "swarm-demo",
        "swarm_demo",
        seed,
        Bounds((0.0, 0.0, 0.0), (40.0, 40.0, height)),
        0.2,
        starts,
        goals,
        static,
        moving,
        Separation(d_min=1.5, d_max=10.0),
        Sensing(range=8.0),
        Comms(rate_hz=10.0, latency_s=0.1, loss=0.05, range=60.0),
        "6 UAVs (4 west->east, 2 south->north) crossing a 40 x 40 x 12 m forest of "
        "40 static obstacles with 4 moving spheres",
    )


def swarm_large(seed: int = 0) -> Scenario:
    """100 UAVs, 200 static and 20 moving obstacles (built-in ``swarm-large``).

    Bounds 160 x 160 x 30 m, clearance 0.3 m. The UAVs start on a 4 m grid of two
    layers (x = 5 and 9 m) of 10 x 5 (y = 62 to 98 m, z = 5 to 21 m) and fly 146 m in
    +x to the same grid shifted to x = 151 and 155 m, so all straight paths are
    parallel and 4 m apart. 200 static obstacles lie wholly in 25 < x < 135 m (centres
    20 <= y <= 140 m), alternately a vertical cylinder (radius 0.5 to 2 m, full height)
    and a sphere (radius 1 to 3 m), surfaces >= 5 m from every start and goal. 20 moving
    spheres (radius 0.8 to 1.5 m, horizontal speed 0.5 to 1.5 m/s, random motion) start
    in the same region, clear of the static obstacles and of each other. Separation
    d_min 3 m, d_max 15 m; sensing range 15 m; comms at 10 Hz with 0.1 s latency, 5 %
    loss and 80 m range.

    ``planner`` sets ``rho0`` 1.5 m (so speed 3 m/s) and ``max_turn_rate`` 6 rad/s: the
    defaults derived from the 160 m bounds (rho0 4 m, 8 m/s, turning radius 2 m) cannot
    keep ``d_min`` above the 0.6 m collision distance in a head-on encounter (see
    :func:`apfplan.fleet.swarm.resolve_separation`). ``d_min`` is 3 m rather than the 2 m that
    check allows: at 2 m, UAVs squeezed between poles and a neighbour touched (1 to 2
    UAV-UAV collisions per run over 60 s), at 3 m none did.
    """
    _check_seed(seed)
    rng = np.random.default_rng(seed)
    height = 30.0
    starts: list[tuple[float, float, float]] = []
    goals: list[tuple[float, float, float]] = []
    for i in range(100):
        layer, j = divmod(i, 50)
        row, col = divmod(j, 10)
        y, z = 62.0 + 4.0 * col, 5.0 + 4.0 * row
        starts.append((5.0 + 4.0 * layer, y, z))
        goals.append((151.0 + 4.0 * layer, y, z))
    ends = np.array(starts + goals)
    static = _place_static(
        rng,
        n=200,
        xy_low=(25.0, 20.0),
        xy_high=(135.0, 140.0),
        height=height,
        cylinder_radius=(0.5, 2.0),
        sphere_radius=(1.0, 3.0),
        ends=ends,
        keep_out=5.0,
    )
    moving = _place_moving(
        rng,
        n=20,
        low=(25.0, 20.0, 3.0),
        high=(135.0, 140.0, 27.0),
        radius=(0.8, 1.5),
        speed=(0.5, 1.5),
        static=static,
        ends=ends,
        keep_out=5.0,
    )
    return _fleet_scenario(
        "swarm-large",
        "swarm_large",
        seed,
        Bounds((0.0, 0.0, 0.0), (160.0, 160.0, height)),
        0.3,
        starts,
        goals,
        static,
        moving,
        Separation(d_min=3.0, d_max=15.0),
        Sensing(range=15.0),
        Comms(rate_hz=10.0, latency_s=0.1, loss=0.05, range=80.0),
        "100 UAVs flying 146 m in parallel through 200 static and 20 moving obstacles",
        planner={"rho0": 1.5, "max_turn_rate": 6.0},
    )


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise ValueError("seed must be >= 0")


def _place_static(
    rng: np.random.Generator,
    n: int,
    xy_low: tuple[float, float],
    xy_high: tuple[float, float],
    height: float,
    cylinder_radius: tuple[float, float],
    sphere_radius: tuple[float, float],
    ends: FloatArray,
    keep_out: float,
) -> list[Obstacle]:
    """``n`` obstacles, alternately a full-height cylinder and a sphere, wholly inside the
    ``xy_low``..``xy_high`` columns (m), surfaces >= ``keep_out`` m from every point of
    ``ends``; a draw too close is drawn again."""
    out: list[Obstacle] = []
    for _ in range(_MAX_TRIES_PER_SPHERE * n):
        if len(out) == n:
            break
        if len(out) % 2 == 0:
            r = float(rng.uniform(*cylinder_radius))
            x, y = rng.uniform(np.add(xy_low, r), np.subtract(xy_high, r))
            gap = float(np.min(np.hypot(ends[:, 0] - x, ends[:, 1] - y))) - r
            if gap >= keep_out:
                out.append(Cylinder((float(x), float(y)), r, 0.0, height))
        else:
            r = float(rng.uniform(*sphere_radius))
            lo = np.array([xy_low[0] + r, xy_low[1] + r, r])
            hi = np.array([xy_high[0] - r, xy_high[1] - r, height - r])
            c = rng.uniform(lo, hi)
            if float(np.min(np.linalg.norm(ends - c, axis=1))) - r >= keep_out:
                out.append(Sphere(_point(c), r))
    if len(out) < n:
        raise ValueError(f"could not place {n} static obstacles")
    return out


def _place_moving(
    rng: np.random.Generator,
    n: int,
    low: tuple[float, float, float],
    high: tuple[float, float, float],
    radius: tuple[float, float],
    speed: tuple[float, float],
    static: list[Obstacle],
    ends: FloatArray,
    keep_out: float,
) -> list[MovingObstacleSpec]:
    """``n`` moving spheres with centres in ``low``..``high`` (m), horizontal velocity of a
    random heading, random motion; clear of ``static`` and of each other, surfaces
    >= ``keep_out`` m from every point of ``ends``."""
    world = World(Bounds((-1e9,) * 3, (1e9,) * 3), tuple(static))
    out: list[MovingObstacleSpec] = []
    for _ in range(_MAX_TRIES_PER_SPHERE * n):
        if len(out) == n:
            break
        c = rng.uniform(low, high)
        r = float(rng.uniform(*radius))
        v = float(rng.uniform(*speed))
        heading = float(rng.uniform(0.0, 2.0 * np.pi))
        if float(np.min(np.linalg.norm(ends - c, axis=1))) - r < keep_out:
            continue
        if float(world.signed_distance(c)[0][0]) <= r:
            continue
        if any(np.linalg.norm(c - np.array(m.center)) <= r + m.radius for m in out):
            continue
        velocity = (v * float(np.cos(heading)), v * float(np.sin(heading)), 0.0)
        out.append(MovingObstacleSpec("sphere", _point(c), velocity, radius=r, motion="random"))
    if len(out) < n:
        raise ValueError(f"could not place {n} moving obstacles")
    return out


def _fleet_scenario(
    name: str,
    generator: str,
    seed: int,
    bounds: Bounds,
    clearance: float,
    starts: list[tuple[float, float, float]],
    goals: list[tuple[float, float, float]],
    static: list[Obstacle],
    moving: list[MovingObstacleSpec],
    separation: Separation,
    sensing: Sensing,
    comms: Comms,
    description: str,
    planner: dict[str, float] | None = None,
) -> Scenario:
    uavs = tuple(UAVSpec(a, b) for a, b in zip(starts, goals, strict=True))
    return Scenario(
        name=f"{name}-s{seed}",
        bounds=bounds,
        start=uavs[0].start,
        goal=uavs[0].goal,
        clearance=clearance,
        obstacles=tuple(static),
        seed=seed,
        planner=dict(planner or {}),
        meta={"generator": generator, "seed": seed, "description": description},
        source=f"generator:{name}-s{seed}",
        uavs=uavs,
        separation=separation,
        moving_obstacles=tuple(moving),
        sensing=sensing,
        comms=comms,
    )


def _point(p: FloatArray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


#: built-in name -> generator call (resolved by :func:`apfplan.scenario.schema.load_scenario`)
GENERATED_BUILTINS: dict[str, Callable[[], Scenario]] = {
    **{f"forest-{n}": partial(forest, n, 0) for n in (20, 60, 150)},
    "swarm-demo": partial(swarm_demo, 0),
    "swarm-large": partial(swarm_large, 0),
}
