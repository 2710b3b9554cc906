"""Tuning the improved planner's parameters over a scenario set (``apfplan tune``).

Two searches maximise the certified success rate over every (scenario, seed) run of a
set, then minimise the path length: :func:`random_search` and :func:`genetic` (a genetic
algorithm, as the paper's reference [9] uses to tune APF gains). :func:`tune` runs one on
named sets and writes the history, the best ``planner:`` block and tuned scenario files.

Factors, not values
-------------------
Good values scale with the map (a 10 m room and a 1 km city; see
:func:`apfplan.core.params.resolve`), so a candidate is a set of
*multipliers* of each scenario's derived defaults, one per tuned parameter
(:data:`PARAMETERS`): the same candidate applies to every scenario of a set, and the
candidate with every factor 1 is the untuned planner. Factors are searched in log space
(a factor 2 is as far from 1 as a factor 1/2). For a scenario with resolved defaults
``p`` (its own ``planner:`` block on top of the derived values),
:func:`overrides_for` gives

* ``k_att``, ``k_rep``, ``rho0``, ``speed``, ``waypoint_spacing`` -- factor times ``p``;
* ``max_turn_rate`` -- factor times ``p.max_turn_rate * f_speed``: the turn rate
  follows the tuned speed, so its factor sets the turn radius ``v / omega`` relative to
  the vehicle's scale ``L`` (default radius ``L / 2``; factor ``f`` gives ``L / (2 f)``)
  whatever the speed factor. Multiplying the default turn rate alone would let a fast
  candidate turn on a radius larger than the repulsion zone.

The scale ``L`` itself is passed as resolved, so a tuned ``rho0`` changes the fields,
not the vehicle (Reading 17). Everything else (``dt``, ``max_steps``, ``stuck_window``,
the RRT step, ``goal_shield``) stays derived, from ``L``, the tuned ``speed`` and the
tuned ``rho0``. Factors are positive and the defaults are, so every candidate is a
valid :class:`~apfplan.core.params.PlannerParams`.

Objective
---------
Every run is certified (:func:`apfplan.bench.tasks.certify`, exact segment check, with
the goal tolerance). A candidate's :class:`Score` holds its success rate and its mean
normalised length: each certified path's length over the straight start-goal distance,
averaged per scenario, then over the scenarios (so every scenario weighs the same).
:func:`objective_key` orders candidates: higher success first, then shorter. Planning
times are reported but never compared, so a search's choices, and its history apart
from the time column, do not depend on the machine or the executor.

Every run goes through :func:`apfplan.bench.executors.map_ordered` with the module-level
:func:`run_job` on picklable :class:`RunJob` items, so ``serial``, ``process`` and
``dask`` give the same results; each batch (a random search's candidates, a GA
generation) is one call. Run seeds are the benchmark's
(:func:`apfplan.bench.tasks.run_seeds`), every random choice of a search comes from
``numpy.random.default_rng(rng_seed)``, and the default candidate is always evaluated
first, so the best candidate is never worse than the defaults on the tuning runs (ties
keep the earlier candidate).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from apfplan.bench.executors import DaskScheduler, Pool, map_ordered
from apfplan.bench.runners import RunOptions, resolved_params, run
from apfplan.bench.tasks import _warmed_up, certify, run_seeds
from apfplan.core.geometry import FloatArray
from apfplan.scenario.schema import save_scenario
from apfplan.scenario.sets import SETS
from apfplan.scenario.types import Scenario

#: the tuned PlannerParams fields, in the order of a candidate's log-factor vector
PARAMETERS: tuple[str, ...] = (
    "k_att",
    "k_rep",
    "rho0",
    "speed",
    "max_turn_rate",
    "waypoint_spacing",
)
METHODS: tuple[str, ...] = ("random", "ga")
#: history CSV columns, in order (``median_time_s`` is the only machine-dependent one)
HISTORY_COLUMNS: tuple[str, ...] = (
    "method",
    "generation",
    "candidate",
    *PARAMETERS,
    "success",
    "mean_length",
    "median_time_s",
    "n_runs",
)
#: the planner that is tuned
PLANNER = "improved"

Candidate = dict[str, float]
Range = tuple[float, float]


# --------------------------------------------------------------------------- search space


@dataclass(frozen=True)
class SearchSpace:
    """Per-parameter ranges of the factors (multipliers of the derived defaults).

    Every range is ``(low, high)`` with ``0 < low <= 1 <= high`` (dimensionless), searched
    log-uniformly; ``(1, 1)`` keeps a parameter at its default. See the module docstring
    for what each factor multiplies.

    Attributes
    ----------
    k_att : attraction gain factor.
    k_rep : repulsion gain factor (the gain's useful range is wider: default 1/4 to 4).
    rho0 : obstacle influence radius factor.
    speed : cruise speed factor.
    max_turn_rate : turn-rate factor at the candidate's speed: the turn radius is
        ``L / (2 factor)`` for the default planner block (L the vehicle's scale).
    waypoint_spacing : RRT waypoint spacing factor.
    """

    k_att: Range = (0.5, 2.0)
    k_rep: Range = (0.25, 4.0)
    rho0: Range = (0.5, 2.0)
    speed: Range = (0.5, 2.0)
    max_turn_rate: Range = (0.5, 2.0)
    waypoint_spacing: Range = (0.5, 2.0)

    def __post_init__(self) -> None:
        for name in PARAMETERS:
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= 1 <= hi):
                raise ValueError(f"{name}: need 0 < low <= 1 <= high, got ({lo:g}, {hi:g})")
            object.__setattr__(self, name, (lo, hi))

    @property
    def ranges(self) -> dict[str, Range]:
        """Parameter name -> (low, high) factor range."""
        return {name: getattr(self, name) for name in PARAMETERS}

    @property
    def log_low(self) -> FloatArray:
        """Natural logs of the low ends, in :data:`PARAMETERS` order."""
        return np.log(np.array([self.ranges[n][0] for n in PARAMETERS], dtype=np.float64))

    @property
    def log_high(self) -> FloatArray:
        """Natural logs of the high ends, in :data:`PARAMETERS` order."""
        return np.log(np.array([self.ranges[n][1] for n in PARAMETERS], dtype=np.float64))

    def sample(self, rng: np.random.Generator, n: int) -> FloatArray:
        """``n`` log-factor vectors drawn log-uniformly, shape (n, len(PARAMETERS))."""
        lo, hi = self.log_low, self.log_high
        return lo + rng.random((n, len(PARAMETERS))) * (hi - lo)

    def fold(self, x: FloatArray) -> FloatArray:
        """Log-factor vectors folded back into the ranges (reflected at the ends)."""
        lo, hi = self.log_low, self.log_high
        width = hi - lo
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.mod(np.asarray(x, dtype=np.float64) - lo, 2.0 * width)
        folded = np.where(width > 0, lo + width - np.abs(t - width), lo)
        return np.clip(folded, lo, hi)

    def candidate(self, x: FloatArray) -> Candidate:
        """The factors of a log-factor vector (clipped to the ranges)."""
        out: Candidate = {}
        for name, value in zip(PARAMETERS, np.asarray(x, dtype=np.float64), strict=True):
            lo, hi = self.ranges[name]
            out[name] = min(max(float(np.exp(value)), lo), hi)
        return out

    def vector(self, candidate: Mapping[str, float]) -> FloatArray:
        """The log-factor vector of a candidate (missing factors: 1)."""
        check_candidate(candidate)
        factors = np.array([float(candidate.get(n, 1.0)) for n in PARAMETERS], dtype=np.float64)
        out: FloatArray = np.log(factors)
        return out

    def contains(self, candidate: Mapping[str, float]) -> bool:
        """True when every factor of ``candidate`` is within its range."""
        ranges = self.ranges
        return all(ranges[n][0] <= float(candidate.get(n, 1.0)) <= ranges[n][1] for n in PARAMETERS)


def default_candidate() -> Candidate:
    """Every factor 1: the untuned planner."""
    return dict.fromkeys(PARAMETERS, 1.0)


def check_candidate(candidate: Mapping[str, float]) -> None:
    """Raise ValueError for an unknown parameter or a factor that is not finite and > 0."""
    for name, value in candidate.items():
        if name not in PARAMETERS:
            raise ValueError(f"unknown tuned parameter '{name}' (choose from {PARAMETERS})")
        if not (math.isfinite(float(value)) and float(value) > 0):
            raise ValueError(f"{name}: a factor must be finite and > 0, got {value!r}")


def overrides_for(scenario: Scenario, candidate: Mapping[str, float]) -> dict[str, float]:
    """Absolute :class:`~apfplan.core.params.PlannerParams` overrides of ``candidate`` on
    ``scenario``.

    Parameters
    ----------
    scenario : the problem; its ``planner:`` block and map size give the defaults.
    candidate : factors by parameter name (missing: 1), dimensionless.

    Returns
    -------
    dict
        ``k_att`` (1/s^2), ``k_rep``, ``rho0`` (m), ``speed`` (m/s), ``max_turn_rate``
        (rad/s) and ``waypoint_spacing`` (m), to pass on top of the scenario's block,
        and the resolved ``scale`` (m), which keeps the vehicle.

    >>> from apfplan.scenario.schema import load_scenario
    >>> o = overrides_for(load_scenario("paper"), {"rho0": 2.0, "speed": 2.0})
    >>> o["scale"], o["rho0"], o["speed"], o["max_turn_rate"]  # radius stays L / 2
    (0.5, 1.0, 2.0, 8.0)
    """
    check_candidate(candidate)
    f = {n: float(candidate.get(n, 1.0)) for n in PARAMETERS}
    base = resolved_params(scenario, {})
    field, vehicle = base.field, base.vehicle
    turn = vehicle.max_turn_rate * f["speed"]
    return {
        "scale": vehicle.scale,
        "k_att": f["k_att"] * field.k_att,
        "k_rep": f["k_rep"] * field.k_rep,
        "rho0": f["rho0"] * field.rho0,
        "speed": f["speed"] * vehicle.speed,
        "max_turn_rate": f["max_turn_rate"] * turn,
        "waypoint_spacing": f["waypoint_spacing"] * base.guidance.waypoint_spacing,
    }


def planner_block(scenario: Scenario, candidate: Mapping[str, float]) -> dict[str, Any]:
    """The ``planner:`` block of ``scenario`` tuned with ``candidate``: its own block with
    the tuned absolute values on top (plain floats, ready for a scenario file)."""
    return {**scenario.planner, **overrides_for(scenario, candidate)}


# --------------------------------------------------------------------------- evaluation


@dataclass(frozen=True)
class RunJob:
    """One improved-planner run of a candidate: picklable, for any executor.

    Attributes
    ----------
    scenario : the problem.
    overrides : absolute planner parameters (from :func:`overrides_for`).
    seed : the run's integer seed.
    """

    scenario: Scenario
    overrides: dict[str, float]
    seed: int


@dataclass(frozen=True)
class RunRecord:
    """What :func:`run_job` returns.

    Attributes
    ----------
    certified : the path reached the goal and passed the exact check.
    length : certified path length over the straight start-goal distance (NaN when not
        certified), dimensionless.
    planning_time : planning wall time, s.
    """

    certified: bool
    length: float
    planning_time: float


def run_job(job: RunJob) -> RunRecord:
    """Run the improved planner for ``job`` and certify its path."""
    _warmed_up()
    scenario = job.scenario
    options = RunOptions(overrides=dict(job.overrides))
    outcome = run(scenario, PLANNER, job.seed, options)
    params = resolved_params(scenario, options.overrides)
    path = np.asarray(outcome.path, dtype=np.float64).reshape(-1, 3)
    ok = bool(outcome.success) and certify(scenario, path, params.guidance.goal_tolerance)
    length = math.nan
    if ok:
        flown = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        straight = float(np.linalg.norm(scenario.goal_array - scenario.start_array))
        length = flown / straight if straight > 0 else math.nan
    return RunRecord(ok, length, float(outcome.planning_time))


@dataclass(frozen=True)
class Score:
    """How a candidate did over every (scenario, seed) run.

    Attributes
    ----------
    success : fraction of certified runs, in [0, 1].
    mean_length : certified path length over the straight start-goal distance, averaged
        per scenario then over the scenarios with a certified run (dimensionless, >= 1;
        ``inf`` when nothing was certified).
    median_time : median planning time over every run, s.
    n_runs : number of runs.
    """

    success: float
    mean_length: float
    median_time: float
    n_runs: int


def objective_key(score: Score) -> tuple[float, float]:
    """Sort key of a score, smaller is better: higher success first, then shorter paths.

    >>> a = Score(1.0, 1.4, 0.01, 4)
    >>> b = Score(0.75, 1.1, 0.01, 4)
    >>> min([b, a], key=objective_key) is a
    True
    """
    return (-score.success, score.mean_length)


def score_runs(records: Sequence[RunRecord], scenario_names: Sequence[str]) -> Score:
    """Aggregate the records of one candidate (``scenario_names[i]`` ran ``records[i]``)."""
    if len(records) != len(scenario_names):
        raise ValueError("one scenario name per record")
    n = len(records)
    per: dict[str, list[float]] = {}
    for record, name in zip(records, scenario_names, strict=True):
        if record.certified:
            per.setdefault(name, []).append(record.length)
    means = [float(np.mean(v)) for v in per.values()]
    return Score(
        success=sum(r.certified for r in records) / n if n else 0.0,
        mean_length=float(np.mean(means)) if means else math.inf,
        median_time=float(np.median([r.planning_time for r in records])) if n else math.nan,
        n_runs=n,
    )


@dataclass(frozen=True)
class _Runs:
    """How candidates are evaluated: the scenarios, their seeds, the executor."""

    scenarios: tuple[Scenario, ...]
    seeds: dict[str, tuple[int, ...]]
    executor: str
    workers: int | None
    scheduler: str | DaskScheduler | None
    progress: bool
    pool: Pool | None = None

    def evaluate(self, candidates: Sequence[Mapping[str, float]]) -> list[Score]:
        """Scores of ``candidates``, all their runs in one :func:`map_ordered` batch."""
        jobs: list[RunJob] = []
        names: list[str] = []
        for candidate in candidates:
            for scenario in self.scenarios:
                overrides = overrides_for(scenario, candidate)
                for seed in self.seeds[scenario.name]:
                    jobs.append(RunJob(scenario, overrides, seed))
                    names.append(scenario.name)
        if self.pool is not None:  # one executor for every batch (GA generations)
            records = self.pool.map(run_job, jobs, self.progress, "runs")
        else:
            records = map_ordered(
                run_job, jobs, self.executor, self.workers, self.scheduler, self.progress, "runs"
            )
        per = len(jobs) // len(candidates) if candidates else 0
        return [
            score_runs(records[i * per : (i + 1) * per], names[i * per : (i + 1) * per])
            for i in range(len(candidates))
        ]


def _runs(
    scenarios: Sequence[Scenario],
    seeds: int,
    root_seed: int,
    executor: str,
    workers: int | None,
    scheduler: str | DaskScheduler | None,
    progress: bool,
) -> _Runs:
    if not scenarios:
        raise ValueError("no scenarios to tune on")
    if seeds < 1:
        raise ValueError("need at least one seed per scenario")
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError("scenario names must be unique")
    return _Runs(
        scenarios=tuple(scenarios),
        seeds={s.name: tuple(run_seeds(root_seed, s.name, seeds)) for s in scenarios},
        executor=executor,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
    )


def evaluate(
    candidate: Mapping[str, float],
    scenarios: Sequence[Scenario],
    seeds: int,
    *,
    root_seed: int = 0,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    progress: bool = False,
) -> Score:
    """Run the improved planner with ``candidate`` on every (scenario, seed) and score it.

    Parameters
    ----------
    candidate : factors by parameter name (missing: 1).
    scenarios : the tuning set (unique names).
    seeds : runs per scenario; their seeds are ``run_seeds(root_seed, name, seeds)``
        (the benchmark's).
    root_seed : root of the run seeds.
    executor, workers, scheduler, progress : as for
        :func:`apfplan.bench.executors.map_ordered`.
    """
    runs = _runs(scenarios, seeds, root_seed, executor, workers, scheduler, progress)
    return runs.evaluate([candidate])[0]


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class HistoryRow:
    """One evaluated candidate.

    Attributes
    ----------
    method : "random" or "ga".
    generation : GA generation (random search: 0).
    candidate : position in the search's evaluation order (0: the default).
    factors : the candidate.
    score : its score.
    """

    method: str
    generation: int
    candidate: int
    factors: Candidate
    score: Score

    def to_dict(self) -> dict[str, Any]:
        """The row as :data:`HISTORY_COLUMNS` -> value."""
        return {
            "method": self.method,
            "generation": self.generation,
            "candidate": self.candidate,
            **{n: self.factors[n] for n in PARAMETERS},
            "success": self.score.success,
            "mean_length": self.score.mean_length,
            "median_time_s": self.score.median_time,
            "n_runs": self.score.n_runs,
        }


@dataclass(frozen=True)
class TuneResult:
    """What a search found.

    Attributes
    ----------
    method : "random" or "ga".
    factors : the best candidate (factors of the derived defaults).
    score : its score.
    default_score : the default candidate's score on the same runs.
    history : every evaluated candidate, in evaluation order.
    space : the search space.
    wall_time : the search's wall time, s.
    """

    method: str
    factors: Candidate
    score: Score
    default_score: Score
    history: tuple[HistoryRow, ...]
    space: SearchSpace = field(default_factory=SearchSpace)
    wall_time: float = 0.0

    @property
    def length_vs_default(self) -> float:
        """The best mean normalised length over the default's (below 1: shorter)."""
        return self.score.mean_length / self.default_score.mean_length

    def overrides(self, scenario: Scenario) -> dict[str, float]:
        """The best candidate's absolute overrides on ``scenario``."""
        return overrides_for(scenario, self.factors)

    def planner_block(self, scenario: Scenario) -> dict[str, Any]:
        """The tuned ``planner:`` block of ``scenario`` (see :func:`planner_block`)."""
        return planner_block(scenario, self.factors)

    def tuned_scenario(self, scenario: Scenario) -> Scenario:
        """``scenario`` with its ``planner:`` block tuned."""
        return dataclasses.replace(scenario, planner=self.planner_block(scenario))

    def history_rows(self) -> list[dict[str, Any]]:
        """The history as plain rows (see :data:`HISTORY_COLUMNS`)."""
        return [row.to_dict() for row in self.history]

    def write_history_csv(self, path: str | Path) -> Path:
        """Write the history as CSV (:data:`HISTORY_COLUMNS`); returns the path."""
        target = Path(path)
        with target.open("w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=list(HISTORY_COLUMNS))
            writer.writeheader()
            for row in self.history_rows():
                writer.writerow({k: _csv_value(v) for k, v in row.items()})
        return target


def _csv_value(value: Any) -> Any:
    return repr(value) if isinstance(value, float) else value


class _Log:
    """Scores evaluated so far, in order, with the best one (ties keep the first)."""

    def __init__(self, method: str, space: SearchSpace) -> None:
        self.method, self.space = method, space
        self.rows: list[HistoryRow] = []
        self.cache: dict[bytes, Score] = {}

    def add(self, generation: int, vectors: FloatArray, scores: Sequence[Score]) -> None:
        for x, score in zip(vectors, scores, strict=True):
            self.cache[_key(x)] = score
            self.rows.append(
                HistoryRow(self.method, generation, len(self.rows), self.space.candidate(x), score)
            )

    def result(self, started: float) -> TuneResult:
        best = min(self.rows, key=lambda r: objective_key(r.score))  # min keeps the first
        return TuneResult(
            method=self.method,
            factors=dict(best.factors),
            score=best.score,
            default_score=self.rows[0].score,
            history=tuple(self.rows),
            space=self.space,
            wall_time=time.perf_counter() - started,
        )


def _key(x: FloatArray) -> bytes:
    return np.ascontiguousarray(x, dtype=np.float64).tobytes()


# --------------------------------------------------------------------------- searches


def random_search(
    scenarios: Sequence[Scenario],
    n_candidates: int,
    seeds: int,
    rng_seed: int,
    *,
    space: SearchSpace | None = None,
    root_seed: int = 0,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    progress: bool = False,
) -> TuneResult:
    """Random search: the default candidate, then log-uniform draws, in one batch.

    Parameters
    ----------
    scenarios : the tuning set (unique names).
    n_candidates : candidates evaluated, the default included (>= 1).
    seeds : runs per scenario (seeds ``run_seeds(root_seed, name, seeds)``).
    rng_seed : seed of the search's ``numpy.random.default_rng``.
    space : factor ranges (None: :class:`SearchSpace` defaults).
    root_seed : root of the run seeds.
    executor, workers, scheduler, progress : see
        :func:`apfplan.bench.executors.map_ordered`.
    """
    if n_candidates < 1:
        raise ValueError("n_candidates must be >= 1")
    started = time.perf_counter()
    space = space or SearchSpace()
    runs = _runs(scenarios, seeds, root_seed, executor, workers, scheduler, progress)
    rng = np.random.default_rng(rng_seed)
    vectors = np.vstack([np.zeros((1, len(PARAMETERS))), space.sample(rng, n_candidates - 1)])
    log = _Log("random", space)
    log.add(0, vectors, runs.evaluate([space.candidate(x) for x in vectors]))
    return log.result(started)


def tournament(keys: Sequence[tuple[float, float]], rng: np.random.Generator, size: int) -> int:
    """Index of the best of ``size`` entries drawn with replacement (ties: lowest index)."""
    drawn = rng.integers(0, len(keys), size)
    return int(min(drawn.tolist(), key=lambda i: (keys[i], i)))


def blend_crossover(
    a: FloatArray, b: FloatArray, rng: np.random.Generator, space: SearchSpace, alpha: float
) -> FloatArray:
    """BLX-alpha in log space: each gene uniform in ``[min - alpha d, max + alpha d]``
    (``d`` the parents' gap), folded back into the space."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    d = hi - lo
    u = rng.random(len(PARAMETERS))
    child = lo - alpha * d + u * (1.0 + 2.0 * alpha) * d
    return space.fold(child)


def gaussian_mutation(
    x: FloatArray, rng: np.random.Generator, space: SearchSpace, rate: float, scale: float
) -> FloatArray:
    """Gaussian mutation in log space: each gene with probability ``rate`` (at least one
    gene always) moves by N(0, (scale * range width)^2), folded back into the space."""
    n = len(PARAMETERS)
    mask = rng.random(n) < rate
    mask[int(rng.integers(0, n))] = True
    width = space.log_high - space.log_low
    step = rng.normal(0.0, 1.0, n) * scale * width
    return space.fold(np.where(mask, x + step, x))


def genetic(
    scenarios: Sequence[Scenario],
    population: int,
    generations: int,
    seeds: int,
    rng_seed: int,
    *,
    space: SearchSpace | None = None,
    elite: int = 1,
    tournament_size: int = 3,
    crossover_rate: float = 0.9,
    blend_alpha: float = 0.5,
    mutation_rate: float | None = None,
    mutation_scale: float = 0.15,
    root_seed: int = 0,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    progress: bool = False,
) -> TuneResult:
    """Genetic algorithm over the log factors.

    Generation 0 is the default candidate plus log-uniform draws. Each later generation
    keeps the ``elite`` best (not re-run) and breeds the rest: two parents by tournament
    selection, blend crossover (BLX-alpha) with probability ``crossover_rate`` (else a
    copy of the first parent), then Gaussian mutation; all in log space and folded into
    the space. A generation's new candidates run in one batch; a child equal to an
    evaluated candidate reuses its score and is not added to the history. Evaluations:
    ``population + (generations - 1) * (population - elite)`` at most.

    Parameters
    ----------
    scenarios : the tuning set (unique names).
    population : candidates per generation (>= 2).
    generations : generations, the first included (>= 1).
    seeds : runs per scenario (seeds ``run_seeds(root_seed, name, seeds)``).
    rng_seed : seed of the search's ``numpy.random.default_rng`` (every random choice).
    space : factor ranges (None: :class:`SearchSpace` defaults).
    elite : best candidates carried over unchanged (0 <= elite < population).
    tournament_size : entries per tournament (>= 1).
    crossover_rate : probability of crossover, in [0, 1].
    blend_alpha : BLX-alpha extension of the parents' interval (>= 0).
    mutation_rate : per-gene mutation probability (None: 1 / number of parameters).
    mutation_scale : mutation standard deviation as a fraction of each log range.
    root_seed : root of the run seeds.
    executor, workers, scheduler, progress : see
        :func:`apfplan.bench.executors.map_ordered`.
    """
    if population < 2 or generations < 1 or not 0 <= elite < population:
        raise ValueError("need population >= 2, generations >= 1, 0 <= elite < population")
    if tournament_size < 1 or not 0 <= crossover_rate <= 1 or blend_alpha < 0:
        raise ValueError("need tournament_size >= 1, 0 <= crossover_rate <= 1, alpha >= 0")
    if mutation_scale < 0:
        raise ValueError("mutation_scale must be >= 0")
    started = time.perf_counter()
    space = space or SearchSpace()
    rate = 1.0 / len(PARAMETERS) if mutation_rate is None else float(mutation_rate)
    with Pool(executor, workers, scheduler) as pool:
        runs = dataclasses.replace(
            _runs(scenarios, seeds, root_seed, executor, workers, scheduler, progress), pool=pool
        )
        return _genetic_loop(
            runs, space, population, generations, rng_seed, elite, tournament_size,
            crossover_rate, blend_alpha, rate, mutation_scale, started,
        )  # fmt: skip


def _genetic_loop(
    runs: _Runs,
    space: SearchSpace,
    population: int,
    generations: int,
    rng_seed: int,
    elite: int,
    tournament_size: int,
    crossover_rate: float,
    blend_alpha: float,
    rate: float,
    mutation_scale: float,
    started: float,
) -> TuneResult:
    rng = np.random.default_rng(rng_seed)
    log = _Log("ga", space)

    pop = np.vstack([np.zeros((1, len(PARAMETERS))), space.sample(rng, population - 1)])
    log.add(0, pop, runs.evaluate([space.candidate(x) for x in pop]))
    scores = [log.cache[_key(x)] for x in pop]
    for generation in range(1, generations):
        keys = [objective_key(s) for s in scores]
        order = sorted(range(population), key=lambda i: (keys[i], i))
        children = [pop[i] for i in order[:elite]]
        while len(children) < population:
            first = pop[tournament(keys, rng, tournament_size)]
            second = pop[tournament(keys, rng, tournament_size)]
            if rng.random() < crossover_rate:
                child = blend_crossover(first, second, rng, space, blend_alpha)
            else:
                child = first.copy()
            children.append(gaussian_mutation(child, rng, space, rate, mutation_scale))
        pop = np.vstack(children)
        new: list[FloatArray] = []
        for x in pop:
            if _key(x) not in log.cache and all(_key(x) != _key(y) for y in new):
                new.append(x)
        if new:
            fresh = np.vstack(new)
            log.add(generation, fresh, runs.evaluate([space.candidate(x) for x in fresh]))
        scores = [log.cache[_key(x)] for x in pop]
    return log.result(started)


# --------------------------------------------------------------------------- tune


def ga_shape(budget: int, elite: int = 1) -> tuple[int, int]:
    """(population, generations) of a GA spending at most ``budget`` evaluations.

    >>> ga_shape(40)
    (8, 5)
    """
    if budget < 2:
        raise ValueError("a GA needs a budget of at least 2 evaluations")
    population = min(budget, max(4, min(24, budget // 5)))
    generations = 1 + (budget - population) // (population - elite)
    return population, generations


def load_sets(set_names: Iterable[str], root_seed: int) -> list[Scenario]:
    """The scenarios of the named sets (:data:`apfplan.scenario.sets.SETS`), each once."""
    out: list[Scenario] = []
    for name in set_names:
        if name not in SETS:
            raise ValueError(f"unknown scenario set '{name}' (choose from {', '.join(SETS)})")
        for scenario in SETS[name](root_seed):
            if all(s.name != scenario.name for s in out):
                out.append(scenario)
    return out


def tune(
    set_names: Sequence[str],
    method: Literal["random", "ga"],
    budget: int,
    n_seeds: int,
    root_seed: int = 0,
    out_dir: str | Path | None = None,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | DaskScheduler | None = None,
    progress: bool = False,
    space: SearchSpace | None = None,
) -> TuneResult:
    """Tune the improved planner on named scenario sets; write the results.

    Parameters
    ----------
    set_names : names in :data:`apfplan.scenario.sets.SETS`, generated with
        ``root_seed``.
    method : "random" (``budget`` candidates) or "ga" (shape from :func:`ga_shape`).
    budget : candidate evaluations (each runs every scenario ``n_seeds`` times).
    n_seeds : runs per scenario; seeds ``run_seeds(root_seed, name, n_seeds)``.
    root_seed : seed of the sets, the runs and the search.
    out_dir : where to write (None: nothing is written): ``history.csv``; ``best.yaml``
        (the ``planner:`` block for the first scenario, factors and scores as comments);
        ``factors.yaml`` (factors, scores, settings); ``scenarios/NAME.yaml``, every
        scenario with its tuned ``planner:`` block (validated as it is written).
    executor, workers, scheduler, progress : see
        :func:`apfplan.bench.executors.map_ordered`.
    space : factor ranges (None: :class:`SearchSpace` defaults).
    """
    if method not in METHODS:
        raise ValueError(f"unknown tuning method '{method}' (choose from {', '.join(METHODS)})")
    scenarios = load_sets(set_names, root_seed)
    common: dict[str, Any] = {
        "space": space,
        "root_seed": root_seed,
        "executor": executor,
        "workers": workers,
        "scheduler": scheduler,
        "progress": progress,
    }
    if method == "random":
        result = random_search(scenarios, budget, n_seeds, root_seed, **common)
    else:
        population, generations = ga_shape(budget)
        result = genetic(scenarios, population, generations, n_seeds, root_seed, **common)
    if out_dir is not None:
        write_outputs(result, scenarios, Path(out_dir), list(set_names), budget, n_seeds, root_seed)
    return result


def write_outputs(
    result: TuneResult,
    scenarios: Sequence[Scenario],
    out_dir: Path,
    set_names: list[str],
    budget: int,
    n_seeds: int,
    root_seed: int,
) -> list[Path]:
    """Write ``history.csv``, ``best.yaml``, ``factors.yaml`` and ``scenarios/*.yaml``
    (see :func:`tune`); returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [result.write_history_csv(out_dir / "history.csv")]
    summary = {
        "method": result.method,
        "sets": set_names,
        "budget": budget,
        "n_seeds": n_seeds,
        "root_seed": root_seed,
        "evaluated": len(result.history),
        "factors": {n: float(v) for n, v in result.factors.items()},
        "score": _score_dict(result.score),
        "default_score": _score_dict(result.default_score),
        "space": {n: list(r) for n, r in result.space.ranges.items()},
    }
    factors_path = out_dir / "factors.yaml"
    factors_path.write_text(yaml.safe_dump(summary, sort_keys=False), encoding="utf-8")
    files.append(factors_path)
    first = scenarios[0]
    s, d = result.score, result.default_score
    header = [
        f"# apfplan tune ({result.method}, sets {', '.join(set_names)}): the improved planner's",
        f"# tuned planner block for scenario {first.name}; other scenarios: scenarios/*.yaml.",
        "# factors of the derived defaults: "
        + ", ".join(f"{n} {v:.4g}" for n, v in result.factors.items()),
        f"# success {s.success:.1%} (defaults {d.success:.1%}), mean length / straight line "
        f"{s.mean_length:.4g} (defaults {d.mean_length:.4g}) over {s.n_runs} runs",
    ]
    best_path = out_dir / "best.yaml"
    body = yaml.safe_dump({"planner": result.planner_block(first)}, sort_keys=False)
    best_path.write_text("\n".join(header) + "\n" + body, encoding="utf-8")
    files.append(best_path)
    folder = out_dir / "scenarios"
    folder.mkdir(exist_ok=True)
    for scenario in scenarios:
        path = folder / f"{_file_stem(scenario.name)}.yaml"
        save_scenario(result.tuned_scenario(scenario), path)
        files.append(path)
    return files


def _score_dict(score: Score) -> dict[str, Any]:
    return {
        "success": score.success,
        "mean_length": score.mean_length,
        "median_time_s": score.median_time,
        "n_runs": score.n_runs,
    }


def _file_stem(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name) or "scenario"
