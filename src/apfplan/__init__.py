"""apfplan: 3D UAV path planning with RRT-guided artificial potential fields.

The simple case::

    import apfplan
    scenario = apfplan.load_scenario("paper")
    result = apfplan.plan(scenario, planner="improved", seed=0)
    result.status, result.metrics.length
    fleet = apfplan.simulate(apfplan.load_scenario("crossing"), seed=0)

The parts (:mod:`apfplan.geometry`, :mod:`apfplan.world`, :mod:`apfplan.fields`,
:mod:`apfplan.vehicle`, :mod:`apfplan.rrt`, :mod:`apfplan.planners`) stay public for
people who compose their own planner.
"""

from __future__ import annotations

__version__ = "0.1.0"

from apfplan.errors import ScenarioError
from apfplan.params import ParameterError, PlannerParams
from apfplan.planners import PLANNERS, plan
from apfplan.result import Metrics, PlanResult, RRTResult, Status
from apfplan.scenario import Scenario
from apfplan.schema import load_scenario, save_scenario
from apfplan.swarm import FleetMetrics, FleetResult, simulate

__all__ = [
    "PLANNERS",
    "FleetMetrics",
    "FleetResult",
    "Metrics",
    "ParameterError",
    "PlanResult",
    "PlannerParams",
    "RRTResult",
    "Scenario",
    "ScenarioError",
    "Status",
    "__version__",
    "load_scenario",
    "plan",
    "save_scenario",
    "simulate",
]
