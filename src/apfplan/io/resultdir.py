"""Reading result folders: the one validated reader of what ``plan``, ``compare`` and
``swarm`` write (the writers are in :mod:`apfplan.io.output`).

:func:`read_result` reads ``result.json`` and the trajectories of a folder, checks the
summary's shape (the type of every field read) and every trajectory row (width,
numbers, finite values, time increasing, UAV indices, as many rows as the summary
says), and returns a :class:`ResultDir`. :func:`check_scenario` then checks the
trajectories against the run's scenario: the UAV count, every start, and the end of
every run that the summary says reached its goal (within the planner's
``goal_tolerance``). :meth:`ResultDir.obstacles` and :meth:`ResultDir.saved_points`
read the optional files (``obstacles.csv``, pre-plan CSVs) the same way.

Every problem is a :class:`ResultDirError` naming the file and the field, or the line
and column. Sizes come from the summary and are checked before anything of that size
is allocated: a row count beyond what ``result.json`` says, an overlong line or an
oversized ``result.json`` stop the reading at once. Lengths are metres, times seconds.
"""

from __future__ import annotations

import csv
import json
import math
import re
from array import array
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NoReturn

import numpy as np
from numpy.typing import NDArray

from apfplan.core.geometry import FloatArray
from apfplan.core.result import Status
from apfplan.io.output import FLEET_HEADER, OBSTACLES_HEADER, TRAJECTORY_HEADER

if TYPE_CHECKING:
    from apfplan.scenario.types import Scenario

__all__ = [
    "MAX_LINE",
    "MAX_POINTS",
    "MAX_SUMMARY_BYTES",
    "MovingObstacles",
    "ResultDir",
    "ResultDirError",
    "Trajectory",
    "check_scenario",
    "read_result",
]

Kind = Literal["plan", "compare", "fleet"]

#: ``result.json`` larger than this is refused unread (a 1000-UAV summary is ~0.3 MB)
MAX_SUMMARY_BYTES = 64 * 1024**2
#: longest CSV line read, characters (a row of 8 ``repr`` floats is below 200)
MAX_LINE = 4096
#: most rows of a pre-plan CSV (``rrt_path.csv``, ``waypoints.csv``)
MAX_POINTS = 1_000_000
#: the statuses a summary may give
STATUSES = tuple(s.value for s in Status)
#: the result folder's summary
SUMMARY = "result.json"
_WHO = "a result folder written by `apfplan plan`, `compare` or `swarm`"
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


class ResultDirError(ValueError):
    """A result folder that cannot be read: which file, where in it, and what is wrong.

    Attributes
    ----------
    path : the file (or folder).
    where : the field (``parameters.speed``), ``line 5, column z``, or "" for the file.
    problem : what is wrong.
    """

    def __init__(self, path: Path | str, where: str, problem: str) -> None:
        super().__init__(f"{path}: {where}: {problem}" if where else f"{path}: {problem}")
        self.path = Path(path)
        self.where = where
        self.problem = problem


def _fail(path: Path, where: str, problem: str) -> NoReturn:
    raise ResultDirError(path, where, problem)


# --------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One trajectory file, checked against its run's summary.

    Attributes
    ----------
    name : the planner of a ``compare`` file (``trajectory-NAME.csv``), else "".
    path : the CSV file.
    summary : the run's summary (``result.json``, or its entry ``NAME`` in a compare).
    statuses : how each UAV's run ended (one for ``plan`` and ``compare``).
    goal_tolerance : the planner's ``goal_tolerance`` (m) from the summary, if given.
    speed : the planner's ``speed`` (m/s) from the summary, if given.
    times : (T,) sample times, s, strictly increasing.
    positions : (T, N, 3) positions, m.
    velocities : (T, N, 3) velocities, m/s.
    """

    name: str
    path: Path
    summary: dict[str, Any]
    statuses: tuple[str, ...]
    goal_tolerance: float | None
    speed: float | None
    times: FloatArray
    positions: FloatArray
    velocities: FloatArray

    @property
    def uavs(self) -> int:
        """Number of UAVs N."""
        return len(self.statuses)


@dataclass(frozen=True, eq=False)
class MovingObstacles:
    """``obstacles.csv`` of a fleet run: centres (T, M, 3), m, and bounding radii (M,), m,
    at the trajectory's sample times."""

    path: Path
    centres: FloatArray
    radius: FloatArray


@dataclass(frozen=True, eq=False)
class ResultDir:
    """A read result folder.

    Attributes
    ----------
    folder : the folder.
    kind : ``"plan"``, ``"compare"`` or ``"fleet"``.
    summary : ``result.json`` as read (shape checked).
    trajectories : one for ``plan`` and ``fleet``, one per planner for ``compare`` (in
        ``result.json`` order).
    moving_obstacles : M, the fleet run's moving obstacle count (0 otherwise).
    """

    folder: Path
    kind: Kind
    summary: dict[str, Any]
    trajectories: tuple[Trajectory, ...]
    moving_obstacles: int = 0

    @property
    def summary_path(self) -> Path:
        """The folder's ``result.json``."""
        return self.folder / SUMMARY

    def scenario(self, given: Scenario | str | Path | None = None) -> Scenario:
        """The scenario the run was planned on, found the same way for every reader
        (``export``, ``view``).

        ``given`` (a :class:`~apfplan.scenario.types.Scenario`, used as it is, or a file
        or built-in name); else a ``scenario.yaml`` (``.yml``, ``.json``) saved in the
        folder; else the ``scenario_source`` that ``result.json`` records
        (``builtin:NAME``, or a file that still exists); else the run's scenario name (a
        built-in, or a generated one by the name it gives its scenarios,
        ``swarm-demo-s3``). A loaded scenario whose name is not the run's is refused.
        Raises :class:`ResultDirError`; a ``given`` file or name that does not load
        raises :class:`~apfplan.core.errors.ScenarioError`.
        """
        from apfplan.core.errors import ScenarioError
        from apfplan.scenario.schema import load_scenario
        from apfplan.scenario.types import Scenario

        if isinstance(given, Scenario):
            return given
        info = self.trajectories[0].summary
        name, source = info.get("scenario"), info.get("scenario_source")
        saved = (self.folder / f for f in ("scenario.yaml", "scenario.yml", "scenario.json"))
        ref: str | Path | None = given
        if ref is None:
            ref = next((f for f in saved if f.is_file()), None)
        if ref is None and isinstance(source, str) and source.startswith("builtin:"):
            ref = source.removeprefix("builtin:")
        elif ref is None and isinstance(source, str) and source and Path(source).is_file():
            ref = Path(source)
        if ref is None and isinstance(name, str) and name:
            ref = name
        if ref is None:
            _fail(
                self.summary_path,
                "scenario",
                "names no scenario; pass the scenario file (--scenario FILE)",
            )
        try:
            found = load_scenario(ref)
        except ScenarioError as exc:
            generated = (
                _generated(ref) if given is None and isinstance(ref, str) and ref == name else None
            )
            if given is not None:
                raise
            if generated is None:
                where = f" (its recorded source {source!r} is not a file)" if source else ""
                _fail(
                    self.summary_path,
                    "scenario",
                    f"cannot load the run's scenario {str(ref)!r}{where}: {exc}; pass the "
                    "scenario file (--scenario FILE)",
                )
            found = generated
        if found.name != name:
            _fail(
                self.summary_path,
                "scenario",
                f"{str(ref)!r} is scenario {found.name!r}, but the run was of {name!r}; pass "
                "the run's scenario file (--scenario FILE)",
            )
        return found

    def obstacles(self) -> MovingObstacles | None:
        """The moving obstacles of a fleet run (``obstacles.csv``); None when the file is
        missing or the run is no fleet. Raises :class:`ResultDirError` when it is bad."""
        path = self.folder / "obstacles.csv"
        if self.kind != "fleet" or not path.is_file():
            return None
        traj = self.trajectories[0]
        m, times = self.moving_obstacles, traj.times
        limit = len(times) * m
        why = f"{len(times)} samples x {m} moving obstacles in {SUMMARY}"
        buf: array[float] = array("d")
        for k, (line, v) in enumerate(_rows(path, OBSTACLES_HEADER, limit, why)):
            j, sample = (k % m, k // m) if m else (0, 0)
            _index(path, line, "obstacle", v[1], j, m, "moving_obstacles")
            if not math.isclose(v[0], times[sample], rel_tol=1e-12, abs_tol=1e-9):
                _fail(
                    path,
                    f"line {line}, column t",
                    f"time {v[0]:g} s, but sample {sample} of {traj.path.name} is at "
                    f"{times[sample]:g} s",
                )
            if v[5] < 0:
                _fail(path, f"line {line}, column radius", f"{v[5]:g} m is negative")
            buf.extend(v)
        _complete(path, len(buf) // len(OBSTACLES_HEADER), limit, why)
        table = np.frombuffer(buf, dtype=np.float64).reshape(len(times), m, 6)
        return MovingObstacles(path, table[..., 2:5].copy(), table[0, :, 5].copy())

    def saved_points(
        self, stem: str, name: str = ""
    ) -> tuple[FloatArray, NDArray[np.int64]] | None:
        """A saved pre-plan file ``STEM.csv`` (``STEM-NAME.csv`` of a compare planner):
        points (K, 3), m, and their UAV indices (K,) (all 0 but in fleets); None when
        the file is missing."""
        path = self.folder / (f"{stem}-{name}.csv" if name else f"{stem}.csv")
        if not path.is_file():
            return None
        fleet = self.kind == "fleet"
        header = ("uav", "x", "y", "z") if fleet else ("x", "y", "z")
        n = self.trajectories[0].uavs
        buf: array[float] = array("d")
        for line, v in _rows(path, header, MAX_POINTS, "the most a pre-plan file may hold"):
            if fleet:
                _index(path, line, "uav", v[0], None, n, "uavs")
            buf.extend(v if fleet else [0.0, *v])
        table = np.frombuffer(buf, dtype=np.float64).reshape(-1, 4)
        return table[:, 1:].copy(), table[:, 0].astype(np.int64)


def _generated(name: str) -> Scenario | None:
    """A generated built-in by the name it gives its scenarios (``swarm-demo-s3``)."""
    from apfplan.scenario.generators import GENERATED_BUILTINS
    from apfplan.scenario.types import Scenario

    match = re.fullmatch(r"(?P<base>.+)-s(?P<seed>\d+)", name)
    if match is None:
        return None
    make = GENERATED_BUILTINS.get(match["base"])
    if not isinstance(make, partial) or not make.args:
        return None
    try:  # the built-ins are partials whose last argument is the seed
        scenario = make.func(*make.args[:-1], int(match["seed"]), **make.keywords)
    except (TypeError, ValueError):
        return None
    return scenario if isinstance(scenario, Scenario) and scenario.name == name else None


def read_result(folder: str | Path) -> ResultDir:
    """Read and check the result folder ``folder`` (see the module docstring).

    The kind comes from ``result.json``: ``statuses`` makes a fleet (``swarm``),
    ``status`` a single run (``plan``), an object of planner entries a ``compare``.
    Raises :class:`ResultDirError`.
    """
    root = Path(folder)
    if not root.exists():
        _fail(root, "", f"no such file or directory; expected {_WHO}")
    if not root.is_dir():
        _fail(root, "", f"not a folder; expected {_WHO}")
    path = root / SUMMARY
    if not path.exists():
        _fail(root, "", f"no {SUMMARY}: not {_WHO}")
    data = _read_json(path)
    if not isinstance(data, dict):
        _fail(path, "", f"must be a JSON object, got {_json_type(data)}")
    if "statuses" in data:
        return _read_fleet(root, path, data)
    if "status" in data:
        return ResultDir(root, "plan", data, (_read_plan(root, path, data, ""),))
    return _read_compare(root, path, data)


def _read_plan(root: Path, path: Path, info: dict[str, Any], name: str) -> Trajectory:
    """The trajectory of one single-UAV run (``plan``, or planner ``name`` of a compare)."""
    at = f"{name}." if name else ""
    status = _status(path, info.get("status"), f"{at}status")
    _scenario_fields(path, info, at)
    params = _object(path, info, "parameters", at)
    metrics = _object(path, info, "metrics", at)
    steps = _integer(path, metrics.get("steps"), f"{at}metrics.steps", 0)
    rrt = info.get("rrt")
    if rrt is not None and not isinstance(rrt, dict):
        _fail(path, f"{at}rrt", f"must be an object or null, got {_json_type(rrt)}")
    csv_path = root / (f"trajectory-{name}.csv" if name else "trajectory.csv")
    why = f"{at}metrics.steps + 1 in {SUMMARY}"
    buf: array[float] = array("d")
    last = -math.inf
    for line, v in _rows(csv_path, TRAJECTORY_HEADER, steps + 1, why):
        if not v[0] > last:
            _fail(csv_path, f"line {line}, column t", _not_after(v[0], last))
        last = v[0]
        buf.extend(v)
    _complete(csv_path, len(buf) // 7, steps + 1, why)
    table = np.frombuffer(buf, dtype=np.float64).reshape(steps + 1, 1, 7)
    return Trajectory(
        name,
        csv_path,
        info,
        (status,),
        _positive(path, params, "goal_tolerance", at),
        _positive(path, params, "speed", at),
        table[:, 0, 0].copy(),
        table[:, :, 1:4].copy(),
        table[:, :, 4:7].copy(),
    )


def _read_compare(root: Path, path: Path, data: dict[str, Any]) -> ResultDir:
    files = {f.name.removeprefix("trajectory-").removesuffix(".csv") for f in _compare_files(root)}
    if not data:
        _fail(path, "", "an empty object: no run is described")
    for name, info in data.items():
        if not _NAME.fullmatch(name):
            _fail(path, name, "not a planner name (letters, digits, _ . -)")
        if not isinstance(info, dict):
            _fail(
                path,
                name,
                f"must be a run summary (an object), got {_json_type(info)}; {path.name} is "
                "not the summary of a plan, compare or swarm run",
            )
    extra = sorted(files - set(data))
    if extra:
        _fail(root / f"trajectory-{extra[0]}.csv", "", f"{path} has no entry {extra[0]!r}")
    trajectories = tuple(_read_plan(root, path, info, name) for name, info in data.items())
    return ResultDir(root, "compare", data, trajectories)


def _compare_files(root: Path) -> list[Path]:
    return sorted(root.glob("trajectory-*.csv"))


def _read_fleet(root: Path, path: Path, data: dict[str, Any]) -> ResultDir:
    raw = data["statuses"]
    if not isinstance(raw, list) or not raw:
        _fail(path, "statuses", f"must be a non-empty list of statuses, got {_json_type(raw)}")
    statuses = tuple(_status(path, s, f"statuses[{k}]") for k, s in enumerate(raw))
    n = _integer(path, data.get("uavs"), "uavs", 1)
    if n != len(statuses):
        _fail(path, "uavs", f"{n} UAVs, but statuses lists {len(statuses)}")
    steps = _integer(path, data.get("steps"), "steps", 1)
    moving = _integer(path, data.get("moving_obstacles"), "moving_obstacles", 0)
    _scenario_fields(path, data, "")
    params = _object(path, data, "parameters", "")
    _object(path, data, "metrics", "")
    rrt = data.get("rrt")
    if rrt is not None and not isinstance(rrt, list):
        _fail(path, "rrt", f"must be a list (one entry per UAV) or null, got {_json_type(rrt)}")
    csv_path = root / "trajectory.csv"
    limit = steps * n
    why = f"steps x uavs = {steps} x {n} in {SUMMARY}"
    buf: array[float] = array("d")
    now = -math.inf
    for k, (line, v) in enumerate(_rows(csv_path, FLEET_HEADER, limit, why)):
        j = k % n
        _index(path=csv_path, line=line, column="uav", value=v[1], want=j, n=n, field="uavs")
        if j == 0:
            if not v[0] > now:
                _fail(csv_path, f"line {line}, column t", _not_after(v[0], now))
            now = v[0]
        elif v[0] != now:
            _fail(
                csv_path,
                f"line {line}, column t",
                f"time {v[0]!r} s, but uav 0 of this sample is at {now!r} s (rows are "
                "time-major: every UAV at each time)",
            )
        buf.extend(v)
    _complete(csv_path, len(buf) // 8, limit, why)
    table = np.frombuffer(buf, dtype=np.float64).reshape(steps, n, 8)
    traj = Trajectory(
        "",
        csv_path,
        data,
        statuses,
        _positive(path, params, "goal_tolerance", ""),
        _positive(path, params, "speed", ""),
        table[:, 0, 0].copy(),
        table[:, :, 2:5].copy(),
        table[:, :, 5:8].copy(),
    )
    return ResultDir(root, "fleet", data, (traj,), moving)


# --------------------------------------------------------------------------- the scenario


def check_scenario(result: ResultDir, scenario: Scenario) -> None:
    """Check that ``result`` is a run of ``scenario``: as many UAVs, every trajectory
    starting at its UAV's start, and every UAV that the summary says reached its goal
    ending within the planner's ``goal_tolerance`` of it (from the summary's
    ``parameters``, else the scenario's planner settings, else the default).

    Raises :class:`ResultDirError` naming the trajectory file.
    """
    from apfplan.core.params import DEFAULTS

    fleet = scenario.fleet
    what = f"scenario {scenario.name!r} ({scenario.source})"
    scale = 1e-6 * max(1.0, scenario.bounds.extent)
    for traj in result.trajectories:
        if traj.uavs != len(fleet):
            _fail(
                result.summary_path,
                "uavs" if result.kind == "fleet" else "",
                f"the run has {traj.uavs} UAV(s), but {what} has {len(fleet)}; pass the run's "
                "scenario",
            )
        for j, uav in enumerate(fleet):
            who = f"uav {j}: " if result.kind == "fleet" else ""
            first = traj.positions[0, j]
            if not np.allclose(first, uav.start, rtol=0.0, atol=scale):
                _fail(
                    traj.path,
                    "",
                    f"{who}the trajectory does not start at the start {list(uav.start)} of "
                    f"{what} but at {first.tolist()}; pass the run's scenario",
                )
        tol = traj.goal_tolerance
        if tol is None:
            tol = float(scenario.planner.get("goal_tolerance", DEFAULTS["goal_tolerance"]))
        for j, (uav, status) in enumerate(zip(fleet, traj.statuses, strict=True)):
            if status != Status.REACHED.value:
                continue
            end = traj.positions[-1, j]
            gap = float(np.linalg.norm(end - np.asarray(uav.goal)))
            if gap > tol * (1.0 + 1e-9) + scale:
                who = f"uav {j}: " if result.kind == "fleet" else ""
                _fail(
                    traj.path,
                    f"line {len(traj.times) * traj.uavs - traj.uavs + j + 2}",
                    f"{who}the trajectory ends at {end.tolist()}, {gap:.3f} m from the goal "
                    f"{list(uav.goal)} of {what}, but {SUMMARY} says reached (within "
                    f"goal_tolerance {tol:g} m): the file is cut short or not of this run",
                )


# --------------------------------------------------------------------------- JSON fields


class _Constant(ValueError):
    pass


def _no_constant(name: str) -> float:
    raise _Constant(name)


def _read_json(path: Path) -> Any:
    """The JSON value of ``path`` (at most :data:`MAX_SUMMARY_BYTES`)."""
    try:
        if not path.is_file():
            _fail(path, "", "not a file")
        size = path.stat().st_size
        if size > MAX_SUMMARY_BYTES:
            _fail(path, "", f"{size} bytes, more than the {MAX_SUMMARY_BYTES} a summary may have")
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        _fail(path, "", f"not UTF-8 text (byte {exc.start}): not a summary written by apfplan")
    except OSError as exc:
        _fail(path, "", f"cannot read: {exc.strerror or exc}")
    try:
        return json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        _fail(
            path,
            f"line {exc.lineno}, column {exc.colno}",
            f"not valid JSON ({exc.msg}): the file is cut short or damaged",
        )
    except _Constant as exc:
        _fail(path, "", f"{exc} is not a JSON number (apfplan writes null)")
    except RecursionError:
        _fail(path, "", "nested too deeply to be a summary")


def _json_type(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({json.dumps(value)})"
    if isinstance(value, int | float):
        return f"a number ({value!r})"
    if isinstance(value, str):
        return f"a string ({value[:40]!r})"
    return "a list" if isinstance(value, list) else "an object"


def _status(path: Path, value: object, where: str) -> str:
    if not isinstance(value, str):
        _fail(path, where, f"must be a status string, got {_json_type(value)}")
    if value not in STATUSES:
        _fail(path, where, f"unknown status {value[:40]!r}; expected one of {', '.join(STATUSES)}")
    return value


def _integer(path: Path, value: object, where: str, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(path, where, f"must be an integer >= {lo}, got {_json_type(value)}")
    if value < lo:
        _fail(path, where, f"must be an integer >= {lo}, got {value}")
    return value


def _object(path: Path, info: Mapping[str, Any], key: str, at: str) -> dict[str, Any]:
    value = info.get(key)
    if not isinstance(value, dict):
        _fail(path, f"{at}{key}", f"must be an object, got {_json_type(value)}")
    return value


def _scenario_fields(path: Path, info: Mapping[str, Any], at: str) -> None:
    name = info.get("scenario")
    if not isinstance(name, str) or not name:
        _fail(path, f"{at}scenario", f"must be the scenario's name, got {_json_type(name)}")
    source = info.get("scenario_source")
    if source is not None and not isinstance(source, str):
        _fail(path, f"{at}scenario_source", f"must be a string, got {_json_type(source)}")
    planner = info.get("planner")
    if planner is not None and not isinstance(planner, str):
        _fail(path, f"{at}planner", f"must be a string, got {_json_type(planner)}")


def _positive(path: Path, params: Mapping[str, Any], key: str, at: str) -> float | None:
    """``params[key]`` as a finite number > 0, None when absent or null."""
    value = params.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        _fail(path, f"{at}parameters.{key}", f"must be a number > 0, got {_json_type(value)}")
    if not math.isfinite(value):
        _fail(path, f"{at}parameters.{key}", f"must be finite, got {value!r}")
    return float(value)


# --------------------------------------------------------------------------- CSV rows


def _lines(fh: Any, path: Path) -> Iterator[str]:
    """The lines of ``fh``, each at most :data:`MAX_LINE` characters."""
    number = 0
    while True:
        line = fh.readline(MAX_LINE + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE:
            _fail(path, f"line {number}", f"longer than {MAX_LINE} characters: not a result row")
        yield line


def _rows(
    path: Path, header: Sequence[str], limit: int, why: str
) -> Iterator[tuple[int, list[float]]]:
    """``(line number, values)`` of every row of the CSV file ``path``: the header must
    be ``header``, every row as wide, every cell a finite number, at most ``limit``
    rows (``why`` says where the limit comes from). Blank lines only at the end."""
    width = len(header)
    try:
        fh = path.open(encoding="utf-8", newline="")
    except FileNotFoundError:
        _fail(path, "", f"no such file, but {SUMMARY} describes a run that writes it")
    except OSError as exc:
        _fail(path, "", f"cannot read: {exc.strerror or exc}")
    with fh:
        reader = csv.reader(_lines(fh, path), strict=True)
        try:
            first = next(reader, None)
            if first is None:
                _fail(path, "", f"empty file; expected the header line {','.join(header)}")
            if [c.strip() for c in first] != list(header):
                _fail(
                    path,
                    "line 1",
                    f"header {','.join(first)[:80]!r}, expected {','.join(header)}",
                )
            count = 0
            blank = 0
            for row in reader:
                line = reader.line_num
                if not any(c.strip() for c in row):
                    blank = blank or line
                    continue
                if blank:
                    _fail(path, f"line {blank}", "empty line between rows")
                count += 1
                if count > limit:
                    _fail(path, f"line {line}", f"more rows than the {limit} of {why}")
                if len(row) != width:
                    _fail(
                        path,
                        f"line {line}",
                        f"{len(row)} cells, expected {width} ({','.join(header)})",
                    )
                values: list[float] = []
                for name, cell in zip(header, row, strict=True):
                    try:
                        x = float(cell)
                    except ValueError:
                        _fail(path, f"line {line}, column {name}", f"{cell[:40]!r} is not a number")
                    if not math.isfinite(x):
                        _fail(path, f"line {line}, column {name}", f"{cell!r} is not finite")
                    values.append(x)
                yield line, values
        except UnicodeDecodeError:
            _fail(path, "", "not UTF-8 text: not a CSV file written by apfplan")
        except csv.Error as exc:
            _fail(path, f"line {reader.line_num}", f"not a CSV row: {exc}")
        except OSError as exc:
            _fail(path, "", f"cannot read: {exc.strerror or exc}")


def _complete(path: Path, count: int, expected: int, why: str) -> None:
    if count == 0 and expected > 0:
        _fail(path, "", f"no samples (header only), but {why} gives {expected}")
    if count < expected:
        _fail(
            path,
            "",
            f"{count} rows, but {why} gives {expected}: the file is cut short",
        )


def _index(
    path: Path, line: int, column: str, value: float, want: int | None, n: int, field: str
) -> None:
    """``value`` must be an index in [0, n) (``n`` from the summary's ``field``), and
    ``want`` when given (rows are time-major)."""
    if not (value.is_integer() and 0 <= value < n):
        _fail(
            path,
            f"line {line}, column {column}",
            f"{value:g} is not an index in [0, {n}) ({SUMMARY} {field} is {n})",
        )
    if want is not None and int(value) != want:
        _fail(
            path,
            f"line {line}, column {column}",
            f"{column} {int(value)} where {column} {want} was expected (rows are time-major: "
            f"{column}s 0 to {n - 1} at each time)",
        )


def _not_after(t: float, previous: float) -> str:
    return f"time {t!r} s is not after the previous sample's {previous!r} s"
