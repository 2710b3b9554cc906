"""Hostile inputs to ``plan``, ``compare`` and ``swarm``: each exits 2 with one clear line.

The table is the contract: a row names the command and the words its message must hold
(the file or flag and the field). ``Accepted`` rows are hostile but valid inputs that
must keep working. The harness (``hostile.py``) runs each row as a child process under
a time and an address-space limit, so a hang or an unbounded allocation fails the row.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from hostile import Accepted, Hostile, check_accepted, check_hostile, run_entry_point

HEAD = "name: h\nbounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [1, 1, 1]\ngoal: [9, 9, 9]\n"


def file(name: str, text: str | bytes) -> Callable[[Path], None]:
    """A setup writing one file into the case's folder."""

    def setup(tmp: Path) -> None:
        target = tmp / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            target.write_bytes(text)
        else:
            target.write_text(text, encoding="utf-8")

    return setup


def sparse(name: str, size: int) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        with (tmp / name).open("wb") as fh:
            fh.truncate(size)

    return setup


def alias_bomb() -> str:
    """Nine levels of nine aliases: 9^9 strings if expanded, a few nodes if not."""
    lines = [HEAD.rstrip("\n"), "meta:", '  l0: &l0 ["lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        lines.append(f"  l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


FLEET = (
    "name: f\nbounds: {min: [0, 0, 0], max: [20, 20, 10]}\n"
    "uavs:\n  - {start: [2, 2, 5], goal: [18, 18, 5]}\n  - {start: [2, 18, 5], goal: [18, 2, 5]}\n"
    "separation: {d_min: 2.0, d_max: 30.0}\n"
)

HOSTILE = [
    # --seed
    Hostile("seed-negative", ["plan", "paper", "--seed", "-1"], ["--seed", ">= 0", "-1"]),
    Hostile("seed-fraction", ["plan", "paper", "--seed", "1.5"], ["--seed", "integer"]),
    Hostile("compare-seed-negative", ["compare", "paper", "--seed", "-3"], ["--seed", ">= 0"]),
    # --out
    Hostile(
        "out-is-a-file",
        ["plan", "paper", "--out", "taken"],
        ["--out taken", "exists and is not a folder"],
        file("taken", "x"),
    ),
    Hostile(
        "out-below-a-file",
        ["compare", "paper", "--out", "taken/sub"],
        ["--out taken/sub", "cannot create the folder"],
        file("taken", "x"),
    ),
    Hostile(
        "swarm-out-is-a-file",
        ["swarm", "swarm-demo", "--out", "taken"],
        ["--out taken", "exists and is not a folder"],
        file("taken", "x"),
    ),
    # --set
    Hostile("set-unknown", ["plan", "paper", "--set", "spead=1"], ["--set spead", "'speed'"]),
    Hostile("set-no-value", ["plan", "paper", "--set", "speed"], ["--set 'speed'", "key=value"]),
    Hostile("set-text", ["plan", "paper", "--set", "speed=fast"], ["--set speed", "got 'fast'"]),
    Hostile("set-nan", ["plan", "paper", "--set", "k_att=.nan"], ["--set k_att", "finite"]),
    Hostile(
        "set-max-steps-huge",
        ["plan", "paper", "--set", "max_steps=1e13"],
        ["--set max_steps", "1e+13 steps", "1e+07"],
    ),
    Hostile(
        "set-rrt-max-iter-huge",
        ["plan", "paper", "--set", "rrt_max_iter=1e11"],
        ["--set rrt_max_iter", "<= 1e+06"],
    ),
    Hostile("set-batch-huge", ["plan", "paper", "--set", "rrt_batch=1e12"], ["rrt_batch", "<="]),
    Hostile("set-scale-huge", ["plan", "paper", "--set", "scale=1e300"], ["--set scale", "<="]),
    Hostile(
        "set-dt-tiny",
        ["plan", "paper", "--set", "dt=1e-9"],
        ["builtin:paper", "planner.max_steps (derived)", "dt 1e-09 s"],
    ),
    Hostile(
        "set-window-huge",
        ["plan", "paper", "--set", "dt=1e-8", "--set", "max_steps=100"],
        ["stuck_window", "steps of speed x dt"],
    ),
    Hostile("set-in-compare", ["compare", "paper", "--set", "rho0=-1"], ["--set rho0", "> 0"]),
    # --planner and scenario names
    Hostile("planner-typo", ["plan", "paper", "--planner", "improvd"], ["'improved'"]),
    Hostile("builtin-typo", ["plan", "papr"], ["papr", "no such file", "'paper'"]),
    Hostile(
        "file-typo",
        ["plan", "scenaro.yaml"],
        ["scenaro.yaml: no such file", "'scenario.yaml'"],
        file("scenario.yaml", HEAD),
    ),
    Hostile("directory", ["plan", "maps"], ["maps: is a directory"], file("maps/a.yaml", HEAD)),
    # the file itself
    Hostile("empty", ["plan", "e.yaml"], ["e.yaml", "empty"], file("e.yaml", "\n")),
    Hostile("not-utf8", ["plan", "b.yaml"], ["b.yaml", "UTF-8"], file("b.yaml", b"\xff\xfe\x00")),
    Hostile("extension", ["plan", "s.txt"], ["s.txt", "extension"], file("s.txt", HEAD)),
    Hostile("top-list", ["plan", "l.json"], ["l.json", "mapping"], file("l.json", "[1, 2]")),
    Hostile("huge-file", ["plan", "h.yaml"], ["h.yaml", "64 MiB"], sparse("h.yaml", 65 << 20)),
    Hostile(
        "json-deep",
        ["plan", "d.json"],
        ["d.json", "nesting deeper than 64"],
        file("d.json", "[" * 200_000 + "]" * 200_000),
    ),
    Hostile(
        "yaml-deep",
        ["plan", "d.yaml"],
        ["d.yaml", "nesting deeper than 64"],
        file("d.yaml", "meta: " + "[" * 50_000 + "]" * 50_000 + "\n"),
    ),
    Hostile(
        "yaml-many-keys",
        ["plan", "k.yaml"],
        ["k.yaml", "duplicate key 'k3'"],
        file("k.yaml", "meta:\n" + "".join(f"  k{i}: 1\n" for i in range(100_000)) + "  k3: 1\n"),
    ),
    Hostile(
        "two-merge-keys",
        ["plan", "m.yaml"],
        ["m.yaml", "line 9", "more than one '<<' merge key"],
        file("m.yaml", HEAD + "a: &a {x: 1}\nb: &b {y: 1}\nmeta:\n  <<: *a\n  <<: *b\n"),
    ),
    Hostile(
        "quoted-number",
        ["plan", "q.yaml"],
        ["q.yaml: clearance", "'1.0e3'", "remove the quotes"],
        file("q.yaml", HEAD + "clearance: '1.0e3'\n"),
    ),
    Hostile(
        "bounds-1e308",
        ["plan", "o.yaml"],
        ["o.yaml: bounds.min[0]", "within +-1e+07 m"],
        file("o.yaml", HEAD.replace("min: [0, 0, 0]", "min: [-1.0e+308, 0, 0]")),
    ),
    Hostile(
        "bounds-1e300",
        ["plan", "o.json"],
        ["o.json: bounds.max[2]", "within +-1e+07 m"],
        file(
            "o.json",
            '{"name": "o", "bounds": {"min": [0, 0, 0], "max": [10, 10, 1e300]},'
            ' "start": [1, 1, 1], "goal": [9, 9, 9]}',
        ),
    ),
    Hostile(
        "radius-1e300",
        ["plan", "r.yaml"],
        ["r.yaml: obstacles[0].radius", "within"],
        file("r.yaml", HEAD + "obstacles: [{type: sphere, center: [5, 5, 5], radius: 1e300}]\n"),
    ),
    Hostile(
        "file-max-steps-huge",
        ["plan", "p.yaml"],
        ["p.yaml: planner.max_steps", "1e+13 steps"],
        file("p.yaml", HEAD + "planner: {max_steps: 1e13}\n"),
    ),
    # swarm
    Hostile(
        "duration-1e308",
        ["swarm", "swarm-demo", "--duration", "1e308"],
        ["--duration 1e+308 s", "1e+07"],
    ),
    Hostile("duration-negative", ["swarm", "swarm-demo", "--duration", "-1"], ["--duration"]),
    Hostile("duration-nan", ["swarm", "swarm-demo", "--duration", "nan"], ["--duration nan"]),
    Hostile(
        "swarm-max-steps-huge",
        ["swarm", "f.yaml", "--set", "max_steps=1e13"],
        ["--set max_steps", "1e+13 steps"],
        file("f.yaml", FLEET),
    ),
    Hostile(
        "fleet-to-plan",
        ["plan", "f.yaml"],
        ["f.yaml: uavs", "apfplan swarm"],
        file("f.yaml", FLEET),
    ),
]

ACCEPTED = [
    Accepted(
        "alias-bomb-in-meta", ["plan", "bomb.yaml", "--out", "o"], file("bomb.yaml", alias_bomb())
    ),
    Accepted("seed-30-digits", ["plan", "paper", "--seed", "1" * 30, "--out", "o"]),
    Accepted("set-exponent", ["plan", "paper", "--set", "goal_tolerance=2e-1", "--out", "o"]),
    Accepted(
        "yaml-1.2-exponent",
        ["plan", "x.yaml", "--out", "o"],
        file("x.yaml", HEAD + "clearance: 1.0e-1\n"),
    ),
    Accepted(
        "huge-step-cap-bounded-by-duration",
        ["swarm", "f.yaml", "--set", "max_steps=1e13", "--duration", "3", "--out", "o"],
        file("f.yaml", FLEET),
    ),
]


@pytest.mark.parametrize("case", HOSTILE, ids=[c.id for c in HOSTILE])
def test_hostile_input_exits_2_with_one_line(case: Hostile, tmp_path: Path) -> None:
    check_hostile(case, tmp_path)


@pytest.mark.parametrize("case", ACCEPTED, ids=[c.id for c in ACCEPTED])
def test_hostile_but_valid_input_works(case: Accepted, tmp_path: Path) -> None:
    check_accepted(case, tmp_path)
    assert (tmp_path / "o" / "result.json").is_file()


def test_the_entry_point_keeps_the_contract(tmp_path: Path) -> None:
    # the table runs main() in forked children; this one row runs the real start-up
    proc = run_entry_point(["plan", "paper", "--seed", "-1"], tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].startswith("apfplan plan: error: argument --seed")
    assert "Traceback" not in proc.stderr
