"""Command line: parse -> load -> run -> write. No planning logic lives here.

Exit status: 0 when the goal was reached (``plan``) or the comparison ran
(``compare``), 1 when planning failed, 2 on bad input (message on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from apfplan import __version__
from apfplan.errors import ScenarioError
from apfplan.params import ParameterError, PlannerParams, did_you_mean
from apfplan.planners import PLANNERS, plan, warm_up
from apfplan.result import PlanResult
from apfplan.scenario import Scenario
from apfplan.schema import load_scenario

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

COMPARE_COLUMNS = ("planner", "status", "length_m", "min_clearance_m", "turns", "time_ms")


class InputError(Exception):
    """Bad command-line input (reported with exit status 2)."""


def parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``key=value`` strings -> overrides; values are read as YAML scalars.

    >>> parse_set(["k_att=2.5", "vehicle=gradient"])
    {'k_att': 2.5, 'vehicle': 'gradient'}
    """
    out: dict[str, Any] = {}
    names = PlannerParams.names()
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"--set {item!r}: expected key=value")
        if key not in names:
            raise InputError(f"--set {key}: unknown planner parameter{did_you_mean(key, names)}")
        try:
            out[key] = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError as exc:
            raise InputError(f"--set {key}: cannot read value {raw!r}") from exc
    return out


def build_parser() -> argparse.ArgumentParser:
    """The ``apfplan`` argument parser (also the source of the CLI reference)."""
    parser = argparse.ArgumentParser(
        prog="apfplan",
        description="3D UAV path planning with RRT-guided artificial potential fields.",
    )
    parser.add_argument("--version", action="version", version=f"apfplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("scenario", help="scenario file (.yaml/.yml/.json) or built-in name")
        p.add_argument("--seed", type=int, default=None, help="random seed (default: scenario's)")
        p.add_argument("--out", type=Path, default=None, help="output folder (default: out/NAME)")
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a planner parameter (repeatable), e.g. --set vehicle=gradient",
        )

    p_plan = sub.add_parser("plan", help="plan one path and write trajectory, result, figure")
    common(p_plan)
    p_plan.add_argument(
        "--planner",
        choices=tuple(PLANNERS),
        default="improved",
        help="planner (default: %(default)s)",
    )
    p_cmp = sub.add_parser("compare", help="run the three planners on one scenario and seed")
    common(p_cmp)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``apfplan`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        overrides = parse_set(args.overrides)
        scenario.planner_params(**overrides)  # validate before running anything
        out = args.out if args.out is not None else Path("out") / scenario.name
        if args.command == "plan":
            return _cmd_plan(scenario, args.planner, args.seed, overrides, out)
        return _cmd_compare(scenario, args.seed, overrides, out)
    except (ScenarioError, InputError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ParameterError as exc:
        print(f"apfplan: error: --set {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _cmd_plan(
    scenario: Scenario, planner: str, seed: int | None, overrides: dict[str, Any], out: Path
) -> int:
    from apfplan.output import result_summary, write_json, write_trajectory_csv
    from apfplan.viz import plot_plan

    warm_up()
    result = plan(scenario, planner, seed=seed, **overrides)
    out.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(result, out / "trajectory.csv")
    write_json(result_summary(result), out / "result.json")
    plot_plan(result, scenario, out / "plan.png")
    m = result.metrics
    print(
        f"{scenario.name}: {planner} {result.status.value} "
        f"length {m.length:.2f} m, min clearance {m.min_clearance:.3f} m, "
        f"{m.turns} turns, {1e3 * m.planning_time:.1f} ms -> {out}"
    )
    return EXIT_OK if result.reached else EXIT_FAILED


def compare_rows(results: dict[str, PlanResult]) -> list[dict[str, Any]]:
    """One table row per planner (the columns of :data:`COMPARE_COLUMNS`)."""
    return [
        {
            "planner": name,
            "status": r.status.value,
            "length_m": round(r.metrics.length, 3),
            "min_clearance_m": round(r.metrics.min_clearance, 4),
            "turns": r.metrics.turns,
            "time_ms": round(1e3 * r.metrics.planning_time, 2),
        }
        for name, r in results.items()
    ]


def format_table(rows: list[dict[str, Any]]) -> str:
    """Fixed-width text table of ``rows``."""
    widths = {c: max(len(c), *(len(str(r[c])) for r in rows)) for c in COMPARE_COLUMNS}
    lines = ["  ".join(c.ljust(widths[c]) for c in COMPARE_COLUMNS)]
    lines.append("  ".join("-" * widths[c] for c in COMPARE_COLUMNS))
    lines += ["  ".join(str(r[c]).ljust(widths[c]) for c in COMPARE_COLUMNS) for r in rows]
    return "\n".join(lines)


def _cmd_compare(scenario: Scenario, seed: int | None, overrides: dict[str, Any], out: Path) -> int:
    from apfplan.output import result_summary, write_json, write_trajectory_csv
    from apfplan.viz import plot_compare

    warm_up()  # keep numba's one-off compilation out of the first planner's time
    results = {name: plan(scenario, name, seed=seed, **overrides) for name in PLANNERS}
    out.mkdir(parents=True, exist_ok=True)
    rows = compare_rows(results)
    with (out / "compare.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COMPARE_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    for name, r in results.items():
        write_trajectory_csv(r, out / f"trajectory-{name}.csv")
    write_json({n: result_summary(r) for n, r in results.items()}, out / "result.json")
    plot_compare(results, scenario, out / "compare.png")
    print(f"scenario {scenario.name}, seed {next(iter(results.values())).seed}")
    print(format_table(rows))
    print(f"wrote {out / 'compare.png'}, {out / 'compare.csv'}")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
