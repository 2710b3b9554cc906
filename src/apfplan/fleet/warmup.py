"""Compile (or load from numba's cache) every kernel before a timing begins.

One layer above the planners and the fleets, so it can fly both: a benchmark or a
fleet run calls :func:`warm_up` once, and no compilation enters its clocks. A single
``apfplan plan`` does not: it loads only the kernels its own plan calls (the CLI's
``_timed_plan``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from apfplan.core.geometry import Box, Cylinder, Sphere
from apfplan.core.world import Bounds, World
from apfplan.fleet.swarm import simulate
from apfplan.planning import planners
from apfplan.planning.rrt import rrt_connect_measured, taut_length
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.specs import Comms, MovingObstacleSpec, Separation, UAVSpec
from apfplan.scenario.types import Scenario


def warm_up() -> None:
    """Compile (or load from numba's cache) every hot kernel, so timings exclude it.

    Plans a tiny three-obstacle problem with every planner and option that reaches its
    own kernels, flies a fleet, queries two worlds, and plans the paper's room a few
    times; takes a few seconds the first time after installation and well under a
    second afterwards.
    """
    obstacles = (
        Sphere((2.0, 2.0, 2.0), 0.5),
        Box((0.5, 2.5, 0), (1.0, 3.0, 1)),
        Cylinder((3.0, 1.0), 0.3, 0.0, 3.0),
    )
    tiny = Scenario(
        "warm-up", Bounds((0, 0, 0), (4, 4, 4)), (0.5, 0.5, 0.5), (3.5, 3.5, 3.5), 0.05, obstacles
    )
    for name in planners.PLANNERS:
        planners.plan(tiny, name, seed=0)
    planners.plan(tiny, "improved", seed=0, rrt_method="rrt")  # the paper's single tree
    # a free straight line: the pre-plan without a tree, flown in its call (a plan) and
    # not (fleets' pre-plans)
    straight = dataclasses.replace(tiny, start=(0.5, 3.5, 0.5), goal=(3.5, 3.5, 0.5))
    planners.plan(straight, "improved")
    # a wall across the way: the probe stalls, the overflight is a candidate (Readings
    # 23-24), in a plan and in the pre-plan alone
    wall = dataclasses.replace(
        tiny, start=(0.5, 2.0, 0.5), goal=(3.5, 2.0, 0.5),
        obstacles=(Box((1.8, 0.0, 0.0), (2.2, 4.0, 2.5)),),
    )  # fmt: skip
    planners.plan(wall, "improved")
    resolved = planners.PLANNERS["improved"].resolve(wall.planner_params(), wall.world)
    pre = planners.preplan(
        wall.world, wall.start_array, wall.goal_array, resolved, np.random.default_rng(0)
    )
    # and the taut gauge, which hard trees (Reading 22) and their finish (25) compare by
    taut_length(wall.world, pre.path, resolved.preplan.rrt_hard_taut)
    rrt_connect_measured(
        straight.world, straight.start_array, straight.goal_array, np.random.default_rng(0), 1.0
    )
    pair = (UAVSpec((0.5, 0.5, 2.5), (3.5, 3.5, 2.5)), UAVSpec((3.5, 0.5, 2.5), (0.5, 3.5, 2.5)))
    moving = (MovingObstacleSpec("sphere", (2.0, 0.5, 3.5), (0.2, 0.0, 0.0), radius=0.2),)
    fleet = Scenario(
        "warm-up-fleet", tiny.bounds, pair[0].start, pair[0].goal, 0.05, obstacles,
        uavs=pair, separation=Separation(1.0, 3.0), moving_obstacles=moving,
        comms=Comms(rate_hz=10, latency_s=0.1, loss=0.1),
    )  # fmt: skip
    simulate(fleet, seed=0, duration=0.5)
    # and the world's own exact queries, which the benchmark's OMPL checkers call
    # (signed distance, segment distances), below and above the k-d tree's threshold:
    # a first call compiles them, on a fresh machine a second or more inside OMPL's clock
    ends = np.array([[0.2, 0.2, 0.2], [3.8, 3.8, 3.8]])
    lattice = np.linspace(0.3, 3.7, 13)  # 13^3 = 2197 spheres: a k-d tree
    crowd = tuple(Sphere((x, y, z), 0.02) for x in lattice for y in lattice for z in lattice)
    for world in (World(tiny.bounds, obstacles, 0.05), World(tiny.bounds, crowd, 0.05)):
        world.points_free(ends)  # signed_distance
        world.segments_free(ends[:1], ends[1:])  # segment_distances
        world.path_free(ends)
    # last, a few improved plans of the paper's room: without them the first real plan
    # of a process ran markedly slower than the next ones (machine code run for the
    # first time), and a timing that begins after warm_up would count it
    room = load_scenario("paper")
    for seed in range(3):
        planners.plan(room, "improved", seed=seed)
