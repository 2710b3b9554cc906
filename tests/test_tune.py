"""Parameter tuning: factors, scores, searches, executors and the files written."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from apfplan.bench.runners import resolved_params
from apfplan.bench.tune import (
    PARAMETERS,
    RunRecord,
    SearchSpace,
    TuneResult,
    blend_crossover,
    default_candidate,
    evaluate,
    ga_shape,
    gaussian_mutation,
    genetic,
    load_sets,
    objective_key,
    overrides_for,
    random_search,
    score_runs,
    tournament,
    tune,
)
from apfplan.core.params import PlannerParams
from apfplan.scenario.schema import load_scenario
from apfplan.scenario.types import Scenario

PAPER = load_sets(["paper"], 0)


def _history(result: TuneResult) -> list[dict[str, Any]]:
    """The history without its (machine-dependent) time column."""
    return [{k: v for k, v in row.items() if k != "median_time_s"} for row in result.history_rows()]


# --------------------------------------------------------------------------- factors


def test_default_candidate_gives_the_derived_defaults() -> None:
    scenario = load_sets(["trap"], 0)[0]
    base = resolved_params(scenario, {})
    overrides = overrides_for(scenario, default_candidate())
    assert overrides == {name: base.to_dict()[name] for name in ("scale", *PARAMETERS)}
    assert resolved_params(scenario, overrides) == base


def test_factors_scale_every_map_and_keep_the_vehicle() -> None:
    small, big = load_sets(["paper"], 0)[0], load_sets(["urban"], 0)[0]
    for scenario in (small, big):
        base = resolved_params(scenario, {})
        radius = float(base.vehicle.speed or 0) / float(base.vehicle.max_turn_rate or 1)
        o = overrides_for(scenario, {"speed": 2.0, "rho0": 0.5, "k_rep": 3.0})
        assert o["speed"] == pytest.approx(2.0 * float(base.vehicle.speed or 0))
        assert o["rho0"] == pytest.approx(0.5 * float(base.field.rho0 or 0))
        assert o["k_rep"] == pytest.approx(3.0 * float(base.field.k_rep or 0))
        # the turn radius is the vehicle's, whatever the speed and rho0 factors
        assert o["speed"] / o["max_turn_rate"] == pytest.approx(radius)
        tuned = resolved_params(scenario, o)
        assert tuned.vehicle.scale == base.vehicle.scale and tuned.vehicle.dt == pytest.approx(
            float(base.vehicle.dt or 0) / 2
        )
        o = overrides_for(scenario, {"speed": 2.0, "max_turn_rate": 2.0})
        assert o["speed"] / o["max_turn_rate"] == pytest.approx(radius / 2.0)
        PlannerParams.from_mapping({**scenario.planner, **o})


def test_bad_candidates_and_spaces_are_rejected() -> None:
    with pytest.raises(ValueError, match="unknown tuned parameter"):
        overrides_for(PAPER[0], {"dt": 2.0})
    with pytest.raises(ValueError, match="> 0"):
        overrides_for(PAPER[0], {"speed": 0.0})
    with pytest.raises(ValueError, match="low <= 1 <= high"):
        SearchSpace(rho0=(1.5, 2.0))
    with pytest.raises(ValueError, match="low <= 1 <= high"):
        SearchSpace(k_att=(0.0, 2.0))


def test_score_orders_success_then_length() -> None:
    names = ["a", "a", "b", "b"]
    # scenario a: one success of length 3; b: two of 1 -> mean of scenario means = 2
    records = [
        RunRecord(True, 3.0, 0.1),
        RunRecord(False, math.nan, 0.2),
        RunRecord(True, 1.0, 0.3),
        RunRecord(True, 1.0, 0.4),
    ]
    score = score_runs(records, names)
    assert score.success == 0.75
    assert score.mean_length == pytest.approx(2.0)
    assert score.median_time == pytest.approx(0.25)
    assert score.n_runs == 4
    none = score_runs([RunRecord(False, math.nan, 0.1)], ["a"])
    assert none.mean_length == math.inf
    assert objective_key(score) < objective_key(none)
    longer_but_surer = score_runs([RunRecord(True, 5.0, 0.1)] * 4, names)
    assert objective_key(longer_but_surer) < objective_key(score)


# --------------------------------------------------------------------------- operators

ranges = st.tuples(st.floats(0.05, 1.0), st.floats(1.0, 20.0))


@st.composite
def spaces(draw: st.DrawFn) -> SearchSpace:
    return SearchSpace(**{name: draw(ranges) for name in PARAMETERS})


def _inside(space: SearchSpace, x: np.ndarray) -> bool:
    return bool(np.all(x >= space.log_low) and np.all(x <= space.log_high))


@given(
    space=spaces(),
    seed=st.integers(0, 2**32 - 1),
    alpha=st.floats(0.0, 3.0),
    rate=st.floats(0.0, 1.0),
    scale=st.floats(0.0, 5.0),
)
def test_ga_operators_stay_in_the_space(
    space: SearchSpace, seed: int, alpha: float, rate: float, scale: float
) -> None:
    rng = np.random.default_rng(seed)
    a, b = space.sample(rng, 2)
    child = blend_crossover(a, b, rng, space, alpha)
    assert _inside(space, child)
    mutant = gaussian_mutation(child, rng, space, rate, scale)
    assert _inside(space, mutant)
    assert space.contains(space.candidate(mutant))
    # folding is the identity inside the space
    np.testing.assert_allclose(space.fold(a), a, rtol=0, atol=1e-12)


@given(space=spaces(), x=st.lists(st.floats(-50, 50), min_size=6, max_size=6))
def test_fold_maps_anything_into_the_space(space: SearchSpace, x: list[float]) -> None:
    folded = space.fold(np.array(x))
    assert _inside(space, folded)
    assert space.contains(space.candidate(folded))


def test_tournament_prefers_the_best() -> None:
    keys = [(-1.0, 2.0), (-1.0, 1.5), (-0.5, 1.0)]
    rng = np.random.default_rng(0)
    picks = [tournament(keys, rng, 3) for _ in range(200)]
    assert picks.count(1) > picks.count(0) > picks.count(2)
    assert tournament(keys, rng, 50) == 1


def test_ga_shape_fits_the_budget() -> None:
    for budget in (2, 3, 10, 40, 100, 500):
        population, generations = ga_shape(budget)
        assert 2 <= population <= budget
        assert population + (generations - 1) * (population - 1) <= budget


# --------------------------------------------------------------------------- searches


def test_random_search_is_deterministic_and_never_worse_than_defaults() -> None:
    first = random_search(PAPER, 5, seeds=1, rng_seed=7, executor="serial")
    again = random_search(PAPER, 5, seeds=1, rng_seed=7, executor="serial")
    assert _history(first) == _history(again)
    assert len(first.history) == 5
    assert first.history[0].factors == default_candidate()
    assert first.default_score == first.history[0].score
    keys = [objective_key(row.score) for row in first.history]
    assert objective_key(first.score) == min(keys) <= objective_key(first.default_score)
    other = random_search(PAPER, 5, seeds=1, rng_seed=8, executor="serial")
    assert _history(other)[1:] != _history(first)[1:]
    # evaluate() scores the default on the same runs
    alone = evaluate(default_candidate(), PAPER, 1, executor="serial")
    assert alone.success == first.default_score.success
    assert alone.mean_length == first.default_score.mean_length


def test_genetic_is_deterministic_and_keeps_its_elite() -> None:
    scenarios = load_sets(["trap"], 0)[:2]
    first = genetic(scenarios, 4, 3, seeds=1, rng_seed=3, executor="serial")
    again = genetic(scenarios, 4, 3, seeds=1, rng_seed=3, executor="serial")
    assert _history(first) == _history(again)
    assert first.history[0].factors == default_candidate()
    assert [row.generation for row in first.history[:4]] == [0, 0, 0, 0]
    assert 4 < len(first.history) <= 4 + 2 * 3
    assert all(first.space.contains(row.factors) for row in first.history)
    # the elite is carried over, not run again: at most population - 1 new per generation
    for generation in (1, 2):
        assert 1 <= sum(r.generation == generation for r in first.history) <= 3
    assert objective_key(first.score) <= objective_key(first.default_score)


def test_serial_and_process_executors_agree() -> None:
    serial = random_search(PAPER, 3, seeds=1, rng_seed=1, executor="serial")
    pool = random_search(PAPER, 3, seeds=1, rng_seed=1, executor="process", workers=2)
    assert _history(serial) == _history(pool)


# --------------------------------------------------------------------------- files


def test_tune_writes_history_best_and_valid_scenarios(tmp_path: Path) -> None:
    result = tune(["paper"], "ga", budget=6, n_seeds=1, out_dir=tmp_path, executor="serial")
    with (tmp_path / "history.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(result.history)
    assert [float(rows[i]["rho0"]) for i in range(len(rows))] == [
        row.factors["rho0"] for row in result.history
    ]
    best = yaml.safe_load((tmp_path / "best.yaml").read_text(encoding="utf-8"))
    scenario: Scenario = PAPER[0]
    assert best["planner"] == result.planner_block(scenario)
    PlannerParams.from_mapping(best["planner"])
    factors = yaml.safe_load((tmp_path / "factors.yaml").read_text(encoding="utf-8"))
    assert factors["factors"] == result.factors
    assert factors["method"] == "ga"
    tuned = load_scenario(tmp_path / "scenarios" / "paper.yaml")
    assert tuned.planner == result.planner_block(scenario)
    assert resolved_params(tuned, {}) == resolved_params(scenario, result.overrides(scenario))


def test_tune_rejects_unknown_sets_and_methods() -> None:
    with pytest.raises(ValueError, match="unknown scenario set"):
        tune(["nowhere"], "random", budget=2, n_seeds=1, executor="serial")
    with pytest.raises(ValueError, match="unknown tuning method"):
        tune(["paper"], "grid", budget=2, n_seeds=1, executor="serial")  # type: ignore[arg-type]
