"""Wall time of a whole ``plan()`` call against the planning time it reports.

Usage: ``python benchmarks/plan_wall.py [--runs N] [--sets paper,urban,...]``

A ``plan()`` call also certifies a reached path (exact check with the clearance) and
computes its metrics (least distance to the obstacles, turns, curvature); neither is in
its planning clock. Per set: the first two scenarios of ``SETS[name](0)``, seeds 0-2,
each planned ``--runs`` times warm (numba compiled, each world prepared). Prints a
Markdown table of the median wall time of the call and the median planning time (ms).
Only public functions, so the script runs unchanged on older commits.
"""

from __future__ import annotations

import argparse
import statistics
import time

from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import plan, prepare
from apfplan.scenario.sets import SETS

DEFAULT_SETS = "paper,forest-150,urban,voxel,forest-1000,city"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs per scenario and seed")
    ap.add_argument("--sets", default=DEFAULT_SETS, help="comma-separated set names")
    args = ap.parse_args()
    warm_up()
    print("| set | runs | median plan() wall time (ms) | median planning time (ms) |")
    print("|---|---|---|---|")
    for name in args.sets.split(","):
        walls, clocks = [], []
        for sc in SETS[name](0)[:2]:
            prepare(sc.world)
            plan(sc, "improved", seed=0)  # warms this world's caches
            for _ in range(args.runs):
                for seed in range(3):
                    t0 = time.perf_counter()
                    r = plan(sc, "improved", seed=seed)
                    walls.append(time.perf_counter() - t0)
                    clocks.append(r.metrics.planning_time)
        print(
            f"| {name} | {len(walls)} | {1e3 * statistics.median(walls):.2f} "
            f"| {1e3 * statistics.median(clocks):.2f} |"
        )


if __name__ == "__main__":
    main()
