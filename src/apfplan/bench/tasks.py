"""Benchmark runs as plain, picklable tasks, and the scored row each one produces.

A :class:`Task` is everything one run needs (the scenario itself, the planner, an
integer seed), so any executor -- a loop, a process pool, a Dask cluster -- can run it
with :func:`execute` and get back the same row, apart from the timings and the worker's
machine description.

Seeds: every scenario gets its own :class:`numpy.random.SeedSequence` from the root seed
and a key derived from the scenario's name (CRC-32), and ``spawn`` gives one child per
seed index, so a run's seed depends only on (root seed, scenario name, seed index):
neither on which other sets or planners are in the benchmark, nor on which worker ran it.
All planners see the same seed for the same (scenario, seed index).
"""

from __future__ import annotations

import functools
import json
import math
import os
import platform
import socket
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfplan._version import __version__
from apfplan.bench.outcome import Outcome
from apfplan.bench.runners import (
    OMPL_NAMES,
    RRT_PLANNER,
    RunOptions,
    resolved_params,
    run,
)
from apfplan.core.metrics import TURN_THRESHOLD_DEG, max_curvature, min_clearance, turn_angles
from apfplan.io.output import ENGINE
from apfplan.planning.rrt import cut_waypoints
from apfplan.scenario.types import Scenario

#: the pseudo-planner computing a scenario's reference path (OMPL Informed RRT*, long run)
REFERENCE = "reference"

#: where a run ran (:func:`machine_info`), the last CSV columns
MACHINE_COLUMNS: tuple[str, ...] = (
    "host",
    "cpu",
    "cores",
    "python",
    "numpy",
    "apfplan",
    "ompl",
    "backend",
)
#: CSV columns, in order. Timing columns are the ones allowed to differ between reruns.
COLUMNS: tuple[str, ...] = (
    "set",
    "scenario",
    "planner",
    "seed_index",
    "seed",
    "success",
    "certified",
    "status",
    "planning_time_s",
    "post_time_s",
    "length_m",
    "reference_m",
    "reference_source",
    "length_ratio",
    "min_clearance_m",
    "turns",
    "max_curvature_per_m",
    "turn_limit_per_m",
    "flyable",
    "n_obstacles",
    "params",
    *MACHINE_COLUMNS,
)
TIMING_COLUMNS: tuple[str, ...] = ("planning_time_s", "post_time_s")


@dataclass(frozen=True)
class Task:
    """One planner run (or one reference computation) to execute anywhere.

    Attributes
    ----------
    index : position in the benchmark (results are reported in this order).
    set_name : the scenario set it belongs to.
    scenario : the problem.
    planner : a planner name (:data:`apfplan.bench.runners.ALL_PLANNERS`) or
        :data:`REFERENCE`.
    seed_index : which of the scenario's seeds (0, 1, ...).
    seed : the integer seed of the run.
    options : how planners are run.
    reference_time : OMPL time budget of a :data:`REFERENCE` task, s.
    """

    index: int
    set_name: str
    scenario: Scenario
    planner: str
    seed_index: int
    seed: int
    options: RunOptions = field(default_factory=RunOptions)
    reference_time: float = 5.0


def run_seeds(root_seed: int, scenario_name: str, n_seeds: int) -> list[int]:
    """The ``n_seeds`` integer seeds of a scenario (see the module docstring).

    >>> run_seeds(0, "paper", 3) == run_seeds(0, "paper", 3)
    True
    >>> run_seeds(0, "paper", 2) == run_seeds(0, "paper", 3)[:2]
    True
    """
    if root_seed < 0 or n_seeds < 0:
        raise ValueError("root_seed and n_seeds must be >= 0")
    key = zlib.crc32(scenario_name.encode("utf-8"))
    children = np.random.SeedSequence(root_seed, spawn_key=(key,)).spawn(n_seeds)
    return [int(c.generate_state(1, np.uint32)[0]) for c in children]


def make_tasks(
    scenario_sets: dict[str, list[Scenario]],
    planners: list[str],
    n_seeds: int,
    root_seed: int,
    options: RunOptions,
    ompl_reference_time: float | None = None,
) -> list[Task]:
    """Every (scenario, seed index, planner) run, plus one :data:`REFERENCE` task per
    scenario when ``ompl_reference_time`` is given (and the scenario has no known
    optimal length)."""
    tasks: list[Task] = []
    for set_name, scenarios in scenario_sets.items():
        for scenario in scenarios:
            seeds = run_seeds(root_seed, scenario.name, max(n_seeds, 1))
            if ompl_reference_time is not None and known_optimal(scenario) is None:
                tasks.append(
                    Task(
                        len(tasks), set_name, scenario, REFERENCE, 0, seeds[0], options,
                        reference_time=ompl_reference_time,
                    )
                )  # fmt: skip
            for k in range(n_seeds):
                for planner in planners:
                    tasks.append(
                        Task(len(tasks), set_name, scenario, planner, k, seeds[k], options)
                    )
    return tasks


def known_optimal(scenario: Scenario) -> float | None:
    """The scenario's optimal path length when its generator knows one (voxel sets), m."""
    value = scenario.meta.get("optimal_length")
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


@functools.cache
def _warmed_up() -> bool:
    # once per process: compile (or load) the numba kernels before anything is timed
    from apfplan.fleet.warmup import warm_up

    warm_up()
    return True


def execute(task: Task) -> dict[str, Any]:
    """Run ``task`` and score it: one CSV row (see :data:`COLUMNS`) without references.

    The reference columns are filled by :func:`attach_references` once every row is in.
    """
    _warmed_up()
    if task.planner == REFERENCE:
        from apfplan.bench.ompl_planners import reference

        outcome = reference(task.scenario, task.seed, time_limit=task.reference_time)
    else:
        outcome = run(task.scenario, task.planner, task.seed, task.options)
    return score(task, outcome)


def score(task: Task, outcome: Outcome) -> dict[str, Any]:
    """The row of one finished run: certification and every metric of its path."""
    scenario = task.scenario
    world = scenario.world
    limits = resolved_params(scenario, task.options.overrides)
    path = np.asarray(outcome.path, dtype=np.float64).reshape(-1, 3)
    certified = outcome.success and certify(scenario, path, limits.guidance.goal_tolerance)
    angles = turn_angles(path)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0
    # the vehicle as flown: an APF run reports its own parameters (a stuck retry flies
    # slower, turning tighter at the same rate); other planners get the scenario's
    flown = outcome.params or {}
    vehicle = limits.vehicle
    speed = float(flown.get("speed") or vehicle.speed or 1.0)
    turn_limit = float(flown.get("max_turn_rate") or vehicle.max_turn_rate or 0.0) / speed
    curvature = flown_curvature(path, speed * float(flown.get("dt") or vehicle.dt or 0.0))
    row: dict[str, Any] = {
        "set": task.set_name,
        "scenario": scenario.name,
        "planner": task.planner,
        "seed_index": task.seed_index,
        "seed": task.seed,
        "success": bool(outcome.success),
        "certified": bool(certified),
        "status": outcome.status,
        "planning_time_s": outcome.planning_time,
        "post_time_s": outcome.post_time,
        "length_m": length if outcome.success else math.nan,
        "reference_m": math.nan,
        "reference_source": "",
        "length_ratio": math.nan,
        "min_clearance_m": min_clearance(world, path) if len(path) else math.nan,
        "turns": int(np.sum(angles > np.radians(TURN_THRESHOLD_DEG))),
        "max_curvature_per_m": curvature,
        "turn_limit_per_m": turn_limit,
        "flyable": bool(outcome.success and curvature <= turn_limit * (1 + 1e-9)),
        "n_obstacles": len(scenario.obstacles),
        "params": json.dumps(
            outcome.params if outcome.params is not None else run_parameters(scenario, task),
            sort_keys=True,
        ),
        **machine_info(),
    }
    return row


def flown_curvature(path: np.ndarray[Any, Any], step: float) -> float:
    """Largest curvature (1/m) of ``path`` resampled every ``step`` m of arc length.

    A vertex of a polyline is a corner -- infinite curvature -- that no constant-speed
    vehicle flies; resampled at the vehicle's own step ``v dt`` a corner of angle theta
    shows as about theta / step, the turn rate it would need, so geometric paths and
    flown trajectories are measured alike.
    """
    if len(path) < 3 or not step > 0:
        return 0.0
    samples = np.vstack([path[:1], cut_waypoints(path, step)])
    return max_curvature(samples)


def certify(scenario: Scenario, path: np.ndarray[Any, Any], goal_tolerance: float) -> bool:
    """True when ``path`` starts at the start, ends within ``goal_tolerance`` (m) of the
    goal, stays in the bounds and every segment keeps the clearance (exact check)."""
    if len(path) < 2:
        return False
    world = scenario.world
    starts_right = float(np.linalg.norm(path[0] - scenario.start_array)) <= 1e-6
    ends_right = float(np.linalg.norm(path[-1] - scenario.goal_array)) <= goal_tolerance + 1e-9
    inside = bool(np.all(world.bounds.contains(path)))
    return starts_right and ends_right and inside and world.path_free(path)


def run_parameters(scenario: Scenario, task: Task) -> dict[str, Any]:
    """The parameters of a run whose outcome does not report its own (apfplan's APF
    planners do): the RRT's resolved parameters, or OMPL's budget."""
    options = task.options
    if task.planner == RRT_PLANNER:
        params = resolved_params(scenario, options.overrides)
        return {k: v for k, v in params.to_dict().items() if k.startswith("rrt_")} | {
            "waypoint_spacing": params.guidance.waypoint_spacing
        }
    if task.planner in OMPL_NAMES:
        return {"time_limit": options.ompl_time_limit, "simplify": options.ompl_simplify}
    return {"time_limit": task.reference_time, "simplify": True}


@functools.cache
def machine_info() -> dict[str, Any]:
    """Where a run ran: host, CPU model, cores, and the versions that shape timings."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        from importlib.metadata import version

        ompl_version = version("ompl")
    except Exception:
        ompl_version = ""
    return {
        "host": socket.gethostname(),
        "cpu": cpu,
        "cores": os.cpu_count() or 0,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "apfplan": __version__,
        "ompl": ompl_version,
        "backend": ENGINE,
    }


def attach_references(
    rows: list[dict[str, Any]], optimal: dict[str, float], mode: str = "auto"
) -> list[dict[str, Any]]:
    """Rows of the planner runs with ``reference_m``, ``reference_source`` and
    ``length_ratio`` filled; the :data:`REFERENCE` rows themselves are dropped.

    Per scenario the reference is, in this order: the generator's known optimal length
    (``optimal``, by scenario name; voxel sets: a grid path, so continuous paths may be
    shorter), OMPL's long Informed RRT* run when one was made and succeeded
    (``ompl-informedrrtstar``), else the shortest certified path of any run on that
    scenario (``best-of-run``).
    ``mode`` "best" always uses the last. The ratio is length over reference, never
    clipped: below 1 means the run beat the reference.
    """
    if mode not in ("auto", "best"):
        raise ValueError("reference mode must be 'auto' or 'best'")
    references: dict[str, tuple[float, str]] = {}
    best: dict[str, float] = {}
    for row in rows:
        name = row["scenario"]
        if row["certified"]:
            best[name] = min(best.get(name, math.inf), float(row["length_m"]))
        if row["planner"] == REFERENCE and row["certified"] and mode == "auto":
            references[name] = (float(row["length_m"]), "ompl-informedrrtstar")
    out = []
    for row in rows:
        if row["planner"] == REFERENCE:
            continue
        name = row["scenario"]
        ref = references.get(name)
        if mode == "auto" and name in optimal:
            ref = (optimal[name], "optimal")
        if ref is None and name in best:
            ref = (best[name], "best-of-run")
        new = dict(row)
        if ref is not None:
            new["reference_m"], new["reference_source"] = ref
            if row["certified"]:
                new["length_ratio"] = float(row["length_m"]) / ref[0]
        out.append(new)
    return out
