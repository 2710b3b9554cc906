"""Every built-in scenario loads and runs with every planner (smoke test)."""

from __future__ import annotations

import pytest

from apfplan import PLANNERS, Status, plan
from apfplan.scenario.schema import builtin_names, load_scenario


@pytest.mark.parametrize("name", builtin_names())
@pytest.mark.parametrize("planner", list(PLANNERS))
def test_builtin_runs(name: str, planner: str) -> None:
    sc = load_scenario(name)
    r = plan(sc, planner, seed=0, rrt_max_iter=2000)
    assert isinstance(r.status, Status)
    assert r.positions.shape[1] == 3 and len(r.times) == len(r.positions)
    if r.status is Status.REACHED:
        assert sc.world.path_free(r.positions)
    if name.startswith("forest") and planner == "improved":
        assert r.status is Status.REACHED
