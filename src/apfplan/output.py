"""Result files: trajectory CSV and result JSON (the outer layer; no planning here)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from apfplan import __version__, backend
from apfplan.result import PlanResult
from apfplan.rrt import path_length

TRAJECTORY_HEADER = ("t", "x", "y", "z", "vx", "vy", "vz")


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
            "seed": result.seed,
            "metrics": result.metrics.to_dict(),
            "parameters": result.params.to_dict(),
            "rrt": None
            if rrt is None
            else {
                "success": rrt.success,
                "iterations": rrt.iterations,
                "nodes": len(rrt.nodes),
                "raw_path_length": path_length(rrt.raw_path),
                "path_length": path_length(rrt.path),
                "waypoints": len(rrt.waypoints),
            },
            "notes": list(result.notes),
            "version": __version__,
            "backend": backend.NAME,
        }
    )
    return summary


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
