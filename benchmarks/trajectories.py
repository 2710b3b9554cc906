"""Record, or compare bit for bit, the trajectories of a fixed set of runs.

Usage: ``python benchmarks/trajectories.py save FILE.npz`` on one version, then
``python benchmarks/trajectories.py compare FILE.npz`` on another: prints how many runs
differ (and which). For changes meant to alter speed only.

The runs: every planner of :data:`apfplan.planning.planners.PLANNERS` on every scenario of 12
sets at root seeds 0 and 1 and on the single-UAV built-ins, with run seeds 0-2, and the
built-in fleets ``crossing`` and ``swarm-demo`` (their full duration) and
``swarm-large`` (20 s), seeds 0-1; each run is kept as its positions and velocities
(fleets: positions) and its number of notes. A run the record does not hold (a planner
added since) is counted as new, not as a difference.
"""

from __future__ import annotations

import argparse

import numpy as np

from apfplan.fleet.swarm import simulate
from apfplan.fleet.warmup import warm_up
from apfplan.planning.planners import PLANNERS, plan
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.sets import SETS

SETS_USED = (
    "paper,forest-20,forest-60,forest-150,urban,trap,voxel,bug-trap,floors,window,forest-500,city"
)
ROOT_SEEDS = (0, 1)
BUILTINS = ("paper", "sealed", "forest-20", "forest-60", "forest-150")


def record() -> dict[str, np.ndarray]:
    """Every run's trajectory, by run name."""
    out: dict[str, np.ndarray] = {}
    problems = [(f"builtin-{b}", 0, load_scenario(b)) for b in BUILTINS]
    for name in SETS_USED.split(","):
        for root in ROOT_SEEDS:
            problems += [(f"{name}@{root}", j, sc) for j, sc in enumerate(SETS[name](root))]
    for name, j, sc in problems:
        for seed in range(3):
            for planner in PLANNERS:
                r = plan(sc, planner, seed=seed)
                out[f"{name}/{j}/{seed}/{planner}"] = np.concatenate(
                    [r.positions.ravel(), r.velocities.ravel(), [len(r.notes)]]
                )
    for name in ("crossing", "swarm-demo", "swarm-large"):
        for seed in range(2):
            f = simulate(
                load_scenario(name), seed=seed, duration=20.0 if name == "swarm-large" else None
            )
            out[f"fleet/{name}/{seed}"] = np.asarray(f.positions, dtype=np.float64).ravel()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("action", choices=["save", "compare"])
    ap.add_argument("file", help="the .npz record")
    args = ap.parse_args()
    warm_up()
    runs = record()
    if args.action == "save":
        np.savez(args.file, **{k.replace("/", "|"): v for k, v in runs.items()})
        print(f"saved {len(runs)} runs to {args.file}")
        return
    ref = {k.replace("|", "/"): v for k, v in np.load(args.file).items()}
    new = [k for k in runs if k not in ref]
    differ = [k for k in runs if k in ref and not np.array_equal(ref[k], runs[k])]
    missing = [k for k in ref if k not in runs]
    print(
        f"compared {len(runs) - len(new)} runs: {len(differ)} differ, {len(missing)} missing"
        f" ({len(new)} new runs not in the record)"
    )
    by_kind: dict[str, int] = {}
    for k in differ:
        kind = k.split("/")[1] if k.startswith("fleet/") else k.split("/")[-1]
        by_kind[kind] = by_kind.get(kind, 0) + 1
    if by_kind:
        print("  differ by planner or fleet:", ", ".join(f"{k} {n}" for k, n in by_kind.items()))
    for k in differ[:20]:
        print("  differs:", k)


if __name__ == "__main__":
    main()
