"""Every planner the benchmark can run, behind one call: ``run(scenario, planner, seed)``.

* ``traditional``, ``guided``, ``improved`` -- apfplan's APF planners
  (:func:`apfplan.planning.planners.plan`); the planning time covers the RRT pre-plan and the
  roll-out.
* ``rrt`` -- apfplan's RRT pre-planner alone (Steps 1-8, then shortcut), with the
  parameters the improved planner would use on the scenario.
* ``ompl-rrt``, ``ompl-rrtconnect``, ``ompl-rrtstar``, ``ompl-informedrrtstar`` --
  OMPL's planners on the same exact collision geometry
  (:mod:`apfplan.bench.ompl_planners`, optional extra ``apfplan[ompl]``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfplan.bench.outcome import Outcome
from apfplan.core.params import PlannerParams, ResolvedParams
from apfplan.planning.planners import PLANNERS, plan, preplan
from apfplan.planning.rrt import prepare as prepare_preplan
from apfplan.scenario.types import Scenario

APF_PLANNERS: tuple[str, ...] = tuple(PLANNERS)
RRT_PLANNER = "rrt"
#: OMPL planner names (the adapter module is imported only when one is run)
OMPL_NAMES: tuple[str, ...] = (
    "ompl-rrt",
    "ompl-rrtconnect",
    "ompl-rrtstar",
    "ompl-informedrrtstar",
)
ALL_PLANNERS: tuple[str, ...] = (*APF_PLANNERS, RRT_PLANNER, *OMPL_NAMES)


@dataclass(frozen=True)
class RunOptions:
    """How planners are run (the same for every run of a benchmark).

    Attributes
    ----------
    overrides : planner parameters (:class:`~apfplan.core.params.PlannerParams` fields) for
        apfplan's planners, on top of each scenario's ``planner:`` block.
    ompl_time_limit : OMPL time budget per run, s (RRT and RRTConnect stop at the first
        solution; RRT* and Informed RRT* use all of it).
    ompl_simplify : run OMPL's path simplifier after the (timed) solve; its time is
        reported separately as ``post_time``.
    """

    overrides: dict[str, Any] = field(default_factory=dict)
    ompl_time_limit: float = 1.0
    ompl_simplify: bool = True

    def __post_init__(self) -> None:
        PlannerParams.from_mapping(dict(self.overrides))  # unknown or invalid names fail here
        if not self.ompl_time_limit > 0:
            raise ValueError("ompl_time_limit must be > 0 s")


def check_planners(names: list[str]) -> None:
    """Raise ValueError naming an unknown planner."""
    for name in names:
        if name not in ALL_PLANNERS:
            raise ValueError(f"unknown planner '{name}' (choose from {', '.join(ALL_PLANNERS)})")


def resolved_params(scenario: Scenario, overrides: dict[str, Any]) -> ResolvedParams:
    """The improved planner's resolved parameters on ``scenario`` (also used by ``rrt``
    and for the vehicle's turn limit)."""
    return PLANNERS["improved"].resolve(scenario.planner_params(**overrides), scenario.world)


def run(scenario: Scenario, planner: str, seed: int, options: RunOptions) -> Outcome:
    """Run ``planner`` once on ``scenario`` with the integer ``seed``."""
    if planner in APF_PLANNERS:
        result = plan(scenario, planner, seed=seed, **options.overrides)
        return Outcome(
            success=result.reached,
            status=str(result.status),
            path=result.positions,
            planning_time=result.metrics.planning_time,
            params=result.params.to_dict(),
        )
    if planner == RRT_PLANNER:
        # the trees alone: no APF probe, no overflight (Readings 23-24), unless given
        trees = {"apf_probe": False, "overflight": False, **options.overrides}
        params = resolved_params(scenario, trees)
        rng = np.random.default_rng(seed)
        prepare_preplan(scenario.world)
        t0 = time.perf_counter()
        pre = preplan(scenario.world, scenario.start_array, scenario.goal_array, params, rng)
        elapsed = time.perf_counter() - t0
        return Outcome(
            success=pre.success,
            status="reached" if pre.success else "no_solution",
            path=pre.path,
            planning_time=elapsed,
        )
    if planner in OMPL_NAMES:
        from apfplan.bench.ompl_planners import solve

        return solve(
            scenario,
            planner,
            seed,
            time_limit=options.ompl_time_limit,
            simplify=options.ompl_simplify,
        )
    raise ValueError(f"unknown planner '{planner}' (choose from {', '.join(ALL_PLANNERS)})")
