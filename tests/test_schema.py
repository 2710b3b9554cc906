"""Scenario file format: every bad input gives a ScenarioError naming file, field and problem."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from apfplan.errors import ScenarioError
from apfplan.geometry import segment_distance
from apfplan.scenario import Scenario
from apfplan.schema import builtin_names, load_scenario, parse_scenario, save_scenario
from apfplan.world import World

VALID: dict[str, Any] = {
    "name": "unit",
    "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
    "start": [1, 1, 1],
    "goal": [9, 9, 9],
    "clearance": 0.1,
    "obstacles": [
        {"type": "sphere", "center": [5, 5, 5], "radius": 1.0},
        {"type": "box", "min": [1, 6, 0], "max": [2, 7, 4]},
        {"type": "cylinder", "center": [7, 2], "radius": 0.5, "z_min": 0, "z_max": 6},
    ],
    "seed": 0,
    "planner": {"k_att": 5, "k_rep": 3, "rho0": 0.5},
    "meta": {"anything": ["free", {"form": 1}]},
}


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def dump(tmp_path: Path, data: object, fmt: str) -> Path:
    text = json.dumps(data) if fmt == "json" else yaml.safe_dump(data, sort_keys=False)
    return write(tmp_path, f"scenario.{fmt}", text)


def expect_error(path: Path, field: str, *fragments: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.field == field, str(err)
    assert path.name in str(err)
    for fragment in fragments:
        assert fragment in err.problem, str(err)
    return err


def without_source(s: Scenario) -> Scenario:
    return dataclasses.replace(s, source="")


# --------------------------------------------------------------------------- whole-file problems


def test_valid_file_loads(tmp_path: Path) -> None:
    s = load_scenario(dump(tmp_path, VALID, "yaml"))
    assert s.name == "unit"
    assert s.start == (1.0, 1.0, 1.0)
    assert [o.kind for o in s.obstacles] == ["sphere", "box", "cylinder"]
    assert s.planner == {"k_att": 5, "k_rep": 3, "rho0": 0.5}
    assert s.meta == VALID["meta"]
    assert s.seed == 0


def test_defaults(tmp_path: Path) -> None:
    data = {k: VALID[k] for k in ("name", "bounds", "start", "goal")}
    s = load_scenario(dump(tmp_path, data, "yaml"))
    assert (s.obstacles, s.clearance, s.seed, s.planner, s.meta) == ((), 0.0, None, {}, {})


@pytest.mark.parametrize("name", ["empty.yaml", "empty.json", "comments.yaml"])
def test_empty_file(tmp_path: Path, name: str) -> None:
    text = "# nothing here\n" if name.startswith("comments") else "\n"
    expect_error(write(tmp_path, name, text), "", "file is empty")


def test_malformed_yaml_names_line(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.yaml", "name: x\nstart: [1, 1\ngoal: [9, 9, 9]\n")
    expect_error(path, "", "invalid YAML", "line 3")


def test_malformed_json_names_line(tmp_path: Path) -> None:
    path = write(tmp_path, "bad.json", '{"name": "x",\n "start": }\n')
    expect_error(path, "", "invalid JSON", "line 2")


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_duplicate_key(tmp_path: Path, fmt: str) -> None:
    text = "name: a\nname: b\n" if fmt == "yaml" else '{"name": "a", "name": "b"}'
    expect_error(write(tmp_path, f"dup.{fmt}", text), "", "duplicate key 'name'")


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_top_level_not_a_mapping(tmp_path: Path, fmt: str) -> None:
    expect_error(dump(tmp_path, [1, 2, 3], fmt), "", "top level must be a mapping")


def test_unsupported_extension(tmp_path: Path) -> None:
    expect_error(write(tmp_path, "scenario.txt", "name: x\n"), "", "unsupported file extension")


def test_unknown_name_lists_builtins_with_hint() -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario("papr")
    assert "did you mean 'paper'?" in info.value.problem
    for name in builtin_names():
        assert name in info.value.problem


def test_missing_file_is_a_scenario_error(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such file or built-in"):
        load_scenario(tmp_path / "nope.yaml")


# --------------------------------------------------------------------------- field problems

# (test id, mutation of VALID, expected field, problem fragments)
CASES: list[tuple[str, Any, str, tuple[str, ...]]] = [
    ("missing-name", lambda d: d.pop("name"), "name", ("required key is missing",)),
    ("missing-bounds", lambda d: d.pop("bounds"), "bounds", ("required key is missing",)),
    ("missing-start", lambda d: d.pop("start"), "start", ("required key is missing",)),
    ("missing-goal", lambda d: d.pop("goal"), "goal", ("required key is missing",)),
    ("missing-bounds-max", lambda d: d["bounds"].pop("max"), "bounds.max", ("missing",)),
    ("missing-radius", lambda d: d["obstacles"][0].pop("radius"), "obstacles[0].radius", ()),
    ("name-not-string", lambda d: d.update(name=5), "name", ("must be a string",)),
    ("name-empty", lambda d: d.update(name=""), "name", ("must not be empty",)),
    ("string-for-number", lambda d: d.update(start=[1, "a", 1]), "start[1]", ("number", "'a'")),
    ("bool-for-number", lambda d: d.update(clearance=True), "clearance", ("number", "true")),
    ("null-for-number", lambda d: d.update(clearance=None), "clearance", ("number", "null")),
    ("quoted-number", lambda d: d.update(clearance="0.5"), "clearance", ("remove the quotes",)),
    ("vector-not-list", lambda d: d.update(goal=9), "goal", ("list of 3 numbers",)),
    ("vector-too-short", lambda d: d["bounds"].update(min=[0, 0]), "bounds.min", ("3", "got 2")),
    ("vector-too-long", lambda d: d.update(start=[1, 1, 1, 1]), "start", ("3", "got 4")),
    (
        "cylinder-center-3d",
        lambda d: d["obstacles"][2].update(center=[7, 2, 0]),
        "obstacles[2].center",
        ("2 numbers", "got 3"),
    ),
    ("nan", lambda d: d.update(clearance=math.nan), "clearance", ("finite",)),
    (
        "inf",
        lambda d: d["obstacles"][0].update(radius=math.inf),
        "obstacles[0].radius",
        ("finite",),
    ),
    ("neg-inf-in-vector", lambda d: d["bounds"].update(min=[0, -math.inf, 0]), "bounds.min[1]", ()),
    (
        "unknown-top-key",
        lambda d: d.update(obstacle=[]),
        "",
        ("unknown key 'obstacle'", "did you mean 'obstacles'?"),
    ),
    (
        "unknown-obstacle-key",
        lambda d: d["obstacles"][0].update(radus=1.0),
        "obstacles[0]",
        ("unknown key 'radus' (did you mean 'radius'?)",),
    ),
    (
        "unknown-bounds-key",
        lambda d: d["bounds"].update(maxx=[1, 1, 1]),
        "bounds",
        ("unknown key 'maxx'", "did you mean 'max'?"),
    ),
    (
        "unknown-obstacle-type",
        lambda d: d["obstacles"][1].update(type="bx"),
        "obstacles[1].type",
        ("unknown obstacle type 'bx'", "did you mean 'box'?", "sphere, box, cylinder"),
    ),
    (
        "unknown-obstacle-type-cylinder",
        lambda d: d["obstacles"][2].update(type="cilinder"),
        "obstacles[2].type",
        ("did you mean 'cylinder'?",),
    ),
    ("missing-obstacle-type", lambda d: d["obstacles"][0].pop("type"), "obstacles[0].type", ()),
    ("obstacle-not-mapping", lambda d: d["obstacles"].append([1, 2]), "obstacles[3]", ("mapping",)),
    ("obstacles-not-list", lambda d: d.update(obstacles={}), "obstacles", ("must be a list",)),
    ("zero-radius", lambda d: d["obstacles"][0].update(radius=0), "obstacles[0].radius", ("> 0",)),
    (
        "negative-radius",
        lambda d: d["obstacles"][2].update(radius=-0.5),
        "obstacles[2].radius",
        ("> 0", "-0.5"),
    ),
    (
        "box-min-ge-max",
        lambda d: d["obstacles"][1].update(min=[1, 7, 0]),
        "obstacles[1]",
        ("min must be < max", "y"),
    ),
    (
        "cylinder-z-order",
        lambda d: d["obstacles"][2].update(z_min=6),
        "obstacles[2]",
        ("z_min must be < z_max",),
    ),
    (
        "bounds-min-ge-max",
        lambda d: d["bounds"].update(max=[10, 10, 0]),
        "bounds",
        ("min must be < max", "z"),
    ),
    ("negative-clearance", lambda d: d.update(clearance=-0.1), "clearance", (">= 0",)),
    ("negative-seed", lambda d: d.update(seed=-1), "seed", (">= 0",)),
    ("float-seed", lambda d: d.update(seed=1.5), "seed", ("integer",)),
    (
        "unknown-planner-param",
        lambda d: d["planner"].update(k_atr=1),
        "planner.k_atr",
        ("unknown planner parameter", "did you mean 'k_att'?"),
    ),
    ("bad-planner-value", lambda d: d["planner"].update(rho0=-1), "planner.rho0", ("> 0",)),
    ("planner-string-value", lambda d: d["planner"].update(k_rep="3"), "planner.k_rep", ()),
    ("planner-not-mapping", lambda d: d.update(planner=[1]), "planner", ("mapping",)),
    ("start-outside", lambda d: d.update(start=[-1, 1, 1]), "start", ("outside the bounds",)),
    ("goal-outside", lambda d: d.update(goal=[9, 9, 11]), "goal", ("outside the bounds",)),
    (
        "start-inside-obstacle",
        lambda d: d.update(start=[5, 5, 5.5]),
        "start",
        ("inside obstacles[0] (sphere)",),
    ),
    (
        "goal-inside-box",
        lambda d: d.update(goal=[1.5, 6.5, 2]),
        "goal",
        ("inside obstacles[1] (box)",),
    ),
    (
        "goal-within-clearance",
        lambda d: d.update(goal=[5, 5, 6.05]),
        "goal",
        ("obstacles[0]", "clearance 0.1"),
    ),
]


@pytest.mark.parametrize("fmt", ["yaml", "json"])
@pytest.mark.parametrize(
    ("mutate", "field", "fragments"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_field(
    tmp_path: Path, fmt: str, mutate: Any, field: str, fragments: tuple[str, ...]
) -> None:
    data = copy.deepcopy(VALID)
    mutate(data)
    expect_error(dump(tmp_path, data, fmt), field, *fragments)


def test_yaml_exponent_without_dot_is_explained(tmp_path: Path) -> None:
    text = yaml.safe_dump(VALID, sort_keys=False).replace("clearance: 0.1", "clearance: 1e-1")
    expect_error(write(tmp_path, "exp.yaml", text), "clearance", "1.0e3")


def test_yaml_nan_literal(tmp_path: Path) -> None:
    text = yaml.safe_dump(VALID, sort_keys=False).replace("clearance: 0.1", "clearance: .nan")
    expect_error(write(tmp_path, "nan.yml", text), "clearance", "finite")


def test_parse_scenario_uses_given_source() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario({"name": "x"}, "my-source")
    assert info.value.source == "my-source"
    assert str(info.value).startswith("my-source: bounds:")


def test_parse_scenario_none_is_empty() -> None:
    with pytest.raises(ScenarioError, match="file is empty"):
        parse_scenario(None, "s")


json_values = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4)
    ),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from([*VALID, "obstacles.0", "bounds.min"]), value=json_values)
def test_any_bad_value_is_a_scenario_error(key: str, value: object) -> None:
    """Whatever is put in a key, the result is a Scenario or a ScenarioError, nothing else."""
    data = copy.deepcopy(VALID)
    head, _, tail = key.partition(".")
    if tail:
        target = data[head]
        target[int(tail) if tail.isdigit() else tail] = value
    else:
        data[head] = value
    try:
        parse_scenario(data, "fuzz")
    except ScenarioError as err:
        assert err.source == "fuzz"


# --------------------------------------------------------------------------- round trip, built-ins


@pytest.mark.parametrize("name", ["out.yaml", "out.yml", "out.json"])
def test_round_trip(tmp_path: Path, name: str) -> None:
    original = load_scenario(dump(tmp_path, VALID, "yaml"))
    path = tmp_path / name
    save_scenario(original, path)
    assert without_source(load_scenario(path)) == without_source(original)


@pytest.mark.parametrize("builtin", builtin_names())
@pytest.mark.parametrize("ext", ["yaml", "json"])
def test_builtin_round_trip(tmp_path: Path, builtin: str, ext: str) -> None:
    original = load_scenario(builtin)
    path = tmp_path / f"copy.{ext}"
    save_scenario(original, path)
    assert without_source(load_scenario(path)) == without_source(original)


def test_save_refuses_unknown_extension(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="unsupported file extension"):
        save_scenario(load_scenario("paper"), tmp_path / "out.txt")


def test_builtin_names() -> None:
    assert set(builtin_names()) == {"paper", "sealed", "forest-20", "forest-60", "forest-150"}


@pytest.mark.parametrize("builtin", builtin_names())
def test_builtin_loads_with_free_endpoints(builtin: str) -> None:
    s = load_scenario(builtin)
    assert s.source == f"builtin:{builtin}"
    assert s.world.points_free([s.start, s.goal]).all()
    assert s.meta


def test_file_wins_over_builtin_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "paper", "name: x\n")  # exists, so it is read as a file
    expect_error(tmp_path / "paper", "", "unsupported file extension")


def test_paper_has_the_trap() -> None:
    s = load_scenario("paper")
    assert len(s.obstacles) == 7
    assert {o.kind for o in s.obstacles} == {"sphere", "box", "cylinder"}
    assert (s.start, s.goal, s.clearance, s.seed) == ((1, 1, 1), (9, 9, 9), 0.1, 0)
    assert s.planner == {"k_att": 5, "k_rep": 3, "rho0": 0.5}
    # exactly one obstacle centre lies on the start-goal line
    centers = s.world.shapes.center
    direction = (s.goal_array - s.start_array) / np.linalg.norm(s.goal_array - s.start_array)
    offset = centers - s.start_array
    off_line = np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)
    assert np.count_nonzero(off_line < 1e-12) == 1
    trap = int(np.argmin(off_line))
    assert s.obstacles[trap].kind == "sphere"


def test_paper_layout_constraints() -> None:
    s = load_scenario("paper")
    shapes = s.world.shapes
    n = len(shapes)
    trap = 0
    seg = segment_distance(np.tile(s.start, (n, 1)), np.tile(s.goal, (n, 1)), shapes)
    others = np.arange(n) != trap
    assert seg[trap] == 0.0
    assert np.all(seg[others] >= 1.2)  # (a) only the trap is near the straight line
    d_ends, _ = s.world.signed_distance([s.start, s.goal])
    assert np.all(d_ends >= 1.5)  # (b) start and goal have room
    # (c) a route over the trap keeps > 1 m from every obstacle
    roomy = World(s.bounds, s.obstacles, clearance=1.0)
    assert roomy.path_free([s.start, (4.1, 4.1, 6.8), s.goal])


def test_sealed_start_is_enclosed() -> None:
    s = load_scenario("sealed")
    assert len(s.obstacles) == 6
    directions = np.random.default_rng(0).normal(size=(500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    ends = s.start_array + 2.0 * directions  # beyond the shell (outer half-size 1.2 m)
    starts = np.tile(s.start_array, (len(ends), 1))
    assert not s.world.segments_free(starts, ends).any()
