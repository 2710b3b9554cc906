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

``import apfplan`` is cheap: the names below are imported on first use (PEP 562), so
numba, scipy, pydantic and matplotlib load only when a call needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:  # what the lazy names are, for type checkers and IDEs
    from apfplan.errors import ScenarioError
    from apfplan.params import ParameterError, PlannerParams
    from apfplan.planners import PLANNERS, plan
    from apfplan.result import Metrics, PlanResult, RRTResult, Status
    from apfplan.scenario import Scenario
    from apfplan.schema import load_scenario, save_scenario
    from apfplan.swarm import FleetMetrics, FleetResult, simulate

#: each public name -> the module that defines it
_LAZY = {
    "ScenarioError": "apfplan.errors",
    "ParameterError": "apfplan.params",
    "PlannerParams": "apfplan.params",
    "PLANNERS": "apfplan.planners",
    "plan": "apfplan.planners",
    "Metrics": "apfplan.result",
    "PlanResult": "apfplan.result",
    "RRTResult": "apfplan.result",
    "Status": "apfplan.result",
    "Scenario": "apfplan.scenario",
    "load_scenario": "apfplan.schema",
    "save_scenario": "apfplan.schema",
    "FleetMetrics": "apfplan.swarm",
    "FleetResult": "apfplan.swarm",
    "simulate": "apfplan.swarm",
}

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


def __getattr__(name: str) -> Any:
    """A public name, imported from its module on first use (then kept here)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'apfplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
