"""Start-up costs a user pays on every call: import, a warm CLI plan, the first call.

Usage: ``python benchmarks/startup.py [--runs N] [--first]``. Each figure is the wall
time of a fresh interpreter, as a shell runs it, median of N runs (default 5):

* ``import apfplan``;
* ``apfplan plan paper --out DIR`` with the kernels already in numba's cache (warm);
* with ``--first``: the same command with an empty numba cache (one run): what the
  first call after an install costs, compilation included.

Issue 17's targets: import under 0.3 s, warm plan under 0.6 s, first call under 20 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wall(argv: list[str], env: dict[str, str], cwd: Path) -> float:
    """Wall time of one child process, s (it must exit 0 or 1: a plan may fail)."""
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}):\n{proc.stderr}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per figure (default 5)")
    parser.add_argument("--first", action="store_true", help="also time a cold first call")
    args = parser.parse_args()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    py = sys.executable
    plan = [py, "-m", "apfplan.cli", "plan", "paper", "--out", "run"]
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        wall(plan, env, tmp)  # fill the cache (and the OS's file cache)
        imp = [py, "-c", "import apfplan"]
        rows = {
            "import apfplan": [wall(imp, env, tmp) for _ in range(args.runs)],
            "apfplan plan paper (warm)": [wall(plan, env, tmp) for _ in range(args.runs)],
        }
        if args.first:
            cold = {**env, "NUMBA_CACHE_DIR": str(tmp / "empty-cache")}
            rows["apfplan plan paper (first call)"] = [wall(plan, cold, tmp)]
    print(f"{'call':32s} {'median (s)':>10s}  runs (s)")
    for name, times in rows.items():
        runs = ", ".join(f"{t:.2f}" for t in times)
        print(f"{name:32s} {statistics.median(times):10.2f}  {runs}")


if __name__ == "__main__":
    main()
