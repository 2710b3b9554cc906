"""Planning speed, success and path length of the three planners (issue 2 benchmark).

Usage: ``python benchmarks/plan_speed.py [--repeats N] [--out DIR]``

* ``paper``: each planner, >= 20 warm runs (seeds 0..N-1).
* random 20 m forests of 20/60/150 spheres, 10 seeds each (``apfplan.scenario.generators.forest``),
  each planned twice (20 warm runs per planner and size).

Writes a tidy CSV (one row per run, with machine info) and prints a Markdown table of
medians, and the median compiled roll-out time on paper. Ratios are against the
traditional planner measured in the same run, since these machines are shared and
noisy. Targets (issue 2): improved on paper <= 20 ms median,
forest-150 <= 100 ms median, improved success 100 % on the forests.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import time
from pathlib import Path

from apfplan import PLANNERS, __version__, plan
from apfplan.fleet.warmup import warm_up
from apfplan.io.output import ENGINE
from apfplan.planning.planners import rollout
from apfplan.scenario.generators import forest
from apfplan.scenario.schema import load_scenario

TARGET_MS = {"paper": 20.0, "forest-150": 100.0}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    return f"{cpu}, {os.cpu_count()} cpu, python {platform.python_version()}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="runs on paper per planner")
    ap.add_argument("--out", type=Path, default=Path("out/bench"))
    args = ap.parse_args()
    warm_up()
    sets = {"paper": [(load_scenario("paper"), s) for s in range(args.repeats)]}
    for n in (20, 60, 150):
        sets[f"forest-{n}"] = [(forest(n, s), r) for s in range(10) for r in range(2)]
    rows = []
    for set_name, runs in sets.items():
        for planner in PLANNERS:
            for sc, seed in runs:
                r = plan(sc, planner, seed=seed)
                rows.append(
                    {
                        "set": set_name,
                        "scenario": sc.name,
                        "planner": planner,
                        "seed": seed,
                        "status": r.status.value,
                        "time_ms": 1e3 * r.metrics.planning_time,
                        "length_m": r.metrics.length,
                        "turns": r.metrics.turns,
                        "backend": ENGINE,
                        "version": __version__,
                        "machine": machine(),
                    }
                )
    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / "plan_speed.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    print(f"apfplan {__version__}, {machine()}")
    print(
        "| set | planner | runs | success | median time (ms) | vs traditional | median length (m) |"
    )
    print("|---|---|---|---|---|---|---|")
    verdicts = []
    for set_name in sets:
        base = statistics.median(
            x["time_ms"] for x in rows if x["set"] == set_name and x["planner"] == "traditional"
        )
        for planner in PLANNERS:
            sel = [x for x in rows if x["set"] == set_name and x["planner"] == planner]
            ok = [x for x in sel if x["status"] == "reached"]
            t = statistics.median(x["time_ms"] for x in sel)
            length = statistics.median(x["length_m"] for x in ok) if ok else float("nan")
            rate = 100.0 * len(ok) / len(sel)
            print(
                f"| {set_name} | {planner} | {len(sel)} | {rate:.0f} % | {t:.2f} | "
                f"{t / base:.2f} | {length:.2f} |"
            )
            if planner == "improved":
                if set_name in TARGET_MS:
                    verdicts.append(
                        (
                            f"{set_name} improved <= {TARGET_MS[set_name]} ms",
                            t <= TARGET_MS[set_name],
                            f"{t:.2f} ms",
                        )
                    )
                if set_name.startswith("forest"):
                    verdicts.append(
                        (f"{set_name} improved success 100 %", rate == 100.0, f"{rate:.0f} %")
                    )

    # the compiled roll-out alone on paper
    sc = load_scenario("paper")
    ref = plan(sc, "improved", seed=0)
    roll_args = (
        sc.world,
        sc.start_array,
        sc.goal_array,
        ref.waypoints,
        ref.params,
        PLANNERS["improved"],
    )
    ts = []
    for _ in range(7):
        t0 = time.perf_counter()
        rollout(*roll_args)
        ts.append(time.perf_counter() - t0)
    print(f"\nroll-out on paper (improved): {1e3 * statistics.median(ts):.3f} ms")
    print("\ntargets:")
    for what, ok, value in verdicts:
        print(f"  [{'PASS' if ok else 'FAIL'}] {what}: {value}")
    print(f"\nrows written to {args.out / 'plan_speed.csv'}")


if __name__ == "__main__":
    main()
