"""Wall time of the improved planner's APF roll-out (``planning.planners.rollout``) per step.

Usage: ``python benchmarks/rollout_speed.py [--runs N] [--sets paper,urban,...]``

Per set: every scenario of ``SETS[name](0)`` with run seeds 0-2; each seed's RRT
pre-plan is made once (untimed), then the roll-out from it is timed ``--runs`` times
warm (numba compiled, each world's packing built). Prints a Markdown table of the
median roll-out time (ms), the median number of steps and the median time per step
(us) -- a figure comparable across versions, since it only uses ``rollout``'s public
signature (the same script runs unchanged on older commits).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from apfplan.core.params import Profile, resolve
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import PLANNERS, preplan, rollout
from apfplan.scenario.sets import SETS

#: the roll-out measured: the improved fields and heading vehicle with the paper's rho0
#: and gain carried to the scale, following the waypoints from take-off (taking off for
#: the goal), with the approach factor; the pre-plan by trees alone
ROLLOUT = Profile(
    "rollout-speed",
    {"vehicle": "heading", "follow_waypoints": True, "takeoff_along_route": False,
     "approach_repulsion": True, "apf_probe": False, "overflight": False},
)  # fmt: skip

DEFAULT_SETS = "paper,forest-20,forest-150,urban,trap,voxel,window,forest-500,forest-1000,city"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=10, help="timed runs per scenario and seed")
    ap.add_argument("--sets", default=DEFAULT_SETS, help="comma-separated set names")
    args = ap.parse_args()
    warm_up()
    strategy = PLANNERS["improved"]
    print(f"{args.runs} runs x scenarios x 3 seeds per set")
    print("| set | runs | median roll-out (ms) | median steps | median per step (us) |")
    print("|---|---|---|---|---|")
    for name in args.sets.split(","):
        cases = []
        for sc in SETS[name](0):
            w = sc.world
            params = resolve(sc.planner_params(), ROLLOUT, w)
            for seed in range(3):
                pre = preplan(w, sc.start_array, sc.goal_array, params, np.random.default_rng(seed))
                cases.append((w, sc.start_array, sc.goal_array, pre.waypoints, params))
        times, steps, per_step = [], [], []
        for rep in range(args.runs + 1):
            for w, start, goal, wps, params in cases:
                t0 = time.perf_counter()
                _, pos, _ = rollout(w, start, goal, wps, params, strategy)
                elapsed = time.perf_counter() - t0
                if rep:  # the first round warms each world's caches
                    times.append(elapsed)
                    steps.append(len(pos) - 1)
                    per_step.append(elapsed / max(len(pos) - 1, 1))
        print(
            f"| {name} | {len(times)} | {1e3 * statistics.median(times):.3f} "
            f"| {statistics.median(steps):.0f} | {1e6 * statistics.median(per_step):.2f} |"
        )


if __name__ == "__main__":
    main()
