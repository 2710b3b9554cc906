"""One benchmark from start to finish: sets -> tasks -> executor -> references -> files.

:func:`benchmark` is what ``apfplan bench`` runs; the pieces it composes stay usable on
their own (:mod:`~apfplan.bench.tasks`, :mod:`~apfplan.bench.executors`,
:mod:`~apfplan.bench.report`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apfplan.bench.executors import DaskScheduler, run_tasks
from apfplan.bench.report import box_plots, summary_markdown, write_csv
from apfplan.bench.runners import (
    OMPL_NAMES,
    RRT_PLANNER,
    RunOptions,
    check_planners,
    resolved_params,
)
from apfplan.bench.tasks import attach_references, known_optimal, make_tasks
from apfplan.scenario.sets import SETS
from apfplan.scenario.types import Scenario

#: names that stand for several sets
SET_GROUPS: dict[str, tuple[str, ...]] = {
    "forest": ("forest-20", "forest-60", "forest-150"),
}


def expand_sets(names: list[str]) -> list[str]:
    """Set names with groups expanded, duplicates removed; ValueError on unknown names."""
    out: list[str] = []
    for name in names:
        for member in SET_GROUPS.get(name, (name,)):
            if member not in SETS:
                known = ", ".join([*SET_GROUPS, *SETS])
                raise ValueError(f"unknown scenario set '{member}' (choose from {known})")
            if member not in out:
                out.append(member)
    return out


@dataclass(frozen=True)
class BenchResult:
    """What :func:`benchmark` produced: the rows and the files it wrote."""

    rows: list[dict[str, Any]]
    files: list[Path]
    notes: list[str]


def benchmark(
    sets: list[str],
    planners: list[str],
    n_seeds: int,
    root_seed: int = 0,
    out_dir: Path | None = None,
    options: RunOptions | None = None,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    reference: str = "auto",
    reference_time: float = 5.0,
    progress: bool = False,
    command: str = "",
) -> BenchResult:
    """Run every planner on every scenario of ``sets`` with ``n_seeds`` seeds.

    ``reference`` "auto": a scenario's known optimal length, else a long OMPL Informed
    RRT* run of ``reference_time`` seconds when OMPL is installed, else the best run;
    "best": always the shortest certified path of the benchmark itself. With
    ``out_dir``, writes ``runs.csv``, ``summary.md``, ``time.png``, ``length_ratio.png``
    and the scenarios as files under ``scenarios/``.
    """
    from apfplan.bench.ompl_planners import ompl_missing

    check_planners(planners)
    if n_seeds < 1:
        raise ValueError("n_seeds must be >= 1")
    options = options or RunOptions()
    notes: list[str] = []
    missing = ompl_missing()
    skipped = [p for p in planners if p in OMPL_NAMES]
    if missing is not None and skipped:
        # the suite runs without OMPL, and says so
        planners = [p for p in planners if p not in OMPL_NAMES]
        if not planners:
            raise ValueError(f"only OMPL planners were asked for: {missing}")
        notes.append(f"skipped {', '.join(skipped)}: {missing}")
    elif missing is not None:
        notes.append(f"OMPL not available ({missing}); references come from the runs")
    scenario_sets: dict[str, list[Scenario]] = {s: SETS[s](root_seed) for s in expand_sets(sets)}
    check_overrides(scenario_sets, planners, options)
    use_ompl_reference = reference == "auto" and missing is None
    tasks = make_tasks(
        scenario_sets,
        planners,
        n_seeds,
        root_seed,
        options,
        ompl_reference_time=reference_time if use_ompl_reference else None,
    )
    raw = run_tasks(tasks, executor, workers, scheduler, progress)
    optimal = {
        s.name: value
        for scenarios in scenario_sets.values()
        for s in scenarios
        if (value := known_optimal(s)) is not None
    }
    rows = attach_references(raw, optimal, reference)
    if any(p in OMPL_NAMES for p in planners):
        notes.append(
            "OMPL's RRT and RRTConnect repeat for a seed when they finish within the "
            "budget; the time-bounded RRT*, Informed RRT* and the references do not."
        )
    files: list[Path] = []
    if out_dir is not None:
        files = write_outputs(rows, scenario_sets, out_dir, command, notes)
    return BenchResult(rows, files, notes)


def check_overrides(
    scenario_sets: dict[str, list[Scenario]], planners: list[str], options: RunOptions
) -> None:
    """Resolve the overrides on every scenario for every apfplan planner before any run,
    so a parameter that cannot work on some map (a step too short to cross it, ...)
    fails at once with :class:`~apfplan.core.params.ParameterError`, not from a worker."""
    from apfplan.planning.planners import PLANNERS

    for scenarios in scenario_sets.values():
        for scenario in scenarios:
            for name in planners:
                if name in PLANNERS:
                    strategy = PLANNERS[name]
                    strategy.resolve(scenario.planner_params(**options.overrides), scenario.world)
                elif name == RRT_PLANNER:
                    resolved_params(scenario, options.overrides)


def write_outputs(
    rows: list[dict[str, Any]],
    scenario_sets: dict[str, list[Scenario]],
    out_dir: Path,
    command: str,
    notes: list[str],
) -> list[Path]:
    """Write the CSV, the summary, the plots and the scenario files; return their paths."""
    from apfplan.scenario.schema import save_scenario

    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "runs.csv"
    write_csv(rows, csv_path)
    md_path = out_dir / "summary.md"
    md_path.write_text(summary_markdown(rows, command, notes=notes), encoding="utf-8")
    files = [csv_path, md_path, *box_plots(rows, out_dir)]
    scenario_dir = out_dir / "scenarios"
    scenario_dir.mkdir(exist_ok=True)
    for scenarios in scenario_sets.values():
        for s in scenarios:
            path = scenario_dir / f"{s.name}.yaml"
            save_scenario(s, path)
            files.append(path)
    return files
