"""Length and time of the improved planner with its derived defaults scaled by factors.

Usage: ``python benchmarks/factor_lengths.py RUNS.csv [--sets a,b] [--factors k=v,...]
[--params k=v,...] [--root-seed N]``

``RUNS.csv`` is an ``apfplan bench`` run (its ``reference_m`` column gives each scenario
and seed's reference length; ``--root-seed``: the run's, which generated its scenarios).
For every set, the improved planner plans each scenario with the run seeds of that CSV,
once with the defaults and once with the factors (``apfplan.bench.tune.overrides_for``:
the same factors ``apfplan tune`` searches; e.g. ``rho0=0.55`` halves-ish the influence
radius, with the turn radius following it). Prints a Markdown table of success, the
median length over the reference, the median planning time (``plan()``'s clock, warm,
serial), the median of the runs' least distance to an obstacle (m; the clearance is the
floor) and how many runs needed the stuck retry with half the influence radius and how
many were flown again with the full repulsion after the approach factor's flight crashed
(Reading 18), for both. ``--params`` (planner parameters, name=value, e.g.
``rrt_tries=1``) are set on top of the factors' overrides, so ``--factors "" --params
rrt_tries=1`` compares the defaults with one option changed."""

from __future__ import annotations

import argparse
import csv
import statistics
from collections import defaultdict

import yaml

from apfplan.bench.tune import overrides_for
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import plan, prepare
from apfplan.scenario.sets import SETS


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("runs", help="runs.csv of an apfplan bench run (references)")
    ap.add_argument("--sets", default=None, help="comma-separated sets (default: the CSV's)")
    ap.add_argument(
        "--factors",
        default="k_att=1.6,k_rep=0.5,rho0=0.55,max_turn_rate=1.35,waypoint_spacing=1.2",
        help="factors of the derived defaults, name=value,...",
    )
    ap.add_argument("--params", default="", help="planner parameters on top, name=value,...")
    ap.add_argument(
        "--root-seed", type=int, default=0, help="the bench run's --root-seed (default 0)"
    )
    args = ap.parse_args()
    factors = {k: float(v) for k, v in (kv.split("=") for kv in args.factors.split(",") if kv)}
    params = {
        k: yaml.safe_load(v) for k, v in (kv.split("=") for kv in args.params.split(",") if kv)
    }
    refs: dict[tuple[str, int], float] = {}
    seeds: dict[str, set[int]] = defaultdict(set)
    sets: list[str] = []
    with open(args.runs, newline="") as f:
        for row in csv.DictReader(f):
            if row["planner"] != "improved":
                continue
            if row["set"] not in sets:
                sets.append(row["set"])
            seeds[row["scenario"]].add(int(row["seed"]))
            if row["reference_m"] not in ("", "nan"):
                refs[(row["scenario"], int(row["seed"]))] = float(row["reference_m"])
    if args.sets:
        sets = args.sets.split(",")
    warm_up()
    print(f"factors: {factors}; parameters: {params}")
    print(
        "| set | success (defaults) | success (variant) | length ratio (defaults) "
        "| length ratio (variant) | time (ms, defaults) | time (ms, variant) "
        "| min distance (m, defaults) | min distance (m, variant) "
        "| stuck retries (defaults) | stuck retries (variant) "
        "| approach fallbacks (defaults) | approach fallbacks (variant) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in sets:
        out: dict[str, dict[str, list[float]]] = {
            v: {"ok": [], "ratio": [], "time": [], "gap": [], "retry": [], "fallback": []}
            for v in ("defaults", "factors")
        }
        for sc in SETS[name](args.root_seed):
            prepare(sc.world)
            tuned = {**(overrides_for(sc, factors) if factors else {}), **params}
            for seed in sorted(seeds.get(sc.name, ())):
                for variant, over in (("defaults", {}), ("factors", tuned)):
                    r = plan(sc, "improved", seed=seed, **over)
                    out[variant]["ok"].append(float(r.reached))
                    out[variant]["time"].append(r.metrics.planning_time)
                    out[variant]["retry"].append(float(any("stuck" in n for n in r.notes)))
                    out[variant]["fallback"].append(
                        float(any("full repulsion" in n for n in r.notes))
                    )
                    if r.reached:
                        out[variant]["gap"].append(r.metrics.min_clearance)
                    if r.reached and (sc.name, seed) in refs:
                        out[variant]["ratio"].append(r.metrics.length / refs[(sc.name, seed)])

        d, t = out["defaults"], out["factors"]
        print(
            f"| {name} | {100 * statistics.mean(d['ok']):.0f} % "
            f"| {100 * statistics.mean(t['ok']):.0f} % "
            f"| {_median(d['ratio'], 1.0, '.3f')} | {_median(t['ratio'], 1.0, '.3f')} "
            f"| {_median(d['time'], 1e3, '.2f')} | {_median(t['time'], 1e3, '.2f')} "
            f"| {_median(d['gap'], 1.0, '.2f')} | {_median(t['gap'], 1.0, '.2f')} "
            f"| {_count(d['retry'])} | {_count(t['retry'])} "
            f"| {_count(d['fallback'])} | {_count(t['fallback'])} |"
        )


def _count(flags: list[float]) -> str:
    return f"{sum(flags):.0f}/{len(flags)}"


def _median(xs: list[float], scale: float, fmt: str) -> str:
    return format(scale * statistics.median(xs), fmt) if xs else "–"


if __name__ == "__main__":
    main()
