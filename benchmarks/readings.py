"""The measurements behind docs/model.md's Readings 13-25 and the parameter table.

Usage: ``python benchmarks/readings.py [--seeds N] [--fleets] [--only TEXT]``

For each planner option the improved planner is run with the option changed and
without, on the first three scenarios of each benchmark set (root seed 0) with seeds
0..N-1, and the script prints, per set, the certified success, the median path length
over the straight start-goal distance (certified runs) and the median planning time.
``--fleets`` adds arrivals and minimum separation of ``swarm-demo`` and ``swarm-large``
(10 seeds, 60 s) with the defaults and with ``follow_waypoints``, ``rho0 = L / 2``,
``goal_homing: false`` or a tenth of the repulsion gain. ``--factors FILE`` (a
``factors.yaml`` written by ``apfplan tune``) scores those factors against the
defaults on sets the tuning did not see, with the tuner's own objective.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from apfplan import load_scenario, simulate
from apfplan.bench.tune import default_candidate, evaluate, load_sets
from apfplan.fleet.swarm import FLEET
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import PLANNERS, plan, preplan
from apfplan.scenario.sets import SETS
from apfplan.scenario.types import Scenario

SETS_USED = (
    "paper", "trap", "urban", "window", "voxel", "bug-trap", "floors",
    "forest-150", "forest-500", "forest-1000", "city",
)  # fmt: skip

#: (label, option changed, default) pairs compared
VARIANTS: tuple[tuple[str, dict[str, Any], dict[str, Any]], ...] = (
    ("follow_waypoints (Reading 13)", {"follow_waypoints": False}, {}),
    ("rrt_method (Reading 14)", {"rrt_method": "rrt"}, {}),
    # rho0 as a multiple of the resolved scale L: the paper's single rho0 (= L) against
    # the default L / 2
    ("improved rho0 = L / 2 (Reading 17)", {"rho0_of_scale": 1.0}, {}),
    ("approach_repulsion (Reading 18)", {"approach_repulsion": False}, {}),
    ("stuck_retries (Reading 16)", {"stuck_retries": 0}, {}),
    ("goal_homing (Reading 19)", {"goal_homing": False}, {}),
    # the paper's repulsion gain carried to the scale against the default tenth of it
    ("improved k_rep = paper / 10 (Reading 20)", {"k_rep_of_paper": 1.0}, {}),
    ("takeoff_along_route (Reading 21)", {"takeoff_along_route": False}, {}),
    ("rrt_hard_samples (Reading 22)", {"rrt_hard_samples": 0}, {}),
    ("apf_probe (Reading 23)", {"apf_probe": False}, {}),
    ("overflight (Reading 24)", {"overflight": False}, {}),
    ("rrt_tries", {}, {"rrt_tries": 4}),
)


def expand(sc: Scenario, overrides: dict[str, Any], planner: str = "improved") -> dict[str, Any]:
    """``overrides`` with ``rho0_of_scale: f`` replaced by ``rho0 = f L`` and ``scale = L``
    (L the scenario's resolved scale), so the vehicle stays the default one, and
    ``k_rep_of_paper: f`` by ``k_rep`` = f times the paper's gain carried to the
    scenario's scale (the scenario's own ``k_rep`` when its block gives one)."""
    rest = {k: v for k, v in overrides.items() if k not in ("rho0_of_scale", "k_rep_of_paper")}
    if "k_rep_of_paper" in overrides:
        world = sc.world
        # the paper's profile derives the paper's gain (k_rep_factor 1)
        paper = PLANNERS["paper"].resolve(sc.planner_params(**rest), world)
        rest["k_rep"] = overrides["k_rep_of_paper"] * paper.field.k_rep
    if "rho0_of_scale" not in overrides:
        return rest
    scale = PLANNERS[planner].resolve(sc.planner_params(**rest), sc.world).vehicle.scale
    return {**rest, "rho0": overrides["rho0_of_scale"] * scale, "scale": scale}


def measure(scenarios: list[Scenario], seeds: int, overrides: dict[str, Any]) -> str:
    """``success, median length / straight, median time`` of the improved planner."""
    ok, ratios, times = 0, [], []
    for sc in scenarios:
        straight = float(np.linalg.norm(sc.goal_array - sc.start_array))
        for seed in range(seeds):
            r = plan(sc, "improved", seed=seed, **expand(sc, overrides))
            times.append(r.metrics.planning_time)
            if r.reached and sc.world.path_free(r.positions):
                ok += 1
                ratios.append(r.metrics.length / straight)
    n = len(times)
    length = f"{statistics.median(ratios):.3f}" if ratios else "-"
    return f"{100 * ok / n:.0f} % | {length} | {1e3 * statistics.median(times):.2f}"


def preplan_time(name: str, method: str, repeats: int = 50) -> float:
    """Median wall time of the pre-plan alone on a built-in scenario, ms."""
    sc = load_scenario(name)
    # the trees alone (the fleet's profile: no probe, no overflight)
    params = FLEET.resolve(sc.planner_params(rrt_method=method), sc.world)
    out = []
    for seed in range(repeats):
        rng = np.random.default_rng(seed)
        t0 = time.perf_counter()
        preplan(sc.world, sc.start_array, sc.goal_array, params, rng)
        out.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(out)


def fleets() -> None:
    print("\n### fleets (10 seeds, 60 s)\n")
    print(
        "| scenario | variant | arrivals (median) | min separation (m) "
        "| violations (median) | collisions |"
    )
    print("|---|---|---:|---:|---:|---:|")
    variants: tuple[tuple[str, dict[str, Any]], ...] = (
        ("default", {}),
        ("follow_waypoints", {"follow_waypoints": True}),
        (
            "follow_waypoints, takeoff_along_route",
            {"follow_waypoints": True, "takeoff_along_route": True},
        ),
        ("rho0 = L / 2", {"rho0_of_scale": 0.5}),
        ("goal_homing: false", {"goal_homing": False}),
        ("k_rep = paper / 10", {"k_rep_of_paper": 0.1}),
    )
    for name in ("swarm-demo", "swarm-large"):
        sc = load_scenario(name)
        for label, over in variants:
            o = expand(sc, over)
            runs = [simulate(sc, seed=s, duration=60.0, **o) for s in range(10)]
            arrivals = statistics.median(r.metrics.reached for r in runs)
            separation = min(r.metrics.min_separation for r in runs)
            violations = statistics.median(r.metrics.separation_violations for r in runs)
            hits = sum(r.metrics.uav_collisions + r.metrics.obstacle_collisions for r in runs)
            print(
                f"| {name} | {label} | {arrivals:g} | {separation:.2f} | {violations:g} | {hits} |"
            )


def held_out(factors_file: Path) -> None:
    """The tuner's score of the factors in ``factors_file`` against the defaults."""
    factors = yaml.safe_load(factors_file.read_text(encoding="utf-8"))["factors"]
    print(f"\n### tuned factors from {factors_file} on other sets (2 seeds)\n")
    print("| sets (root seed) | default success | default length | tuned success | tuned length |")
    print("|---|---:|---:|---:|---:|")
    for names, root in ((["trap"], 5), (["urban"], 0), (["window"], 0), (["forest-150"], 0)):
        scenarios = load_sets(names, root)
        base = evaluate(default_candidate(), scenarios, 2, root_seed=root, executor="serial")
        tuned = evaluate(factors, scenarios, 2, root_seed=root, executor="serial")
        print(
            f"| {', '.join(names)} ({root}) | {100 * base.success:.0f} % | "
            f"{base.mean_length:.3f} | {100 * tuned.success:.0f} % | {tuned.mean_length:.3f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeds per scenario")
    ap.add_argument("--fleets", action="store_true", help="also the fleet comparison")
    ap.add_argument("--factors", type=Path, default=None, help="factors.yaml of apfplan tune")
    ap.add_argument("--only-factors", action="store_true", help="skip the option tables")
    ap.add_argument("--only", default="", help="only the option tables whose label has this")
    args = ap.parse_args()
    warm_up()
    if args.factors is not None:
        held_out(args.factors)
    if args.only_factors:
        return
    sets = {name: SETS[name](0)[:3] for name in SETS_USED}
    for label, off, on in VARIANTS:
        if args.only not in label:
            continue
        print(f"\n### {label}: {off or 'default'} -> {on or 'default'}\n")
        print("| set | success | length / straight | time (ms) | -> success | length | time |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for name, scenarios in sets.items():
            before = measure(scenarios, args.seeds, off)
            after = measure(scenarios, args.seeds, on)
            print(f"| {name} | {before} | {after} |")
    print("\npre-plan alone on paper (median of 50): ", end="")
    print(", ".join(f"{m} {preplan_time('paper', m):.2f} ms" for m in ("rrt", "connect")))
    if args.fleets:
        fleets()


if __name__ == "__main__":
    main()
