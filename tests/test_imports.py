"""Start-up: what ``import apfplan`` and the CLI import, and where numba is imported."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import apfplan

SRC = Path(apfplan.__file__).parent
#: packages a plain ``import apfplan`` must not load (each costs 0.1-1 s or more)
HEAVY = ("numba", "llvmlite", "scipy", "matplotlib", "pydantic", "plotly", "yaml")


def imported_after(code: str) -> set[str]:
    """The top-level packages in ``sys.modules`` of a fresh interpreter after ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    return {name.split(".")[0] for name in json.loads(proc.stdout.splitlines()[-1])}


def test_import_apfplan_loads_no_heavy_package() -> None:
    loaded = imported_after("import apfplan")
    assert not loaded & set(HEAVY), f"import apfplan loaded {sorted(loaded & set(HEAVY))}"


@pytest.mark.parametrize(
    "module", ["apfplan.cli", "apfplan.planning.planners", "apfplan.core.world"]
)
def test_modules_on_the_plan_path_load_neither_numba_nor_scipy(module: str) -> None:
    # the CLI's parser, the planners and the world import the kernels (numba) only
    # when a call needs them, and scipy only for maps and trees large enough
    heavy = imported_after(f"import {module}") & {"numba", "scipy", "matplotlib"}
    assert not heavy, f"import {module} loaded {sorted(heavy)}"


def test_the_lazy_names_are_the_modules_objects() -> None:
    from apfplan.fleet.swarm import simulate
    from apfplan.planning.planners import plan

    assert apfplan.plan is plan and apfplan.simulate is simulate
    assert set(apfplan.__all__) <= set(dir(apfplan))
    for name in apfplan.__all__:
        assert getattr(apfplan, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        apfplan.nonexistent  # noqa: B018


def test_numba_is_imported_by_the_kernel_modules_only() -> None:
    importers = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            if any(n == "numba" or n.startswith("numba.") for n in names):
                importers.add(path.relative_to(SRC).as_posix())
    assert importers == {
        "_engine/kernels.py",
        "_engine/rrt_kernels.py",
        "_engine/fieldmath.py",
        "_engine/jit.py",
    }


def test_cli_plan_loads_only_the_kernels_it_calls(tmp_path: Path) -> None:
    # `apfplan plan` warms up on its own plan, not with warm_up(): the fleets' and the
    # trees' kernels stay unloaded (and, on a first call, uncompiled) on the paper's
    # room, whose pre-plan is the APF probe's route
    probe = (
        "import json\n"
        "from apfplan.cli import main\n"
        f"assert main(['plan', 'paper', '--out', {str(tmp_path / 'out')!r}]) == 0\n"
        "from apfplan._engine import kernels as K, rrt_kernels as RK\n"
        "used = {f.__name__: len(f.signatures) for f in (K.fleet_step, RK.probe_flown,"
        " RK.connect_flown, RK.connect, RK.overflight_flown)}\n"
        "print(json.dumps(used))\n"
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-c", probe],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
        env=env,
    )
    used = json.loads(proc.stdout.splitlines()[-1])
    assert used["probe_flown"] == 1, used
    assert not any(
        used[k] for k in ("fleet_step", "connect_flown", "connect", "overflight_flown")
    ), used


def test_the_planning_clock_leaves_numba_s_one_off_work_out() -> None:
    # a fresh interpreter loads the plan's kernels from numba's cache (or compiles them)
    # inside plan()'s window: that time is jit_time, not planning_time; the same plan
    # again loads nothing
    probe = (
        "import json, time\n"
        "from apfplan import load_scenario, plan\n"
        "sc = load_scenario('paper')\n"
        "t = time.perf_counter(); a = plan(sc, 'improved'); wall = time.perf_counter() - t\n"
        "b = plan(sc, 'improved')\n"
        "print(json.dumps([wall, a.metrics.planning_time, a.metrics.jit_time,"
        " b.metrics.planning_time, b.metrics.jit_time]))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=600
    )
    wall, clock_a, jit_a, clock_b, jit_b = json.loads(proc.stdout.splitlines()[-1])
    assert jit_a > 0.0 and jit_b == 0.0, (jit_a, jit_b)
    assert clock_a > 0.0 and clock_a + jit_a < wall, (clock_a, jit_a, wall)
    # loading (let alone compiling) the kernels takes far longer than the warm plan
    assert jit_a > 10 * clock_b > 0.0, (jit_a, clock_b)
