"""What one planner run returns before the benchmark scores it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from apfplan.core.geometry import FloatArray


@dataclass(frozen=True)
class Outcome:
    """The raw result of one planner run on one scenario.

    Attributes
    ----------
    success : the planner says it connected start and goal (scored separately by an
        exact segment check: a success is not trusted, it is certified).
    status : the planner's own word for how it ended ("reached", "stuck", "timeout",
        "no_solution", ...).
    path : (N, 3) polyline from start to wherever the run ended, m (may be empty).
    planning_time : wall time of planning, s (what the benchmark compares).
    post_time : wall time of post-processing not counted in ``planning_time``
        (e.g. OMPL's path simplification), s.
    params : the resolved planner parameters the run flew with (apfplan's APF planners:
        they can differ from the scenario's, e.g. after a stuck retry), else None.
    """

    success: bool
    status: str
    path: FloatArray
    planning_time: float
    post_time: float = 0.0
    params: dict[str, Any] | None = None
