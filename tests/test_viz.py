"""Figures of real planning results: files are written and are valid PNGs."""

from __future__ import annotations

import struct
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from apfplan.core.geometry import Box, Cylinder, ShapeArrays, Sphere
from apfplan.core.result import PlanResult
from apfplan.core.world import Bounds
from apfplan.io.viz import draw_obstacles, plot_compare, plot_plan
from apfplan.planning.planners import plan
from apfplan.scenario.types import Scenario

PLANNERS = ("traditional", "guided", "improved")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PARAMS = {"k_att": 5, "k_rep": 3, "rho0": 0.5}


def _scenario(obstacles: tuple[Any, ...] = ()) -> Scenario:
    bounds = Bounds((0, 0, 0), (10, 10, 10))
    return Scenario("viz", bounds, (1, 1, 1), (9, 9, 9), 0.1, obstacles, 0, PARAMS)


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    obs = (Sphere((5, 5, 5), 1.0), Box((1, 6, 0), (2, 7, 4)), Cylinder((7, 2), 0.5, 0, 6))
    return _scenario(obs)


@pytest.fixture(scope="module")
def results(scenario: Scenario) -> dict[str, PlanResult]:
    return {name: plan(scenario, name, seed=0) for name in PLANNERS}


def _assert_png(path: Path, min_bytes: int = 10_000) -> None:
    """A real, non-trivial PNG of the expected pixel size (7.5 x 6.5 in at 120 dpi)."""
    assert path.is_file()
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (900, 780)
    assert len(data) > min_bytes


@pytest.mark.parametrize("name", ["guided", "improved"])
def test_plot_plan_with_rrt(
    results: dict[str, PlanResult], scenario: Scenario, tmp_path: Path, name: str
) -> None:
    res = results[name]
    assert res.rrt is not None and len(res.rrt.nodes) > 1
    out = plot_plan(res, scenario, tmp_path / f"{name}.png")
    assert out == tmp_path / f"{name}.png"
    _assert_png(out)


def test_plot_plan_without_rrt(
    results: dict[str, PlanResult], scenario: Scenario, tmp_path: Path
) -> None:
    res = results["traditional"]
    assert res.rrt is None
    _assert_png(plot_plan(res, scenario, str(tmp_path / "traditional.png")))


def test_plot_plan_without_obstacles(tmp_path: Path) -> None:
    sc = _scenario()
    res = plan(sc, "improved", seed=0)
    out = plot_plan(res, sc, tmp_path / "sub" / "dir" / "free.png")  # parents are created
    _assert_png(out, min_bytes=5_000)


def test_plot_compare(results: dict[str, PlanResult], scenario: Scenario, tmp_path: Path) -> None:
    _assert_png(plot_compare(results, scenario, tmp_path / "compare.png"))


def test_plot_compare_other_names(
    results: dict[str, PlanResult], scenario: Scenario, tmp_path: Path
) -> None:
    renamed = {f"variant-{i}": r for i, r in enumerate(results.values())}
    _assert_png(plot_compare(renamed, scenario, tmp_path / "variants.png"))


@dataclass(frozen=True)
class _Foreign:
    """An obstacle of a kind viz does not know: drawn from its shape record."""

    record: ShapeArrays
    kind: str = field(default="foreign")

    def shapes(self) -> ShapeArrays:
        return self.record


def _record(center: list[float], half: list[float], rounding: float, radial: bool) -> ShapeArrays:
    return ShapeArrays(
        np.array([center]), np.array([half]), np.array([rounding]), np.array([radial])
    )


def test_draw_obstacles_adds_surfaces() -> None:
    from matplotlib.figure import Figure

    ax: Any = Figure().add_subplot(projection="3d")
    known = (Sphere((5, 5, 5), 1.0), Box((1, 6, 0), (2, 7, 4)), Cylinder((7, 2), 0.5, 0, 6))
    draw_obstacles(ax, known, alpha=0.3)
    assert len(ax.collections) == 4  # sphere, box, cylinder side + caps
    foreign = [
        _Foreign(_record([1, 1, 1], [0, 0, 0], 0.5, False)),  # sphere
        _Foreign(_record([2, 2, 2], [0.5, np.inf, 1.0], 0.0, True)),  # cylinder
        _Foreign(_record([3, 3, 3], [0.5, 0.5, 0.5], 0.1, False)),  # rounded box
    ]
    draw_obstacles(ax, foreign)  # type: ignore[arg-type]
    assert len(ax.collections) == 4 + 4


def test_import_is_lazy() -> None:
    code = "import sys, apfplan.io.viz; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_field_slice_figure(tmp_path: Path) -> None:
    from apfplan.io.viz import plot_field_slice, slice_axes
    from apfplan.scenario.schema import load_scenario

    sc = load_scenario("paper")
    origin, e1, e2 = slice_axes(sc)
    assert np.array_equal(origin, sc.start_array)
    assert abs(float(e1 @ e2)) < 1e-12 and np.isclose(np.linalg.norm(e2), 1.0)
    out = plot_field_slice(sc, tmp_path / "field.png", resolution=60)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
