"""The improved planner against OMPL RRTConnect, one line per set, from a bench CSV.

Usage::

    apfplan bench --set paper,forest,urban,trap,voxel,bug-trap,floors,window,\\
        forest-500,forest-1000,city --planners traditional,improved,rrt,ompl-rrtconnect \\
        --seeds 5 --workers 2 --reference-time 3 --out out/bench/sets
    python benchmarks/ompl_table.py out/bench/sets/runs.csv

Prints the Markdown table of ``docs/performance.md`` (issue 4): success, median times,
the median paired time ratio, median length ratios and flyable shares.
"""

from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path

from apfplan.bench.report import read_csv, summary_rows, time_ratios


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:.0f} %"


def _num(x: float, digits: int) -> str:
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("csv", type=Path, help="runs.csv written by apfplan bench")
    args = ap.parse_args()
    rows = read_csv(args.csv)
    summary = {(s["set"], s["planner"]): s for s in summary_rows(rows)}
    ratios = time_ratios(rows, "improved", "ompl-rrtconnect")
    print(
        "| set | improved success | traditional success | improved time (ms) "
        "| RRTConnect time (ms) | time ratio | improved length ratio "
        "| RRTConnect length ratio | improved flyable | RRTConnect flyable "
        "| apfplan `rrt` time (ms) |"
    )
    print("|---|" + "---:|" * 10)
    nan = {"certified": math.nan, "time_ms": math.nan, "length_ratio": math.nan}
    for set_name in dict.fromkeys(r["set"] for r in rows):
        imp = summary.get((set_name, "improved"), nan | {"flyable": math.nan})
        trad = summary.get((set_name, "traditional"), nan)
        ompl = summary.get((set_name, "ompl-rrtconnect"), nan | {"flyable": math.nan})
        rrt = summary.get((set_name, "rrt"), nan)
        print(
            f"| {set_name} | {_pct(imp['certified'])} | {_pct(trad['certified'])} "
            f"| {_num(imp['time_ms'], 2)} | {_num(ompl['time_ms'], 2)} "
            f"| {_num(ratios.get(set_name, math.nan), 2)} | {_num(imp['length_ratio'], 3)} "
            f"| {_num(ompl['length_ratio'], 3)} | {_pct(imp['flyable'])} "
            f"| {_pct(ompl['flyable'])} | {_num(rrt['time_ms'], 2)} |"
        )
    post = [r["post_time_s"] for r in rows if r["planner"] == "ompl-rrtconnect"]
    if post:
        print(f"\nOMPL simplification, median: {1e3 * statistics.median(post):.1f} ms")


if __name__ == "__main__":
    main()
