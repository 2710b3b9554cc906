"""The scenario file format: the one place it is defined, read, checked and written.

A scenario file is YAML (``.yaml``/``.yml``) or JSON (``.json``); see
``docs/scenarios.md`` for every key. Validation runs in two stages:

1. the pydantic models below check the *shape* of the data: known keys, types,
   vector lengths, finite numbers and per-object limits (radius > 0, min < max);
2. :func:`_build` turns the models into domain objects and checks what needs them:
   planner parameters, start/goal (or every UAV's) inside the bounds and clear of every
   obstacle inflated by the clearance, the fleet's separation, and moving obstacles
   against the bounds.

Every problem is raised as :class:`~apfplan.core.errors.ScenarioError` with a dotted
``field`` path (``obstacles[2].radius``); no pydantic or YAML error escapes.

To add a top-level key, add one field to :class:`ScenarioSpec` (and use it in
:func:`_build`).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from functools import partial
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Annotated, Any, Literal, cast

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import ErrorDetails, PydanticCustomError

from apfplan.core.errors import ScenarioError
from apfplan.core.geometry import Box, Cylinder, Obstacle, Sphere
from apfplan.core.params import MAX_LENGTH, ParameterError, PlannerParams, did_you_mean
from apfplan.core.world import Bounds, World
from apfplan.scenario import generators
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

_YAML_SUFFIXES = (".yaml", ".yml")
#: largest coordinate or length a scenario may hold, m: a local frame 10 000 km across
#: (the planner parameters' limit too)
MAX_COORD = MAX_LENGTH
#: largest scenario file read, bytes (a city of 10^5 obstacles takes about 10 MB)
MAX_FILE_BYTES = 64 * 1024**2
#: deepest nesting of lists and mappings a scenario file may have (the format needs 4)
MAX_DEPTH = 64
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


def _check_metres(value: float) -> float:
    if not abs(value) <= MAX_COORD:
        raise PydanticCustomError(
            "coordinate_range",
            "must be within +-{limit} m, got {got}",
            {"limit": f"{MAX_COORD:g}", "got": _show(value)},
        )
    return value


#: a coordinate or length, m, within +-MAX_COORD
Metres = Annotated[float, AfterValidator(_check_metres)]
Vec3 = Annotated[tuple[Metres, Metres, Metres], _vector(3)]
Vec2 = Annotated[tuple[Metres, Metres], _vector(2)]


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
    radius: Metres = Field(gt=0)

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
    radius: Metres = Field(gt=0)
    z_min: Metres
    z_max: Metres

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


# --------------------------------------------------------------------------- fleet models


class UAVSpecModel(_Spec):
    """One entry of ``uavs``: ``{start: [x, y, z], goal: [x, y, z]}``, m."""

    start: Vec3
    goal: Vec3

    def to_uav(self) -> UAVSpec:
        return UAVSpec(self.start, self.goal)


class SeparationSpec(_Spec):
    """``separation``: the safe distance interval between UAV centres, m (see fleet.Separation)."""

    d_min: Metres = Field(gt=0)
    d_max: Metres
    collision: Metres | None = Field(default=None, gt=0)
    k_rep: float | None = Field(default=None, ge=0)
    k_att: float | None = Field(default=None, ge=0)

    @field_validator("d_max")
    @classmethod
    def _above_d_min(cls, value: float, info: ValidationInfo) -> float:
        d_min = info.data.get("d_min")
        if d_min is not None and not value > d_min:
            raise PydanticCustomError(
                "separation_order",
                "must be > d_min ({d_min}), got {got}",
                {"d_min": _show(d_min), "got": _show(value)},
            )
        return value

    @field_validator("collision")
    @classmethod
    def _below_d_min(cls, value: float | None, info: ValidationInfo) -> float | None:
        d_min = info.data.get("d_min")
        if value is not None and d_min is not None and not value < d_min:
            raise PydanticCustomError(
                "collision_order",
                "must be < d_min ({d_min}), got {got}",
                {"d_min": _show(d_min), "got": _show(value)},
            )
        return value

    def to_separation(self) -> Separation:
        return Separation(self.d_min, self.d_max, self.collision, self.k_rep, self.k_att)


def _check_speed(value: tuple[float, float, float]) -> tuple[float, float, float]:
    with np.errstate(over="ignore"):  # an overflowing speed is reported, not warned about
        speed = float(np.linalg.norm(value))  # as MovingObstacleSpec.speed computes it
    if not (math.isfinite(speed) and speed > 0):
        raise PydanticCustomError(
            "speed",
            "speed (the length of velocity) must be > 0 and finite, got {speed}",
            {"speed": _show(speed)},
        )
    return value


def _check_motion(value: str) -> str:
    if value not in MOTIONS:
        raise PydanticCustomError(
            "motion",
            "unknown motion {got}{hint}; expected one of {motions}",
            {
                "got": _show(value),
                "hint": did_you_mean(value, MOTIONS),
                "motions": ", ".join(MOTIONS),
            },
        )
    return value


def _check_path(value: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    if len(value) < 2:
        raise PydanticCustomError(
            "path_length", "a path needs at least 2 points, got {n}", {"n": len(value)}
        )
    return value


def _check_half(value: tuple[float, float, float]) -> tuple[float, float, float]:
    for axis, h in zip(_AXES, value, strict=True):
        if not h > 0:
            raise PydanticCustomError(
                "half_positive",
                "must be > 0 on every axis, got {axis}: {h}",
                {"axis": axis, "h": _show(h)},
            )
    return value


Velocity = Annotated[tuple[float, float, float], _vector(3), AfterValidator(_check_speed)]
MotionName = Annotated[str, AfterValidator(_check_motion)]
PathPoints = Annotated[list[Vec3], AfterValidator(_check_path)]
HalfExtents = Annotated[Vec3, AfterValidator(_check_half)]


class MovingSphereSpec(_Spec):
    """A moving sphere: ``{type: sphere, center, radius, velocity, motion, ...}``, m and m/s."""

    type: Literal["sphere"]
    center: Vec3 | None = None
    radius: Metres = Field(gt=0)
    velocity: Velocity
    motion: MotionName = "random"
    turn_interval: float = Field(default=2.0, gt=0)
    path: PathPoints | None = None


class MovingBoxSpec(_Spec):
    """A moving box: ``{type: box, min, max, velocity, ...}`` or ``center``/``half`` extents, m."""

    type: Literal["box"]
    min: Vec3 | None = None
    max: Vec3 | None = None
    center: Vec3 | None = None
    half: HalfExtents | None = None
    velocity: Velocity
    motion: MotionName = "random"
    turn_interval: float = Field(default=2.0, gt=0)
    path: PathPoints | None = None


#: moving obstacle ``type`` -> model
MOVING_SPECS: dict[str, type[MovingSphereSpec | MovingBoxSpec]] = {
    "sphere": MovingSphereSpec,
    "box": MovingBoxSpec,
}
MovingSpec = Annotated[MovingSphereSpec | MovingBoxSpec, Field(discriminator="type")]


class SensingSpec(_Spec):
    """``sensing``: UAVs perceive moving obstacles within ``range`` m (default unlimited)."""

    range: float = Field(default=math.inf, gt=0)

    def to_sensing(self) -> Sensing:
        return Sensing(self.range)


class OriginSpec(_Spec):
    """``origin``: geodetic origin of the local ENU frame (degrees, metres AMSL)."""

    lat: float = Field(ge=-90, le=90)
    lon: float = Field(ge=-180, le=180)
    alt: Metres


class CircleFenceSpec(_Spec):
    """``geofence`` as a circle: centre (degrees) and radius (m)."""

    center_lat: float = Field(ge=-90, le=90)
    center_lon: float = Field(ge=-180, le=180)
    radius: Metres = Field(gt=0)


class GeofenceSpec(_Spec):
    """``geofence``: exactly one of ``circle`` or ``polygon`` (>= 3 [lat, lon] points)."""

    circle: CircleFenceSpec | None = None
    polygon: Annotated[list[Vec2], Field(min_length=3)] | None = None

    @model_validator(mode="after")
    def _one(self) -> GeofenceSpec:
        if (self.circle is None) == (self.polygon is None):
            raise PydanticCustomError("fence_kind", "give exactly one of circle or polygon", {})
        return self


class CommsSpec(_Spec):
    """``comms``: how UAVs share their state (see fleet.Comms)."""

    rate_hz: float | None = Field(default=None, gt=0)
    latency_s: float = Field(default=0.0, ge=0)
    loss: float = Field(default=0.0, ge=0, le=1)
    range: float = Field(default=math.inf, gt=0)

    def to_comms(self) -> Comms:
        return Comms(self.rate_hz, self.latency_s, self.loss, self.range)


class ScenarioSpec(_Spec):
    """The whole file: one field per top-level key.

    ``start``/``goal`` and ``uavs`` are optional here; :func:`_build` requires exactly
    one of the two forms.
    """

    name: str = Field(min_length=1)
    bounds: BoundsSpec
    start: Vec3 | None = None
    goal: Vec3 | None = None
    uavs: list[UAVSpecModel] | None = Field(default=None, min_length=1)
    clearance: Metres = Field(default=0.0, ge=0)
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    separation: SeparationSpec | None = None
    moving_obstacles: list[MovingSpec] = Field(default_factory=list)
    sensing: SensingSpec | None = None
    comms: CommsSpec | None = None
    origin: OriginSpec | None = None
    geofence: GeofenceSpec | None = None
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
    :class:`~apfplan.core.errors.ScenarioError` when the argument is neither, or the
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
    if path.is_dir():
        raise ScenarioError(text, "", "is a directory, not a scenario file")
    names = builtin_names()
    if len(path.parts) > 1 or path.suffix.lower() in _YAML_SUFFIXES + _JSON_SUFFIXES:
        hint = did_you_mean(text, _scenario_files_beside(path))
        raise ScenarioError(text, "", "no such file" + hint)
    raise ScenarioError(
        text,
        "",
        "no such file or built-in scenario"
        + did_you_mean(text, [*names, *_scenario_files_beside(path)])
        + f"; built-ins: {', '.join(names)}",
    )


def _scenario_files_beside(path: Path, limit: int = 10_000) -> list[str]:
    """Scenario files in ``path``'s folder, spelled as ``path`` is (for did-you-mean)."""
    folder = path.parent
    try:
        entries = list(itertools.islice(folder.iterdir(), limit))
    except OSError:
        return []
    suffixes = _YAML_SUFFIXES + _JSON_SUFFIXES
    return [
        os.fspath(folder / e.name) if len(path.parts) > 1 else e.name
        for e in entries
        if e.suffix.lower() in suffixes
    ]


def parse_scenario(data: object, source: str) -> Scenario:
    """Validate already-parsed data (a mapping, as read from a file) into a Scenario.

    ``source`` names where the data came from, for error messages. Raises
    :class:`~apfplan.core.errors.ScenarioError` on the first problem found.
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
    folder = files("apfplan.scenario").joinpath("builtin")
    if not folder.is_dir():
        return {}
    return {f.name.rsplit(".", 1)[0]: f for f in folder.iterdir() if f.name.endswith(".yaml")}


def _read(path: Path, source: str) -> object:
    """Parse a scenario file into plain data (YAML or JSON by extension)."""
    suffix = path.suffix.lower()
    if suffix not in _YAML_SUFFIXES + _JSON_SUFFIXES:
        raise ScenarioError(source, "", _unsupported(suffix))
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(
                source,
                "",
                f"file is {size / 1024**2:.0f} MiB, more than the "
                f"{MAX_FILE_BYTES // 1024**2} MiB a scenario file may have",
            )
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(source, "", "not a UTF-8 text file") from None
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot read file: {exc.strerror}") from None
    if not text.strip():
        raise ScenarioError(source, "", "file is empty")
    return _parse_yaml(text, source) if suffix in _YAML_SUFFIXES else _parse_json(text, source)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader for scenario files and ``--set`` values.

    On top of PyYAML's safe subset it rejects duplicate keys (PyYAML silently keeps the
    last one) and more than one ``<<`` merge key in a mapping, refuses nesting deeper
    than :data:`MAX_DEPTH` (PyYAML composes recursively), and reads numbers as YAML 1.2
    does: ``1e3`` and ``1.0e3`` are floats, not text as in YAML 1.1.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"nesting deeper than {MAX_DEPTH} levels",
                    self.peek_event().start_mark,  # type: ignore[no-untyped-call]
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# YAML 1.2's core schema float (exponent without a dot or sign); the int and YAML 1.1
# float resolvers are tried first, so this only adds what 1.1 read as text
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: set[object] = set()
    merges = 0
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            merges += 1  # `<<: *anchor` merges may be overridden by the node's own keys
            if merges > 1:
                raise yaml.MarkedYAMLError(
                    problem="more than one '<<' merge key in a mapping "
                    "(merge several anchors with '<<: [*a, *b]')",
                    problem_mark=key_node.start_mark,
                )
            continue
        key = loader.construct_object(key_node)
        try:
            duplicate = key in seen
        except TypeError:  # an unhashable key: construct_mapping reports it
            continue
        if duplicate:
            raise yaml.MarkedYAMLError(
                problem=f"duplicate key {_show(key)}", problem_mark=key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def parse_yaml_value(text: str) -> object:
    """Plain data from YAML text, read as scenario files are (also ``--set`` values).

    Raises :class:`yaml.YAMLError` when ``text`` is not valid YAML.
    """
    return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass: safe


def _parse_yaml(text: str, source: str) -> object:
    try:
        return parse_yaml_value(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context
        raise ScenarioError(source, "", f"invalid YAML{where}: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, "", f"invalid YAML: {exc}") from None


def _parse_json(text: str, source: str) -> object:
    try:
        data = json.loads(text, object_pairs_hook=partial(_unique_pairs, source))
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            source, "", f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:  # deeper than Python's stack, so deeper than MAX_DEPTH too
        raise ScenarioError(
            source, "", f"invalid JSON: nesting deeper than {MAX_DEPTH} levels"
        ) from None
    _check_depth(data, source)
    return data


def _check_depth(data: object, source: str) -> None:
    """Refuse lists and mappings nested deeper than :data:`MAX_DEPTH` (linear in size)."""
    level: list[object] = [data]
    for _ in range(MAX_DEPTH):
        level = [
            child
            for item in level
            if isinstance(item, dict | list)
            for child in (item.values() if isinstance(item, dict) else item)
        ]
        if not level:
            return
    raise ScenarioError(source, "", f"invalid JSON: nesting deeper than {MAX_DEPTH} levels")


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
    uavs = _uavs(spec, source)
    if len(uavs) >= 2 and spec.separation is None:
        raise ScenarioError(
            source,
            "separation",
            f"required key is missing (a fleet of {len(uavs)} UAVs needs d_min and d_max)",
        )
    moving = tuple(
        _moving(m, f"moving_obstacles[{i}]", source) for i, m in enumerate(spec.moving_obstacles)
    )
    start, goal = (uavs[0].start, uavs[0].goal) if uavs else (spec.start, spec.goal)
    assert start is not None and goal is not None  # _uavs checked the single form
    try:
        separation = spec.separation.to_separation() if spec.separation else None
        sensing = spec.sensing.to_sensing() if spec.sensing else None
        comms = spec.comms.to_comms() if spec.comms else None
    except ValueError as exc:  # a backstop: the models check the same limits
        raise ScenarioError(source, "", str(exc)) from None
    scenario = Scenario(
        name=spec.name,
        bounds=spec.bounds.to_bounds(),
        start=start,
        goal=goal,
        clearance=spec.clearance,
        obstacles=tuple(o.to_obstacle() for o in spec.obstacles),
        seed=spec.seed,
        planner=dict(spec.planner),
        meta=dict(spec.meta),
        source=source,
        uavs=uavs,
        separation=separation,
        moving_obstacles=moving,
        sensing=sensing,
        comms=comms,
        origin=(spec.origin.lat, spec.origin.lon, spec.origin.alt) if spec.origin else None,
        geofence=_geofence(spec.geofence, source),
    )
    _check_endpoints(scenario)
    _check_separation(scenario)
    _check_moving(scenario)
    return scenario


def _geofence(
    spec: GeofenceSpec | None, source: str
) -> dict[str, float] | tuple[tuple[float, float], ...] | None:
    """Plain-data geofence: a circle mapping or a polygon of (lat, lon)."""
    if spec is None:
        return None
    if spec.circle is not None:
        c = spec.circle
        return {"center_lat": c.center_lat, "center_lon": c.center_lon, "radius": c.radius}
    assert spec.polygon is not None
    for k, (lat, lon) in enumerate(spec.polygon):
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise ScenarioError(
                source,
                f"geofence.polygon[{k}]",
                f"({lat:g}, {lon:g}) is not a latitude, longitude",
            )
    return tuple((float(a), float(b)) for a, b in spec.polygon)


def _uavs(spec: ScenarioSpec, source: str) -> tuple[UAVSpec, ...]:
    """The fleet (empty for the single ``start``/``goal`` form); exactly one form is allowed."""
    given = spec.model_fields_set
    for key in ("start", "goal", "uavs"):
        if key in given and getattr(spec, key) is None:
            what = "a list of UAVs" if key == "uavs" else "a list of 3 numbers"
            raise ScenarioError(source, key, f"must be {what}, got null")
    if spec.uavs is not None:
        for key in ("start", "goal"):
            if key in given:
                raise ScenarioError(
                    source,
                    key,
                    "give either start and goal (one UAV) or uavs (a fleet), not both; "
                    "with uavs, every UAV has its own start and goal",
                )
        return tuple(u.to_uav() for u in spec.uavs)
    if spec.start is None:
        raise ScenarioError(source, "start", "required key is missing (or give uavs for a fleet)")
    if spec.goal is None:
        raise ScenarioError(source, "goal", "required key is missing")
    return ()


def _moving(m: MovingSphereSpec | MovingBoxSpec, field: str, source: str) -> MovingObstacleSpec:
    """One moving obstacle, with the checks between its keys."""
    if m.motion == "path" and m.path is None:
        raise ScenarioError(source, f"{field}.path", "required key is missing (motion is 'path')")
    if m.motion != "path" and m.path is not None:
        raise ScenarioError(
            source,
            f"{field}.path",
            f"a path is only followed with motion: path (motion is {_show(m.motion)})",
        )
    center = m.center
    if isinstance(m, MovingBoxSpec):
        center, half = _box_extents(m, field, source)
    if center is None:
        if m.path is None:
            raise ScenarioError(
                source,
                f"{field}.center",
                "required key is missing (only motion: path may leave it out)",
            )
        center = m.path[0]
    try:
        return MovingObstacleSpec(
            kind=m.type,
            center=center,
            velocity=m.velocity,
            radius=m.radius if isinstance(m, MovingSphereSpec) else 0.0,
            half=half if isinstance(m, MovingBoxSpec) else (0.0, 0.0, 0.0),
            motion=cast(Motion, m.motion),
            turn_interval=m.turn_interval,
            path=tuple(m.path or ()),
        )
    except ValueError as exc:  # a backstop: the models check the same limits
        raise ScenarioError(source, field, str(exc)) from None


def _box_extents(
    m: MovingBoxSpec, field: str, source: str
) -> tuple[tuple[float, float, float] | None, tuple[float, float, float]]:
    """Centre (None when left to the path) and half extents of a moving box."""
    corners = m.min is not None or m.max is not None
    if corners and (m.half is not None or m.center is not None):
        key = "half" if m.half is not None else "center"
        raise ScenarioError(
            source,
            f"{field}.{key}",
            "give the box either as min and max, or as half (and center), not both",
        )
    if corners:
        for key in ("min", "max"):
            if getattr(m, key) is None:
                raise ScenarioError(source, f"{field}.{key}", "required key is missing")
        assert m.min is not None and m.max is not None
        try:
            _check_ordered(m.min, m.max)
        except PydanticCustomError as exc:
            raise ScenarioError(source, field, exc.message()) from None
        return _mid(m.min, m.max), _halfway(m.min, m.max)
    if m.half is None:
        raise ScenarioError(
            source, f"{field}.min", "required key is missing (give min and max, or half)"
        )
    return m.center, m.half


def _mid(lo: Sequence[float], hi: Sequence[float]) -> tuple[float, float, float]:
    a, b, c = ((x + y) / 2 for x, y in zip(lo, hi, strict=True))
    return (a, b, c)


def _halfway(lo: Sequence[float], hi: Sequence[float]) -> tuple[float, float, float]:
    a, b, c = ((y - x) / 2 for x, y in zip(lo, hi, strict=True))
    return (a, b, c)


def _endpoints(scenario: Scenario) -> list[tuple[str, tuple[float, float, float]]]:
    """(field, point) of every start and goal, in file order."""
    if not scenario.uavs:
        return [("start", scenario.start), ("goal", scenario.goal)]
    out: list[tuple[str, tuple[float, float, float]]] = []
    for k, uav in enumerate(scenario.uavs):
        out += [(f"uavs[{k}].start", uav.start), (f"uavs[{k}].goal", uav.goal)]
    return out


def _check_endpoints(scenario: Scenario) -> None:
    """Every start and goal in the bounds, farther than ``clearance`` from every surface."""
    labelled = _endpoints(scenario)
    points = [p for _, p in labelled]
    world = World(scenario.bounds, scenario.obstacles, scenario.clearance)
    dist, index = world.signed_distance(points)
    inside = world.bounds.contains(points)
    for k, (label, p) in enumerate(labelled):
        if not inside[k]:
            raise ScenarioError(scenario.source, label, _outside(p, scenario.bounds))
        if dist[k] <= scenario.clearance:
            i = int(index[k])
            _too_close(scenario, label, p, float(dist[k]), f"obstacles[{i}]", scenario.obstacles[i])


def _outside(point: Sequence[float], bounds: Bounds) -> str:
    return (
        f"{_show(list(point))} is outside the bounds min {_show(list(bounds.min))} "
        f"max {_show(list(bounds.max))}"
    )


def _too_close(
    scenario: Scenario,
    label: str,
    point: Sequence[float],
    dist: float,
    name: str,
    obstacle: Obstacle,
    when: str = "",
) -> None:
    """Raise for a point ``dist`` m from an obstacle's surface (not more than the clearance)."""
    where = f"{name} ({obstacle.kind}){when}"
    raise ScenarioError(
        scenario.source,
        label,
        f"{_show(list(point))} is inside {where}"
        if dist <= 0
        else f"{_show(list(point))} is {dist:.3g} m from {where}, not more than the "
        f"clearance {scenario.clearance:g} m",
    )


def _check_separation(scenario: Scenario) -> None:
    """No two starts, and no two goals, closer than ``separation.d_min``."""
    if scenario.separation is None or len(scenario.uavs) < 2:
        return
    d_min = scenario.separation.d_min
    for end in ("start", "goal"):
        p = np.array([getattr(u, end) for u in scenario.uavs])
        dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        close = np.tril(dist < d_min, k=-1)  # pairs (k, j) with j < k
        if close.any():
            k = int(np.flatnonzero(close.any(axis=1))[0])
            j = int(np.flatnonzero(close[k])[0])
            raise ScenarioError(
                scenario.source,
                f"uavs[{k}].{end}",
                f"{_show(list(p[k]))} is {dist[k, j]:.3g} m from uavs[{j}].{end} "
                f"{_show(list(p[j]))}, closer than separation.d_min {d_min:g} m",
            )


def _check_moving(scenario: Scenario) -> None:
    """Moving obstacles start wholly in the bounds (path points: in them), no UAV starts
    inside one."""
    if not scenario.moving_obstacles:
        return
    bounds = scenario.bounds
    shapes: list[Obstacle] = []
    for i, m in enumerate(scenario.moving_obstacles):
        field = f"moving_obstacles[{i}]"
        if m.motion == "path":
            inside = bounds.contains(m.path)
            if not inside.all():
                j = int(np.flatnonzero(~inside)[0])
                raise ScenarioError(
                    scenario.source, f"{field}.path[{j}]", _outside(m.path[j], bounds)
                )
        else:
            # random and linear obstacles reflect off the bounds with their whole shape
            # inside, so they must start inside
            c, ext = np.array(m.center), np.array(m.half) + m.radius
            if not (bounds.contains(c - ext)[0] and bounds.contains(c + ext)[0]):
                # a box may have been given by its corners: name the obstacle, not a key
                where = f"{field}.center" if m.kind == "sphere" else field
                size = f"radius {m.radius:g}" if m.kind == "sphere" else "box"
                raise ScenarioError(
                    scenario.source,
                    where,
                    f"the {m.motion} obstacle must start wholly inside the bounds (it "
                    f"reflects off them); its {size} about {_show(list(m.center))} reaches "
                    f"{_show(list(c - ext))} .. {_show(list(c + ext))}, outside min "
                    f"{_show(list(bounds.min))} max {_show(list(bounds.max))}",
                )
        c = m.initial_center
        if m.kind == "sphere":
            shapes.append(Sphere(_tuple3(c), m.radius))
        else:
            h = np.array(m.half)
            shapes.append(Box(_tuple3(c - h), _tuple3(c + h)))
    labelled = [(label, p) for label, p in _endpoints(scenario) if label.endswith("start")]
    world = World(bounds, tuple(shapes), scenario.clearance)
    dist, index = world.signed_distance([p for _, p in labelled])
    for k, (label, p) in enumerate(labelled):
        if dist[k] <= scenario.clearance:
            i = int(index[k])
            _too_close(
                scenario, label, p, float(dist[k]), f"moving_obstacles[{i}]", shapes[i], " at t = 0"
            )


def _tuple3(v: Any) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


# --------------------------------------------------------------------------- error text


def _field(err: ErrorDetails) -> str:
    """Dotted path (``obstacles[2].radius``) of a pydantic error's location."""
    loc = err["loc"]
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif i > 0 and isinstance(loc[i - 1], int) and part in {*OBSTACLE_SPECS, *MOVING_SPECS}:
            continue  # the discriminated unions insert the obstacle type; not a key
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
    if kind == "less_than_equal":
        return f"must be <= {ctx['le']:g}, got {_show(value)}"
    if kind == "string_too_short":
        return "must not be empty"
    if kind == "too_short":
        return f"must have at least {ctx['min_length']} item(s), got {ctx['actual_length']}"
    moving = err["loc"][:1] == ("moving_obstacles",)
    types = tuple(MOVING_SPECS if moving else OBSTACLE_SPECS)
    if kind == "union_tag_invalid":
        tag = str(ctx["tag"])
        return (
            f"unknown {'moving ' if moving else ''}obstacle type '{tag}'"
            f"{did_you_mean(tag, types)}; expected one of {', '.join(types)}"
        )
    if kind == "union_tag_not_found":
        return f"required key is missing (one of {', '.join(types)})"
    msg = str(err["msg"]).removeprefix("Value error, ")
    return msg[:1].lower() + msg[1:]


def _yaml_number_hint(kind: str, value: object) -> str:
    """Explain a number that arrived as text: it was quoted in the file."""
    if kind not in ("float_type", "int_type") or not isinstance(value, str):
        return ""
    try:
        unquoted = parse_yaml_value(value)
    except yaml.YAMLError:
        return ""
    if isinstance(unquoted, int | float) and not isinstance(unquoted, bool):
        return " (text, not a number: remove the quotes)"
    return ""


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
