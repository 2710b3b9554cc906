"""The ``apfplan bench`` command: argument parsing and the run, kept out of ``cli.py``."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from apfplan.bench.executors import ExecutorError
from apfplan.bench.runners import ALL_PLANNERS, RunOptions
from apfplan.bench.suite import SET_GROUPS, benchmark
from apfplan.params import ParameterError
from apfplan.scenario_sets import SETS

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def add_set_argument(p: argparse.ArgumentParser) -> None:
    """``--set NAME`` (repeatable, comma-separated): the scenario sets (bench and tune)."""
    p.add_argument(
        "--set", dest="sets", action="append", required=True, metavar="NAME",
        help=f"scenario set, repeatable or comma-separated: {', '.join([*SET_GROUPS, *SETS])}",
    )  # fmt: skip


def set_names(args: argparse.Namespace) -> list[str]:
    """The ``--set`` values split at commas."""
    return [s.strip() for item in args.sets for s in item.split(",") if s.strip()]


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--serial``, ``--dask local``, ``--scheduler`` (bench and tune)."""
    p.add_argument(
        "--workers", type=int, default=None, metavar="N",
        help="worker processes (default: one per CPU)",
    )  # fmt: skip
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--serial", action="store_true", help="run in this process (no pool): the reference"
    )
    where.add_argument(
        "--dask", choices=("local",), default=None,
        help="run on a local Dask cluster (extra apfplan[dask]) instead of a process pool",
    )  # fmt: skip
    where.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT",
        help="run on the Dask cluster of this scheduler (extra apfplan[dask])",
    )  # fmt: skip
    p.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )  # fmt: skip


def executor_of(
    args: argparse.Namespace, default: str = "process"
) -> tuple[str, int | None, str | None, bool]:
    """(executor, workers, scheduler, progress) from the parsed executor arguments;
    ``default`` applies when none of ``--serial``, ``--dask``, ``--scheduler`` (and, for
    a serial default, ``--workers``) is given."""
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: must be >= 1")
    if args.serial:
        executor = "serial"
    elif args.dask or args.scheduler:
        executor = "dask"
    elif default == "serial" and args.workers is None:
        executor = "serial"
    else:
        executor = "process"
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    return executor, args.workers, args.scheduler, progress


def add_bench_parser(sub: Any) -> None:
    """Register ``bench`` on the CLI's subparsers."""
    p = sub.add_parser(
        "bench",
        help="benchmark planners (apfplan's and OMPL's) on scenario sets",
        description=(
            "Run planners on generated scenario sets with per-run seeds derived from one "
            "root seed; write runs.csv (one row per run), summary.md, box plots and the "
            "scenario files."
        ),
    )
    add_set_argument(p)
    p.add_argument(
        "--planners", default="traditional,guided,improved,rrt", metavar="LIST",
        help=f"comma-separated planners from {', '.join(ALL_PLANNERS)} (default: %(default)s)",
    )  # fmt: skip
    p.add_argument("--seeds", type=int, default=5, metavar="N", help="seeds per scenario")
    p.add_argument("--root-seed", type=int, default=0, help="root of every seed (default 0)")
    p.add_argument("--out", type=Path, default=Path("out/bench"), help="output folder")
    p.add_argument(
        "--param", dest="params", action="append", default=[], metavar="KEY=VALUE",
        help="planner parameter for apfplan's planners (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--ompl-time", type=float, default=1.0, metavar="S",
        help="OMPL time budget per run, s (default %(default)s)",
    )  # fmt: skip
    p.add_argument("--no-simplify", action="store_true", help="do not simplify OMPL's paths")
    p.add_argument(
        "--reference", choices=("auto", "best"), default="auto",
        help="length reference: auto = known optimum, else a long OMPL Informed RRT* run, "
        "else the best run; best = the best run (default %(default)s)",
    )  # fmt: skip
    p.add_argument(
        "--reference-time", type=float, default=5.0, metavar="S",
        help="time of the Informed RRT* reference run per scenario, s (default %(default)s)",
    )  # fmt: skip
    add_executor_arguments(p)


def cmd_bench(args: argparse.Namespace, overrides: dict[str, Any]) -> int:
    """Run ``apfplan bench``; prints the summary path and the head-to-head table."""
    try:
        sets = set_names(args)
        planners = [p.strip() for p in args.planners.split(",") if p.strip()]
        if not planners:
            raise ValueError("--planners: give at least one planner")
        if args.seeds < 1:
            raise ValueError(f"--seeds {args.seeds}: must be >= 1")
        if args.root_seed < 0:
            raise ValueError(f"--root-seed {args.root_seed}: must be >= 0")
        budgets = {"--ompl-time": args.ompl_time, "--reference-time": args.reference_time}
        for flag, value in budgets.items():
            if not value > 0:
                raise ValueError(f"{flag} {value:g}: must be > 0 s")
        executor, workers, scheduler, progress = executor_of(args)
        options = RunOptions(overrides, args.ompl_time, not args.no_simplify)
        result = benchmark(
            sets, planners, args.seeds, args.root_seed, args.out, options,
            executor, workers, scheduler, args.reference, args.reference_time, progress,
            command="apfplan " + " ".join(shlex.quote(a) for a in sys.argv[1:]),
        )  # fmt: skip
    except ParameterError as exc:
        print(f"apfplan: error: --param {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ValueError, ExecutorError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for note in result.notes:
        print(f"note: {note}")
    print((args.out / "summary.md").read_text(encoding="utf-8"))
    print(f"wrote {len(result.rows)} runs to {args.out / 'runs.csv'}")
    return EXIT_OK


def add_tune_parser(sub: Any) -> None:
    """Register ``tune`` on the CLI's subparsers."""
    p = sub.add_parser(
        "tune",
        help="tune the improved planner's parameters on scenario sets (random search or GA)",
        description=(
            "Search k_att, k_rep, rho0, speed, max_turn_rate and waypoint_spacing, as factors "
            "of each scenario's derived defaults, to maximise success then minimise length. "
            "Writes history.csv, best.yaml (a planner: block), factors.yaml and the tuned "
            "scenario files. Runs in this process unless --workers, --dask or --scheduler "
            "is given (a pool's start-up is paid once per search)."
        ),
    )
    add_set_argument(p)
    p.add_argument("--method", choices=("random", "ga"), default="ga", help="search method")
    p.add_argument(
        "--budget", type=int, default=40, metavar="N", help="candidate evaluations (default 40)"
    )
    p.add_argument("--seeds", type=int, default=2, metavar="N", help="runs per scenario")
    p.add_argument("--root-seed", type=int, default=0, help="seed of sets, runs and search")
    p.add_argument("--out", type=Path, default=Path("out/tune"), help="output folder")
    add_executor_arguments(p)


def cmd_tune(args: argparse.Namespace) -> int:
    """Run ``apfplan tune``; prints the best factors against the defaults."""
    from apfplan.bench.suite import expand_sets
    from apfplan.bench.tune import tune

    try:
        sets = expand_sets(set_names(args))
        for flag, value in (("--budget", args.budget), ("--seeds", args.seeds)):
            if value < 1:
                raise ValueError(f"{flag} {value}: must be >= 1")
        if args.root_seed < 0:
            raise ValueError(f"--root-seed {args.root_seed}: must be >= 0")
        executor, workers, scheduler, progress = executor_of(args, default="serial")
        result = tune(
            sets, args.method, args.budget, args.seeds, args.root_seed, args.out,
            executor, workers, scheduler, progress,
        )  # fmt: skip
    except (ValueError, ExecutorError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    best, base = result.score, result.default_score
    factors = ", ".join(f"{k} x{v:.3g}" for k, v in result.factors.items())
    print(f"{result.method}: {len(result.history)} candidates in {result.wall_time:.1f} s")
    print(f"defaults: success {100 * base.success:.0f} %, length {base.mean_length:.3f}")
    print(f"best:     success {100 * best.success:.0f} %, length {best.mean_length:.3f}")
    print(f"factors:  {factors}")
    print(f"wrote {args.out / 'best.yaml'}, {args.out / 'history.csv'}")
    return EXIT_OK
