"""Result files: trajectory CSVs and result JSON (the outer layer; no planning here).

Single runs (:class:`~apfplan.core.result.PlanResult`): :func:`result_summary`,
:func:`write_trajectory_csv`. Fleet runs (:class:`~apfplan.fleet.swarm.FleetResult`):
:func:`fleet_summary`, :func:`write_fleet_csv`, :func:`write_obstacles_csv`. Floats in
CSV files are written with ``repr`` (they read back exactly); JSON never holds NaN or
infinity tokens (they become ``null``).
"""

from __future__ import annotations

import csv
import json
import math
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from apfplan._version import __version__
from apfplan.core.errors import InputError
from apfplan.core.geometry import FloatArray
from apfplan.core.result import PlanResult
from apfplan.planning.rrt import path_length

if TYPE_CHECKING:
    from apfplan.core.result import RRTResult
    from apfplan.fleet.swarm import FleetResult

#: the engine behind every run, the ``backend`` of result files and benchmark rows: one
#: compiled engine since the numpy twins left the package (the key stays, so files
#: written before and after read alike)
ENGINE = "numba"

TRAJECTORY_HEADER = ("t", "x", "y", "z", "vx", "vy", "vz")
#: columns of a fleet's ``trajectory.csv`` (one row per time sample per UAV)
FLEET_HEADER = ("t", "uav", "x", "y", "z", "vx", "vy", "vz")
#: columns of a fleet's ``obstacles.csv`` (one row per time sample per moving obstacle)
OBSTACLES_HEADER = ("t", "obstacle", "x", "y", "z", "radius")


def _clean(value: Any) -> Any:
    """JSON-safe copy: non-finite floats become None, numpy scalars become Python."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def result_summary(result: PlanResult) -> dict[str, Any]:
    """Plain-data summary of a run (what ``result.json`` holds)."""
    rrt = result.rrt
    summary: dict[str, Any] = _clean(
        {
            "status": result.status.value,
            "planner": result.planner,
            "scenario": result.scenario,
            "scenario_source": result.scenario_source,
            "seed": result.seed,
            "metrics": result.metrics.to_dict(),
            "parameters": result.params.to_dict(),
            "rrt": None if rrt is None else _rrt_summary(rrt),
            "notes": list(result.notes),
            "version": __version__,
            "backend": ENGINE,
        }
    )
    return summary


def _rrt_summary(rrt: RRTResult) -> dict[str, Any]:
    return {
        "success": rrt.success,
        "source": rrt.source,
        "iterations": rrt.iterations,
        "nodes": len(rrt.nodes),
        "raw_path_length": path_length(rrt.raw_path),
        "path_length": path_length(rrt.path),
        "waypoints": len(rrt.waypoints),
    }


def fleet_summary(result: FleetResult) -> dict[str, Any]:
    """Plain-data summary of a fleet run (what the ``swarm`` command's ``result.json`` holds).

    Keys: ``scenario``, ``seed``, ``uavs`` (N), ``moving_obstacles`` (M), ``steps`` (time
    samples T), ``duration`` (simulated time, s), ``statuses`` (per UAV), ``metrics``,
    ``separation`` (resolved interval parameters), ``parameters`` (resolved planner
    parameters), ``rrt`` (per UAV pre-plan figures), ``notes``, ``version``, ``backend``.
    Infinities (e.g. the minimum separation of a fleet of one) become ``None``.
    """
    summary: dict[str, Any] = _clean(
        {
            "scenario": result.scenario,
            "scenario_source": result.scenario_source,
            "seed": result.seed,
            "uavs": len(result.statuses),
            "moving_obstacles": int(result.obstacle_positions.shape[1]),
            "steps": len(result.times),
            "duration": float(result.times[-1]) if len(result.times) else 0.0,
            "statuses": [s.value for s in result.statuses],
            "metrics": result.metrics.to_dict(),
            "separation": result.separation.to_dict(),
            "parameters": result.params.to_dict(),
            "rrt": [_rrt_summary(r) for r in result.rrt],
            "notes": list(result.notes),
            "version": __version__,
            "backend": ENGINE,
        }
    )
    return summary


def _fleet_rows(
    times: FloatArray, values: FloatArray, extra: FloatArray | None
) -> Iterator[list[str]]:
    """Rows ``t, index, *values[k, j], *extra[j]`` for every sample ``k`` and item ``j``."""
    for k in range(values.shape[0]):
        t = repr(float(times[k]))
        for j, row in enumerate(values[k].tolist()):
            cells = [t, str(j), *(repr(float(x)) for x in row)]
            if extra is not None:
                cells.append(repr(float(extra[j])))
            yield cells


def write_fleet_csv(result: FleetResult, path: str | Path) -> Path:
    """Write ``t,uav,x,y,z,vx,vy,vz`` rows (s, UAV index, m, m/s) to ``path``.

    One row per time sample per UAV (T x N rows), time-major: all UAVs at ``t[0]``, then
    all at ``t[1]``, ...
    """
    out = Path(path)
    values = np.concatenate([result.positions, result.velocities], axis=2)
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(FLEET_HEADER)
        writer.writerows(_fleet_rows(result.times, values, None))
    return out


def write_obstacles_csv(result: FleetResult, path: str | Path) -> Path:
    """Write ``t,obstacle,x,y,z,radius`` rows (s, obstacle index, m, m) to ``path``.

    The moving obstacles' centres over time (T x M rows, time-major); ``radius`` is the
    obstacle's bounding radius (``result.obstacle_radius``). Header only when there are
    no moving obstacles.
    """
    out = Path(path)
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(OBSTACLES_HEADER)
        writer.writerows(
            _fleet_rows(result.times, result.obstacle_positions, result.obstacle_radius)
        )
    return out


def write_trajectory_csv(result: PlanResult, path: str | Path) -> Path:
    """Write ``t,x,y,z,vx,vy,vz`` rows (s, m, m/s) to ``path``."""
    out = Path(path)
    rows = np.column_stack([result.times, result.positions, result.velocities])
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRAJECTORY_HEADER)
        writer.writerows([[repr(float(x)) for x in row] for row in rows])
    return out


def write_json(data: Any, path: str | Path) -> Path:
    """Write ``data`` as indented JSON (never NaN tokens)."""
    out = Path(path)
    out.write_text(json.dumps(_clean(data), indent=2, allow_nan=False) + "\n")
    return out


def write_points_csv(points: np.ndarray, path: str | Path, uav: np.ndarray | None = None) -> Path:
    """Write points (N, 3), m, as ``x,y,z`` rows (``uav,x,y,z`` when ``uav`` (N,) is given)."""
    out = Path(path)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(("x", "y", "z") if uav is None else ("uav", "x", "y", "z"))
        for k, row in enumerate(pts):
            cells = [repr(float(x)) for x in row]
            writer.writerow(cells if uav is None else [int(uav[k]), *cells])
    return out


def write_preplan_csvs(result: PlanResult, folder: str | Path, suffix: str = "") -> None:
    """``rrt_path{suffix}.csv`` and ``waypoints{suffix}.csv`` of a run with a pre-plan."""
    if result.rrt is None:
        return
    write_points_csv(result.rrt.path, Path(folder) / f"rrt_path{suffix}.csv")
    write_points_csv(result.rrt.waypoints, Path(folder) / f"waypoints{suffix}.csv")


def write_fleet_preplan_csvs(result: FleetResult, folder: str | Path) -> None:
    """Every UAV's shortcut RRT path and waypoints as ``uav,x,y,z`` rows."""
    for name, pick in (("rrt_path", "path"), ("waypoints", "waypoints")):
        parts = [getattr(r, pick).reshape(-1, 3) for r in result.rrt]
        ids = np.concatenate([np.full(len(p), i, dtype=int) for i, p in enumerate(parts)])
        write_points_csv(np.concatenate(parts), Path(folder) / f"{name}.csv", ids)


def prepare_out(path: Path, flag: str = "--out", subfolders: tuple[str, ...] = ()) -> None:
    """Create the output folder ``path`` (and its ``subfolders``) and check that it takes
    files, before any work; :class:`~apfplan.core.errors.InputError` naming ``flag`` and the
    path otherwise."""
    if path.exists() and not path.is_dir():
        raise InputError(f"{flag} {path}: exists and is not a folder (it is a file)")
    try:
        for folder in (path, *(path / sub for sub in subfolders)):
            folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(
            f"{flag} {path}: cannot create the folder or write in it ({reason})"
        ) from None
