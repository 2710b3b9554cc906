"""The ``apfplan bench`` and ``apfplan tune`` commands: argument parsing and the runs,
kept out of ``cli.py``.

Every count, time and name is checked before any work starts, and so is the output
folder, so bad input ends in one ``apfplan: error:`` line and exit status 2 within
seconds instead of a traceback after the whole run. The ceilings (:data:`LIMITS`) are
sizes past which a run would take days or its task list would not fit in memory, not
limits of the algorithms.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from apfplan.bench.executors import DaskScheduler, ExecutorError, parse_scheduler_address
from apfplan.bench.runners import ALL_PLANNERS, RunOptions
from apfplan.bench.suite import SET_GROUPS, benchmark, expand_sets
from apfplan.core.errors import InputError
from apfplan.core.params import ParameterError, did_you_mean
from apfplan.io.output import prepare_out
from apfplan.scenario.sets import SETS

EXIT_OK, EXIT_BAD_INPUT = 0, 2

#: worker processes allowed per CPU of this machine (more only slows every run's clock)
WORKERS_PER_CPU = 4
#: (lowest, highest) value of each numeric flag; times in s
LIMITS: dict[str, tuple[float, float]] = {
    "--seeds": (1, 1000),
    "--root-seed": (0, 2**64 - 1),
    "--budget": (1, 1000),
    "--tune-seeds": (1, 100),  # tune's --seeds
    "--ompl-time": (0.0, 3600.0),  # > 0
    "--reference-time": (0.0, 3600.0),  # > 0
}
TUNE_METHODS: tuple[str, ...] = ("random", "ga")
REFERENCES: tuple[str, ...] = ("auto", "best")
LOCAL_DASK: tuple[str, ...] = ("local",)


def _quote(text: str, limit: int = 40) -> str:
    """``text`` quoted for a message, cut to ``limit`` characters."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


def choice(choices: Sequence[str]) -> Callable[[str], str]:
    """An argparse ``type`` accepting one of ``choices``; anything else is refused with
    the closest choice suggested (argparse's ``choices=`` suggests nothing)."""

    def parse(text: str) -> str:
        if text in choices:
            return text
        raise argparse.ArgumentTypeError(
            f"unknown value {_quote(text)}{did_you_mean(text, tuple(choices))}; choose from "
            + ", ".join(choices)
        )

    return parse


def _range(key: str) -> str:
    """``LOW to HIGH`` of a count in :data:`LIMITS`."""
    low, high = LIMITS[key]
    return f"{int(low)} to {int(high)}"


def whole(flag: str, key: str | None = None, allowed: str | None = None) -> Callable[[str], int]:
    """An argparse ``type`` reading a whole number for ``flag``; its range
    (``LIMITS[key or flag]``, or the text ``allowed``) is checked later, with
    :func:`check_count`, so that both messages name the range."""

    def parse(text: str) -> int:
        try:
            return int(text.strip())
        except ValueError:
            expected = allowed or f"from {_range(key or flag)}"
            raise argparse.ArgumentTypeError(
                f"expected a whole number {expected}, got {_quote(text)}"
            ) from None

    return parse


def seconds(text: str) -> float:
    """An argparse ``type`` reading a time in s (finite and positive: checked later)."""
    try:
        return float(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in s, got {_quote(text)}") from None


def check_count(flag: str, value: int, limits: str | None = None) -> None:
    """InputError unless ``low <= value <= high`` of ``LIMITS[limits or flag]``."""
    low, high = LIMITS[limits or flag]
    if not low <= value <= high:
        raise InputError(f"{flag} {value}: must be from {_range(limits or flag)}")


def check_time(flag: str, value: float) -> None:
    """InputError unless ``0 < value <= high`` s (so never NaN or infinite)."""
    high = LIMITS[flag][1]
    if not 0 < value <= high:
        raise InputError(f"{flag} {value:g}: must be > 0 s and at most {high:g} s")


def max_workers() -> int:
    """The most worker processes ``--workers`` may ask for on this machine."""
    return WORKERS_PER_CPU * (os.cpu_count() or 1)


def add_set_argument(p: argparse.ArgumentParser) -> None:
    """``--set NAME`` (repeatable, comma-separated): the scenario sets (bench and tune)."""
    p.add_argument(
        "--set", dest="sets", action="append", required=True, metavar="NAME",
        help=f"scenario set, repeatable or comma-separated: {', '.join([*SET_GROUPS, *SETS])}",
    )  # fmt: skip


def set_names(args: argparse.Namespace) -> list[str]:
    """The ``--set`` values split at commas, checked (groups expanded, each set once);
    InputError naming an unknown set, with the closest name."""
    names = [s.strip() for item in args.sets for s in item.split(",") if s.strip()]
    if not names:
        raise InputError("--set: give at least one scenario set")
    known = [*SET_GROUPS, *SETS]
    for name in names:
        if name not in known:
            raise InputError(
                f"--set: unknown scenario set '{name}'{did_you_mean(name, known)}; "
                f"choose from {', '.join(known)}"
            )
    return expand_sets(names)


def planner_names(text: str) -> list[str]:
    """``--planners`` split at commas, each once; InputError naming an unknown planner."""
    names: list[str] = []
    for name in (p.strip() for p in text.split(",")):
        if not name:
            continue
        if name not in ALL_PLANNERS:
            raise InputError(
                f"--planners: unknown planner '{name}'{did_you_mean(name, ALL_PLANNERS)}; "
                f"choose from {', '.join(ALL_PLANNERS)}"
            )
        if name not in names:
            names.append(name)
    if not names:
        raise InputError("--planners: give at least one planner")
    return names


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--serial``, ``--dask local``, ``--scheduler`` and its TLS files
    (bench and tune)."""
    p.add_argument(
        "--workers", type=whole("--workers", allowed=f"from 1 to {WORKERS_PER_CPU} per CPU"),
        default=None, metavar="N",
        help=f"worker processes, at most {WORKERS_PER_CPU} per CPU (default: one per CPU)",
    )  # fmt: skip
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--serial", action="store_true", help="run in this process (no pool): the reference"
    )
    where.add_argument(
        "--dask", type=choice(LOCAL_DASK), default=None, metavar="local",
        help="run on a local Dask cluster (extra apfplan[dask]) instead of a process pool",
    )  # fmt: skip
    where.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT",
        help="run on the Dask cluster of this scheduler, tcp:// or tls:// (extra apfplan[dask])",
    )  # fmt: skip
    p.add_argument(
        "--tls-ca-file", default=None, metavar="FILE",
        help="for a tls:// scheduler: the cluster's CA certificate, PEM "
        "(default: Dask's config distributed.comm.tls.ca-file)",
    )  # fmt: skip
    p.add_argument(
        "--tls-cert", default=None, metavar="FILE",
        help="for a tls:// scheduler: this client's certificate, PEM, may hold the key too "
        "(default: distributed.comm.tls.client.cert)",
    )  # fmt: skip
    p.add_argument(
        "--tls-key", default=None, metavar="FILE",
        help="for a tls:// scheduler: this client's private key, PEM "
        "(default: distributed.comm.tls.client.key)",
    )  # fmt: skip
    p.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )  # fmt: skip


def executor_of(
    args: argparse.Namespace, default: str = "process"
) -> tuple[str, int | None, DaskScheduler | None, bool]:
    """(executor, workers, scheduler, progress) from the parsed executor arguments;
    ``default`` applies when none of ``--serial``, ``--dask``, ``--scheduler`` (and, for
    a serial default, ``--workers``) is given. Checks the worker count, the scheduler's
    address and its TLS files (importing Dask only for ``--scheduler``); InputError or
    ExecutorError otherwise."""
    if args.workers is not None:
        top = max_workers()
        if not 1 <= args.workers <= top:
            raise InputError(
                f"--workers {args.workers}: must be from 1 to {top} "
                f"({WORKERS_PER_CPU} per CPU of this machine)"
            )
        if args.serial or args.scheduler:
            other = "--serial" if args.serial else "--scheduler"
            raise InputError(f"--workers: has no effect with {other} (its workers are its own)")
    tls = {"tls_ca_file": args.tls_ca_file, "tls_cert": args.tls_cert, "tls_key": args.tls_key}
    if args.scheduler is None and any(v is not None for v in tls.values()):
        given = [f"--{k.replace('_', '-')}" for k, v in tls.items() if v is not None]
        raise InputError(f"{', '.join(given)}: needs --scheduler tls://HOST:PORT")
    if args.serial:
        executor = "serial"
    elif args.dask or args.scheduler:
        executor = "dask"
    elif default == "serial" and args.workers is None:
        executor = "serial"
    else:
        executor = "process"
    scheduler = None
    if args.scheduler is not None:
        parse_scheduler_address(args.scheduler)
        scheduler = DaskScheduler(args.scheduler, **tls)
        scheduler.security()  # the TLS files are read and loaded now, before any work
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    return executor, args.workers, scheduler, progress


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
    p.add_argument(
        "--seeds", type=whole("--seeds"), default=5, metavar="N",
        help=f"seeds per scenario, {_range('--seeds')} (default %(default)s)",
    )  # fmt: skip
    p.add_argument(
        "--root-seed", type=whole("--root-seed"), default=0, metavar="N",
        help="root of every seed, 0 to 2**64-1 (default 0)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("out/bench"), help="output folder")
    p.add_argument(
        "--param", dest="params", action="append", default=[], metavar="KEY=VALUE",
        help="planner parameter for apfplan's planners (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--ompl-time", type=seconds, default=1.0, metavar="S",
        help="OMPL time budget per run, s, at most 3600 (default %(default)s)",
    )  # fmt: skip
    p.add_argument("--no-simplify", action="store_true", help="do not simplify OMPL's paths")
    p.add_argument(
        "--reference", type=choice(REFERENCES), default="auto", metavar="{auto,best}",
        help="length reference: auto = known optimum, else a long OMPL Informed RRT* run, "
        "else the best run; best = the best run (default %(default)s)",
    )  # fmt: skip
    p.add_argument(
        "--reference-time", type=seconds, default=5.0, metavar="S",
        help="time of the Informed RRT* reference run per scenario, s, at most 3600 "
        "(default %(default)s)",
    )  # fmt: skip
    add_executor_arguments(p)


def cmd_bench(args: argparse.Namespace, overrides: dict[str, Any]) -> int:
    """Run ``apfplan bench``; prints the summary path and the head-to-head table."""
    try:
        sets = set_names(args)
        planners = planner_names(args.planners)
        check_count("--seeds", args.seeds)
        check_count("--root-seed", args.root_seed)
        check_time("--ompl-time", args.ompl_time)
        check_time("--reference-time", args.reference_time)
        options = RunOptions(overrides, args.ompl_time, not args.no_simplify)
        executor, workers, scheduler, progress = executor_of(args)
        prepare_out(args.out, "--out", ("scenarios",))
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
    except OSError as exc:  # the folder was checked; this is its files (a full disk, ...)
        print(f"apfplan: error: --out {args.out}: cannot write the results: {exc}", file=sys.stderr)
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
    p.add_argument(
        "--method", type=choice(TUNE_METHODS), default="ga", metavar="{random,ga}",
        help="search method (default %(default)s)",
    )  # fmt: skip
    p.add_argument(
        "--budget", type=whole("--budget"), default=40, metavar="N",
        help=f"candidate evaluations, {_range('--budget')}, at least 2 for ga (default 40)",
    )  # fmt: skip
    p.add_argument(
        "--seeds", type=whole("--seeds", "--tune-seeds"), default=2, metavar="N",
        help=f"runs per scenario, {_range('--tune-seeds')} (default 2)",
    )  # fmt: skip
    p.add_argument(
        "--root-seed", type=whole("--root-seed"), default=0, metavar="N",
        help="seed of sets, runs and search, 0 to 2**64-1 (default 0)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("out/tune"), help="output folder")
    add_executor_arguments(p)


def cmd_tune(args: argparse.Namespace) -> int:
    """Run ``apfplan tune``; prints the best factors against the defaults."""
    from apfplan.bench.tune import tune

    try:
        sets = set_names(args)
        check_count("--budget", args.budget)
        if args.method == "ga" and args.budget < 2:
            raise InputError(f"--budget {args.budget}: --method ga needs at least 2")
        check_count("--seeds", args.seeds, "--tune-seeds")
        check_count("--root-seed", args.root_seed)
        executor, workers, scheduler, progress = executor_of(args, default="serial")
        prepare_out(args.out, "--out", ("scenarios",))
        result = tune(
            sets, args.method, args.budget, args.seeds, args.root_seed, args.out,
            executor, workers, scheduler, progress,
        )  # fmt: skip
    except (ValueError, ExecutorError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # the folder was checked; this is its files (a full disk, ...)
        print(f"apfplan: error: --out {args.out}: cannot write the results: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    best, base = result.score, result.default_score
    factors = ", ".join(f"{k} x{v:.3g}" for k, v in result.factors.items())
    print(f"{result.method}: {len(result.history)} candidates in {result.wall_time:.1f} s")
    print(f"defaults: success {100 * base.success:.0f} %, length {base.mean_length:.3f}")
    print(f"best:     success {100 * best.success:.0f} %, length {best.mean_length:.3f}")
    print(f"factors:  {factors}")
    print(f"wrote {args.out / 'best.yaml'}, {args.out / 'history.csv'}")
    return EXIT_OK
