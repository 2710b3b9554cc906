"""The benchmark: seeds, certification, references, executors, reports and the CLI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apfplan.bench.executors import ExecutorError, map_ordered, run_tasks
from apfplan.bench.outcome import Outcome
from apfplan.bench.report import read_csv, summary_markdown, time_ratios, write_csv
from apfplan.bench.runners import RunOptions, check_planners, run
from apfplan.bench.suite import benchmark, expand_sets
from apfplan.bench.tasks import (
    COLUMNS,
    TIMING_COLUMNS,
    Task,
    attach_references,
    certify,
    execute,
    flown_curvature,
    make_tasks,
    run_seeds,
    score,
)
from apfplan.cli import main
from apfplan.scenario.schema import load_scenario

PAPER = load_scenario("paper")


def _untimed(rows: list[dict[str, object]]) -> list[dict[str, object]]:
    # NaN != NaN, so missing values compare as None
    return [
        {k: None if v != v else v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows
    ]


# --------------------------------------------------------------------------- seeds


@given(st.integers(0, 2**32), st.text(min_size=1, max_size=20), st.integers(1, 6))
@settings(max_examples=30, deadline=None)
def test_run_seeds_are_prefix_stable_and_per_scenario(root: int, name: str, n: int) -> None:
    seeds = run_seeds(root, name, n)
    assert seeds == run_seeds(root, name, n)
    assert seeds[: n - 1] == run_seeds(root, name, n - 1)
    assert all(0 <= s < 2**32 for s in seeds)
    assert run_seeds(root, name + "x", n) != seeds


def test_every_planner_sees_the_same_seed_and_other_sets_do_not_matter() -> None:
    options = RunOptions()
    alone = make_tasks({"paper": [PAPER]}, ["improved", "rrt"], 3, 7, options)
    with_more = make_tasks(
        {"forest": [load_scenario("forest-20")], "paper": [PAPER]}, ["rrt"], 3, 7, options
    )
    seeds = {(t.seed_index, t.planner): t.seed for t in alone}
    assert all(seeds[(k, "improved")] == seeds[(k, "rrt")] for k in range(3))
    assert [t.seed for t in with_more if t.scenario.name == "paper"] == [
        seeds[(k, "rrt")] for k in range(3)
    ]
    assert [t.index for t in alone] == list(range(len(alone)))


# --------------------------------------------------------------------------- scoring


def test_certify_needs_start_goal_bounds_and_exact_clearance() -> None:
    start, goal = PAPER.start_array, PAPER.goal_array
    result = run(PAPER, "rrt", 0, RunOptions())
    assert result.success and certify(PAPER, result.path, 0.2)
    straight = np.array([start, goal])
    assert not PAPER.world.path_free(straight)  # the paper puts obstacles on the line
    assert not certify(PAPER, straight, 0.2)
    assert not certify(PAPER, result.path[:-1], 0.0)  # stops short of the goal
    assert not certify(PAPER, result.path[1:], 0.2)  # does not start at the start
    assert not certify(PAPER, start[None], 0.2)


def test_the_rrt_planner_is_the_trees_alone() -> None:
    """``rrt`` measures apfplan's RRT-Connect pre-plan (shortcut), not the APF probe
    or the overflight that come before it in the improved planner (Readings 23-24)."""
    from apfplan.planning.planners import PLANNERS, preplan
    from apfplan.scenario.sets import SETS

    for sc in (PAPER, SETS["city"](0)[0]):
        params = PLANNERS["improved"].resolve(
            sc.planner_params(apf_probe=False, overflight=False), sc.world
        )
        trees = preplan(sc.world, sc.start_array, sc.goal_array, params, np.random.default_rng(4))
        assert trees.source == "rrt" and trees.iterations > 0
        assert np.array_equal(run(sc, "rrt", 4, RunOptions()).path, trees.path)


def test_a_claimed_success_through_an_obstacle_is_not_certified() -> None:
    task = Task(0, "paper", PAPER, "improved", 0, 0)
    fake = Outcome(True, "reached", np.array([PAPER.start, PAPER.goal]), 0.001)
    row = score(task, fake)
    assert row["success"] and not row["certified"] and not math.isnan(row["length_m"])
    assert set(row) == set(COLUMNS)


def test_references_fill_ratios_without_clipping() -> None:
    rows = [
        {"scenario": "a", "planner": "x", "certified": True, "length_m": 9.0},
        {"scenario": "a", "planner": "y", "certified": True, "length_m": 12.0},
        {"scenario": "a", "planner": "reference", "certified": True, "length_m": 10.0},
        {"scenario": "b", "planner": "x", "certified": False, "length_m": math.nan},
        {"scenario": "b", "planner": "y", "certified": True, "length_m": 4.0},
        {"scenario": "c", "planner": "x", "certified": True, "length_m": 3.0},
    ]
    for r in rows:
        r.update(reference_m=math.nan, reference_source="", length_ratio=math.nan)
    out = attach_references(rows, {"c": 2.0})
    assert [r["planner"] for r in out] == ["x", "y", "x", "y", "x"]
    assert out[0]["length_ratio"] == pytest.approx(0.9)  # beat the reference: ratio < 1
    assert out[0]["reference_source"] == "ompl-informedrrtstar"
    assert math.isnan(out[2]["length_ratio"]) and out[2]["reference_source"] == "best-of-run"
    assert out[3]["length_ratio"] == 1.0
    assert out[4]["reference_source"] == "optimal" and out[4]["length_ratio"] == 1.5
    best = attach_references(rows, {"c": 2.0}, mode="best")
    assert best[0]["reference_m"] == 9.0 and best[4]["reference_source"] == "best-of-run"


def test_time_ratio_pairs_runs_by_scenario_and_seed() -> None:
    rows = [
        {"set": "s", "scenario": "a", "seed_index": k, "planner": p, "planning_time_s": t}
        for k, (ta, tb) in enumerate([(1.0, 2.0), (3.0, 1.0), (1.0, 4.0)])
        for p, t in (("fast", ta), ("base", tb))
    ]
    assert time_ratios(rows, "fast", "base") == {"s": 0.5}
    assert time_ratios(rows, "fast", "missing") == {}


# --------------------------------------------------------------------------- executors


def test_serial_process_and_dask_give_identical_rows(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    sets = {"paper": [PAPER], "trap": [load_scenario("paper")]}
    tasks = make_tasks(sets, ["traditional", "improved", "rrt"], 2, 3, RunOptions())
    serial = run_tasks(tasks, "serial")
    pooled = run_tasks(tasks, "process", workers=2)
    dasked = run_tasks(tasks, "dask", workers=2)
    assert _untimed(serial) == _untimed(pooled) == _untimed(dasked)
    assert [r["planner"] for r in serial] == [t.planner for t in tasks]
    write_csv(serial, tmp_path / "a.csv")
    write_csv(pooled, tmp_path / "b.csv")
    assert _untimed(read_csv(tmp_path / "a.csv")) == _untimed(read_csv(tmp_path / "b.csv"))


def test_executor_errors_are_clear() -> None:
    with pytest.raises(ExecutorError, match="unknown executor"):
        map_ordered(abs, [1], "threads")
    with pytest.raises(ExecutorError, match="needs the dask executor"):
        map_ordered(abs, [1], "process", scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ExecutorError, match="workers"):
        map_ordered(abs, [1], "process", workers=0)
    assert map_ordered(abs, [-1, 2, -3], "serial") == [1, 2, 3]


def test_execute_is_deterministic_for_apfplan_planners() -> None:
    task = make_tasks({"paper": [PAPER]}, ["improved"], 1, 0, RunOptions())[0]
    assert _untimed([execute(task)]) == _untimed([execute(task)])


# --------------------------------------------------------------------------- suite


def test_sets_and_planners_are_checked() -> None:
    assert expand_sets(["forest", "paper", "forest-20"]) == [
        "forest-20",
        "forest-60",
        "forest-150",
        "paper",
    ]
    with pytest.raises(ValueError, match="unknown scenario set 'forrest'"):
        expand_sets(["forrest"])
    with pytest.raises(ValueError, match="unknown planner 'rrt-star'"):
        check_planners(["rrt-star"])
    with pytest.raises(ValueError, match="k_atr"):
        RunOptions(overrides={"k_atr": 1.0})


def test_benchmark_writes_csv_summary_plots_and_scenarios(tmp_path: Path) -> None:
    result = benchmark(
        ["paper"], ["traditional", "improved"], 2, out_dir=tmp_path, executor="serial",
        reference="best",
    )  # fmt: skip
    names = {p.name for p in result.files}
    assert {"runs.csv", "summary.md", "time.png", "length_ratio.png", "paper.yaml"} <= names
    rows = read_csv(tmp_path / "runs.csv")
    assert len(rows) == 4 and [r["planner"] for r in rows[:2]] == ["traditional", "improved"]
    improved = [r for r in rows if r["planner"] == "improved"]
    assert all(
        r["certified"] and r["length_ratio"] == pytest.approx(1.0, abs=0.05) for r in improved
    )
    assert all(not r["certified"] for r in rows if r["planner"] == "traditional")
    text = (tmp_path / "summary.md").read_text()
    assert "| paper | improved | 2 | 100 % | 100 % |" in text
    assert load_scenario(str(tmp_path / "scenarios" / "paper.yaml")) == PAPER
    assert "| paper | traditional" in summary_markdown(rows)


def test_cli_bench_runs_and_rejects_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "b"
    code = main(
        ["bench", "--set", "paper", "--planners", "improved,rrt", "--seeds", "1", "--serial",
         "--reference", "best", "--out", str(out), "--no-progress"]
    )  # fmt: skip
    assert code == 0 and (out / "runs.csv").exists()
    assert "| paper | rrt | 1 |" in capsys.readouterr().out
    bad = [
        (["--set", "nope"], "unknown scenario set 'nope'"),
        (["--set", "paper", "--planners", "improve"], "unknown planner 'improve'"),
        (["--set", "paper", "--param", "rho0=-1"], "--param rho0"),
        (["--set", "paper", "--param", "rh0=1"], "did you mean"),
        (["--set", "paper", "--seeds", "0"], "--seeds 0"),
        (["--set", "paper", "--workers", "0"], "--workers 0"),
        (["--set", "paper", "--ompl-time", "0"], "--ompl-time 0"),
    ]
    for extra, message in bad:
        assert main(["bench", "--out", str(out), "--serial", *extra]) == 2, extra
        assert message in capsys.readouterr().err


@given(st.floats(0.5, 20.0), st.floats(0.01, 0.2))
@settings(max_examples=25, deadline=None)
def test_flown_curvature_of_an_arc_is_one_over_its_radius(radius: float, step: float) -> None:
    # the polyline's vertices are 20 times denser than the resampling step
    t = np.linspace(0.0, np.pi, int(np.ceil(20 * np.pi * radius / step)) + 1)
    arc = np.column_stack([radius * np.cos(t), radius * np.sin(t), np.zeros_like(t)])
    assert flown_curvature(arc, step) == pytest.approx(1.0 / radius, rel=0.02)


@given(st.floats(0.1, 3.0), st.floats(0.01, 0.2))
@settings(max_examples=25, deadline=None)
def test_a_corner_needs_about_its_angle_over_the_step(angle: float, step: float) -> None:
    corner = np.array([[0.0, 0, 0], [5.0, 0, 0], [5 + 5 * np.cos(angle), 5 * np.sin(angle), 0]])
    kappa = flown_curvature(corner, step)
    assert angle / (2.01 * step) <= kappa <= angle / step * 1.01
    assert flown_curvature(corner[:2], step) == 0.0


def test_cli_tune_writes_a_planner_block_and_rejects_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t"
    code = main(["tune", "--set", "paper", "--method", "random", "--budget", "3", "--seeds", "1",
                 "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0 and "best:" in capsys.readouterr().out
    assert (out / "best.yaml").exists() and (out / "history.csv").exists()
    assert load_scenario(str(out / "scenarios" / "paper.yaml")).planner
    for extra, message in [
        (["--set", "nope"], "unknown scenario set 'nope'"),
        (["--set", "paper", "--budget", "0"], "--budget 0"),
        (["--set", "paper", "--workers", "0"], "--workers 0"),
    ]:
        assert main(["tune", "--out", str(out), *extra]) == 2, extra
        assert message in capsys.readouterr().err


def test_without_ompl_the_suite_runs_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    import apfplan.bench.ompl_planners as adapter

    monkeypatch.setattr(adapter, "ompl_missing", lambda: "OMPL is not installed")
    result = benchmark(
        ["paper"], ["improved", "ompl-rrtconnect"], 1, executor="serial", reference="best"
    )
    assert [r["planner"] for r in result.rows] == ["improved"]
    assert any("skipped ompl-rrtconnect: OMPL is not installed" in n for n in result.notes)
    with pytest.raises(ValueError, match="only OMPL planners"):
        benchmark(["paper"], ["ompl-rrt"], 1, executor="serial")


def test_a_running_dask_scheduler_gives_the_same_rows() -> None:
    distributed = pytest.importorskip("distributed")
    tasks = make_tasks({"paper": [PAPER]}, ["improved", "rrt"], 2, 5, RunOptions())
    serial = run_tasks(tasks, "serial")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = run_tasks(tasks, "dask", scheduler=cluster.scheduler_address)
    assert _untimed(serial) == _untimed(remote)
    with pytest.raises(ExecutorError, match="cannot reach Dask scheduler"):
        run_tasks(tasks[:1], "dask", scheduler="tcp://127.0.0.1:9")


def test_the_turn_limit_is_the_flown_vehicles() -> None:
    task = Task(0, "paper", PAPER, "improved", 0, 0)
    path = np.array([PAPER.start, [5.0, 1.0, 1.0]])
    scenario_vehicle = score(task, Outcome(False, "stuck", path, 0.0))
    slower = score(
        task,
        Outcome(False, "stuck", path, 0.0, params={"speed": 0.5, "max_turn_rate": 4.0, "dt": 0.05}),
    )
    assert scenario_vehicle["turn_limit_per_m"] == 4.0  # 4 rad/s at 1 m/s in the paper room
    assert slower["turn_limit_per_m"] == 8.0
    assert '"speed": 0.5' in slower["params"]
