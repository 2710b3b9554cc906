"""Hostile result folders for ``apfplan export`` and ``apfplan view`` (and bad flags).

Every case builds a small result folder in its own tmp dir with the writers of
:mod:`apfplan.io.output` (a straight flight in an empty box, or a pair of UAVs), breaks one
thing, and runs the command as a user would (:mod:`hostile`): exit 2 with one
``apfplan: error:`` line naming the file and the field (or line and column), or the
flag. The in-process tests at the end check the reader (:mod:`apfplan.io.resultdir`)
itself.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hostile import Accepted, Hostile, check_accepted, check_hostile

from apfplan.core.metrics import compute_metrics
from apfplan.core.params import PlannerParams
from apfplan.core.result import PlanResult, Status
from apfplan.io.export import MissionError, export_result, load_geofence, read_trajectories
from apfplan.io.output import (
    result_summary,
    write_fleet_csv,
    write_json,
    write_obstacles_csv,
    write_points_csv,
    write_trajectory_csv,
)
from apfplan.io.resultdir import MAX_LINE, ResultDirError, check_scenario, read_result
from apfplan.scenario.schema import load_scenario

ORIGIN = "origin: {lat: 47.397742, lon: 8.545594, alt: 488.0}\n"
BOX = "bounds: {min: [0, 0, 0], max: [20, 20, 20]}\nclearance: 0.2\nobstacles: []\n"
PLAN_YAML = f"name: open-box\n{BOX}start: [1, 1, 1]\ngoal: [9, 9, 9]\n{ORIGIN}"
FLEET_YAML = (
    f"name: open-pair\n{BOX}{ORIGIN}"
    "uavs:\n  - {start: [1, 10, 5], goal: [19, 10, 5]}\n"
    "  - {start: [10, 1, 7], goal: [10, 19, 7]}\n"
    "separation: {d_min: 1.5, d_max: 6.0}\n"
)
PARAMS = PlannerParams(speed=1.0, dt=0.1, goal_tolerance=0.2)
#: samples of the synthetic flights
PLAN_SAMPLES, FLEET_SAMPLES = 81, 21

Edit = Callable[[Path], object]


def _line(start: list[float], goal: list[float], n: int, stop: int | None = None) -> np.ndarray:
    """``n`` samples from ``start`` to ``goal`` (the first ``stop`` of them)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    p = np.asarray(start, float) + s * (np.asarray(goal, float) - np.asarray(start, float))
    return np.asarray(p[:stop], dtype=np.float64)


def write_plan(run: Path, status: str = "reached", stop: int | None = None) -> None:
    """A ``plan`` result folder: a straight flight start -> goal (``stop`` samples)."""
    run.mkdir(parents=True, exist_ok=True)
    (run / "scenario.yaml").write_text(PLAN_YAML)
    scenario = load_scenario(run / "scenario.yaml")
    p = _line([1, 1, 1], [9, 9, 9], PLAN_SAMPLES, stop)
    t = 0.1 * np.arange(len(p), dtype=np.float64)
    v = np.tile((np.array([8.0, 8.0, 8.0]) / 8.0), (len(p), 1))
    result = PlanResult(
        status=Status(status),
        planner="improved",
        times=t,
        positions=p,
        velocities=v,
        rrt=None,
        metrics=compute_metrics(scenario.world, p, 0.001),
        params=PARAMS,
        seed=0,
        scenario=scenario.name,
        scenario_source=scenario.source_ref,
    )
    write_trajectory_csv(result, run / "trajectory.csv")
    write_json(result_summary(result), run / "result.json")


def write_fleet(run: Path) -> None:
    """A ``swarm`` result folder: two UAVs flying straight to their goals."""
    run.mkdir(parents=True, exist_ok=True)
    (run / "scenario.yaml").write_text(FLEET_YAML)
    scenario = load_scenario(run / "scenario.yaml")
    tracks = [_line(list(u.start), list(u.goal), FLEET_SAMPLES) for u in scenario.uavs]
    positions = np.stack(tracks, axis=1)
    velocities = np.gradient(positions, axis=0)
    fake = SimpleNamespace(
        times=np.arange(FLEET_SAMPLES, dtype=float),
        positions=positions,
        velocities=velocities,
        obstacle_positions=np.zeros((FLEET_SAMPLES, 0, 3)),
        obstacle_radius=np.zeros(0),
    )
    write_fleet_csv(fake, run / "trajectory.csv")  # type: ignore[arg-type]
    write_obstacles_csv(fake, run / "obstacles.csv")  # type: ignore[arg-type]
    ids = np.repeat([0, 1], 2)
    write_points_csv(np.concatenate([t[[0, -1]] for t in tracks]), run / "rrt_path.csv", ids)
    summary = {
        "scenario": scenario.name,
        "scenario_source": scenario.source_ref,
        "seed": 0,
        "uavs": 2,
        "moving_obstacles": 0,
        "steps": FLEET_SAMPLES,
        "duration": float(FLEET_SAMPLES - 1),
        "statuses": ["reached", "reached"],
        "metrics": {"reached": 2},
        "parameters": PARAMS.to_dict(),
        "rrt": [],
        "notes": [],
    }
    write_json(summary, run / "result.json")


def write_compare(run: Path) -> None:
    """A ``compare``-style folder: two planners, the same straight flight."""
    write_plan(run)
    info = json.loads((run / "result.json").read_text())
    for name in ("traditional", "improved"):
        shutil.copy(run / "trajectory.csv", run / f"trajectory-{name}.csv")
    (run / "trajectory.csv").unlink()
    write_json({"traditional": info, "improved": info}, run / "result.json")


# --------------------------------------------------------------------------- edits


def summary(fn: Callable[[dict[str, Any]], object]) -> Edit:
    """Edit ``result.json`` in place (``fn`` mutates the loaded object)."""

    def edit(run: Path) -> None:
        data = json.loads((run / "result.json").read_text())
        fn(data)
        (run / "result.json").write_text(json.dumps(data))

    return edit


def lines(name: str, fn: Callable[[list[str]], list[str]]) -> Edit:
    """Rewrite the lines of ``name`` (without line ends)."""

    def edit(run: Path) -> None:
        path = run / name
        path.write_text("\n".join(fn(path.read_text().splitlines())) + "\n")

    return edit


def text(name: str, content: str | bytes) -> Edit:
    def edit(run: Path) -> None:
        if isinstance(content, bytes):
            (run / name).write_bytes(content)
        else:
            (run / name).write_text(content)

    return edit


def truncate(name: str, size: int) -> Edit:
    """Keep the first ``size`` bytes of ``name`` (a write cut short)."""

    def edit(run: Path) -> None:
        (run / name).write_bytes((run / name).read_bytes()[:size])

    return edit


def cell(line: int, column: int, value: str, name: str = "trajectory.csv") -> Edit:
    """Set one cell (``line`` 1-based, header is 1; ``column`` 0-based)."""

    def fn(rows: list[str]) -> list[str]:
        cells = rows[line - 1].split(",")
        cells[column] = value
        rows[line - 1] = ",".join(cells)
        return rows

    return lines(name, fn)


def remove(name: str) -> Edit:
    return lambda run: (run / name).unlink()


def folder(make: Callable[[Path], None], *edits: Edit) -> Callable[[Path], None]:
    """Setup: the folder ``{tmp}/run`` made by ``make``, then ``edits`` applied."""

    def setup(tmp: Path) -> None:
        run = tmp / "run"
        make(run)
        for e in edits:
            e(run)

    return setup


def plan(*edits: Edit) -> Callable[[Path], None]:
    return folder(write_plan, *edits)


def fleet(*edits: Edit) -> Callable[[Path], None]:
    return folder(write_fleet, *edits)


def unreached(run: Path) -> None:
    write_plan(run, status="stuck", stop=41)


def _set(key: str, value: object) -> Callable[[dict[str, Any]], None]:
    """Set the dotted field ``key`` of the summary."""

    def fn(data: dict[str, Any]) -> None:
        *outer, last = key.split(".")
        for k in outer:
            data = data[k]
        data[last] = value

    return fn


def _cut_plan(keep: int, fix_steps: bool) -> Callable[[Path], None]:
    """A reached plan whose trajectory.csv is cut after ``keep`` samples (a row
    boundary); ``fix_steps``: result.json's step count edited to match."""
    edits: list[Edit] = [lines("trajectory.csv", lambda r: r[: keep + 1])]
    if fix_steps:
        edits.append(summary(_set("metrics.steps", keep - 1)))
    return plan(*edits)


def _more_rows(n: int) -> Edit:
    def fn(rows: list[str]) -> list[str]:
        return rows + [rows[-1]] * n

    return lines("trajectory.csv", fn)


EXPORT = ["export", "{tmp}/run", "--format", "wpl"]
VIEW = ["view", "{tmp}/run", "--out", "{tmp}/view.html"]
TRAJ = "{tmp}/run/trajectory.csv"
SUMMARY = "{tmp}/run/result.json"
LAST = PLAN_SAMPLES + 1  # line of the last sample of the plan trajectory

CASES = [
    # the folder itself
    Hostile("export-missing-folder", ["export", "{tmp}/nothing", "--format", "wpl"],
            ["{tmp}/nothing", "no such file or directory"]),
    Hostile("view-folder-is-a-file", ["view", "{tmp}/run/trajectory.csv"],
            [TRAJ, "not a folder"], plan()),
    Hostile("export-no-result-json", EXPORT, ["{tmp}/run", "no result.json"],
            plan(remove("result.json"))),
    Hostile("export-no-trajectory", EXPORT, [TRAJ, "no such file", "result.json describes"],
            plan(remove("trajectory.csv"))),
    Hostile("view-no-trajectory-of-a-planner", VIEW,
            ["{tmp}/run/trajectory-improved.csv", "no such file"],
            folder(write_compare, remove("trajectory-improved.csv"))),
    Hostile("export-compare-folder", EXPORT, [SUMMARY, "`compare` result", "apfplan plan"],
            folder(write_compare)),
    # result.json
    Hostile("view-truncated-json", VIEW, [SUMMARY, ", column ", "not valid JSON"],
            plan(truncate("result.json", 200))),
    Hostile("export-truncated-json", EXPORT, [SUMMARY, "not valid JSON", "cut short"],
            fleet(truncate("result.json", 500))),
    Hostile("export-json-not-an-object", EXPORT, [SUMMARY, "must be a JSON object", "a list"],
            plan(text("result.json", "[1, 2]"))),
    Hostile("export-statuses-5", EXPORT, [SUMMARY, "statuses", "must be a non-empty list"],
            fleet(summary(_set("statuses", 5)))),
    Hostile("view-statuses-5", VIEW, [SUMMARY, "statuses", "a number (5)"],
            fleet(summary(_set("statuses", 5)))),
    Hostile("export-parameters-null", EXPORT,
            [SUMMARY, "parameters", "must be an object, got null"],
            plan(summary(_set("parameters", None)))),
    Hostile("view-parameters-null", VIEW, [SUMMARY, "parameters", "null"],
            fleet(summary(_set("parameters", None)))),
    Hostile("view-unknown-status", VIEW, [SUMMARY, "status", "unknown status 'flying'"],
            plan(summary(_set("status", "flying")))),
    Hostile("export-uavs-not-statuses", EXPORT, [SUMMARY, "uavs", "statuses lists 2"],
            fleet(summary(_set("uavs", 10**12)))),
    Hostile("view-compare-entry-not-an-object", VIEW, [SUMMARY, "improved", "an object"],
            folder(write_compare, summary(_set("improved", 3)))),
    # fleet rows: indices bounded by result.json
    Hostile("export-uav-index-1e12", EXPORT,
            [TRAJ, "line 5, column uav", "1e+12 is not an index in [0, 2)"],
            fleet(cell(5, 1, "1e12"))),
    Hostile("view-uav-index-1e12", VIEW, [TRAJ, "line 5, column uav", "[0, 2)"],
            fleet(cell(5, 1, "1000000000000"))),
    Hostile("export-uav-minus-1", EXPORT, [TRAJ, "line 3, column uav", "-1 is not an index"],
            fleet(cell(3, 1, "-1"))),
    Hostile("view-uav-minus-1", VIEW, [TRAJ, "line 3, column uav", "-1"],
            fleet(cell(3, 1, "-1"))),
    Hostile("export-fleet-huge-steps", EXPORT, [TRAJ, "42 rows", "cut short"],
            fleet(summary(_set("steps", 10**12)))),
    # trajectory rows
    Hostile("export-cut-at-row-boundary", EXPORT,
            [TRAJ, "line 62", "from the goal", "says reached", "goal_tolerance 0.2"],
            _cut_plan(61, fix_steps=True)),
    Hostile("view-cut-at-row-boundary", VIEW, [TRAJ, "from the goal", "says reached"],
            _cut_plan(61, fix_steps=True)),
    Hostile("export-cut-rows-missing", EXPORT, [TRAJ, "61 rows", "metrics.steps", "cut short"],
            _cut_plan(61, fix_steps=False)),
    Hostile("export-cut-mid-row", EXPORT, [TRAJ, f"line {LAST}", "4 cells, expected 7"],
            plan(lines("trajectory.csv", lambda r: [*r[:-1], ",".join(r[-1].split(",")[:4])]))),
    Hostile("export-nan-value", EXPORT, [TRAJ, "line 7, column z", "'nan' is not finite"],
            plan(cell(7, 3, "nan"))),
    Hostile("view-inf-value", VIEW, [TRAJ, "line 9, column vy", "not finite"],
            plan(cell(9, 5, "inf"))),
    Hostile("export-non-numeric", EXPORT, [TRAJ, "line 4, column x", "'abc' is not a number"],
            plan(cell(4, 1, "abc"))),
    Hostile("view-wrong-header", VIEW, [TRAJ, "line 1", "expected t,x,y,z,vx,vy,vz"],
            plan(cell(1, 1, "east"))),
    Hostile("export-empty-file", EXPORT, [TRAJ, "empty file"], plan(text("trajectory.csv", ""))),
    Hostile("export-time-not-increasing", EXPORT, [TRAJ, "line 11, column t", "not after"],
            plan(cell(11, 0, "0.5"))),
    Hostile("export-huge-row-count", EXPORT, [TRAJ, f"line {LAST + 1}", "more rows than"],
            plan(_more_rows(200_000))),
    Hostile("export-overlong-line", EXPORT, [TRAJ, "line 2", f"longer than {MAX_LINE}"],
            plan(cell(2, 6, "1" * 1_000_000))),
    # optional files the viewer reads
    Hostile("view-obstacles-index", VIEW, ["obstacles.csv", "line 2", "more rows than the 0"],
            fleet(text("obstacles.csv", "t,obstacle,x,y,z,radius\n0.0,5,1,1,1,0.5\n"))),
    Hostile("view-preplan-uav-7", VIEW, ["rrt_path.csv", "line 3, column uav", "[0, 2)"],
            fleet(cell(3, 0, "7", "rrt_path.csv"))),
    # flags
    Hostile("export-unreached-names-the-flag", EXPORT,
            [SUMMARY, "uav 0 (stuck)", "--allow-unreached"], folder(unreached)),
    Hostile("export-negative-radius", [*EXPORT, "--acceptance-radius", "-1"],
            ["--acceptance-radius -1", "> 0 m"], plan()),
    Hostile("export-nan-tolerance", [*EXPORT, "--tolerance", "nan"],
            ["--tolerance nan", "finite"], plan()),
    Hostile("export-alt-order", [*EXPORT, "--min-alt", "50", "--max-alt", "10"],
            ["--min-alt 50", "--max-alt 10"], plan()),
    Hostile("export-geofence-missing-file", [*EXPORT, "--geofence", "{tmp}/fence.yaml"],
            ["--geofence {tmp}/fence.yaml", "no such file"], plan()),
    Hostile("export-geofence-is-a-folder", [*EXPORT, "--geofence", "{tmp}"],
            ["--geofence {tmp}: a folder"], plan()),
    Hostile("export-geofence-bad-keys", [*EXPORT, "--geofence", '{"center_lat": 47.4}'],
            ["--geofence inline JSON", "center_lat, center_lon, radius"], plan()),
    Hostile("export-geofence-excludes-path",
            [*EXPORT, "--geofence",
             '{"center_lat": 47.397742, "center_lon": 8.545594, "radius": 5}'],
            ["geofence"], plan()),
]  # fmt: skip

ACCEPTED = [
    Accepted("export-plan-qgc-plan", ["export", "{tmp}/run", "--format", "qgc-plan"], plan(),
             (0,)),
    Accepted("export-plan-wpl", EXPORT, plan(), (0,)),
    Accepted("export-plan-csv", ["export", "{tmp}/run", "--format", "csv"], plan(), (0,)),
    Accepted("export-unreached-allowed", [*EXPORT, "--allow-unreached"], folder(unreached), (0,)),
    Accepted("export-fleet-every-flag",
             ["export", "{tmp}/run", "--format", "qgc-plan", "--out", "{tmp}/missions",
              "--end", "rtl", "--takeoff-alt", "3", "--acceptance-radius", "1",
              "--cruise-speed", "2", "--max-alt", "50", "--min-alt", "0", "--max-leg", "30",
              "--max-items", "100", "--tolerance", "0.1",
              "--geofence", "{tmp}/fence.yaml"],
             folder(write_fleet, lambda run: (run.parent / "missions").mkdir(),
                    lambda run: (run.parent / "fence.yaml").write_text(
                        "circle: {center_lat: 47.397742, center_lon: 8.545594, radius: 500}\n")),
             (0,)),
    Accepted("view-plan", VIEW, plan(), (0,)),
]  # fmt: skip

#: more bad folders, read in process (no command run: the reader's own checks)
READER_CASES = [
    Hostile("read-json-nan-token", EXPORT, [SUMMARY, "NaN is not a JSON number"],
            plan(text("result.json", '{"status": NaN}'))),
    Hostile("read-steps-not-an-integer", EXPORT, [SUMMARY, "metrics.steps", "integer"],
            plan(summary(_set("metrics.steps", "many")))),
    Hostile("read-goal-tolerance-negative", EXPORT,
            [SUMMARY, "parameters.goal_tolerance", "> 0"],
            plan(summary(_set("parameters.goal_tolerance", -1)))),
    Hostile("read-fleet-not-time-major", EXPORT, [TRAJ, "line 2, column uav", "time-major"],
            fleet(lines("trajectory.csv", lambda r: [r[0], r[2], r[1], *r[3:]]))),
    Hostile("read-fleet-header-in-plan", EXPORT, [TRAJ, "line 1", "t,uav,x"],
            fleet(lines("trajectory.csv", lambda r: ["t,x,y,z,vx,vy,vz", *r[1:]]))),
    Hostile("read-header-only", VIEW, [TRAJ, "no samples"],
            plan(lines("trajectory.csv", lambda r: r[:1]))),
    Hostile("read-time-repeated", VIEW, [TRAJ, "line 3, column t", "not after"],
            plan(cell(3, 0, "0.0"))),
    Hostile("read-not-utf8", EXPORT, [TRAJ, "not UTF-8"],
            plan(text("trajectory.csv", b"t,x,y,z,vx,vy,vz\n\xff\xfe,1\n"))),
    Hostile("read-nul-byte", EXPORT, [TRAJ, "line 3, column y", "not a number"],
            plan(cell(3, 2, "1\0"))),
    Hostile("read-summary-is-a-folder", EXPORT, [SUMMARY, "not a file"],
            plan(remove("result.json"), lambda run: (run / "result.json").mkdir())),
    Hostile("read-status-entry-number", EXPORT, [SUMMARY, "statuses[1]", "a number (3)"],
            fleet(summary(_set("statuses", ["reached", 3])))),
    Hostile("read-fleet-time-differs", EXPORT, [TRAJ, "line 3, column t", "uav 0 of this sample"],
            fleet(cell(3, 0, "0.5"))),
    Hostile("read-file-without-entry", VIEW, ["trajectory-extra.csv", "no entry 'extra'"],
            folder(write_compare, lambda run: shutil.copy(run / "trajectory-improved.csv",
                                                          run / "trajectory-extra.csv"))),
    Hostile("read-planner-name-is-a-path", VIEW, [SUMMARY, "../x", "not a planner name"],
            folder(write_compare, summary(lambda d: d.update({"../x": d["improved"]})))),
    Hostile("read-obstacle-time", VIEW, ["obstacles.csv", "line 2, column t", "sample 0"],
            lambda tmp: _moving_fleet(tmp, "1.5")),
]  # fmt: skip


def _moving_fleet(tmp: Path, t0: str) -> None:
    """A fleet folder with one moving obstacle whose first time is ``t0``."""
    run = tmp / "run"
    write_fleet(run)
    summary(_set("moving_obstacles", 1))(run)
    times = [r.split(",")[0] for r in (run / "trajectory.csv").read_text().splitlines()[1::2]]
    rows = [f"{t},0,5.0,5.0,5.0,0.5" for t in [t0, *times[1:]]]
    (run / "obstacles.csv").write_text("t,obstacle,x,y,z,radius\n" + "\n".join(rows) + "\n")


#: files each accepted case must have written
WRITTEN = {
    "export-plan-qgc-plan": ["run/mission.plan"],
    "export-plan-wpl": ["run/mission.waypoints"],
    "export-plan-csv": ["run/mission.csv"],
    "export-unreached-allowed": ["run/mission.waypoints"],
    "export-fleet-every-flag": ["missions/mission-uav00.plan", "missions/mission-uav01.plan"],
    "view-plan": ["view.html"],
}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_result_folder(case: Hostile, tmp_path: Path) -> None:
    check_hostile(case, tmp_path)


@pytest.mark.parametrize("case", ACCEPTED, ids=[c.id for c in ACCEPTED])
def test_valid_result_folder(case: Accepted, tmp_path: Path) -> None:
    check_accepted(case, tmp_path)
    for name in WRITTEN[case.id]:
        assert (tmp_path / name).is_file(), name


@pytest.mark.parametrize("case", READER_CASES, ids=[c.id for c in READER_CASES])
def test_reader_refuses(case: Hostile, tmp_path: Path) -> None:
    assert case.setup is not None
    case.setup(tmp_path)
    with pytest.raises(ResultDirError) as info:
        result = read_result(tmp_path / "run")
        check_scenario(result, load_scenario(tmp_path / "run" / "scenario.yaml"))
        result.obstacles()  # the optional files too, as the viewer reads them
        for traj in result.trajectories:
            result.saved_points("rrt_path", traj.name)
    message = str(info.value)
    assert "\n" not in message
    for word in case.expect:
        assert word.replace("{tmp}", str(tmp_path)) in message, (word, message)


def test_case_ids_are_unique() -> None:
    ids = [c.id for c in CASES + READER_CASES] + [c.id for c in ACCEPTED]
    assert len(ids) == len(set(ids))
    assert set(WRITTEN) == {c.id for c in ACCEPTED}


# --------------------------------------------------------------------------- in process


def test_reader_gives_what_the_writers_wrote(tmp_path: Path) -> None:
    write_plan(tmp_path / "plan")
    write_fleet(tmp_path / "fleet")
    write_compare(tmp_path / "compare")
    p = read_result(tmp_path / "plan")
    assert p.kind == "plan" and len(p.trajectories) == 1
    (traj,) = p.trajectories
    assert traj.positions.shape == (PLAN_SAMPLES, 1, 3) and traj.statuses == ("reached",)
    assert np.array_equal(traj.positions[:, 0], _line([1, 1, 1], [9, 9, 9], PLAN_SAMPLES))
    assert traj.goal_tolerance == 0.2 and traj.speed == 1.0
    f = read_result(tmp_path / "fleet")
    assert f.kind == "fleet" and f.trajectories[0].positions.shape == (FLEET_SAMPLES, 2, 3)
    moving = f.obstacles()
    assert moving is not None and moving.centres.shape == (FLEET_SAMPLES, 0, 3)
    _moving_fleet(tmp_path / "moving", "0.0")
    moving_run = read_result(tmp_path / "moving" / "run")
    found = moving_run.obstacles()
    assert found is not None and found.centres.shape == (FLEET_SAMPLES, 1, 3)
    assert found.radius.tolist() == [0.5]
    saved = f.saved_points("rrt_path")
    assert saved is not None and saved[1].tolist() == [0, 0, 1, 1]
    assert f.saved_points("waypoints") is None
    c = read_result(tmp_path / "compare")
    assert c.kind == "compare" and [t.name for t in c.trajectories] == ["traditional", "improved"]
    for run, name in ((p, "plan"), (f, "fleet"), (c, "plan")):
        check_scenario(run, load_scenario(tmp_path / name / "scenario.yaml"))
    assert len(read_trajectories(tmp_path / "fleet")) == 2


def test_end_check_uses_the_goal_tolerance(tmp_path: Path) -> None:
    # the last sample 0.1 m short of the goal: inside 0.2 m, outside 0.05 m
    run = tmp_path / "run"
    write_plan(run)
    rows = (run / "trajectory.csv").read_text().splitlines()
    cells = rows[-1].split(",")
    cells[1] = repr(9.0 - 0.1)
    (run / "trajectory.csv").write_text("\n".join([*rows[:-1], ",".join(cells)]) + "\n")
    scenario = load_scenario(run / "scenario.yaml")
    check_scenario(read_result(run), scenario)
    summary(_set("parameters.goal_tolerance", 0.05))(run)
    with pytest.raises(ResultDirError, match=r"0\.100 m from the goal .* goal_tolerance 0\.05"):
        check_scenario(read_result(run), scenario)
    # no tolerance in result.json: the scenario's planner setting, else the default
    summary(_set("parameters.goal_tolerance", None))(run)
    check_scenario(read_result(run), scenario)


def test_unreached_runs_are_not_end_checked(tmp_path: Path) -> None:
    unreached(tmp_path / "run")
    run = read_result(tmp_path / "run")
    check_scenario(run, load_scenario(tmp_path / "run" / "scenario.yaml"))
    with pytest.raises(MissionError, match="--allow-unreached"):
        export_result(tmp_path / "run", "csv")
    assert export_result(tmp_path / "run", "csv", allow_unreached=True)


def test_error_names_file_and_place(tmp_path: Path) -> None:
    write_plan(tmp_path / "run")
    cell(5, 2, "")(tmp_path / "run")
    with pytest.raises(ResultDirError) as info:
        read_result(tmp_path / "run")
    err = info.value
    assert err.path == tmp_path / "run" / "trajectory.csv"
    assert err.where == "line 5, column y" and "not a number" in err.problem


def test_blank_lines_only_at_the_end(tmp_path: Path) -> None:
    run = tmp_path / "run"
    write_plan(run)
    lines("trajectory.csv", lambda r: [*r, "", ""])(run)
    assert read_result(run).trajectories[0].times.shape == (PLAN_SAMPLES,)
    lines("trajectory.csv", lambda r: [*r[:5], "", *r[5:]])(run)
    with pytest.raises(ResultDirError, match="line 6: empty line between rows"):
        read_result(run)


def test_a_given_geofence_replaces_the_scenarios_and_other_limits_keep_it(
    tmp_path: Path,
) -> None:
    from apfplan.io.export import MissionLimits

    run = tmp_path / "run"
    write_plan(run)
    tight = "geofence: {circle: {center_lat: 47.397742, center_lon: 8.545594, radius: 3}}\n"
    (run / "scenario.yaml").write_text(PLAN_YAML + tight)
    with pytest.raises(MissionError, match="geofence"):
        export_result(run, "csv")
    with pytest.raises(MissionError, match="geofence"):  # other limits keep the fence
        export_result(run, "csv", limits=MissionLimits(max_alt=60.0))
    wide = {"center_lat": 47.397742, "center_lon": 8.545594, "radius": 500.0}
    assert export_result(run, "csv", limits=MissionLimits(max_alt=60.0), geofence=wide)


@pytest.mark.parametrize(
    ("text_", "match"),
    [
        ('{"center_lat": 47.4, "center_lon": 8.5, "radius": 100}', None),
        ("[[47.39, 8.54], [47.40, 8.54], [47.40, 8.55]]", None),
        ('{"polygon": [[47.39, 8.54], [47.40, 8.54], [47.40, 8.55]]}', None),
        ('{"center_lat": 47.4, "center_lon": 8.5, "radius": -1}', "radius must be > 0"),
        ("[[47.39, 8.54]]", "at least 3 vertices"),
        ('{"center_lat": 47.4', "inline JSON: line 1"),
        ("nope.yaml", "nope.yaml: no such file"),
    ],
)
def test_load_geofence(text_: str, match: str | None, monkeypatch: pytest.MonkeyPatch,
                       tmp_path: Path) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    if match is None:
        assert load_geofence(text_) is not None
    else:
        with pytest.raises(MissionError, match=match):
            load_geofence(text_)


def test_load_geofence_file_forms(tmp_path: Path) -> None:
    path = tmp_path / "fence.yaml"
    path.write_text("polygon:\n  - [47.39, 8.54]\n  - [47.40, 8.54]\n  - [47.40, 8.55]\n")
    assert len(load_geofence(str(path)).vertices) == 3  # type: ignore[union-attr]
    path.write_text("{center_lat: 47.4, center_lon: 8.5, radius: 10}\n")
    assert load_geofence(str(path)).radius == 10.0  # type: ignore[union-attr]
    path.write_text("just: [a, b")
    with pytest.raises(MissionError, match=r"fence\.yaml: not valid JSON or YAML"):
        load_geofence(str(path))


def test_view_and_export_find_the_same_scenario(tmp_path: Path) -> None:
    """One lookup (``ResultDir.scenario``) for both readers: a saved ``scenario.yaml``,
    else the recorded source, else the name; each failure the same for both."""
    from apfplan.io.viewer import ViewerError, write_view

    run = tmp_path / "run"
    write_plan(run)
    assert read_result(run).scenario().name == "open-box"
    # the recorded source (run/scenario.yaml) gone, and the name no built-in
    moved = shutil.move(run / "scenario.yaml", tmp_path / "kept.yaml")
    for call, error in (
        (lambda: export_result(run, "csv", out=tmp_path / "m.csv"), MissionError),
        (lambda: write_view(run, tmp_path / "v.html"), ViewerError),
    ):
        with pytest.raises(error, match=r"cannot load the run's scenario 'open-box'.*not a file"):
            call()
    # a saved scenario of another name is refused by both
    (run / "scenario.yaml").write_text(PLAN_YAML.replace("open-box", "other-box"))
    for call, error in (
        (lambda: export_result(run, "csv", out=tmp_path / "m.csv"), MissionError),
        (lambda: write_view(run, tmp_path / "v.html"), ViewerError),
    ):
        with pytest.raises(error, match=r"is scenario 'other-box', but the run was of 'open-box'"):
            call()
    # given explicitly, it is used as given; the saved file of the run's name is found
    assert read_result(run).scenario(Path(moved)).name == "open-box"
    shutil.copy(moved, run / "scenario.yaml")
    assert export_result(run, "csv", out=tmp_path / "m.csv")
    assert write_view(run, tmp_path / "v.html").is_file()
