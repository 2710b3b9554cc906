"""Where a first call's compilation goes: numba's own timings of each kernel it compiles.

Usage: ``python benchmarks/compile_times.py [--warm-up] [--top N]``

Runs ``plan(load_scenario("paper"), "improved")`` (with ``--warm-up``:
:func:`apfplan.fleet.warmup.warm_up`, every planner's and the fleets' kernels) in this
process with an empty numba cache of its own (a temporary ``NUMBA_CACHE_DIR``, set
before numba is imported), so every kernel it calls is compiled. Prints the call's wall
and CPU time, then per compiled kernel numba's pipeline timings
(``dispatcher.overloads[sig].metadata["pipeline_times"]``, s): the total, type
inference and native lowering (LLVM). A kernel's total includes the compilation of the
kernels it calls for the first time (nested), so the totals do not add up. numba's
optimisation level follows ``NUMBA_OPT`` (default 3), e.g. ``NUMBA_OPT=0 python
benchmarks/compile_times.py``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--warm-up", action="store_true", help="compile what warm_up() calls")
    parser.add_argument("--top", type=int, default=12, help="kernels listed (default 12)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache  # before numba is imported
        from apfplan import load_scenario, plan
        from apfplan._engine import fieldmath, kernels, rrt_kernels
        from apfplan.fleet.warmup import warm_up

        wall, cpu = time.perf_counter(), time.process_time()
        if args.warm_up:
            warm_up()
        else:
            plan(load_scenario("paper"), "improved")
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        rows = []
        for module in (kernels, rrt_kernels, fieldmath):
            short = module.__name__.rsplit(".", 1)[-1]
            for name, obj in vars(module).items():
                if getattr(getattr(obj, "py_func", None), "__module__", "") != module.__name__:
                    continue  # not a kernel, or another module's (imported by name)
                for cres in obj.overloads.values():
                    times = cres.metadata["pipeline_times"]["nopython"]
                    total = sum(t.run for t in times.values())
                    infer = sum(t.run for k, t in times.items() if "type_inference" in k)
                    lower = sum(t.run for k, t in times.items() if "lowering" in k)
                    rows.append((total, f"{short}.{name}", infer, lower))
    what = "warm_up()" if args.warm_up else "plan(paper, improved)"
    print(f"{what} with an empty cache: wall {wall:.1f} s, CPU {cpu:.1f} s")
    print(f"NUMBA_OPT={os.environ.get('NUMBA_OPT', '3 (default)')}; {len(rows)} kernels compiled")
    print("| kernel | total (s) | type inference (s) | lowering (s) |")
    print("|---|---:|---:|---:|")
    for total, name, infer, lower in sorted(rows, reverse=True)[: args.top]:
        print(f"| {name} | {total:.1f} | {infer:.1f} | {lower:.1f} |")


if __name__ == "__main__":
    main()
