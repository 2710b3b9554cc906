"""Benchmark outputs: the tidy CSV, a Markdown summary and box plots.

One CSV row per run (:data:`apfplan.bench.tasks.COLUMNS`); the summary and the plots
are computed from those rows only, so they can be rebuilt from a CSV later.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from apfplan.bench.tasks import COLUMNS

Row = dict[str, Any]


def write_csv(rows: Sequence[Row], path: Path) -> None:
    """Write ``rows`` with the :data:`COLUMNS` header; NaN cells are left empty."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(COLUMNS))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(row.get(k)) for k in COLUMNS})


def read_csv(path: Path) -> list[Row]:
    """Rows of a benchmark CSV with numbers and booleans parsed back (empty -> NaN)."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: _parse(k, v) for k, v in row.items()} for row in csv.DictReader(f)]


_BOOL = {"success", "certified", "flyable"}
_INT = {"seed_index", "seed", "turns", "n_obstacles", "cores"}
_FLOAT = {
    "planning_time_s",
    "post_time_s",
    "length_m",
    "reference_m",
    "length_ratio",
    "min_clearance_m",
    "max_curvature_per_m",
    "turn_limit_per_m",
}


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def _parse(key: str, text: str) -> Any:
    if key in _BOOL:
        return text == "True"
    if key in _INT:
        return int(text)
    if key in _FLOAT:
        return float(text) if text else math.nan
    return text


def _median(values: Iterable[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def group(rows: Sequence[Row], *keys: str) -> dict[tuple[Any, ...], list[Row]]:
    """Rows grouped by the values of ``keys``, groups in first-seen order."""
    out: dict[tuple[Any, ...], list[Row]] = {}
    for row in rows:
        out.setdefault(tuple(row[k] for k in keys), []).append(row)
    return out


def summary_rows(rows: Sequence[Row]) -> list[Row]:
    """One line per (set, planner): runs, rates and medians.

    Medians of length ratio and curvature are over certified runs; time over all runs.
    """
    out = []
    for (set_name, planner), runs in group(rows, "set", "planner").items():
        ok = [r for r in runs if r["certified"]]
        out.append(
            {
                "set": set_name,
                "planner": planner,
                "runs": len(runs),
                "success": sum(r["success"] for r in runs) / len(runs),
                "certified": len(ok) / len(runs),
                "time_ms": 1e3 * _median(r["planning_time_s"] for r in runs),
                "length_ratio": _median(r["length_ratio"] for r in ok),
                "curvature_over_limit": _median(
                    r["max_curvature_per_m"] / r["turn_limit_per_m"] for r in ok
                ),
                "flyable": (sum(r["flyable"] for r in ok) / len(ok)) if ok else math.nan,
            }
        )
    return out


def time_ratios(rows: Sequence[Row], planner: str, baseline: str) -> dict[str, float]:
    """Per set, the median over paired runs (same scenario and seed index) of
    ``planner``'s planning time over ``baseline``'s. Sets lacking either are left out."""
    out: dict[str, float] = {}
    for (set_name,), runs in group(rows, "set").items():
        by_run = group(runs, "scenario", "seed_index")
        ratios = []
        for pair in by_run.values():
            a = [r["planning_time_s"] for r in pair if r["planner"] == planner]
            b = [r["planning_time_s"] for r in pair if r["planner"] == baseline]
            if a and b and b[0] > 0:
                ratios.append(a[0] / b[0])
        if ratios:
            out[set_name] = statistics.median(ratios)
    return out


def summary_markdown(
    rows: Sequence[Row],
    command: str = "",
    baseline: str = "ompl-rrtconnect",
    contender: str = "improved",
    notes: Sequence[str] = (),
) -> str:
    """The Markdown summary: a table per (set, planner) and the head-to-head time ratio."""
    lines = ["# Benchmark summary", ""]
    if command:
        lines += ["Command:", "", f"    {command}", ""]
    if rows:
        m = rows[0]
        lines += [
            f"Machine: {m['host']}, {m['cpu']}, {m['cores']} cores; Python {m['python']}, "
            f"numpy {m['numpy']}, apfplan {m['apfplan']} ({m['backend']}), "
            f"OMPL {m['ompl'] or 'not installed'}.",
            "",
        ]
    sources = sorted({str(r["reference_source"]) for r in rows if r["reference_source"]})
    lines += [
        "Times are medians over all runs (planning only: OMPL's simplification is not "
        "counted). Length ratio (path length over the scenario's reference: "
        f"{', '.join(sources) or 'none'}) and curvature over the vehicle's turn limit are "
        "medians over certified runs (exact segment check with the clearance).",
        "",
        "| set | planner | runs | success | certified | time (ms) | length ratio "
        "| max curvature / limit | flyable |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in summary_rows(rows):
        lines.append(
            f"| {s['set']} | {s['planner']} | {s['runs']} | {_pct(s['success'])} "
            f"| {_pct(s['certified'])} | {_num(s['time_ms'], 2)} | {_num(s['length_ratio'], 3)} "
            f"| {_num(s['curvature_over_limit'], 2)} | {_pct(s['flyable'])} |"
        )
    ratios = time_ratios(rows, contender, baseline)
    if ratios:
        lines += [
            "",
            f"Planning time of {contender} over {baseline}, median of paired runs "
            "(same scenario and seed):",
            "",
            "| set | time ratio |",
            "|---|---:|",
        ]
        lines += [f"| {k} | {v:.3f} |" for k, v in ratios.items()]
    if notes:
        lines += ["", *[f"- {n}" for n in notes]]
    return "\n".join(lines) + "\n"


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:.0f} %"


def _num(x: float, digits: int) -> str:
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def box_plots(rows: Sequence[Row], out_dir: Path) -> list[Path]:
    """``time.png`` and ``length_ratio.png``: one panel per set, one box per planner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    sets = list(group(rows, "set"))
    for column, label, name, log in (
        ("planning_time_s", "planning time (ms)", "time.png", True),
        ("length_ratio", "length / reference", "length_ratio.png", False),
    ):
        ncols = min(4, len(sets))
        nrows = math.ceil(len(sets) / ncols)
        fig, axes = plt.subplots(
            nrows, ncols, figsize=(max(4.0, 3.4 * ncols), 3.6 * nrows), squeeze=False
        )
        for ax in axes.flat[len(sets) :]:
            ax.set_visible(False)
        for ax, (set_name,) in zip(axes.flat, sets, strict=False):
            runs = [r for r in rows if r["set"] == set_name]
            planners = list(group(runs, "planner"))
            data = []
            for (planner,) in planners:
                values = [
                    float(r[column]) * (1e3 if column == "planning_time_s" else 1.0)
                    for r in runs
                    if r["planner"] == planner and math.isfinite(float(r[column]))
                ]
                data.append(values or [math.nan])
            ax.boxplot(data, showfliers=True)
            ax.set_xticks(range(1, len(planners) + 1), [p for (p,) in planners], rotation=45)
            ax.set_title(set_name)
            if log:
                ax.set_yscale("log")
            ax.grid(alpha=0.3)
        for row in axes:
            row[0].set_ylabel(label)
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
