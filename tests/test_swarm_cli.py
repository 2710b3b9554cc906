"""``apfplan swarm``: output files, exit codes and error messages; fleet result files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from apfplan.cli import build_parser, main
from apfplan.fleet.swarm import simulate
from apfplan.io.output import write_fleet_csv, write_obstacles_csv
from apfplan.scenario.schema import load_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
GIF_MAGICS = (b"GIF87a", b"GIF89a")
FLEET_HEADER = ["t", "uav", "x", "y", "z", "vx", "vy", "vz"]
OBSTACLES_HEADER = ["t", "obstacle", "x", "y", "z", "radius"]
OUTPUTS = ("trajectory.csv", "obstacles.csv", "result.json", "swarm.png", "swarm.gif")
SUMMARY_KEYS = {
    "scenario",
    "seed",
    "uavs",
    "moving_obstacles",
    "steps",
    "duration",
    "statuses",
    "metrics",
    "separation",
    "parameters",
    "rrt",
    "notes",
    "version",
    "backend",
}

# two UAVs and two moving obstacles (a sphere and a box) in an empty 20 m box
MOVING_YAML = """\
name: moving-pair
bounds: {min: [0, 0, 0], max: [20, 20, 10]}
clearance: 0.2
uavs:
  - {start: [1, 10, 5], goal: [19, 10, 5]}
  - {start: [10, 1, 5], goal: [10, 19, 5]}
separation: {d_min: 1.5, d_max: 6.0}
moving_obstacles:
  - {type: sphere, center: [15, 15, 5], radius: 0.8, velocity: [0.5, 0, 0], motion: linear}
  - {type: box, min: [4, 14, 1], max: [5, 16, 3], velocity: [0, -0.3, 0], motion: linear}
seed: 3
"""


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def _assert_images(out: Path) -> None:
    png = (out / "swarm.png").read_bytes()
    assert png[:8] == PNG_MAGIC and len(png) > 10_000
    gif = (out / "swarm.gif").read_bytes()
    assert gif[:6] in GIF_MAGICS
    assert 1_000 < len(gif) < 3_000_000


def test_swarm_crossing_writes_everything_and_exits_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["swarm", "crossing", "--out", str(tmp_path)]) == 0
    for name in OUTPUTS:
        assert (tmp_path / name).is_file(), name
    res = json.loads((tmp_path / "result.json").read_text())
    assert set(res) >= SUMMARY_KEYS
    assert res["statuses"] == ["reached", "reached"] and res["uavs"] == 2
    assert res["scenario"] == "crossing" and res["seed"] == 0 and res["version"]
    assert res["metrics"]["reached"] == 2 and res["moving_obstacles"] == 0
    assert {"d_min", "d_max", "collision"} <= set(res["separation"])
    assert len(res["rrt"]) == 2 and all(r["success"] for r in res["rrt"])
    assert "NaN" not in (tmp_path / "result.json").read_text()

    rows = _rows(tmp_path / "trajectory.csv")
    assert rows[0] == FLEET_HEADER
    steps = res["steps"]
    assert len(rows) - 1 == steps * 2
    assert [r[1] for r in rows[1:5]] == ["0", "1", "0", "1"]  # time-major
    assert float(rows[1][0]) == 0.0 and float(rows[-1][0]) == pytest.approx(res["duration"])
    assert _rows(tmp_path / "obstacles.csv") == [OBSTACLES_HEADER]  # no moving obstacles
    _assert_images(tmp_path)

    out = capsys.readouterr().out
    assert "reached 2/2" in out and "min separation" in out and "UAV-steps/s" in out
    assert "violations" in out and "collisions" in out


def test_swarm_with_moving_obstacles_and_duration_cap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "moving.yaml"
    scenario.write_text(MOVING_YAML)
    out = tmp_path / "out"
    # 2 s is not enough to arrive: the run times out and exits 1, files still written
    assert main(["swarm", str(scenario), "--duration", "2", "--out", str(out)]) == 1
    res = json.loads((out / "result.json").read_text())
    assert res["statuses"] == ["timeout", "timeout"] and res["moving_obstacles"] == 2
    assert res["duration"] == pytest.approx(2.0)
    steps = res["steps"]
    assert len(_rows(out / "trajectory.csv")) - 1 == steps * 2
    obs = _rows(out / "obstacles.csv")
    assert obs[0] == OBSTACLES_HEADER
    assert len(obs) - 1 == steps * 2
    assert [r[1] for r in obs[1:3]] == ["0", "1"]
    assert float(obs[1][5]) == pytest.approx(0.8)  # sphere radius
    assert float(obs[2][5]) == pytest.approx(np.linalg.norm([0.5, 1.0, 1.0]))  # box bound
    # the linear sphere moves at 0.5 m/s along x
    first, last = obs[1], obs[-2]
    assert float(last[2]) - float(first[2]) == pytest.approx(0.5 * res["duration"], rel=1e-6)
    _assert_images(out)
    assert "reached 0/2" in capsys.readouterr().out


def test_swarm_flies_a_single_uav_scenario_as_a_fleet_of_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["swarm", "paper", "--duration", "1", "--out", str(tmp_path)]) == 1
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["uavs"] == 1 and res["statuses"] == ["timeout"]
    assert res["metrics"]["min_separation"] is None  # no other UAV: infinite -> null
    assert len(_rows(tmp_path / "trajectory.csv")) - 1 == res["steps"]
    _assert_images(tmp_path)
    assert "reached 0/1" in capsys.readouterr().out


def test_fleet_csv_floats_round_trip_exactly(tmp_path: Path) -> None:
    scenario = tmp_path / "moving.yaml"
    scenario.write_text(MOVING_YAML)
    result = simulate(load_scenario(str(scenario)), duration=1.0)
    n_t, n = result.positions.shape[:2]
    rows = _rows(write_fleet_csv(result, tmp_path / "t.csv"))[1:]
    data = np.array([[float(x) for x in r] for r in rows])
    assert data.shape == (n_t * n, 8)
    assert np.array_equal(data[:, 0], np.repeat(result.times, n))
    assert np.array_equal(data[:, 1], np.tile(np.arange(n), n_t))
    assert np.array_equal(data[:, 2:5], result.positions.reshape(-1, 3))
    assert np.array_equal(data[:, 5:8], result.velocities.reshape(-1, 3))
    obs = np.array(
        [[float(x) for x in r] for r in _rows(write_obstacles_csv(result, tmp_path / "o.csv"))[1:]]
    )
    m = result.obstacle_positions.shape[1]
    assert np.array_equal(obs[:, 2:5], result.obstacle_positions.reshape(-1, 3))
    assert np.array_equal(obs[:, 5], np.tile(result.obstacle_radius, n_t))
    assert obs.shape == (n_t * m, 6)


@pytest.mark.parametrize(
    "args, expected",
    [
        (["swarm", "no-such-scenario"], "no-such-scenario"),
        (["swarm", "crossing", "--set", "k_at=2"], "did you mean 'k_att'"),
        (["swarm", "crossing", "--duration", "0"], "--duration"),
        (["swarm", "crossing", "--duration", "nan"], "--duration"),
        (["plan", "crossing"], "fleet scenario"),
        (["compare", "crossing"], "fleet scenario"),
    ],
)
def test_bad_swarm_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], expected: str
) -> None:
    assert main([*args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
    assert not (tmp_path / "result.json").exists()


def test_plan_on_a_fleet_file_names_the_file_and_the_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "fleet.yaml"
    scenario.write_text(MOVING_YAML)
    assert main(["plan", str(scenario), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "fleet.yaml" in err and "uavs" in err and "apfplan swarm" in err


@pytest.mark.parametrize(
    "text, expected",
    [
        (MOVING_YAML.replace("radius: 0.8", "radius: -1"), "moving_obstacles[0].radius"),
        (MOVING_YAML.replace("d_min: 1.5", "d_min: 0.5, collision: 0.4"), "separation"),
        ("name: [x\n", "line"),
    ],
)
def test_bad_fleet_files_exit_2_with_a_clear_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(text)
    assert main(["swarm", str(scenario), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and expected in err and "Traceback" not in err


def test_parser_lists_the_swarm_command() -> None:
    text = build_parser().format_help()
    assert "swarm" in text
    sub = build_parser().parse_args(["swarm", "crossing", "--duration", "3", "--seed", "2"])
    assert sub.duration == 3.0 and sub.seed == 2 and sub.overrides == []
