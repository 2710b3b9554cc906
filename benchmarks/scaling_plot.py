"""Planning cost against obstacle count, from an ``apfplan bench`` CSV (issue 4).

Usage::

    apfplan bench --set city-scaling --planners improved,rrt,ompl-rrtconnect \\
        --seeds 5 --reference best --out out/bench/scaling
    python benchmarks/scaling_plot.py out/bench/scaling/runs.csv

Writes ``scaling.png`` next to the CSV (median planning time against the number of
obstacles, log-log, with a line proportional to the count for comparison) and prints a
Markdown table with the fitted exponent ``b`` of ``time ~ N^b`` per planner.
"""

from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path

import numpy as np

from apfplan.bench.report import group, read_csv


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("csv", type=Path, help="runs.csv written by apfplan bench")
    args = ap.parse_args()
    rows = read_csv(args.csv)
    counts = sorted({int(r["n_obstacles"]) for r in rows})
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    lines = [
        "| planner | " + " | ".join(f"N = {n}" for n in counts) + " | exponent b | success |",
        "|---|" + "---:|" * (len(counts) + 2),
    ]
    for (planner,), runs in group(rows, "planner").items():
        medians = []
        for n in counts:
            times = [r["planning_time_s"] for r in runs if r["n_obstacles"] == n]
            medians.append(1e3 * statistics.median(times) if times else math.nan)
        slope = float(np.polyfit(np.log(counts), np.log(medians), 1)[0])
        success = sum(r["certified"] for r in runs) / len(runs)
        ax.loglog(counts, medians, "o-", label=f"{planner} (b = {slope:.2f})")
        cells = " | ".join(f"{m:.2f} ms" for m in medians)
        lines.append(f"| {planner} | {cells} | {slope:.2f} | {100 * success:.0f} % |")
    first = [r["planning_time_s"] for r in rows if r["n_obstacles"] == counts[0]]
    base = 1e3 * statistics.median(first)
    ax.loglog(counts, [base * n / counts[0] for n in counts], "k:", label="proportional to N")
    ax.set_xlabel("buildings N")
    ax.set_ylabel("median planning time (ms)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = args.csv.with_name("scaling.png")
    fig.savefig(out, dpi=100)
    print("\n".join(lines))
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
