"""Command line: outputs, exit codes and error messages."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from apfplan.cli import build_parser, main


def test_plan_writes_outputs_and_exits_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["plan", "paper", "--seed", "1", "--out", str(tmp_path)])
    assert code == 0
    with (tmp_path / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "x", "y", "z", "vx", "vy", "vz"]
    assert len(rows) > 10
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["status"] == "reached" and res["seed"] == 1 and res["version"]
    assert set(res["metrics"]) >= {"length", "min_clearance", "turns", "max_curvature"}
    assert (tmp_path / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the paper's room: the improved field alone reaches, so the probe's route is kept
    assert res["rrt"]["source"] == "apf-probe" and res["rrt"]["iterations"] == 0
    out = capsys.readouterr().out
    assert "reached" in out and "pre-plan apf-probe" in out


def test_plan_failure_exits_1(tmp_path: Path) -> None:
    assert main(["plan", "paper", "--planner", "traditional", "--out", str(tmp_path)]) == 1
    assert json.loads((tmp_path / "result.json").read_text())["status"] == "stuck"


def test_compare_prints_table_and_writes_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["compare", "paper", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for word in ("traditional", "guided", "paper", "improved", "stuck", "reached", "length_m"):
        assert word in out
    with (tmp_path / "compare.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # the paper's three planners as written, the first one's field with apfplan's
    # heading vehicle, and apfplan's improved, each naming its vehicle model
    runs = [(r["planner"], r["vehicle"], r["status"]) for r in rows]
    assert runs == [
        ("traditional", "gradient", "stuck"),
        ("guided", "gradient", "reached"),
        ("paper", "heading", "collided"),
        ("traditional", "heading+", "reached"),
        ("improved", "heading+", "reached"),
    ]
    summary = json.loads((tmp_path / "result.json").read_text())
    assert list(summary) == ["traditional", "guided", "paper", "traditional-heading", "improved"]
    assert summary["guided"]["rrt"]["source"] == "rrt"  # the paper's one tree, as written
    assert (tmp_path / "compare.png").exists()


BAD_FILES = {
    "empty.yaml": ("", "file is empty"),
    "typo.yaml": (
        "name: x\nbounds: {min: [0,0,0], max: [5,5,5]}\nstart: [1,1,1]\ngoal: [4,4,4]\n"
        "obstacles:\n  - {type: sphere, center: [2,2,2], radus: 1}\n",
        "did you mean 'radius'",
    ),
    "outside.yaml": (
        "name: x\nbounds: {min: [0,0,0], max: [5,5,5]}\nstart: [1,1,1]\ngoal: [9,4,4]\n",
        "goal",
    ),
    "radius.json": (
        '{"name": "x", "bounds": {"min": [0,0,0], "max": [5,5,5]}, "start": [1,1,1],'
        ' "goal": [4,4,4], "obstacles": [{"type": "sphere", "center": [2,2,2], "radius": -1}]}',
        "radius",
    ),
    "param.yaml": (
        "name: x\nbounds: {min: [0,0,0], max: [5,5,5]}\nstart: [1,1,1]\ngoal: [4,4,4]\n"
        "planner: {k_atr: 3}\n",
        "planner",
    ),
    "broken.yaml": ("name: [x\n", "line"),
}


@pytest.mark.parametrize("fname", sorted(BAD_FILES))
def test_bad_scenarios_exit_2_with_a_clear_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fname: str
) -> None:
    text, expected = BAD_FILES[fname]
    path = tmp_path / fname
    path.write_text(text)
    assert main(["plan", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert fname in err and expected in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "args, expected",
    [
        (["plan", "paper", "--set", "k_at=2"], "did you mean 'k_att'"),
        (["plan", "paper", "--set", "rho0=-1"], "rho0"),
        (["plan", "paper", "--set", "vehicle=boat"], "vehicle"),
        (["plan", "no-such-scenario"], "no-such-scenario"),
    ],
)
def test_bad_options_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], expected: str
) -> None:
    assert main([*args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err


def test_console_script_runs_as_a_process(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    proc = subprocess.run(
        [sys.executable, "-m", "apfplan.cli", "plan", str(bad)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "bad.yaml" in proc.stderr and "Traceback" not in proc.stderr


def test_parser_lists_the_commands() -> None:
    text = build_parser().format_help()
    assert "plan" in text and "compare" in text


def test_cli_reference_matches_the_parser() -> None:
    from apfplan.cli import cli_reference

    doc = Path(__file__).parents[1] / "docs" / "cli.md"
    assert doc.read_text() == cli_reference(), (
        "docs/cli.md is stale: python -m apfplan.cli --reference > docs/cli.md"
    )


def test_export_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "paper", "--out", str(tmp_path / "run")]) == 0
    code = main(
        ["export", str(tmp_path / "run"), "--format", "qgc-plan", "--origin", "47.4,8.5,488"]
    )
    assert code == 0
    plan_file = tmp_path / "run" / "mission.plan"
    data = json.loads(plan_file.read_text())
    assert data["fileType"] == "Plan" and data["mission"]["items"]
    assert str(plan_file) in capsys.readouterr().out
    # no origin anywhere: a clear error, exit 2
    assert main(["export", str(tmp_path / "run"), "--format", "wpl"]) == 2
    assert "origin" in capsys.readouterr().err


def test_view_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("plotly")
    assert main(["plan", "paper", "--out", str(tmp_path / "bare")]) == 0
    assert not (tmp_path / "bare" / "view.html").exists()  # only when asked for
    assert main(["plan", "paper", "--view", "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "view.html").exists()  # written next to the PNG
    assert (tmp_path / "run" / "rrt_path.csv").read_text().startswith("x,y,z\n")
    assert main(["view", str(tmp_path / "run"), "--out", str(tmp_path / "v.html")]) == 0
    html = (tmp_path / "v.html").read_text()
    assert "plotly" in html.lower() and '<script src="http' not in html
    assert main(["view", str(tmp_path / "nothing-here")]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_view_flag_without_the_viewer_extra_is_refused_before_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "plotly" else real(name, *a)
    )
    assert main(["plan", "paper", "--view", "--out", str(tmp_path / "run")]) == 2
    assert "--view: the viewer needs plotly" in capsys.readouterr().err
    assert not (tmp_path / "run" / "trajectory.csv").exists()
