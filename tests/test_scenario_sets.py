"""Benchmark scenario sets: urban, trap, MovingAI voxel files, named sets."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from apfplan.core.geometry import Box, Cylinder
from apfplan.core.result import Status
from apfplan.planning.planners import plan
from apfplan.scenario.hard_sets import HARD_SETS
from apfplan.scenario.schema import parse_scenario
from apfplan.scenario.sets import (
    SETS,
    make_voxel_maze,
    octile3d,
    read_voxel_map,
    read_voxel_scenarios,
    trap,
    urban,
    voxel_boxes,
    voxel_distances,
    voxel_scenario,
    write_voxel_map,
    write_voxel_scenarios,
)
from apfplan.scenario.types import Scenario


def _validates(s: Scenario) -> None:
    again = parse_scenario(s.to_dict(), "x")
    assert dataclasses.replace(again, source=s.source) == s
    assert s.world.points_free([s.start, s.goal]).all()


# --------------------------------------------------------------------------- urban


def test_urban_deterministic_and_valid() -> None:
    assert urban(3) == urban(3)
    assert urban(3).obstacles != urban(4).obstacles
    _validates(urban(3))


def test_urban_layout() -> None:
    s = urban(0)
    buildings = [o for o in s.obstacles if isinstance(o, Box)]
    poles = [o for o in s.obstacles if isinstance(o, Cylinder)]
    assert len(buildings) == 25 and len(poles) == 40
    assert all(10.0 <= b.max[2] <= 55.0 and b.min[2] == 0.0 for b in buildings)
    assert all(0.2 <= p.radius <= 0.4 for p in poles)
    assert 5.0 <= s.start[2] <= 10.0 and 5.0 <= s.goal[2] <= 10.0
    # streets between neighbouring buildings (same row of blocks) are 8 to 12 m wide
    by_cell = sorted(buildings, key=lambda b: (b.min[1], b.min[0]))
    for row in range(5):
        cells = sorted(by_cell[5 * row : 5 * row + 5], key=lambda b: b.min[0])
        gaps = [b.min[0] - a.max[0] for a, b in itertools.pairwise(cells)]
        assert all(8.0 <= g <= 12.0 for g in gaps)
    # poles stand in the streets: their foot is outside every building
    world = dataclasses.replace(s, obstacles=tuple(buildings)).world
    feet = [(p.center[0], p.center[1], 0.5) for p in poles]
    assert (world.signed_distance(feet)[0] > 1.0).all()


# --------------------------------------------------------------------------- trap


@pytest.mark.parametrize("kind", ["u", "cup"])
def test_trap_deterministic_valid_and_blocking(kind: Literal["u", "cup"]) -> None:
    s = trap(0, kind)
    assert s == trap(0, kind)
    assert len(s.obstacles) == (3 if kind == "u" else 5)
    _validates(s)
    assert not s.world.segments_free(s.start, s.goal)[0]
    # the goal lies behind the trap on the start-goal line
    assert s.start[1:] == s.goal[1:] and s.goal[0] > max(
        o.max[0] for o in s.obstacles if isinstance(o, Box)
    )


@pytest.mark.parametrize("kind", ["u", "cup"])
def test_traditional_apf_is_trapped(kind: Literal["u", "cup"]) -> None:
    assert plan(trap(0, kind), "traditional").status is not Status.REACHED


def test_improved_escapes_the_u_trap() -> None:
    assert plan(trap(0, "u"), "improved").status is Status.REACHED


def test_trap_rejects_unknown_kind() -> None:
    with pytest.raises(ValueError, match="kind"):
        trap(0, "v")  # type: ignore[arg-type]


# --------------------------------------------------------------------------- voxel files


def test_voxel_map_round_trip(tmp_path: Path) -> None:
    blocked = {(0, 0, 0), (3, 1, 2), (1, 1, 1), (2, 1, 1)}
    write_voxel_map(tmp_path / "m.3dmap", blocked, (4, 3, 3))
    dims, cells = read_voxel_map(tmp_path / "m.3dmap")
    assert dims == (4, 3, 3)
    assert {tuple(c) for c in cells.tolist()} == blocked and cells.shape == (4, 3)
    # an array gives the same file
    write_voxel_map(tmp_path / "a.3dmap", np.array(sorted(blocked)), (4, 3, 3))
    assert (tmp_path / "a.3dmap").read_text() == (tmp_path / "m.3dmap").read_text()
    write_voxel_map(tmp_path / "e.3dmap", set(), (2, 2, 2))
    dims, cells = read_voxel_map(tmp_path / "e.3dmap")
    assert dims == (2, 2, 2) and cells.shape == (0, 3)
    assert voxel_boxes(cells) == []


def test_voxel_scen_round_trip(tmp_path: Path) -> None:
    problems = [((0, 0, 0), (3, 2, 1), 4.242640687, 1.0), ((1, 2, 0), (0, 0, 2), 3.5, 1.125)]
    write_voxel_scenarios(tmp_path / "s.3dscen", problems, map_name="m.3dmap")
    assert read_voxel_scenarios(tmp_path / "s.3dscen") == problems


def test_voxel_scen_header_optional(tmp_path: Path) -> None:
    (tmp_path / "s.3dscen").write_text("0 0 0 1 1 1 1.7320508 1\n")
    assert read_voxel_scenarios(tmp_path / "s.3dscen") == [((0, 0, 0), (1, 1, 1), 1.7320508, 1.0)]


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("voxel 4 4\n", 1),
        ("voxels 4 4 4\n", 1),
        ("voxel 4 4 4\n0 0 0\n1 1\n", 3),
        ("voxel 4 4 4\n\n0 0 a\n", 3),
        ("voxel 4 4 4\n0 0 4\n", 2),
        ("voxel 4 4 4\n1.5 0 0\n", 2),
    ],
)
def test_malformed_voxel_map(tmp_path: Path, text: str, line: int) -> None:
    path = tmp_path / "bad.3dmap"
    path.write_text(text)
    with pytest.raises(ValueError, match=rf"bad\.3dmap, line {line}:"):
        read_voxel_map(path)


def test_empty_voxel_map(tmp_path: Path) -> None:
    (tmp_path / "empty.3dmap").write_text("\n")
    with pytest.raises(ValueError, match=r"empty\.3dmap: empty"):
        read_voxel_map(tmp_path / "empty.3dmap")


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("version 1\n0 0 0 1 1 1 1.7 1\n0 0 0 1 1 1 1.7\n", 3),
        ("version 1\n0 0 0 1 1 1 1.7 1\nfoo\n", 3),
        ("0 0 0.5 1 1 1 1.7 1\n", 1),
        ("version 1\nmap.3dmap\n0 0 0 1 1 1 nan 1\n", 3),
    ],
)
def test_malformed_voxel_scen(tmp_path: Path, text: str, line: int) -> None:
    path = tmp_path / "bad.3dscen"
    path.write_text(text)
    with pytest.raises(ValueError, match=rf"bad\.3dscen, line {line}:"):
        read_voxel_scenarios(path)


def test_voxel_scen_without_problems(tmp_path: Path) -> None:
    (tmp_path / "none.3dscen").write_text("version 1\n")
    with pytest.raises(ValueError, match="no scenario lines"):
        read_voxel_scenarios(tmp_path / "none.3dscen")


# --------------------------------------------------------------------------- Dijkstra


def test_octile3d() -> None:
    assert octile3d((0, 0, 0), (3, 2, 1)) == pytest.approx(math.sqrt(3) + math.sqrt(2) + 1)


def test_dijkstra_free_grid_is_octile() -> None:
    free = np.ones((4, 3, 2), dtype=bool)
    dist = voxel_distances(free, (0, 0, 0))
    for cell in np.ndindex(free.shape):
        assert dist[cell] == pytest.approx(octile3d((0, 0, 0), cell))


def test_dijkstra_hand_computed_detour() -> None:
    # 3 x 3 x 1 with (1, 0) and (1, 1) blocked: every diagonal past the wall would cut
    # the corner of (1, 1), so (0,0) -> (0,1) -> (0,2) -> (1,2) -> (2,2) -> (2,1) -> (2,0)
    free = np.ones((3, 3, 1), dtype=bool)
    free[1, 0, 0] = free[1, 1, 0] = False
    dist = voxel_distances(free, (0, 0, 0))
    assert dist[2, 0, 0] == pytest.approx(6.0)
    assert math.isinf(dist[1, 0, 0])
    # a second layer lets it hop over; the diagonals would cut the corner of (1, 0, 0),
    # so (0,0,0) -> (0,0,1) -> (1,0,1) -> (2,0,1) -> (2,0,0)
    free2 = np.ones((3, 3, 2), dtype=bool)
    free2[1, 0, 0] = free2[1, 1, 0] = False
    assert voxel_distances(free2, (0, 0, 0))[2, 0, 0] == pytest.approx(4.0)


# --------------------------------------------------------------------------- voxel scenarios


def test_make_voxel_maze_deterministic(tmp_path: Path) -> None:
    m1, s1 = make_voxel_maze(1, folder=tmp_path / "a", n_scenarios=3)
    m2, s2 = make_voxel_maze(1, folder=tmp_path / "b", n_scenarios=3)
    assert m1.read_text() == m2.read_text() and s1.read_text() == s2.read_text()
    dims, blocked = read_voxel_map(m1)
    free = np.ones(dims, dtype=bool)
    free[tuple(blocked.T)] = False
    for start, goal, length, ratio in read_voxel_scenarios(s1):
        assert voxel_distances(free, start)[goal] == pytest.approx(length)
        assert ratio == pytest.approx(length / octile3d(start, goal))
        assert ratio >= 1.0 - 1e-9


def test_voxel_scenario_boxes_keep_exactly_the_blocked_voxels(tmp_path: Path) -> None:
    map_path, scen_path = make_voxel_maze(2, dims=(10, 8, 6), fill=0.3, folder=tmp_path)
    s = voxel_scenario(map_path, scen_path, 0, voxel_size=0.5, clearance=0.1)
    _validates(s)
    dims, blocked = read_voxel_map(map_path)
    assert len(s.obstacles) < len(blocked)  # runs along x were merged
    grid = np.zeros(dims, dtype=bool)
    grid[tuple(blocked.T)] = True
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 1.0, (4000, 3)) * np.array(dims) * 0.5
    cell = np.floor(pts / 0.5).astype(int)
    keep = np.all(np.abs(pts / 0.5 - np.round(pts / 0.5)) > 1e-6, axis=1)  # not on a face
    pts, cell = pts[keep], cell[keep]
    boxes = [o for o in s.obstacles if isinstance(o, Box)]
    lo = np.array([b.min for b in boxes])
    hi = np.array([b.max for b in boxes])
    inside = np.any(np.all((pts[:, None] > lo) & (pts[:, None] < hi), axis=2), axis=1)
    assert np.array_equal(inside, grid[tuple(cell.T)])
    start, goal, length, _ = read_voxel_scenarios(scen_path)[0]
    assert s.start == tuple((c + 0.5) * 0.5 for c in start)
    assert s.goal == tuple((c + 0.5) * 0.5 for c in goal)
    assert s.meta["optimal_length"] == pytest.approx(0.5 * length)
    assert s.bounds.max == (5.0, 4.0, 3.0)


def test_voxel_scenario_rejects_blocked_start(tmp_path: Path) -> None:
    write_voxel_map(tmp_path / "m.3dmap", {(0, 0, 0)}, (3, 3, 3))
    write_voxel_scenarios(tmp_path / "s.3dscen", [((0, 0, 0), (2, 2, 2), 3.0, 1.0)])
    with pytest.raises(ValueError, match=r"start .* is blocked"):
        voxel_scenario(tmp_path / "m.3dmap", tmp_path / "s.3dscen", 0)
    with pytest.raises(ValueError, match="no scenario 1"):
        voxel_scenario(tmp_path / "m.3dmap", tmp_path / "s.3dscen", 1)


# --------------------------------------------------------------------------- sets


def test_sets_names() -> None:
    basic = {"paper", "forest-20", "forest-60", "forest-150", "urban", "trap", "voxel"}
    assert set(SETS) == basic | set(HARD_SETS)


@pytest.mark.parametrize("name", sorted(SETS))
def test_sets_deterministic_and_valid(name: str) -> None:
    scenarios = SETS[name](0)
    assert 1 <= len(scenarios) <= 5
    assert scenarios == SETS[name](0)
    assert len({s.name for s in scenarios}) == len(scenarios)
    for s in scenarios:
        _validates(s)
