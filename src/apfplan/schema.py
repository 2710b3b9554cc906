"""The scenario file format: the one place it is defined, read, checked and written.

A scenario file is YAML (``.yaml``/``.yml``) or JSON (``.json``); see
``docs/scenarios.md`` for every key. Validation runs in two stages:

1. the pydantic models below check the *shape* of the data: known keys, types,
   vector lengths, finite numbers and per-object limits (radius > 0, min < max);
2. :func:`_build` turns the models into domain objects and checks what needs them:
   planner parameters, and start/goal inside the bounds and clear of every obstacle
   inflated by the clearance.

Every problem is raised as :class:`~apfplan.errors.ScenarioError` with a dotted
``field`` path (``obstacles[2].radius``); no pydantic or YAML error escapes.

To add a top-level key, add one field to :class:`ScenarioSpec` (and use it in
:func:`_build`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Mapping, Sequence
from functools import partial
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import ErrorDetails, PydanticCustomError

from apfplan import generators
from apfplan.errors import ScenarioError
from apfplan.geometry import Box, Cylinder, Sphere
from apfplan.params import ParameterError, PlannerParams, did_you_mean
from apfplan.scenario import Scenario
from apfplan.world import Bounds, World

_YAML_SUFFIXES = (".yaml", ".yml")
_JSON_SUFFIXES = (".json",)
_AXES = "xyz"


# --------------------------------------------------------------------------- models


def _vector(n: int) -> BeforeValidator:
    """Accept a list or tuple of exactly ``n`` items (YAML gives lists, strict wants tuples)."""

    def check(value: object) -> object:
        if not isinstance(value, list | tuple):
            raise PydanticCustomError(
                "vector_type",
                "must be a list of {n} numbers, got {got}",
                {"n": n, "got": _show(value)},
            )
        if len(value) != n:
            raise PydanticCustomError(
                "vector_length", "must have {n} numbers, got {got}", {"n": n, "got": len(value)}
            )
        return tuple(value)

    return BeforeValidator(check)


Vec3 = Annotated[tuple[float, float, float], _vector(3)]
Vec2 = Annotated[tuple[float, float], _vector(2)]


class _Spec(BaseModel):
    """Base of every model: strict types, finite numbers, no unknown keys."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        # our own check (extra="forbid" stays as a backstop) to report the model's
        # path with a did-you-mean hint over its own keys
        if isinstance(data, Mapping):
            allowed = list(cls.model_fields)
            for key in data:
                if key not in allowed:
                    hint = did_you_mean(key, allowed) if isinstance(key, str) else ""
                    raise PydanticCustomError(
                        "unknown_key",
                        "unknown key {key}{hint}; allowed: {allowed}",
                        {"key": _show(key), "hint": hint, "allowed": ", ".join(allowed)},
                    )
        return data


class BoundsSpec(_Spec):
    """``bounds``: the axis-aligned flight volume, m."""

    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> BoundsSpec:
        _check_ordered(self.min, self.max)
        return self

    def to_bounds(self) -> Bounds:
        return Bounds(self.min, self.max)


class SphereSpec(_Spec):
    """``{type: sphere, center: [x, y, z], radius: r}``, m."""

    type: Literal["sphere"]
    center: Vec3
    radius: float = Field(gt=0)

    def to_obstacle(self) -> Sphere:
        return Sphere(self.center, self.radius)


class BoxSpec(_Spec):
    """``{type: box, min: [x, y, z], max: [x, y, z]}``: axis-aligned box corners, m."""

    type: Literal["box"]
    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> BoxSpec:
        _check_ordered(self.min, self.max)
        return self

    def to_obstacle(self) -> Box:
        return Box(self.min, self.max)


class CylinderSpec(_Spec):
    """``{type: cylinder, center: [x, y], radius: r, z_min: z0, z_max: z1}``: vertical, m."""

    type: Literal["cylinder"]
    center: Vec2
    radius: float = Field(gt=0)
    z_min: float
    z_max: float

    @model_validator(mode="after")
    def _ordered(self) -> CylinderSpec:
        if not self.z_min < self.z_max:
            raise PydanticCustomError(
                "cylinder_order",
                "z_min must be < z_max, got z_min {lo} >= z_max {hi}",
                {"lo": _show(self.z_min), "hi": _show(self.z_max)},
            )
        return self

    def to_obstacle(self) -> Cylinder:
        return Cylinder(self.center, self.radius, self.z_min, self.z_max)


#: obstacle ``type`` -> model; the union below dispatches on ``type``
OBSTACLE_SPECS: dict[str, type[SphereSpec | BoxSpec | CylinderSpec]] = {
    "sphere": SphereSpec,
    "box": BoxSpec,
    "cylinder": CylinderSpec,
}
ObstacleSpec = Annotated[SphereSpec | BoxSpec | CylinderSpec, Field(discriminator="type")]


class ScenarioSpec(_Spec):
    """The whole file: one field per top-level key."""

    name: str = Field(min_length=1)
    bounds: BoundsSpec
    start: Vec3
    goal: Vec3
    clearance: float = Field(default=0.0, ge=0)
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    seed: int | None = Field(default=None, ge=0)
    planner: dict[str, Any] = Field(default_factory=dict)
    meta: dict[str, Any] = Field(default_factory=dict)


def _check_ordered(lo: Sequence[float], hi: Sequence[float]) -> None:
    """Raise unless ``lo < hi`` on every axis (bounds and box corners)."""
    for axis, a, b in zip(_AXES, lo, hi, strict=True):
        if not a < b:
            raise PydanticCustomError(
                "corner_order",
                "min must be < max on every axis, got {axis}: {a} >= {b}",
                {"axis": axis, "a": _show(a), "b": _show(b)},
            )


# --------------------------------------------------------------------------- public API


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in scenarios: the packaged YAML files and the generated ones."""
    return tuple(sorted({*_builtin_files(), *generators.GENERATED_BUILTINS}))


def load_scenario(path_or_name: str | os.PathLike[str]) -> Scenario:
    """Load a scenario from a ``.yaml``/``.yml``/``.json`` file or a built-in name.

    An existing file wins over a built-in of the same name. Raises
    :class:`~apfplan.errors.ScenarioError` when the argument is neither, or the
    scenario is invalid. Lengths in the result are metres.
    """
    text = os.fspath(path_or_name)
    path = Path(text)
    if path.is_file():
        return parse_scenario(_read(path, text), text)
    if text in generators.GENERATED_BUILTINS:
        scenario = generators.GENERATED_BUILTINS[text]()
        return dataclasses.replace(scenario, source=f"builtin:{text}")
    files_ = _builtin_files()
    if text in files_:
        source = f"builtin:{text}"
        return parse_scenario(_parse_yaml(files_[text].read_text(encoding="utf-8"), source), source)
    names = builtin_names()
    raise ScenarioError(
        text,
        "",
        "no such file or built-in scenario"
        + did_you_mean(text, names)
        + f"; built-ins: {', '.join(names)}",
    )


def parse_scenario(data: object, source: str) -> Scenario:
    """Validate already-parsed data (a mapping, as read from a file) into a Scenario.

    ``source`` names where the data came from, for error messages. Raises
    :class:`~apfplan.errors.ScenarioError` on the first problem found.
    """
    if data is None:
        raise ScenarioError(source, "", "file is empty")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", f"top level must be a mapping of keys, got {_show(data)}")
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        raise ScenarioError(source, _field(first), _problem(first)) from None
    return _build(spec, source)


def save_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write ``scenario.to_dict()`` as YAML or JSON, chosen by the file extension.

    The data is validated first (as :func:`load_scenario` would), so a file is only
    written when it will load back equal (up to ``source``).
    """
    target = Path(path)
    data = scenario.to_dict()
    parse_scenario(data, str(target))
    suffix = target.suffix.lower()
    if suffix in _YAML_SUFFIXES:
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    elif suffix in _JSON_SUFFIXES:
        text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    else:
        raise ScenarioError(str(target), "", _unsupported(suffix))
    target.write_text(text, encoding="utf-8")


# --------------------------------------------------------------------------- reading


def _builtin_files() -> dict[str, Traversable]:
    """Built-in name -> packaged YAML file (a Traversable)."""
    folder = files("apfplan").joinpath("scenarios")
    if not folder.is_dir():
        return {}
    return {f.name.rsplit(".", 1)[0]: f for f in folder.iterdir() if f.name.endswith(".yaml")}


def _read(path: Path, source: str) -> object:
    """Parse a scenario file into plain data (YAML or JSON by extension)."""
    suffix = path.suffix.lower()
    if suffix not in _YAML_SUFFIXES + _JSON_SUFFIXES:
        raise ScenarioError(source, "", _unsupported(suffix))
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(source, "", "not a UTF-8 text file") from None
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot read file: {exc.strerror}") from None
    if not text.strip():
        raise ScenarioError(source, "", "file is empty")
    return _parse_yaml(text, source) if suffix in _YAML_SUFFIXES else _parse_json(text, source)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys (PyYAML silently keeps the last one)."""


def _unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: list[object] = []
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # `<<: *anchor` merges may be overridden by the node's own keys
        key = loader.construct_object(key_node)
        if key in seen:
            raise yaml.MarkedYAMLError(
                problem=f"duplicate key {_show(key)}", problem_mark=key_node.start_mark
            )
        seen.append(key)
    return loader.construct_mapping(node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def _parse_yaml(text: str, source: str) -> object:
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass: safe
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context
        raise ScenarioError(source, "", f"invalid YAML{where}: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, "", f"invalid YAML: {exc}") from None


def _parse_json(text: str, source: str) -> object:
    try:
        return json.loads(text, object_pairs_hook=partial(_unique_pairs, source))
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            source, "", f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None


def _unique_pairs(source: str, pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """JSON object hook rejecting duplicate keys (json keeps the last one silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ScenarioError(source, "", f"invalid JSON: duplicate key {_show(key)}")
        out[key] = value
    return out


def _unsupported(suffix: str) -> str:
    return f"unsupported file extension '{suffix}' (use .yaml, .yml or .json)"


# --------------------------------------------------------------------------- building


def _build(spec: ScenarioSpec, source: str) -> Scenario:
    """Domain objects from a validated spec, plus the checks that need them."""
    try:
        PlannerParams.from_mapping(spec.planner)
    except ParameterError as exc:
        raise ScenarioError(source, f"planner.{exc.field}", exc.problem) from None
    scenario = Scenario(
        name=spec.name,
        bounds=spec.bounds.to_bounds(),
        start=spec.start,
        goal=spec.goal,
        clearance=spec.clearance,
        obstacles=tuple(o.to_obstacle() for o in spec.obstacles),
        seed=spec.seed,
        planner=dict(spec.planner),
        meta=dict(spec.meta),
        source=source,
    )
    _check_endpoints(scenario)
    return scenario


def _check_endpoints(scenario: Scenario) -> None:
    """Start and goal must lie in the bounds, farther than ``clearance`` from every surface."""
    world = World(scenario.bounds, scenario.obstacles, scenario.clearance)
    points = [scenario.start, scenario.goal]
    dist, index = world.signed_distance(points)
    inside = world.bounds.contains(points)
    for k, label in enumerate(("start", "goal")):
        point = _show(list(points[k]))
        if not inside[k]:
            raise ScenarioError(
                scenario.source,
                label,
                f"{point} is outside the bounds min {_show(list(scenario.bounds.min))} "
                f"max {_show(list(scenario.bounds.max))}",
            )
        if dist[k] <= scenario.clearance:
            i = int(index[k])
            obstacle = f"obstacles[{i}] ({scenario.obstacles[i].kind})"
            raise ScenarioError(
                scenario.source,
                label,
                f"{point} is inside {obstacle}"
                if dist[k] <= 0
                else f"{point} is {dist[k]:.3g} m from {obstacle}, not more than the "
                f"clearance {scenario.clearance:g} m",
            )


# --------------------------------------------------------------------------- error text


def _field(err: ErrorDetails) -> str:
    """Dotted path (``obstacles[2].radius``) of a pydantic error's location."""
    loc = err["loc"]
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif i > 0 and isinstance(loc[i - 1], int) and part in OBSTACLE_SPECS:
            continue  # the discriminated union inserts the obstacle type; not a key
        elif part == "[key]":
            continue  # a bad mapping key: the key itself is already in the path
        else:
            out += f".{part}" if out else part
    if err["type"].startswith("union_tag_"):
        out += ".type"  # the obstacle's own location, but its `type` key is at fault
    return out


_EXPECTED = {
    "float_type": "must be a number",
    "int_type": "must be an integer",
    "string_type": "must be a string",
    "list_type": "must be a list",
    "dict_type": "must be a mapping (key: value)",
    "model_type": "must be a mapping (key: value)",
    "model_attributes_type": "must be a mapping (key: value)",
    "finite_number": "must be a finite number",
}


def _problem(err: ErrorDetails) -> str:
    """A readable ``problem`` for one pydantic error."""
    kind, ctx, value = err["type"], err.get("ctx", {}), err.get("input")
    if kind in _EXPECTED:
        return f"{_EXPECTED[kind]}, got {_show(value)}{_yaml_number_hint(kind, value)}"
    if kind == "missing":
        return "required key is missing"
    if kind == "greater_than":
        return f"must be > {ctx['gt']:g}, got {_show(value)}"
    if kind == "greater_than_equal":
        return f"must be >= {ctx['ge']:g}, got {_show(value)}"
    if kind == "string_too_short":
        return "must not be empty"
    if kind == "union_tag_invalid":
        types = tuple(OBSTACLE_SPECS)
        tag = str(ctx["tag"])
        return (
            f"unknown obstacle type '{tag}'{did_you_mean(tag, types)}; "
            f"expected one of {', '.join(types)}"
        )
    if kind == "union_tag_not_found":
        return f"required key is missing (one of {', '.join(OBSTACLE_SPECS)})"
    msg = str(err["msg"]).removeprefix("Value error, ")
    return msg[:1].lower() + msg[1:]


def _yaml_number_hint(kind: str, value: object) -> str:
    """Explain a number that arrived as text (quoted, or YAML 1.1 reading ``1e3`` as text)."""
    if kind not in ("float_type", "int_type") or not isinstance(value, str):
        return ""
    try:
        number = float(value)
    except ValueError:
        return ""
    if not math.isfinite(number):
        return ""
    if "e" in value.lower() and "." not in value:
        return " (text, not a number: YAML needs a dot in exponent form, e.g. 1.0e3)"
    return " (text, not a number: remove the quotes)"


def _show(value: object) -> str:
    """Short user-facing rendering of an input value (YAML spelling for scalars)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, int | float):
        return f"{value:g}" if isinstance(value, float) else str(value)
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, list | tuple):
        return "a list"
    return type(value).__name__
