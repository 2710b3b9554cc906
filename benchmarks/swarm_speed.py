"""Fleet simulation speed and safety (issue 3 benchmark).

Usage: ``python benchmarks/swarm_speed.py [--runs N] [--seeds S] [--duration T] [--out DIR]``

* Speed: ``swarm-large`` (100 UAVs, 200 static and 20 moving obstacles) for ``T`` = 60 s
  of simulated time, ``N`` >= 5 runs; UAV-steps per second of the simulation loop
  (median), with the RRT pre-plans timed apart. Baseline in the same run: the same fleet
  with centralised state (no communication model), to show what the comms model costs.
* Safety: ``swarm-demo`` and ``swarm-large`` over ``S`` = 10 seeds: minimum separation,
  separation violations, UAV-UAV and obstacle collisions, arrivals.

Writes a tidy CSV (one row per run, with machine info) and prints Markdown tables.
Targets (issue 3): >= 100,000 UAV-steps/s on one core; zero UAV-UAV and zero obstacle
collisions on both scenarios over the 10 seeds.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import platform
import statistics
from pathlib import Path
from typing import Any

from apfplan import __version__, simulate
from apfplan.core.result import Status
from apfplan.fleet.warmup import warm_up
from apfplan.io.output import ENGINE
from apfplan.scenario.schema import load_scenario


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    return f"{cpu}, {os.cpu_count()} cpu, python {platform.python_version()}"


def run(name: str, scenario: Any, seed: int, duration: float, label: str) -> dict[str, Any]:
    r = simulate(scenario, seed=seed, duration=duration)
    m = r.metrics
    return {
        "scenario": name,
        "variant": label,
        "seed": seed,
        "duration_s": duration,
        "uavs": len(r.statuses),
        "reached": m.reached,
        "timeout": sum(s is Status.TIMEOUT for s in r.statuses),
        "stuck": sum(s is Status.STUCK for s in r.statuses),
        "out_of_bounds": sum(s is Status.OUT_OF_BOUNDS for s in r.statuses),
        "uav_collisions": m.uav_collisions,
        "obstacle_collisions": m.obstacle_collisions,
        "min_separation_m": m.min_separation,
        "violations": m.separation_violations,
        "time_in_interval": m.time_in_interval,
        "uav_steps": m.uav_steps,
        "sim_time_s": m.simulation_time,
        "rrt_time_s": m.planning_time,
        "uav_steps_per_s": m.uav_steps / m.simulation_time,
        "backend": ENGINE,
        "version": __version__,
        "machine": machine(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="speed runs of swarm-large")
    ap.add_argument("--seeds", type=int, default=10, help="seeds per scenario for safety")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated time, s")
    ap.add_argument("--out", type=Path, default=Path("out/bench"))
    args = ap.parse_args()
    warm_up()
    large = load_scenario("swarm-large")
    rows = []
    for k in range(args.runs):
        rows.append(run("swarm-large", large, k, args.duration, "speed"))
        central = dataclasses.replace(large, comms=None)
        rows.append(run("swarm-large", central, k, args.duration, "speed-centralised"))
    for name in ("swarm-demo", "swarm-large"):
        sc = load_scenario(name)
        for seed in range(args.seeds):
            rows.append(run(name, sc, seed, args.duration, "safety"))

    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / "swarm_speed.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    print(f"apfplan {__version__}, {machine()}")
    speed = [r for r in rows if r["variant"] == "speed"]
    central = [r for r in rows if r["variant"] == "speed-centralised"]
    med = statistics.median(r["uav_steps_per_s"] for r in speed)
    med_c = statistics.median(r["uav_steps_per_s"] for r in central)
    print(f"\nswarm-large, {args.duration:g} s simulated, {len(speed)} runs:")
    print("| variant | median UAV-steps/s | runs (UAV-steps/s) | median RRT pre-plan (s) |")
    print("|---|---|---|---|")
    for label, sel, m in (("with comms", speed, med), ("centralised", central, med_c)):
        each = ", ".join(f"{r['uav_steps_per_s']:,.0f}" for r in sel)
        rrt = statistics.median(r["rrt_time_s"] for r in sel)
        print(f"| {label} | {m:,.0f} | {each} | {rrt:.2f} |")
    print(f"comms model cost: centralised / with comms = {med_c / med:.2f}")

    print(f"\nsafety over {args.seeds} seeds ({args.duration:g} s simulated):")
    print(
        "| scenario | UAVs | reached (min-max) | timeout | stuck | out of bounds | "
        "UAV-UAV collisions | obstacle collisions | min separation (m) | violations (median) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    verdicts = [("UAV-steps/s >= 100,000 (swarm-large, median)", med >= 100_000, f"{med:,.0f}")]
    for name in ("swarm-demo", "swarm-large"):
        sel = [r for r in rows if r["variant"] == "safety" and r["scenario"] == name]
        uav_hits = sum(r["uav_collisions"] for r in sel)
        obs_hits = sum(r["obstacle_collisions"] for r in sel)
        reached = [r["reached"] for r in sel]
        print(
            f"| {name} | {sel[0]['uavs']} | {min(reached)}-{max(reached)} | "
            f"{sum(r['timeout'] for r in sel)} | {sum(r['stuck'] for r in sel)} | "
            f"{sum(r['out_of_bounds'] for r in sel)} | {uav_hits} | {obs_hits} | "
            f"{min(r['min_separation_m'] for r in sel):.2f} | "
            f"{statistics.median(r['violations'] for r in sel):.0f} |"
        )
        verdicts.append((f"{name}: zero UAV-UAV collisions", uav_hits == 0, str(uav_hits)))
        verdicts.append((f"{name}: zero obstacle collisions", obs_hits == 0, str(obs_hits)))
    print("\ntargets:")
    for what, ok, value in verdicts:
        print(f"  [{'PASS' if ok else 'FAIL'}] {what}: {value}")
    print(f"\nrows written to {args.out / 'swarm_speed.csv'}")


if __name__ == "__main__":
    main()
