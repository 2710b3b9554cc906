"""How much of the improved planner's length gap is the route, and how much the flight.

Usage: ``python benchmarks/fly_reference.py [--sets urban,trap,...] [--scenarios N]
[--seeds N] [--reference-time S] [--params k=v,...]`` (needs the extra ``apfplan[ompl]``)

Per set: the first ``--scenarios`` scenarios of ``SETS[name](0)``. For each, a reference
path (OMPL Informed RRT* for ``--reference-time`` s, simplified: the benchmark's length
reference) is cut into waypoints at the improved planner's spacing and *flown* by the
improved planner's field and vehicle (the roll-out alone, following the waypoints from
take-off as it does with its own pre-plan). Its flights with its own pre-plans (seeds
0..N-1) are measured against the same reference. Prints a Markdown table of medians
over the set: the reference route flown, over the reference length (what the field and
the vehicle add to a near-optimal route: corners rounded at a distance, turning
radius); the planner's own pre-plan (refined RRT-Connect path) and its flight, over the
same reference. ``--params`` (name=value) are planner parameters for both flights.
"""

from __future__ import annotations

import argparse
import statistics

import yaml

from apfplan.bench.ompl_planners import ompl_missing, reference
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import PLANNERS, _fly, kernel_params, plan, prepare
from apfplan.planning.rrt import cut_waypoints, path_length
from apfplan.scenario.sets import SETS

DEFAULT_SETS = "paper,forest-150,urban,trap,voxel,bug-trap,floors,window,forest-1000,city"


def med(xs: list[float]) -> str:
    """The median to three decimals, or "-" without values."""
    return f"{statistics.median(xs):.3f}" if xs else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--sets", default=DEFAULT_SETS, help="comma-separated sets")
    ap.add_argument("--scenarios", type=int, default=3, help="scenarios per set")
    ap.add_argument("--seeds", type=int, default=3, help="seeds of the planner's own runs")
    ap.add_argument("--reference-time", type=float, default=3.0, help="Informed RRT* time, s")
    ap.add_argument("--params", default="", help="planner parameters, name=value,...")
    args = ap.parse_args()
    missing = ompl_missing()
    if missing:
        raise SystemExit(f"fly_reference.py needs OMPL: {missing}")
    overrides = {
        k: yaml.safe_load(v) for k, v in (kv.split("=") for kv in args.params.split(",") if kv)
    }
    strategy = PLANNERS["improved"]
    warm_up()
    print(f"parameters: {overrides}; reference: Informed RRT*, {args.reference_time:g} s")
    print(
        "| set | reference route flown / reference | own pre-plan / reference "
        "| own flight / reference | reference flights reached |"
    )
    print("|---|---:|---:|---:|---:|")
    for name in args.sets.split(","):
        flown_ref, pre, own, reached = [], [], [], 0
        scenarios = SETS[name](0)[: args.scenarios]
        for sc in scenarios:
            world = sc.world
            prepare(world)
            ref = reference(sc, 0, time_limit=args.reference_time)
            if not ref.success:
                continue
            ref_length = path_length(ref.path)
            given = sc.planner_params(**overrides)
            params = strategy.resolve(given, world)
            waypoints = cut_waypoints(ref.path, params.guidance.waypoint_spacing)
            status, pos, _vel, _ = _fly(
                world, sc.start_array, sc.goal_array, waypoints, params, strategy, [],
                kernel_params(params, strategy, world), None,
                strategy.full_repulsion_gain(given, params),
            )  # fmt: skip
            if status.value == "reached" and world.path_free(pos):
                reached += 1
                flown_ref.append(path_length(pos) / ref_length)
            for seed in range(args.seeds):
                r = plan(sc, "improved", seed=seed, **overrides)
                if r.rrt is not None and r.rrt.success:
                    pre.append(path_length(r.rrt.path) / ref_length)
                if r.reached:
                    own.append(r.metrics.length / ref_length)
        print(
            f"| {name} | {med(flown_ref)} | {med(pre)} | {med(own)} | {reached}/{len(scenarios)} |"
        )


if __name__ == "__main__":
    main()
