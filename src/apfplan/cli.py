"""Command line: parse -> load -> run -> write. No planning logic lives here.

Commands: ``plan`` (one UAV, one planner), ``compare`` (the paper's three planners as
written, the traditional field with apfplan's heading vehicle, and apfplan's
``improved``, on one scenario), ``swarm`` (a fleet, :func:`apfplan.fleet.swarm.simulate`),
``export``, ``view``, ``bench`` (planners side by side, :mod:`apfplan.bench`) and
``tune`` (parameter search).

Exit status: 0 when the goal was reached (``plan``), the comparison ran (``compare``)
or every UAV reached its goal (``swarm``), 1 when planning failed, 2 on bad input
(message on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from apfplan._version import __version__
from apfplan.bench.command import add_bench_parser, add_tune_parser, choice, cmd_bench, cmd_tune
from apfplan.core.errors import InputError, ScenarioError
from apfplan.core.params import REMOVED, ParameterError, PlannerParams, did_you_mean
from apfplan.core.result import Metrics, PlanResult
from apfplan.io.output import prepare_out
from apfplan.planning.planners import PLANNERS, as_written, plan, vehicle_model
from apfplan.scenario.schema import load_scenario, parse_yaml_value
from apfplan.scenario.types import Scenario

if TYPE_CHECKING:
    from apfplan.fleet.swarm import FleetResult

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

COMPARE_COLUMNS = (
    "planner", "vehicle", "status", "length_m", "min_clearance_m", "turns", "time_ms",
)  # fmt: skip
#: ``compare``'s runs in order: (name of the run, planner, with the paper's mechanisms
#: only, parameters under the user's ``--set``). The first three are the paper's
#: Figure 5 as written; the fourth flies the first one's field with apfplan's heading
#: vehicle, so the table tells the field's part from the kinematics'
COMPARE_RUNS: tuple[tuple[str, str, bool, dict[str, Any]], ...] = (
    ("traditional", "traditional", True, {}),
    ("guided", "guided", True, {}),
    ("paper", "paper", True, {}),
    ("traditional-heading", "traditional", True, {
        "vehicle": "heading", "backward_turn": True, "goal_capture": True, "goal_homing": True,
    }),
    ("improved", "improved", False, {}),
)  # fmt: skip
COMPARE_LEGEND = (
    "traditional, guided, paper: the paper's three planners as written (every mechanism "
    "beyond it off,\ndocs/model.md); improved: apfplan's. vehicle heading: turns by the "
    "force's normal component alone\n(the paper's); heading+: also apfplan's rules for a "
    "backward force, the goal in the turning circle\nand homing (Readings 9, 15, 19)"
)


def parse_set(items: Sequence[str], flag: str = "--set") -> dict[str, Any]:
    """``key=value`` strings -> overrides; values are read as a scenario file reads them
    (YAML, numbers as in YAML 1.2: ``1e3`` is a float).

    >>> parse_set(["k_att=2.5", "vehicle=gradient", "speed=1e3"])
    {'k_att': 2.5, 'vehicle': 'gradient', 'speed': 1000.0}
    """
    out: dict[str, Any] = {}
    names = PlannerParams.names()
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"{flag} {item!r}: expected key=value")
        if key in REMOVED:
            raise InputError(f"{flag} {key}: removed parameter: {REMOVED[key]}")
        if key not in names:
            raise InputError(f"{flag} {key}: unknown planner parameter{did_you_mean(key, names)}")
        try:
            out[key] = parse_yaml_value(raw) if raw.strip() else None
        except yaml.YAMLError as exc:
            raise InputError(f"{flag} {key}: cannot read value {raw!r}") from exc
    return out


def seed_arg(text: str) -> int:
    """``--seed``: an integer >= 0 of any size (a ``numpy.random.SeedSequence`` entropy)."""
    try:
        value = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {value}")
    return value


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
        p.add_argument(
            "--seed", type=seed_arg, default=None, metavar="N",
            help="random seed, an integer >= 0 (default: the scenario's)",
        )  # fmt: skip
        p.add_argument("--out", type=Path, default=None, help="output folder (default: out/NAME)")
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a planner parameter (repeatable), e.g. --set vehicle=gradient",
        )
        p.add_argument(
            "--view", action="store_true",
            help="also write view.html, the interactive 3D viewer (extra `viewer`; "
            "`apfplan view DIR` writes it later)",
        )  # fmt: skip

    p_plan = sub.add_parser("plan", help="plan one path and write trajectory, result, figure")
    common(p_plan)
    p_plan.add_argument(
        "--planner",
        type=choice(tuple(PLANNERS)),
        metavar="{" + ",".join(PLANNERS) + "}",
        default="improved",
        help="planner (default: %(default)s)",
    )
    p_cmp = sub.add_parser(
        "compare", help="run the paper's three planners as written and apfplan's improved"
    )
    common(p_cmp)
    p_swarm = sub.add_parser(
        "swarm",
        help="fly a fleet scenario and write trajectories, obstacles, result, figure, animation",
    )
    common(p_swarm)
    p_swarm.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="simulated time limit, s (default: max_steps * dt)",
    )
    p_view = sub.add_parser(
        "view", help="write an interactive 3D viewer (one self-contained HTML file)"
    )
    p_view.add_argument("result_dir", type=Path, help="folder written by plan, compare or swarm")
    p_view.add_argument("--out", type=Path, default=None, help="HTML file (default: view.html)")
    p_view.add_argument("--scenario", default=None, help="scenario file or name, if not found")
    p_exp = sub.add_parser(
        "export", help="export a plan/swarm result as a PX4/ArduPilot mission file"
    )
    p_exp.add_argument("result_dir", type=Path, help="folder written by `apfplan plan` or `swarm`")
    p_exp.add_argument(
        "--format", dest="fmt", required=True, choices=("qgc-plan", "wpl", "csv"),
        help="QGroundControl .plan JSON, QGC WPL 110 text, or a waypoint CSV",
    )  # fmt: skip
    p_exp.add_argument(
        "--out", type=Path, default=None,
        help="output file (a folder for fleets; default: in RESULT_DIR)",
    )  # fmt: skip
    p_exp.add_argument(
        "--tolerance", type=float, default=0.5, metavar="M",
        help="max distance of the mission from the flown trajectory, m (default %(default)s)",
    )  # fmt: skip
    p_exp.add_argument("--firmware", choices=("px4", "ardupilot"), default="px4")
    p_exp.add_argument(
        "--origin", default=None, metavar="LAT,LON,ALT",
        help="geodetic origin of the local ENU frame (deg, deg, m AMSL); default: the scenario's",
    )  # fmt: skip
    p_exp.add_argument(
        "--scenario", default=None, metavar="FILE",
        help="the run's scenario (file or built-in name); default: the one result.json names",
    )  # fmt: skip
    p_exp.add_argument(
        "--allow-unreached", action="store_true",
        help="also export UAVs that did not reach their goal (a mission of a failed run)",
    )  # fmt: skip
    p_exp.add_argument(
        "--cruise-speed", type=float, default=None, metavar="M/S",
        help="horizontal speed between waypoints, m/s (default: the run's planner speed)",
    )  # fmt: skip
    p_exp.add_argument(
        "--acceptance-radius", type=float, default=0.5, metavar="M",
        help="waypoint acceptance radius, m (default %(default)s)",
    )  # fmt: skip
    p_exp.add_argument(
        "--takeoff-alt", type=float, default=None, metavar="M",
        help="take-off altitude above home, m (default: the first waypoint's)",
    )  # fmt: skip
    p_exp.add_argument(
        "--end", choices=("land", "rtl", "hold"), default="land",
        help="after the last waypoint: land there, return to launch, or hold (default land)",
    )  # fmt: skip
    p_exp.add_argument(
        "--min-alt", type=float, default=0.0, metavar="M",
        help="lowest allowed altitude above home, m (default %(default)s)",
    )  # fmt: skip
    p_exp.add_argument(
        "--max-alt", type=float, default=120.0, metavar="M",
        help="highest allowed altitude above home, m (default %(default)s)",
    )  # fmt: skip
    p_exp.add_argument(
        "--max-leg", type=float, default=None, metavar="M",
        help="longest allowed leg between waypoints, m (default: no limit)",
    )  # fmt: skip
    p_exp.add_argument(
        "--max-items", type=int, default=None, metavar="N",
        help="most mission items, home included (default: px4 500, ardupilot 700)",
    )  # fmt: skip
    p_exp.add_argument(
        "--geofence", default=None, metavar="FILE|JSON",
        help="inclusion fence replacing the scenario's: a JSON/YAML file or inline JSON, "
        "{center_lat, center_lon, radius} or [[lat, lon], ...]",
    )  # fmt: skip
    add_bench_parser(sub)
    add_tune_parser(sub)
    return parser


def cli_reference() -> str:
    """The CLI reference in Markdown, rendered from the parser itself (``docs/cli.md``).

    Regenerate the file with ``python -m apfplan.cli --reference > docs/cli.md``; a test
    checks that the file matches, so the reference cannot drift from the code.
    """
    parser = build_parser()
    width = {"COLUMNS": "100"}  # argparse wraps help text to the terminal width
    saved = {k: os.environ.get(k) for k in width}
    os.environ.update(width)
    try:
        parts = [
            "# Command-line reference",
            "",
            "Generated from the argument parser (`python -m apfplan.cli --reference`).",
            "Exit status: 0 success (goal reached by every UAV for `plan` and `swarm`),",
            "1 planning failed, 2 bad input (a message on stderr naming the file and field).",
            "",
            "```text",
            parser.format_help().rstrip(),
            "```",
        ]
        actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        for name, sp in actions[0].choices.items():
            parts += ["", f"## apfplan {name}", "", "```text", sp.format_help().rstrip(), "```"]
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return "\n".join(parts) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``apfplan`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.command == "export":
        return _cmd_export(args)
    if args.command == "view":
        return _cmd_view(args)
    if args.command == "bench":
        try:
            params = parse_set(args.params, "--param")
        except InputError as exc:
            print(f"apfplan: error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        return cmd_bench(args, params)
    if args.command == "tune":
        return cmd_tune(args)
    scenario: Scenario | None = None
    overrides: dict[str, Any] = {}
    try:
        scenario = load_scenario(args.scenario)
        overrides = parse_set(args.overrides)
        scenario.planner_params(**overrides)  # validate before running anything
        out = args.out if args.out is not None else Path("out") / scenario.name
        prepare_out(out, "--out" if args.out is not None else "output folder")
        if args.view and importlib.util.find_spec("plotly") is None:
            raise InputError("--view: the viewer needs plotly: pip install 'apfplan[viewer]'")
        if args.command == "swarm":
            from apfplan.fleet.swarm import InfeasibleSeparation

            duration = args.duration
            if duration is not None and not (math.isfinite(duration) and duration > 0):
                raise InputError(f"--duration {duration:g}: must be a number of seconds > 0")
            try:
                return _cmd_swarm(scenario, args.seed, duration, overrides, out, args.view)
            except InfeasibleSeparation as exc:  # an input error found when resolving
                raise ScenarioError(scenario.source, "", str(exc)) from None
        if scenario.is_fleet:
            raise ScenarioError(
                scenario.source,
                "uavs",
                f"fleet scenario ({len(scenario.uavs)} UAVs): use `apfplan swarm`",
            )
        if args.command == "plan":
            return _cmd_plan(scenario, args.planner, args.seed, overrides, out, args.view)
        return _cmd_compare(scenario, args.seed, overrides, out, args.view)
    except (ScenarioError, InputError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ParameterError as exc:
        print(f"apfplan: error: {_parameter_origin(exc, scenario, overrides)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # writing the results
        print(f"apfplan: error: cannot write {exc.filename}: {exc.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _parameter_origin(
    exc: ParameterError, scenario: Scenario | None, overrides: dict[str, Any]
) -> str:
    """Where a bad planner parameter came from: a flag, the scenario file, or derived."""
    if exc.field == "duration":
        return f"--duration {exc.problem}"
    if exc.field in overrides:
        return f"--set {exc}"
    if scenario is not None and exc.field in scenario.planner:
        return f"{scenario.source}: planner.{exc}"
    source = scenario.source if scenario is not None else "parameters"
    return f"{source}: planner.{exc.field} (derived): {exc.problem}"


def _cmd_plan(
    scenario: Scenario,
    planner: str,
    seed: int | None,
    overrides: dict[str, Any],
    out: Path,
    view: bool,
) -> int:
    from apfplan.io.output import (
        result_summary,
        write_json,
        write_preplan_csvs,
        write_trajectory_csv,
    )
    from apfplan.io.viz import plot_plan

    result = plan(scenario, planner, seed=seed, **overrides)
    write_trajectory_csv(result, out / "trajectory.csv")
    write_preplan_csvs(result, out)
    write_json(result_summary(result), out / "result.json")
    plot_plan(result, scenario, out / "plan.png")
    if view:
        _write_view(out)
    m = result.metrics
    # where the route came from: a tree, the APF probe or the overflight (Readings 23-24)
    source = "" if result.rrt is None else f", pre-plan {result.rrt.source}"
    print(
        f"{scenario.name}: {planner} {result.status.value} "
        f"length {m.length:.2f} m, min clearance {m.min_clearance:.3f} m, "
        f"{m.turns} turns, {_clock_text(m)}{source} -> {out}"
    )
    return EXIT_OK if result.reached else EXIT_FAILED


def _clock_text(m: Metrics) -> str:
    """The planning clock for the one-line summary, ms, and numba's one-off work
    (loading the kernels the plan calls from its cache, or compiling them the first
    time: ``Metrics.jit_time``) beside it when the call had any, s."""
    text = f"{1e3 * m.planning_time:.1f} ms"
    if m.jit_time > 0.0:
        text += f" (+{m.jit_time:.2f} s loading or compiling kernels)"
    return text


def _write_view(out: Path) -> None:
    from apfplan.io.viewer import write_view

    write_view(out)


def _cmd_view(args: argparse.Namespace) -> int:
    try:
        from apfplan.io.viewer import ViewerError, write_view

        path = write_view(args.result_dir, args.out, args.scenario)
    except (ImportError, ViewerError, ScenarioError, OSError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(path)
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from apfplan.io.export import Land, MissionError, MissionLimits, export_result, load_geofence

    # flag -> (value, bound, the bound itself allowed, unit); every number must be finite
    numbers = {
        "--tolerance": (args.tolerance, 0.0, True, "m"),
        "--acceptance-radius": (args.acceptance_radius, 0.0, False, "m"),
        "--takeoff-alt": (args.takeoff_alt, 0.0, False, "m"),
        "--cruise-speed": (args.cruise_speed, 0.0, False, "m/s"),
        "--min-alt": (args.min_alt, -math.inf, False, "m"),
        "--max-alt": (args.max_alt, -math.inf, False, "m"),
        "--max-leg": (args.max_leg, 0.0, False, "m"),
    }
    try:
        for flag, (value, lo, inclusive, unit) in numbers.items():
            if value is None:
                continue
            if not math.isfinite(value):
                raise InputError(f"{flag} {value}: must be a finite number ({unit})")
            if value < lo or (value == lo and not inclusive):
                side = ">=" if inclusive else ">"
                raise InputError(f"{flag} {value:g}: must be {side} {lo:g} {unit}")
        if args.min_alt >= args.max_alt:
            raise InputError(
                f"--min-alt {args.min_alt:g} must be below --max-alt {args.max_alt:g} (m)"
            )
        if args.max_items is not None and args.max_items < 2:
            raise InputError(f"--max-items {args.max_items}: must be >= 2 (home and one more)")
        try:
            fence = None if args.geofence is None else load_geofence(args.geofence)
        except MissionError as exc:
            raise InputError(f"--geofence {exc}") from None
        extra = {} if args.max_items is None else {"max_items": args.max_items}
        limits = MissionLimits.for_firmware(
            args.firmware, min_alt=args.min_alt, max_alt=args.max_alt, max_leg=args.max_leg,
            **extra,
        )  # fmt: skip
        land: Land = "rtl" if args.end == "rtl" else args.end == "land"
        paths = export_result(
            args.result_dir,
            args.fmt,
            args.out,
            tolerance=args.tolerance,
            firmware=args.firmware,
            origin=args.origin,
            limits=limits,
            scenario=args.scenario,
            cruise_speed=args.cruise_speed,
            acceptance_radius=args.acceptance_radius,
            takeoff_alt=args.takeoff_alt,
            land=land,
            allow_unreached=args.allow_unreached,
            geofence=fence,
        )
    except (InputError, MissionError, OSError) as exc:
        print(f"apfplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for p in paths:
        print(p)
    return EXIT_OK


def compare_rows(results: dict[str, PlanResult]) -> list[dict[str, Any]]:
    """One table row per run (the columns of :data:`COMPARE_COLUMNS`): its planner and
    the vehicle model it flew (:func:`apfplan.planning.planners.vehicle_model`)."""
    return [
        {
            "planner": r.planner,
            "vehicle": vehicle_model(r.params),
            "status": r.status.value,
            "length_m": round(r.metrics.length, 3),
            "min_clearance_m": round(r.metrics.min_clearance, 4),
            "turns": r.metrics.turns,
            "time_ms": round(1e3 * r.metrics.planning_time, 2),
        }
        for r in results.values()
    ]


def format_table(rows: list[dict[str, Any]]) -> str:
    """Fixed-width text table of ``rows``."""
    widths = {c: max(len(c), *(len(str(r[c])) for r in rows)) for c in COMPARE_COLUMNS}
    lines = ["  ".join(c.ljust(widths[c]) for c in COMPARE_COLUMNS)]
    lines.append("  ".join("-" * widths[c] for c in COMPARE_COLUMNS))
    lines += ["  ".join(str(r[c]).ljust(widths[c]) for c in COMPARE_COLUMNS) for r in rows]
    return "\n".join(lines)


def _cmd_compare(
    scenario: Scenario, seed: int | None, overrides: dict[str, Any], out: Path, view: bool
) -> int:
    from apfplan.io.output import (
        result_summary,
        write_json,
        write_preplan_csvs,
        write_trajectory_csv,
    )
    from apfplan.io.viz import plot_compare, plot_field_slice

    results: dict[str, PlanResult] = {}
    for name, planner, paper_only, extra in COMPARE_RUNS:
        given = {**extra, **overrides}
        if paper_only:
            given = as_written(scenario, **given)
        results[name] = plan(scenario, planner, seed=seed, **given)
    rows = compare_rows(results)
    with (out / "compare.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COMPARE_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    for name, r in results.items():
        write_trajectory_csv(r, out / f"trajectory-{name}.csv")
        write_preplan_csvs(r, out, f"-{name}")
    write_json({n: result_summary(r) for n, r in results.items()}, out / "result.json")
    plot_compare(results, scenario, out / "compare.png")
    plot_field_slice(
        scenario,
        out / "field.png",
        results["traditional"].params,
        {n: r.positions for n, r in results.items()},
    )
    if view:
        _write_view(out)
    print(f"scenario {scenario.name}, seed {next(iter(results.values())).seed}")
    print(format_table(rows))
    print(COMPARE_LEGEND)
    print(f"wrote {out / 'compare.png'}, {out / 'field.png'}, {out / 'compare.csv'}")
    return EXIT_OK


def _cmd_swarm(
    scenario: Scenario,
    seed: int | None,
    duration: float | None,
    overrides: dict[str, Any],
    out: Path,
    view: bool,
) -> int:
    from apfplan.fleet.swarm import simulate
    from apfplan.fleet.warmup import warm_up
    from apfplan.io.output import (
        fleet_summary,
        write_fleet_csv,
        write_fleet_preplan_csvs,
        write_json,
        write_obstacles_csv,
    )
    from apfplan.io.viz import animate_fleet, plot_fleet

    warm_up()  # keep numba's one-off compilation out of the simulation time
    result = simulate(scenario, seed=seed, duration=duration, **overrides)
    write_fleet_csv(result, out / "trajectory.csv")
    write_fleet_preplan_csvs(result, out)
    write_obstacles_csv(result, out / "obstacles.csv")
    write_json(fleet_summary(result), out / "result.json")
    plot_fleet(result, scenario, out / "swarm.png")
    animate_fleet(result, scenario, out / "swarm.gif")
    if view:
        _write_view(out)
    print(swarm_report(result))
    print(f"wrote {out / 'swarm.png'}, {out / 'swarm.gif'}, {out / 'trajectory.csv'}")
    return EXIT_OK if result.metrics.reached == len(result.statuses) else EXIT_FAILED


def swarm_report(result: FleetResult) -> str:
    """Short text summary of a fleet run (what ``apfplan swarm`` prints)."""
    m = result.metrics
    n = len(result.statuses)
    if math.isfinite(m.min_separation):
        sep = f"{m.min_separation:.3f} m (d_min {result.separation.d_min:g} m)"
    else:
        sep = "n/a"
    rate = m.uav_steps / m.simulation_time if m.simulation_time > 0 else math.inf
    counts: dict[str, int] = {}
    for s in result.statuses:
        counts[s.value] = counts.get(s.value, 0) + 1
    outcome = ", ".join(f"{v} {k}" for k, v in counts.items())
    return "\n".join(
        [
            f"{result.scenario}: seed {result.seed}, {_count(n, 'UAV')}, "
            f"{_count(result.obstacle_positions.shape[1], 'moving obstacle')}, "
            f"{float(result.times[-1]):.1f} s simulated",
            f"reached {m.reached}/{n} ({outcome})",
            f"min separation {sep}, {m.separation_violations} separation violations",
            f"collisions: {m.uav_collisions} UAV-UAV, {m.obstacle_collisions} obstacle "
            f"({m.moving_collisions} moving)",
            f"{rate:,.0f} UAV-steps/s ({m.uav_steps} UAV-steps in {m.simulation_time:.2f} s)",
        ]
    )


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


if __name__ == "__main__":  # pragma: no cover
    if sys.argv[1:] == ["--reference"]:
        sys.stdout.write(cli_reference())
        sys.exit(0)
    sys.exit(main())
