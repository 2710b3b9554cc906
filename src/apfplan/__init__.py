"""apfplan: 3D UAV path planning with RRT-guided artificial potential fields.

The simple case::

    import apfplan
    scenario = apfplan.load_scenario("paper")
    result = apfplan.plan(scenario, planner="improved", seed=0)
    result.status, result.metrics.length
    fleet = apfplan.simulate(apfplan.load_scenario("crossing"), seed=0)

The layers, each a subpackage whose modules import only the layers below it (checked
by import-linter in ``make test``): :mod:`apfplan.core` (geometry, world, fields,
vehicle, params, result, metrics), :mod:`apfplan.scenario` (types, file format,
generators, benchmark sets), :mod:`apfplan.planning` (rrt, planners),
:mod:`apfplan.fleet` (the multi-UAV simulation), :mod:`apfplan.io` (result files,
export, figures, viewer), :mod:`apfplan.bench`, and :mod:`apfplan.cli` on top; the
compiled engine (``apfplan._engine``) sits below them all. The parts stay public for
people who compose their own planner.

``import apfplan`` is cheap: the names below are imported on first use (PEP 562), so
numba, scipy, pydantic and matplotlib load only when a call needs them.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from types import ModuleType
from typing import TYPE_CHECKING, Any

from apfplan._version import __version__

if TYPE_CHECKING:  # what the lazy names are, for type checkers and IDEs
    from apfplan.core.errors import ScenarioError
    from apfplan.core.params import ParameterError, PlannerParams
    from apfplan.core.result import Metrics, PlanResult, RRTResult, Status
    from apfplan.fleet.swarm import FleetMetrics, FleetResult, simulate
    from apfplan.planning.planners import PLANNERS, plan
    from apfplan.scenario.schema import load_scenario, save_scenario
    from apfplan.scenario.types import Scenario

#: each public name -> the module that defines it
_LAZY = {
    "ScenarioError": "apfplan.core.errors",
    "ParameterError": "apfplan.core.params",
    "PlannerParams": "apfplan.core.params",
    "PLANNERS": "apfplan.planning.planners",
    "plan": "apfplan.planning.planners",
    "Metrics": "apfplan.core.result",
    "PlanResult": "apfplan.core.result",
    "RRTResult": "apfplan.core.result",
    "Status": "apfplan.core.result",
    "Scenario": "apfplan.scenario.types",
    "load_scenario": "apfplan.scenario.schema",
    "save_scenario": "apfplan.scenario.schema",
    "FleetMetrics": "apfplan.fleet.swarm",
    "FleetResult": "apfplan.fleet.swarm",
    "simulate": "apfplan.fleet.swarm",
}

#: the flat module paths of the first layout -> where each module lives now. An old
#: path still imports (the same module object, with a DeprecationWarning);
#: ``apfplan.scenario`` and ``apfplan.fleet`` are packages now and re-export their
#: old modules' public names themselves.
MOVED_MODULES: dict[str, str] = {
    "errors": "core.errors",
    "geometry": "core.geometry",
    "world": "core.world",
    "fields": "core.fields",
    "vehicle": "core.vehicle",
    "params": "core.params",
    "result": "core.result",
    "metrics": "core.metrics",
    "schema": "scenario.schema",
    "generators": "scenario.generators",
    "scenario_sets": "scenario.sets",
    "hard_sets": "scenario.hard_sets",
    "rrt": "planning.rrt",
    "planners": "planning.planners",
    "swarm": "fleet.swarm",
    "comms": "fleet.comms",
    "moving": "fleet.moving",
    "output": "io.output",
    "resultdir": "io.resultdir",
    "export": "io.export",
    "viz": "io.viz",
    "viewer": "io.viewer",
}


class _MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``apfplan.<old>`` as the module now at ``apfplan.<new>``."""

    def find_spec(
        self,
        fullname: str,
        path: object = None,
        target: ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        parent, _, short = fullname.rpartition(".")
        if parent != __name__ or short not in MOVED_MODULES:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        new = f"{__name__}.{MOVED_MODULES[spec.name.rpartition('.')[2]]}"
        warnings.warn(f"{spec.name} has moved to {new}", DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the module is the one already imported at its new path."""


if not any(isinstance(f, _MovedModules) for f in sys.meta_path):
    sys.meta_path.append(_MovedModules())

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
