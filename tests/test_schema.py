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

from apfplan.core.errors import ScenarioError
from apfplan.core.geometry import segment_distance
from apfplan.core.world import Bounds, World
from apfplan.scenario.schema import builtin_names, load_scenario, parse_scenario, save_scenario
from apfplan.scenario.specs import (
    MOTIONS,
    Comms,
    Motion,
    MovingObstacleSpec,
    Sensing,
    Separation,
    UAVSpec,
)
from apfplan.scenario.types import Scenario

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
    with pytest.raises(ScenarioError, match=r"no such file$"):
        load_scenario(tmp_path / "nope.yaml")


def test_missing_file_suggests_a_file_beside_it(tmp_path: Path) -> None:
    dump(tmp_path, VALID, "yaml")  # scenario.yaml
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "scenaro.yaml")
    assert info.value.problem == f"no such file (did you mean '{tmp_path / 'scenario.yaml'}'?)"


def test_directory_is_not_a_scenario(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="is a directory, not a scenario file"):
        load_scenario(tmp_path)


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
    ("start-null", lambda d: d.update(start=None), "start", ("list of 3 numbers", "null")),
    (
        "start-and-uavs",
        lambda d: d.update(uavs=[{"start": [1, 1, 1], "goal": [9, 9, 9]}]),
        "start",
        ("either start and goal", "or uavs", "not both"),
    ),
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


@pytest.mark.parametrize("spelling", ["1e-1", "1.0e-1", "1E-1", "+1.0e-1", ".1e0", "1.0e-01"])
def test_yaml_exponent_reads_as_yaml_1_2(tmp_path: Path, spelling: str) -> None:
    # YAML 1.1 (PyYAML) reads these as text; a scenario file reads them as numbers
    text = yaml.safe_dump(VALID, sort_keys=False).replace(
        "clearance: 0.1", f"clearance: {spelling}"
    )
    assert load_scenario(write(tmp_path, "exp.yaml", text)).clearance == 0.1


def test_quoted_number_says_remove_the_quotes(tmp_path: Path) -> None:
    text = yaml.safe_dump(VALID, sort_keys=False).replace("clearance: 0.1", "clearance: '1.0e3'")
    err = expect_error(write(tmp_path, "q.yaml", text), "clearance", "remove the quotes")
    assert "'1.0e3'" in err.problem


def test_text_that_is_no_number_gets_no_quote_hint(tmp_path: Path) -> None:
    text = yaml.safe_dump(VALID, sort_keys=False).replace("clearance: 0.1", "clearance: 1e")
    err = expect_error(write(tmp_path, "t.yaml", text), "clearance", "must be a number")
    assert "quotes" not in err.problem


def test_two_merge_keys_are_refused(tmp_path: Path) -> None:
    text = (
        "name: m\na: &a {min: [0, 0, 0]}\nb: &b {max: [10, 10, 10]}\nbounds:\n  <<: *a\n  <<: *b\n"
    )
    expect_error(write(tmp_path, "m.yaml", text), "", "more than one '<<' merge key")


def test_one_merge_key_of_several_anchors_is_read(tmp_path: Path) -> None:
    text = yaml.safe_dump(VALID, sort_keys=False).replace(
        "bounds:\n  min:\n  - 0\n  - 0\n  - 0\n  max:\n  - 10\n  - 10\n  - 10\n",
        "bounds:\n  <<: [{min: [0, 0, 0]}, {max: [10, 10, 10]}]\n",
    )
    assert "<<" in text
    assert load_scenario(write(tmp_path, "m.yaml", text)).world.bounds.extent == 10.0


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_deep_nesting_is_refused(tmp_path: Path, fmt: str) -> None:
    deep = "[" * 50_000 + "]" * 50_000
    text = f"meta: {deep}\n" if fmt == "yaml" else '{"meta": ' + deep + "}"
    expect_error(write(tmp_path, f"deep.{fmt}", text), "", "nesting deeper than 64 levels")


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_nesting_at_the_limit_is_read(tmp_path: Path, fmt: str) -> None:
    data = copy.deepcopy(VALID)
    inner: list[Any] = []
    data["meta"] = {"deep": inner}
    for _ in range(60):  # meta (2), deep (3) ... 63 levels with the scalar
        inner.append([])
        inner = inner[0]
    inner.append(1)
    assert load_scenario(dump(tmp_path, data, fmt)).meta["deep"]


def test_a_duplicate_among_many_keys_is_found(tmp_path: Path) -> None:
    # 50k keys (the time bound is the hostile table's yaml-many-keys row: 100k keys under
    # its 120 s limit, which the old quadratic check did not meet)
    text = "name: k\nmeta:\n" + "".join(f"  k{i}: 1\n" for i in range(50_000)) + "  k7: 2\n"
    expect_error(write(tmp_path, "keys.yaml", text), "", "duplicate key 'k7'")


def test_coordinates_beyond_the_limit_are_refused(tmp_path: Path) -> None:
    data = copy.deepcopy(VALID)
    data["bounds"] = {"min": [-1e308, 0, 0], "max": [1e308, 10, 10]}
    expect_error(dump(tmp_path, data, "json"), "bounds.min[0]", "within +-1e+07 m")


def test_oversized_file_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    with path.open("wb") as fh:  # a sparse file: no disk used
        fh.truncate(65 * 1024**2)
    expect_error(path, "", "more than the 64 MiB")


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
    assert set(builtin_names()) == {
        "paper",
        "sealed",
        "crossing",
        "forest-20",
        "forest-60",
        "forest-150",
        "swarm-demo",
        "swarm-large",
    }


@pytest.mark.parametrize("builtin", builtin_names())
def test_builtin_loads_with_free_endpoints(builtin: str) -> None:
    s = load_scenario(builtin)
    assert s.source == f"builtin:{builtin}"
    assert s.world.points_free([s.start, s.goal]).all()
    assert s.world.points_free([p for u in s.fleet for p in (u.start, u.goal)]).all()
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


# --------------------------------------------------------------------------- fleets

FLEET: dict[str, Any] = {
    "name": "fleet",
    "bounds": {"min": [0, 0, 0], "max": [20, 20, 10]},
    "clearance": 0.2,
    "obstacles": [{"type": "sphere", "center": [10, 10, 5], "radius": 1.0}],
    "uavs": [
        {"start": [1, 1, 2], "goal": [18, 18, 5]},
        {"start": [1, 3, 2], "goal": [18, 16, 5]},
        {"start": [1, 5, 2], "goal": [18, 14, 5]},
        {"start": [1, 7, 2], "goal": [18, 12, 5]},
    ],
    "separation": {"d_min": 1.0, "d_max": 6.0, "collision": 0.4, "k_rep": 2.0, "k_att": 0.5},
    "moving_obstacles": [
        {"type": "sphere", "center": [10, 14, 5], "radius": 0.8, "velocity": [0.5, 0, 0]},
        {
            "type": "box",
            "min": [4, 8, 0],
            "max": [5, 9, 3],
            "velocity": [0, 0.3, 0],
            "motion": "linear",
        },
        {
            "type": "sphere",
            "radius": 0.5,
            "velocity": [1, 0, 0],
            "motion": "path",
            "path": [[2, 12, 2], [8, 12, 2], [8, 18, 2]],
        },
        {
            "type": "sphere",
            "center": [3, 16, 3],
            "radius": 0.5,
            "velocity": [1, 0, 0],
            "motion": "random",
            "turn_interval": 1.5,
        },
        {"type": "box", "center": [15, 3, 5], "half": [0.5, 0.5, 0.5], "velocity": [0, 0, 0.2]},
    ],
    "sensing": {"range": 5.0},
    "comms": {"rate_hz": 10, "latency_s": 0.1, "loss": 0.05, "range": 30.0},
    "seed": 0,
}


def uav(k: int) -> Any:
    return lambda d: d["uavs"][k]


def mo(k: int) -> Any:
    return lambda d: d["moving_obstacles"][k]


def test_fleet_loads(tmp_path: Path) -> None:
    s = load_scenario(dump(tmp_path, FLEET, "yaml"))
    assert s.is_fleet and len(s.uavs) == 4 and s.fleet == s.uavs
    assert s.uavs[1] == UAVSpec((1, 3, 2), (18, 16, 5))
    assert (s.start, s.goal) == (s.uavs[0].start, s.uavs[0].goal)
    assert s.separation == Separation(1.0, 6.0, collision=0.4, k_rep=2.0, k_att=0.5)
    assert s.sensing == Sensing(5.0)
    assert s.comms == Comms(rate_hz=10.0, latency_s=0.1, loss=0.05, range=30.0)
    assert isinstance(s.comms.rate_hz, float)
    sphere, box, scripted, wander, centred = s.moving_obstacles
    assert (sphere.kind, sphere.motion, sphere.turn_interval) == ("sphere", "random", 2.0)
    assert sphere.center == (10.0, 14.0, 5.0) and sphere.radius == 0.8
    assert (box.kind, box.motion) == ("box", "linear")
    assert box.center == (4.5, 8.5, 1.5) and box.half == (0.5, 0.5, 1.5)
    assert scripted.motion == "path" and scripted.center == (2.0, 12.0, 2.0)
    assert scripted.path == ((2.0, 12.0, 2.0), (8.0, 12.0, 2.0), (8.0, 18.0, 2.0))
    assert wander.turn_interval == 1.5
    assert centred.center == (15.0, 3.0, 5.0) and centred.half == (0.5, 0.5, 0.5)


def test_fleet_defaults(tmp_path: Path) -> None:
    data = {k: FLEET[k] for k in ("name", "bounds")}
    data["uavs"] = [FLEET["uavs"][0]]  # one UAV: separation may be left out
    s = load_scenario(dump(tmp_path, data, "yaml"))
    assert s.is_fleet and len(s.uavs) == 1
    assert (s.separation, s.moving_obstacles, s.sensing, s.comms) == (None, (), None, None)


def test_empty_sensing_and_comms_mean_unlimited(tmp_path: Path) -> None:
    data = {**copy.deepcopy(FLEET), "sensing": {}, "comms": {"rate_hz": None}}
    s = load_scenario(dump(tmp_path, data, "json"))
    assert s.sensing == Sensing() and math.isinf(s.sensing.range)
    assert s.comms == Comms() and s.comms.perfect


def test_single_uav_may_have_moving_obstacles(tmp_path: Path) -> None:
    data = {**copy.deepcopy(VALID), "moving_obstacles": FLEET["moving_obstacles"][:1]}
    data["bounds"] = FLEET["bounds"]
    s = load_scenario(dump(tmp_path, data, "yaml"))
    assert not s.is_fleet and len(s.moving_obstacles) == 1


def _pop(key: str) -> Any:
    return lambda d: d.pop(key)


# (test id, mutation of FLEET, expected field, problem fragments)
FLEET_CASES: list[tuple[str, Any, str, tuple[str, ...]]] = [
    ("no-start-no-uavs", _pop("uavs"), "start", ("required key is missing", "uavs")),
    ("uavs-and-goal", lambda d: d.update(goal=[9, 9, 9]), "goal", ("not both",)),
    ("uavs-empty", lambda d: d.update(uavs=[]), "uavs", ("at least 1",)),
    ("uavs-null", lambda d: d.update(uavs=None), "uavs", ("null",)),
    ("uavs-not-list", lambda d: d.update(uavs={}), "uavs", ("must be a list",)),
    ("uav-not-mapping", lambda d: d["uavs"].append([1, 2, 3]), "uavs[4]", ("mapping",)),
    ("uav-missing-goal", lambda d: uav(1)(d).pop("goal"), "uavs[1].goal", ("missing",)),
    (
        "uav-unknown-key",
        lambda d: uav(1)(d).update(strat=[1, 1, 1]),
        "uavs[1]",
        ("unknown key 'strat'", "did you mean 'start'?"),
    ),
    ("uav-short-vector", lambda d: uav(0)(d).update(start=[1, 1]), "uavs[0].start", ("got 2",)),
    ("uav-nan", lambda d: uav(2)(d).update(goal=[18, math.nan, 5]), "uavs[2].goal[1]", ("finite",)),
    (
        "uav-goal-outside",
        lambda d: uav(2)(d).update(goal=[18, 14, 11]),
        "uavs[2].goal",
        ("outside the bounds",),
    ),
    (
        "uav-goal-inside-obstacle",
        lambda d: uav(3)(d).update(goal=[10, 10, 5.5]),
        "uavs[3].goal",
        ("inside obstacles[0] (sphere)",),
    ),
    (
        "uav-start-within-clearance",
        lambda d: uav(1)(d).update(start=[10, 10, 6.1]),
        "uavs[1].start",
        ("obstacles[0]", "clearance 0.2"),
    ),
    (
        "starts-too-close",
        lambda d: uav(2)(d).update(start=[1, 3.5, 2]),
        "uavs[2].start",
        ("0.5 m from uavs[1].start", "closer than separation.d_min 1 m"),
    ),
    (
        "goals-too-close",
        lambda d: uav(3)(d).update(goal=[18, 14.2, 5]),
        "uavs[3].goal",
        ("0.2 m from uavs[2].goal", "d_min 1 m"),
    ),
    (
        "separation-missing",
        _pop("separation"),
        "separation",
        ("required key is missing", "4 UAVs"),
    ),
    (
        "separation-unknown-key",
        lambda d: d["separation"].update(dmin=1),
        "separation",
        ("unknown key 'dmin'", "did you mean 'd_min'?"),
    ),
    (
        "separation-no-d-max",
        lambda d: d["separation"].pop("d_max"),
        "separation.d_max",
        ("missing",),
    ),
    (
        "d-min-ge-d-max",
        lambda d: d["separation"].update(d_max=1.0),
        "separation.d_max",
        ("must be > d_min (1)", "got 1"),
    ),
    ("d-min-zero", lambda d: d["separation"].update(d_min=0), "separation.d_min", ("> 0",)),
    (
        "d-min-negative",
        lambda d: d["separation"].update(d_min=-1),
        "separation.d_min",
        ("> 0", "-1"),
    ),
    (
        "d-min-nan",
        lambda d: d["separation"].update(d_min=math.nan),
        "separation.d_min",
        ("finite",),
    ),
    (
        "d-max-inf",
        lambda d: d["separation"].update(d_max=math.inf),
        "separation.d_max",
        ("finite",),
    ),
    (
        "collision-ge-d-min",
        lambda d: d["separation"].update(collision=1.0),
        "separation.collision",
        ("must be < d_min (1)",),
    ),
    (
        "collision-zero",
        lambda d: d["separation"].update(collision=0),
        "separation.collision",
        ("> 0",),
    ),
    (
        "k-rep-negative",
        lambda d: d["separation"].update(k_rep=-1),
        "separation.k_rep",
        (">= 0",),
    ),
    (
        "moving-unknown-type",
        lambda d: mo(0)(d).update(type="cylinder"),
        "moving_obstacles[0].type",
        ("unknown moving obstacle type 'cylinder'", "expected one of sphere, box"),
    ),
    (
        "moving-type-typo",
        lambda d: mo(0)(d).update(type="sphre"),
        "moving_obstacles[0].type",
        ("did you mean 'sphere'?",),
    ),
    (
        "moving-no-type",
        lambda d: mo(0)(d).pop("type"),
        "moving_obstacles[0].type",
        ("one of sphere, box",),
    ),
    (
        "moving-unknown-key",
        lambda d: mo(0)(d).update(radus=1),
        "moving_obstacles[0]",
        ("unknown key 'radus'", "did you mean 'radius'?"),
    ),
    (
        "moving-box-key-on-sphere",
        lambda d: mo(0)(d).update(half=[1, 1, 1]),
        "moving_obstacles[0]",
        ("unknown key 'half'",),
    ),
    (
        "moving-not-list",
        lambda d: d.update(moving_obstacles={}),
        "moving_obstacles",
        ("must be a list",),
    ),
    (
        "moving-no-velocity",
        lambda d: mo(0)(d).pop("velocity"),
        "moving_obstacles[0].velocity",
        ("missing",),
    ),
    (
        "moving-zero-speed",
        lambda d: mo(0)(d).update(velocity=[0, 0, 0]),
        "moving_obstacles[0].velocity",
        ("speed", "> 0", "got 0"),
    ),
    (
        "moving-inf-velocity",
        lambda d: mo(0)(d).update(velocity=[math.inf, 0, 0]),
        "moving_obstacles[0].velocity[0]",
        ("finite",),
    ),
    (
        "moving-overflowing-speed",
        lambda d: mo(0)(d).update(velocity=[1e200, 1e200, 0]),
        "moving_obstacles[0].velocity",
        ("finite", "got inf"),
    ),
    (
        "moving-zero-radius",
        lambda d: mo(0)(d).update(radius=0),
        "moving_obstacles[0].radius",
        ("> 0",),
    ),
    (
        "moving-bad-motion",
        lambda d: mo(1)(d).update(motion="lineer"),
        "moving_obstacles[1].motion",
        ("unknown motion 'lineer'", "did you mean 'linear'?", "random, linear, path"),
    ),
    (
        "moving-motion-not-string",
        lambda d: mo(1)(d).update(motion=1),
        "moving_obstacles[1].motion",
        ("must be a string",),
    ),
    (
        "moving-turn-interval-zero",
        lambda d: mo(3)(d).update(turn_interval=0),
        "moving_obstacles[3].turn_interval",
        ("> 0",),
    ),
    (
        "moving-turn-interval-negative",
        lambda d: mo(3)(d).update(turn_interval=-1.5),
        "moving_obstacles[3].turn_interval",
        ("> 0", "-1.5"),
    ),
    (
        "moving-sphere-no-center",
        lambda d: mo(0)(d).pop("center"),
        "moving_obstacles[0].center",
        ("required key is missing", "motion: path"),
    ),
    (
        "moving-center-outside",
        lambda d: mo(0)(d).update(center=[25, 14, 5]),
        "moving_obstacles[0].center",
        ("must start wholly inside the bounds", "[24.2, 13.2, 4.2] .. [25.8, 14.8, 5.8]"),
    ),
    (
        "moving-sphere-sticks-out",
        lambda d: mo(0)(d).update(center=[10, 14, 9.5]),
        "moving_obstacles[0].center",
        ("random obstacle must start wholly inside", "radius 0.8", "max [20, 20, 10]"),
    ),
    (
        "moving-box-outside",
        lambda d: mo(1)(d).update(min=[-3, 8, 0], max=[-2, 9, 3]),
        "moving_obstacles[1]",
        ("linear obstacle must start wholly inside", "its box about [-2.5, 8.5, 1.5]"),
    ),
    (
        "moving-box-sticks-out",
        lambda d: mo(4)(d).update(center=[19.7, 3, 5]),
        "moving_obstacles[4]",
        ("[19.2, 2.5, 4.5] .. [20.2, 3.5, 5.5]",),
    ),
    (
        "moving-box-min-ge-max",
        lambda d: mo(1)(d).update(max=[5, 8, 3]),
        "moving_obstacles[1]",
        ("min must be < max", "y"),
    ),
    (
        "moving-box-no-max",
        lambda d: mo(1)(d).pop("max"),
        "moving_obstacles[1].max",
        ("required key is missing",),
    ),
    (
        "moving-box-corners-and-half",
        lambda d: mo(1)(d).update(half=[1, 1, 1]),
        "moving_obstacles[1].half",
        ("either as min and max, or as half", "not both"),
    ),
    (
        "moving-box-corners-and-center",
        lambda d: mo(1)(d).update(center=[4.5, 8.5, 1.5]),
        "moving_obstacles[1].center",
        ("not both",),
    ),
    (
        "moving-box-no-extents",
        lambda d: mo(4)(d).pop("half"),
        "moving_obstacles[4].min",
        ("required key is missing", "or half"),
    ),
    (
        "moving-box-half-zero",
        lambda d: mo(4)(d).update(half=[0.5, 0, 0.5]),
        "moving_obstacles[4].half",
        ("> 0", "y: 0"),
    ),
    (
        "moving-box-half-no-center",
        lambda d: mo(4)(d).pop("center"),
        "moving_obstacles[4].center",
        ("required key is missing",),
    ),
    (
        "moving-path-one-point",
        lambda d: mo(2)(d).update(path=[[2, 12, 2]]),
        "moving_obstacles[2].path",
        ("at least 2 points", "got 1"),
    ),
    (
        "moving-path-missing",
        lambda d: mo(2)(d).pop("path"),
        "moving_obstacles[2].path",
        ("required key is missing", "motion is 'path'"),
    ),
    (
        "moving-path-point-outside",
        lambda d: mo(2)(d).update(path=[[2, 12, 2], [8, 12, 12]]),
        "moving_obstacles[2].path[1]",
        ("[8, 12, 12] is outside the bounds",),
    ),
    (
        "moving-path-bad-point",
        lambda d: mo(2)(d).update(path=[[2, 12, 2], [8, 12]]),
        "moving_obstacles[2].path[1]",
        ("3 numbers", "got 2"),
    ),
    (
        "moving-path-without-path-motion",
        lambda d: mo(3)(d).update(path=[[2, 12, 2], [8, 12, 2]]),
        "moving_obstacles[3].path",
        ("only followed with motion: path", "'random'"),
    ),
    (
        "moving-on-uav-start",
        lambda d: mo(0)(d).update(center=[1, 1, 2.5]),
        "uavs[0].start",
        ("inside moving_obstacles[0] (sphere) at t = 0",),
    ),
    (
        "moving-box-near-uav-start",
        lambda d: mo(4)(d).update(center=[1.6, 7, 2]),
        "uavs[3].start",
        ("0.1 m from moving_obstacles[4] (box) at t = 0", "clearance 0.2"),
    ),
    (
        "sensing-unknown-key",
        lambda d: d["sensing"].update(rang=1),
        "sensing",
        ("did you mean 'range'?",),
    ),
    ("sensing-zero-range", lambda d: d["sensing"].update(range=0), "sensing.range", ("> 0",)),
    (
        "sensing-inf-range",
        lambda d: d["sensing"].update(range=math.inf),
        "sensing.range",
        ("finite",),
    ),
    ("sensing-not-mapping", lambda d: d.update(sensing=5), "sensing", ("mapping",)),
    (
        "comms-unknown-key",
        lambda d: d["comms"].update(latency=0.1),
        "comms",
        ("unknown key 'latency'", "did you mean 'latency_s'?"),
    ),
    ("comms-loss-above-1", lambda d: d["comms"].update(loss=1.5), "comms.loss", ("<= 1", "1.5")),
    ("comms-loss-negative", lambda d: d["comms"].update(loss=-0.1), "comms.loss", (">= 0",)),
    ("comms-loss-nan", lambda d: d["comms"].update(loss=math.nan), "comms.loss", ("finite",)),
    (
        "comms-latency-negative",
        lambda d: d["comms"].update(latency_s=-0.1),
        "comms.latency_s",
        (">= 0",),
    ),
    ("comms-rate-zero", lambda d: d["comms"].update(rate_hz=0), "comms.rate_hz", ("> 0",)),
    ("comms-rate-negative", lambda d: d["comms"].update(rate_hz=-10), "comms.rate_hz", ("> 0",)),
    (
        "comms-rate-text",
        lambda d: d["comms"].update(rate_hz="10"),
        "comms.rate_hz",
        ("remove the quotes",),
    ),
    ("comms-range-zero", lambda d: d["comms"].update(range=0), "comms.range", ("> 0",)),
    (
        "unknown-top-key-fleet",
        lambda d: d.update(moving_obstacle=[]),
        "",
        ("unknown key 'moving_obstacle'", "did you mean 'moving_obstacles'?"),
    ),
]


@pytest.mark.parametrize("fmt", ["yaml", "json"])
@pytest.mark.parametrize(
    ("mutate", "field", "fragments"),
    [c[1:] for c in FLEET_CASES],
    ids=[c[0] for c in FLEET_CASES],
)
def test_bad_fleet_field(
    tmp_path: Path, fmt: str, mutate: Any, field: str, fragments: tuple[str, ...]
) -> None:
    data = copy.deepcopy(FLEET)
    mutate(data)
    expect_error(dump(tmp_path, data, fmt), field, *fragments)


def test_one_uav_needs_no_separation_but_two_do(tmp_path: Path) -> None:
    data = copy.deepcopy(FLEET)
    del data["separation"]
    data["uavs"] = data["uavs"][:1]
    assert load_scenario(dump(tmp_path, data, "yaml")).separation is None
    data["uavs"] = FLEET["uavs"][:2]
    expect_error(dump(tmp_path, data, "yaml"), "separation", "2 UAVs")


def test_moving_shapes_may_touch_the_bounds_and_paths_may_leave_them(tmp_path: Path) -> None:
    data = copy.deepcopy(FLEET)
    data["moving_obstacles"][0]["center"] = [10, 14, 9.2]  # sphere touches the ceiling
    data["moving_obstacles"][2]["path"][0] = [2, 12, 0]  # path obstacles are not clipped
    s = load_scenario(dump(tmp_path, data, "yaml"))
    assert s.moving_obstacles[0].center == (10.0, 14.0, 9.2)


def test_starts_exactly_d_min_apart_are_fine(tmp_path: Path) -> None:
    data = copy.deepcopy(FLEET)
    data["uavs"][1]["start"] = [1, 2, 2]  # 1.0 m from uavs[0].start: not closer than d_min
    assert load_scenario(dump(tmp_path, data, "yaml")).uavs[1].start == (1.0, 2.0, 2.0)


@pytest.mark.parametrize("name", ["out.yaml", "out.yml", "out.json"])
def test_fleet_round_trip(tmp_path: Path, name: str) -> None:
    original = load_scenario(dump(tmp_path, FLEET, "yaml"))
    path = tmp_path / name
    save_scenario(original, path)
    again = load_scenario(path)
    assert without_source(again) == without_source(original)
    assert again.moving_obstacles == original.moving_obstacles
    assert "start" not in original.to_dict() and "uavs" in original.to_dict()


@pytest.mark.parametrize("ext", ["yaml", "json"])
def test_fleet_round_trip_of_defaults(tmp_path: Path, ext: str) -> None:
    data = {**copy.deepcopy(FLEET), "sensing": {}, "comms": {}}
    original = load_scenario(dump(tmp_path, data, "yaml"))
    path = tmp_path / f"copy.{ext}"
    save_scenario(original, path)
    assert without_source(load_scenario(path)) == without_source(original)


vec = st.floats(-5.0, 5.0, allow_nan=False, allow_subnormal=False)
half = st.floats(0.01, 3.0, allow_nan=False)


@given(
    center=st.tuples(vec, vec, vec),
    extents=st.tuples(half, half, half),
    motion=st.sampled_from(MOTIONS),
    on_path=st.booleans(),
)
def test_moving_box_round_trips_exactly(
    center: tuple[float, float, float],
    extents: tuple[float, float, float],
    motion: Motion,
    on_path: bool,
) -> None:
    """Corners that do not give back the centre exactly are written as center/half."""
    c = (10.0 + center[0], 10.0 + center[1], 10.0 + center[2])
    path = ((c if on_path else (10.0, 10.0, 10.0)), (15.0, 15.0, 15.0))
    box = MovingObstacleSpec(
        "box",
        c,
        (0.3, 0.0, 0.1),
        half=extents,
        motion=motion,
        turn_interval=0.7,
        path=path if motion == "path" else (),
    )
    s = Scenario(
        name="box",
        bounds=Bounds((0, 0, 0), (20, 20, 20)),
        start=(1, 1, 1),
        goal=(19, 19, 19),
        moving_obstacles=(box,),
    )
    again = parse_scenario(json.loads(json.dumps(s.to_dict())), "x")
    assert again.moving_obstacles == (box,)


def test_inexact_box_corners_are_written_as_center_and_half() -> None:
    box = MovingObstacleSpec("box", (0.1, 0.2, 0.3), (1.0, 0.0, 0.0), half=(0.7, 0.7, 0.7))
    lo = [c - h for c, h in zip(box.center, box.half, strict=True)]
    hi = [c + h for c, h in zip(box.center, box.half, strict=True)]
    assert any((a + b) / 2 != c for a, b, c in zip(lo, hi, box.center, strict=True))
    s = Scenario("b", Bounds((-5, -5, -5), (5, 5, 5)), (4, 4, 4), (-4, -4, -4))
    s = dataclasses.replace(s, moving_obstacles=(box,))
    written = s.to_dict()["moving_obstacles"][0]
    assert written["center"] == [0.1, 0.2, 0.3] and "min" not in written
    assert parse_scenario(s.to_dict(), "x").moving_obstacles == (box,)


def test_fleet_json_has_no_infinities(tmp_path: Path) -> None:
    data = {**copy.deepcopy(FLEET), "sensing": {}, "comms": {"loss": 0.5}}
    s = load_scenario(dump(tmp_path, data, "yaml"))
    assert s.to_dict()["sensing"] == {}
    assert s.to_dict()["comms"] == {"rate_hz": None, "latency_s": 0.0, "loss": 0.5}
    save_scenario(s, tmp_path / "out.json")  # allow_nan=False: would raise on inf


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    key=st.sampled_from(
        [*FLEET, "uavs.0", "separation.d_min", "moving_obstacles.1", "comms.rate_hz"]
    ),
    value=json_values,
)
def test_any_bad_fleet_value_is_a_scenario_error(key: str, value: object) -> None:
    data = copy.deepcopy(FLEET)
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


def test_crossing_builtin() -> None:
    s = load_scenario("crossing")
    a, b = s.uavs
    assert s.obstacles == () and s.separation is not None
    # the two straight lines cross, and each UAV is as far from the crossing point
    crossing = np.array([b.start[0], a.start[1], a.start[2]])
    assert np.isclose(np.linalg.norm(crossing - a.start), np.linalg.norm(crossing - b.start))
    for u in (a, b):
        line = np.array(u.goal) - np.array(u.start)
        offset = crossing - np.array(u.start)
        assert np.allclose(np.cross(line, offset), 0) and 0 < offset @ line < line @ line


@pytest.mark.parametrize("name", ["swarm-demo", "swarm-large"])
def test_fleet_builtins_load(name: str) -> None:
    s = load_scenario(name)
    assert s.is_fleet and s.separation is not None and s.moving_obstacles
    assert s.source == f"builtin:{name}"
    again = parse_scenario(s.to_dict(), "again")
    assert without_source(again) == without_source(s)


def test_origin_and_geofence_keys_round_trip_and_validate(tmp_path: Path) -> None:
    from apfplan.scenario.schema import load_scenario, parse_scenario, save_scenario

    base = {
        "name": "geo",
        "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
        "start": [1, 1, 1],
        "goal": [9, 9, 9],
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "geofence": {"circle": {"center_lat": 47.3978, "center_lon": 8.5456, "radius": 300.0}},
    }
    sc = parse_scenario(base, "geo.yaml")
    assert sc.origin == (47.397742, 8.545594, 488.0)
    for ext in ("yaml", "json"):
        save_scenario(sc, tmp_path / f"geo.{ext}")
        again = load_scenario(tmp_path / f"geo.{ext}")
        assert again.origin == sc.origin and again.geofence == sc.geofence
    poly = {**base, "geofence": {"polygon": [[47.39, 8.54], [47.40, 8.54], [47.40, 8.55]]}}
    assert parse_scenario(poly, "p.yaml").geofence == ((47.39, 8.54), (47.40, 8.54), (47.40, 8.55))
    for bad, field in (
        ({**base, "origin": {"lat": 95.0, "lon": 8.5, "alt": 0.0}}, "origin.lat"),
        ({**base, "origin": {"lat": 47.0, "lon": 8.5}}, "origin.alt"),
        ({**base, "geofence": {"polygon": [[47.39, 8.54], [47.40, 8.54]]}}, "geofence.polygon"),
        ({**base, "geofence": {"polygon": [[47.39, 8.54], [47.4, 8.54], [147.4, 8.55]]}},
         "geofence.polygon[2]"),
        ({**base, "geofence": {"circle": {"center_lat": 47.0, "center_lon": 8.0, "radius": -1.0}}},
         "geofence.circle.radius"),
        ({**base, "geofence": {}}, "geofence"),
    ):  # fmt: skip
        with pytest.raises(ScenarioError) as err:
            parse_scenario(bad, "bad.yaml")
        assert err.value.field == field, (field, err.value.field)
