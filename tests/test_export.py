"""Mission export: geodesy round trips, file formats, limits, simplification, result folders."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from apfplan.cli import main
from apfplan.core.geometry import Sphere
from apfplan.core.world import Bounds, World
from apfplan.fleet.swarm import simulate
from apfplan.io.export import (
    CSV_HEADER,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_MISSION,
    FenceCircle,
    FencePolygon,
    Mission,
    MissionError,
    MissionLimits,
    Origin,
    build_mission,
    export_result,
    polyline_distance,
    read_qgc_plan,
    read_wpl,
    simplify,
    write_qgc_plan,
    write_waypoint_csv,
    write_wpl,
)
from apfplan.io.output import fleet_summary, write_fleet_csv, write_json
from apfplan.scenario.schema import load_scenario, save_scenario

ZURICH = Origin(47.397742, 8.545594, 488.0)
ORIGIN_ARG = "47.397742,8.545594,488"

origins = st.builds(
    Origin,
    st.floats(-80.0, 80.0),
    st.floats(-179.0, 179.0),
    st.floats(-100.0, 4000.0),
)


@st.composite
def waypoint_arrays(draw: st.DrawFn) -> np.ndarray:
    """(M, 3) waypoints within 2 km of the origin, 0.5 to 110 m up."""
    m = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-2000.0, 2000.0, (m, 2))
    z = rng.uniform(0.5, 110.0, (m, 1))
    return np.hstack([xy, z])


def _mission(wp: np.ndarray, origin: Origin = ZURICH, **kw: object) -> Mission:
    args: dict[str, object] = {"cruise_speed": 3.0, "acceptance_radius": 0.5, **kw}
    return build_mission(wp, origin, **args)  # type: ignore[arg-type]


def _enu_polygon(x: list[float], y: list[float]) -> FencePolygon:
    """A geofence polygon from local ENU vertices about ZURICH."""
    lat, lon, _ = ZURICH.to_geodetic(np.array(x, float), np.array(y, float), np.zeros(len(x)))
    return FencePolygon(tuple((float(a), float(b)) for a, b in zip(lat, lon, strict=True)))


def _no_nan_constants(name: str) -> float:
    raise AssertionError(f"non-standard JSON constant {name}")


# --------------------------------------------------------------------------- round trips


@given(waypoint_arrays(), origins)
def test_plan_round_trip_within_a_micrometre(
    tmp_path_factory: pytest.TempPathFactory, wp: np.ndarray, origin: Origin
) -> None:
    path = tmp_path_factory.mktemp("plan") / "m.plan"
    write_qgc_plan(_mission(wp, origin), path)
    back = read_qgc_plan(path, origin)
    assert back.shape == wp.shape
    assert np.max(np.abs(back - wp)) < 1e-6


@given(waypoint_arrays(), origins)
def test_wpl_round_trip_within_a_micrometre(
    tmp_path_factory: pytest.TempPathFactory, wp: np.ndarray, origin: Origin
) -> None:
    path = tmp_path_factory.mktemp("wpl") / "m.waypoints"
    write_wpl(_mission(wp, origin), path)
    back = read_wpl(path, origin)
    assert back.shape == wp.shape
    assert np.max(np.abs(back - wp)) < 1e-6


def test_origin_and_enu_axes() -> None:
    lat, lon, alt = ZURICH.to_geodetic([100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 10.0])
    assert lon[0] > ZURICH.lon and lat[0] == pytest.approx(ZURICH.lat, abs=1e-6)  # x east
    assert lat[1] > ZURICH.lat and lon[1] == pytest.approx(ZURICH.lon, abs=1e-9)  # y north
    assert alt[2] == pytest.approx(ZURICH.alt + 10.0)  # z up
    assert Origin.parse(" 47.397742, 8.545594 ,488 ") == ZURICH
    assert Origin.from_mapping({"lat": 47.397742, "lon": 8.545594, "alt": 488}) == ZURICH


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((91.0, 0.0, 0.0), "latitude"),
        ((0.0, -180.5, 0.0), "longitude"),
        ((0.0, 0.0, math.nan), "finite"),
        ((0.0, math.inf, 0.0), "finite"),
    ],
)
def test_origin_is_validated(args: tuple[float, float, float], match: str) -> None:
    with pytest.raises(MissionError, match=match):
        Origin(*args)


@pytest.mark.parametrize("text", ["47,8", "a,b,c", "1,2,3,4"])
def test_origin_parse_rejects_bad_text(text: str) -> None:
    with pytest.raises(MissionError, match="LAT,LON,ALT"):
        Origin.parse(text)


# --------------------------------------------------------------------------- mission content


WP = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 6.0], [10.0, 10.0, 7.0], [0.0, 10.0, 8.0]])


def test_mission_items_follow_mavlink() -> None:
    m = _mission(WP, acceptance_radius=0.7)
    cmds = [it.command for it in m.items]
    assert cmds == [MAV_CMD_NAV_TAKEOFF, MAV_CMD_DO_CHANGE_SPEED, *[16] * 4, MAV_CMD_NAV_LAND]
    takeoff, speed, *wps, land = m.items
    assert takeoff.alt == pytest.approx(5.0) and takeoff.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert speed.frame == MAV_FRAME_MISSION and speed.params[:3] == (1.0, 3.0, -1.0)
    for it, z in zip(wps, WP[:, 2], strict=True):
        assert it.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
        assert it.params[:3] == (0.0, 0.7, 0.0) and math.isnan(it.params[3])
        # above home (on the ground); the tangent plane rises d²/2R (8 µm at 10 m)
        assert it.alt == pytest.approx(z, abs=1e-4)
    assert (land.lat, land.lon, land.alt) == (wps[-1].lat, wps[-1].lon, 0.0)
    assert m.home[2] == pytest.approx(ZURICH.alt, abs=1e-6)


def test_rtl_has_no_position_and_takeoff_altitude_can_be_given() -> None:
    m = _mission(WP, land="rtl", takeoff_alt=12.0, set_speed=False)
    assert [it.command for it in m.items] == [22, 16, 16, 16, 16, MAV_CMD_NAV_RETURN_TO_LAUNCH]
    assert m.items[0].alt == 12.0
    # PX4 accepts RTL only in MAV_FRAME_MISSION
    assert m.items[-1].frame == MAV_FRAME_MISSION and not m.items[-1].has_position
    assert [it.command for it in _mission(WP, land=False).items][-1] == MAV_CMD_NAV_WAYPOINT


def test_plan_file_is_strict_json_with_nulls(tmp_path: Path) -> None:
    fence = _enu_polygon([-5, 15, 15, -5], [-5, -5, 15, 15])  # counter-clockwise
    m = _mission(WP, land="rtl", limits=MissionLimits(geofence=fence))
    path = write_qgc_plan(m, tmp_path / "m.plan", firmware="ardupilot")
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text, parse_constant=_no_nan_constants)
    assert data["fileType"] == "Plan" and data["version"] == 1
    assert data["groundStation"] == "apfplan"
    mission = data["mission"]
    assert mission["version"] == 2 and mission["firmwareType"] == 3
    assert mission["vehicleType"] == 2 and mission["hoverSpeed"] == 3.0
    assert len(mission["plannedHomePosition"]) == 3
    items = mission["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    for it in items:
        assert it["type"] == "SimpleItem" and it["autoContinue"] is True
        assert len(it["params"]) == 7
        if it["command"] in (MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT):
            assert it["params"][3] is None  # yaw unused: NaN in MAVLink
            assert it["AltitudeMode"] == 1 and it["AMSLAltAboveTerrain"] is None
            assert it["Altitude"] == it["params"][6]
    assert data["rallyPoints"] == {"points": [], "version": 2}
    fence_json = data["geoFence"]
    assert fence_json["version"] == 2 and fence_json["circles"] == []
    poly = np.array(fence_json["polygons"][0]["polygon"])
    # clockwise seen from above (QGroundControl's winding): negative shoelace area in
    # (lon, lat) ~ (east, north)
    x, y = poly[:, 1], poly[:, 0]
    assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0
    px4 = json.loads(write_qgc_plan(m, tmp_path / "p.plan").read_text())
    assert px4["mission"]["firmwareType"] == 12


def test_circle_fence_is_written(tmp_path: Path) -> None:
    fence = {"center_lat": ZURICH.lat, "center_lon": ZURICH.lon, "radius": 100.0}
    m = _mission(WP, limits=MissionLimits(geofence=fence))
    data = json.loads(write_qgc_plan(m, tmp_path / "m.plan").read_text())
    circle = data["geoFence"]["circles"][0]
    assert circle == {
        "circle": {"center": [ZURICH.lat, ZURICH.lon], "radius": 100.0},
        "inclusion": True,
        "version": 1,
    }


def test_wpl_loads_with_pymavlink(tmp_path: Path) -> None:
    mavwp = pytest.importorskip("pymavlink.mavwp")
    m = _mission(WP, land="rtl")
    path = write_wpl(m, tmp_path / "m.waypoints")
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert all(len(ln.split("\t")) == 12 for ln in lines[1:])
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(m.items) + 1
    home = loader.wp(0)
    assert (home.seq, home.current, home.frame) == (0, 1, 0)
    assert (home.x, home.y, home.z) == m.home
    for k, it in enumerate(m.items, start=1):
        w = loader.wp(k)
        assert (w.seq, w.command, w.frame, w.autocontinue) == (k, it.command, it.frame, 1)
        assert (w.x, w.y, w.z) == (it.lat, it.lon, it.alt)
        assert w.param2 == (it.params[1] if math.isfinite(it.params[1]) else 0.0)


def test_waypoint_csv(tmp_path: Path) -> None:
    m = _mission(WP, land="rtl")
    lines = write_waypoint_csv(m, tmp_path / "m.csv").read_text().splitlines()
    assert lines[0] == ",".join(CSV_HEADER)
    rows = [ln.split(",") for ln in lines[1:]]
    assert len(rows) == len(m.items) + 1
    assert [int(r[1]) for r in rows[1:]] == [it.command for it in m.items]
    xyz = np.array([[float(v) for v in r[5:8]] for r in rows if r[1] == "16" and r[0] != "0"])
    assert np.max(np.abs(xyz - WP)) < 1e-6
    assert rows[2][2:] == [""] * 6  # the speed change has no position
    home = [float(v) for v in rows[0][5:8]]
    assert home == pytest.approx([0.0, 0.0, 0.0], abs=1e-6)


# --------------------------------------------------------------------------- limits


LEG_FENCE = _enu_polygon(
    # a U opening north, ENU metres: arms x in [0, 10] and [20, 30], base y in [0, 10],
    # arms up to y = 40
    [0, 30, 30, 20, 20, 10, 10, 0],
    [0, 0, 40, 40, 10, 10, 40, 40],
)


@pytest.mark.parametrize(
    ("wp", "limits", "match"),
    [
        (np.tile(WP, (30, 1)), MissionLimits(max_items=100), "more than max_items 100"),
        (WP, MissionLimits(max_alt=7.5), r"item 6 \(waypoint 3\): altitude 8.000 m .* max_alt"),
        (WP, MissionLimits(min_alt=5.5), r"item 1 \(take-off\): altitude 5.000 m .* min_alt"),
        (WP - [0, 0, 5], MissionLimits(), "take-off altitude 0.000 m above home must be > 0"),
        (WP, MissionLimits(max_leg=9.0), r"leg item 3 \(waypoint 0\) -> item 4 .* 10.0"),
        (
            WP,
            MissionLimits(geofence=FenceCircle(ZURICH.lat, ZURICH.lon, 12.0)),
            r"item 5 \(waypoint 2\) is outside the geofence: 14.142 m",
        ),
        (
            # both ends in the U's arms, the leg crosses the gap between them
            np.array([[5.0, 30.0, 5.0], [25.0, 30.0, 5.0]]),
            MissionLimits(geofence=LEG_FENCE),
            r"leg item 3 \(waypoint 0\) -> item 4 \(waypoint 1\) leaves the geofence",
        ),
        (
            np.array([[5.0, 5.0, 5.0], [15.0, 30.0, 5.0]]),
            MissionLimits(geofence=LEG_FENCE),
            r"item 4 \(waypoint 1\) .* outside the geofence polygon",
        ),
    ],
)
def test_limit_violations_raise(wp: np.ndarray, limits: MissionLimits, match: str) -> None:
    with pytest.raises(MissionError, match=match):
        _mission(wp, limits=limits)


def test_legs_inside_a_concave_fence_pass() -> None:
    inside = np.array([[5.0, 30.0, 5.0], [5.0, 5.0, 5.0], [25.0, 5.0, 5.0], [25.0, 30.0, 5.0]])
    _mission(inside, limits=MissionLimits(geofence=LEG_FENCE))
    # RTL flies straight home, across the gap
    with pytest.raises(MissionError, match=r"leg item 6 \(waypoint 3\) -> home"):
        _mission(inside, land="rtl", limits=MissionLimits(geofence=LEG_FENCE))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_items": 0}, "max_items"),
        ({"min_alt": 10.0, "max_alt": 5.0}, "min_alt"),
        ({"max_leg": -1.0}, "max_leg"),
        ({"geofence": {"center_lat": 0.0, "center_lon": 0.0}}, "center_lat"),
        ({"geofence": [(0.0, 0.0), (1.0, 1.0)]}, "at least 3"),
        ({"geofence": {"center_lat": 0.0, "center_lon": 0.0, "radius": 0.0}}, "radius"),
    ],
)
def test_limits_are_validated(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(MissionError, match=match):
        MissionLimits(**kwargs)  # type: ignore[arg-type]


def test_for_firmware_limits() -> None:
    assert MissionLimits.for_firmware("px4").max_items == 500
    assert MissionLimits.for_firmware("ardupilot", max_alt=60).max_items == 700
    with pytest.raises(MissionError, match="unknown firmware"):
        MissionLimits.for_firmware("inav")


# --------------------------------------------------------------------------- simplify


def test_simplify_keeps_ends_and_tolerance() -> None:
    t = np.linspace(0, 2 * np.pi, 400)
    traj = np.column_stack([10 * np.cos(t), 10 * np.sin(t), 5 + t])
    for tol in (0.0, 0.05, 0.5, 3.0):
        wp = simplify(traj, tol)
        assert np.array_equal(wp[0], traj[0]) and np.array_equal(wp[-1], traj[-1])
        assert np.max(polyline_distance(traj, wp)) <= tol + 1e-9
    assert len(simplify(traj, 0.5)) < len(simplify(traj, 0.05)) < len(traj)


def test_simplify_splits_a_leg_that_cuts_an_obstacle() -> None:
    # fly round a sphere at 0.4 m from its surface; a 3 m tolerance alone would go
    # straight through it
    t = np.linspace(0, np.pi, 200)
    traj = np.column_stack([5 - 2.4 * np.cos(t), 5 + 2.4 * np.sin(t), np.full_like(t, 5.0)])
    world = World(Bounds((0, 0, 0), (10, 10, 10)), (Sphere((5, 5, 5), 2.0),), clearance=0.3)
    assert world.path_free(traj)
    assert not world.path_free(simplify(traj, 3.0))
    wp = simplify(traj, 3.0, world=world)
    assert world.path_free(wp)
    assert np.max(polyline_distance(traj, wp)) <= 3.0


def test_simplify_splits_long_legs() -> None:
    traj = np.column_stack([np.linspace(0, 50, 501), np.zeros(501), np.full(501, 5.0)])
    assert len(simplify(traj, 0.1)) == 2
    wp = simplify(traj, 0.1, max_leg=12.0)
    assert np.max(np.linalg.norm(np.diff(wp, axis=0), axis=1)) <= 12.0
    assert np.array_equal(wp[[0, -1]], traj[[0, -1]])
    _mission(wp, limits=MissionLimits(max_leg=12.0))  # builds


def test_simplify_refuses_a_trajectory_that_is_not_clear() -> None:
    world = World(Bounds((0, 0, 0), (10, 10, 10)), (Sphere((5, 5, 5), 1.0),), clearance=0.1)
    traj = np.array([[1.0, 5, 5], [9.0, 5, 5]])
    with pytest.raises(MissionError, match="samples 0 and 1"):
        simplify(traj, 0.5, world=world)


@st.composite
def clear_problems(draw: st.DrawFn) -> tuple[np.ndarray, World]:
    """A random-walk trajectory and spheres shrunk so that it stays clear of them."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(2, 150))
    steps = rng.normal(0.0, 0.3, (n - 1, 3)) + rng.normal(0.0, 0.2, 3)
    traj = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)]) + 20.0
    clearance = draw(st.floats(0.0, 0.3))
    spheres = []
    for _ in range(draw(st.integers(0, 8))):
        c = traj[rng.integers(n)] + rng.normal(0.0, 1.5, 3)
        gap = float(np.min(polyline_distance(c, traj)))
        r = min(float(rng.uniform(0.2, 2.0)), gap - clearance - 1e-3)
        if r > 0.05:
            spheres.append(Sphere(tuple(c), r))
    world = World(Bounds((0, 0, 0), (40, 40, 40)), tuple(spheres), clearance)
    return traj, world


@given(clear_problems(), st.floats(0.0, 5.0), st.none() | st.floats(0.5, 5.0))
def test_simplify_never_violates_tolerance_or_clearance(
    problem: tuple[np.ndarray, World], tol: float, max_leg: float | None
) -> None:
    traj, world = problem
    assume(world.path_free(traj))
    wp = simplify(traj, tol, world=world, max_leg=max_leg)
    assert np.array_equal(wp[0], traj[0]) and np.array_equal(wp[-1], traj[-1])
    assert np.max(polyline_distance(traj, wp)) <= tol + 1e-9
    assert world.path_free(wp)
    if max_leg is not None:  # split down to the samples' own spacing at most
        longest = max(max_leg, float(np.max(np.linalg.norm(np.diff(traj, axis=0), axis=1))))
        assert np.max(np.linalg.norm(np.diff(wp, axis=0), axis=1)) <= longest
    # waypoints are flown samples, in flight order
    idx = [int(np.flatnonzero(np.all(traj == w, axis=1))[0]) for w in wp]
    assert idx == sorted(idx)


# --------------------------------------------------------------------------- result folders


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("paper")
    assert main(["plan", "paper", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def crossing_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # what `apfplan swarm crossing --duration 20` writes, without the slow animation
    out = tmp_path_factory.mktemp("crossing")
    result = simulate(load_scenario("crossing"), duration=20.0)
    write_fleet_csv(result, out / "trajectory.csv")
    write_json(fleet_summary(result), out / "result.json")
    return out


def _flown(result_dir: Path) -> np.ndarray:
    rows = np.loadtxt(result_dir / "trajectory.csv", delimiter=",", skiprows=1)
    return np.asarray(rows[:, 1:4])


@pytest.mark.parametrize(("fmt", "suffix"), [("qgc-plan", ".plan"), ("wpl", ".waypoints")])
def test_export_a_plan_result(paper_dir: Path, tmp_path: Path, fmt: str, suffix: str) -> None:
    out = tmp_path / f"mission{suffix}"
    assert export_result(paper_dir, fmt, out, tolerance=0.2, origin=ORIGIN_ARG) == [out]
    reader = read_qgc_plan if fmt == "qgc-plan" else read_wpl
    wp = reader(out, ZURICH)
    flown = _flown(paper_dir)
    assert np.allclose(wp[0], flown[0], atol=1e-6) and np.allclose(wp[-1], flown[-1], atol=1e-6)
    assert np.max(polyline_distance(flown, wp)) <= 0.2 + 1e-6
    assert load_scenario("paper").world.path_free(wp)
    assert 2 <= len(wp) < len(flown)


def test_export_defaults_next_to_the_result(paper_dir: Path) -> None:
    (path,) = export_result(paper_dir, "csv", origin=ORIGIN_ARG)
    assert path == paper_dir / "mission.csv" and path.read_text().startswith("index,")
    path.unlink()


def test_export_a_fleet_one_file_per_uav(crossing_dir: Path, tmp_path: Path) -> None:
    paths = export_result(crossing_dir, "qgc-plan", tmp_path, origin=ORIGIN_ARG, land="rtl")
    assert [p.name for p in paths] == ["mission-uav00.plan", "mission-uav01.plan"]
    rows = np.loadtxt(crossing_dir / "trajectory.csv", delimiter=",", skiprows=1)
    for k, path in enumerate(paths):
        wp = read_qgc_plan(path, ZURICH)
        flown = rows[rows[:, 1] == k, 2:5]
        assert np.allclose(wp[0], flown[0], atol=1e-6)
        assert np.allclose(wp[-1], flown[-1], atol=1e-6)


def test_origin_from_the_scenario(paper_dir: Path, tmp_path: Path) -> None:
    scenario = load_scenario("paper")
    data = scenario.to_dict()
    data["meta"] = {**data.get("meta", {}), "origin": {"lat": 47.4, "lon": 8.5, "alt": 400.0}}
    path = tmp_path / "paper.json"
    path.write_text(json.dumps(data))
    (out,) = export_result(paper_dir, "wpl", tmp_path / "m.waypoints", scenario=str(path))
    wp = read_wpl(out, Origin(47.4, 8.5, 400.0))
    assert np.allclose(wp[0], _flown(paper_dir)[0], atol=1e-6)


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, "no geodetic origin .* --origin LAT,LON,ALT"),
        ({"origin": ORIGIN_ARG, "limits": MissionLimits(max_alt=5.0)}, "max_alt 5"),
        ({"origin": ORIGIN_ARG, "limits": MissionLimits(max_items=4)}, "max_items 4"),
        ({"origin": ORIGIN_ARG, "scenario": "crossing"}, "is scenario 'crossing'"),
        ({"origin": ORIGIN_ARG, "firmware": "inav"}, "unknown firmware"),
        ({"origin": "1,2"}, "LAT,LON,ALT"),
    ],
)
def test_export_errors_write_nothing(
    paper_dir: Path, tmp_path: Path, kwargs: dict[str, object], match: str
) -> None:
    before = _files(paper_dir)
    with pytest.raises(MissionError, match=match):
        export_result(paper_dir, "qgc-plan", tmp_path / "out" / "m.plan", **kwargs)  # type: ignore[arg-type]
    assert _files(tmp_path) == [] and _files(paper_dir) == before


def test_fleet_limit_violation_writes_no_file(crossing_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(MissionError, match=r"uav 0: .*max_alt 4"):
        export_result(
            crossing_dir, "wpl", tmp_path, origin=ORIGIN_ARG, limits=MissionLimits(max_alt=4.0)
        )
    assert _files(tmp_path) == []


def test_export_refuses_failed_runs_and_other_folders(paper_dir: Path, tmp_path: Path) -> None:
    failed = tmp_path / "failed"
    failed.mkdir()
    (failed / "trajectory.csv").write_text((paper_dir / "trajectory.csv").read_text())
    summary = json.loads((paper_dir / "result.json").read_text())
    (failed / "result.json").write_text(json.dumps({**summary, "status": "stuck"}))
    with pytest.raises(MissionError, match=r"uav 0 \(stuck\)"):
        export_result(failed, "wpl", origin=ORIGIN_ARG)
    assert export_result(failed, "wpl", origin=ORIGIN_ARG, allow_unreached=True)
    with pytest.raises(MissionError, match="no such file"):
        export_result(tmp_path / "nothing", "wpl", origin=ORIGIN_ARG)
    with pytest.raises(MissionError, match="unknown format"):
        export_result(paper_dir, "kml", origin=ORIGIN_ARG)


def test_saved_scenario_round_trip_keeps_meta_origin(tmp_path: Path) -> None:
    # the origin lives in meta for now: it must survive save/load unchanged
    scenario = load_scenario("paper")
    data = scenario.to_dict()
    data["meta"] = {"origin": {"lat": 1.0, "lon": 2.0, "alt": 3.0}}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    loaded = load_scenario(str(path))
    save_scenario(loaded, tmp_path / "t.yaml")
    again = load_scenario(str(tmp_path / "t.yaml"))
    assert Origin.from_mapping(again.meta["origin"]) == Origin(1.0, 2.0, 3.0)
