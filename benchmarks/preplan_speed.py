"""Wall time of the RRT pre-plan (``apfplan.planning.planners.preplan``) per scenario set.

Usage: ``python benchmarks/preplan_speed.py [--runs N] [--sets paper,urban,...]``

Per set: every scenario of ``SETS[name](0)`` with run seeds 0-4, each pre-planned
``--runs`` times warm (numba compiled and each world's packing cached), with the
improved planner's resolved parameters; the run's generator is made outside the timed
call, as ``plan`` passes it in. Prints a Markdown table of the median and 90th
percentile wall time (ms), the pre-plans' success, and the median time of the one-off
map preprocessing ``apfplan.planning.planners.prepare`` on a fresh copy of each world (ms; not
part of a planning time).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from apfplan.core.world import World
from apfplan.fleet.swarm import FLEET
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import prepare, preplan
from apfplan.scenario.sets import SETS

DEFAULT_SETS = "paper,forest-20,urban,trap,voxel,window,forest-500,forest-1000,city"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="timed runs per scenario and seed")
    ap.add_argument("--sets", default=DEFAULT_SETS, help="comma-separated set names")
    args = ap.parse_args()
    warm_up()
    print(f"{args.runs} runs x scenarios x 5 seeds per set")
    print("| set | runs | success | median (ms) | p90 (ms) | map preprocessing (ms) |")
    print("|---|---|---|---|---|---|")
    for name in args.sets.split(","):
        cases = []
        for sc in SETS[name](0):
            w = sc.world
            # the trees alone (the fleet's profile: no probe, no overflight)
            params = FLEET.resolve(sc.planner_params(), w)
            cases += [(w, sc.start_array, sc.goal_array, params, seed) for seed in range(5)]
        prep = []
        for sc in SETS[name](0):
            for _ in range(3):
                fresh = World(sc.world.bounds, sc.world.obstacles, sc.world.clearance)
                t0 = time.perf_counter()
                prepare(fresh)
                prep.append(time.perf_counter() - t0)
        times, ok = [], []
        for rep in range(args.runs + 1):
            for w, start, goal, params, seed in cases:
                rng = np.random.default_rng(seed)
                t0 = time.perf_counter()
                r = preplan(w, start, goal, params, rng)
                if rep:  # the first round warms each world's cache
                    times.append(time.perf_counter() - t0)
                    ok.append(r.success)
        p90 = statistics.quantiles(times, n=10)[-1]
        print(
            f"| {name} | {len(times)} | {100 * sum(ok) / len(ok):.0f} % "
            f"| {1e3 * statistics.median(times):.3f} | {1e3 * p90:.3f} "
            f"| {1e3 * statistics.median(prep):.3f} |"
        )


if __name__ == "__main__":
    main()
