"""Mission export: a flown trajectory -> a PX4 / ArduPilot mission file.

The pipeline (:func:`export_result` runs all of it on an ``apfplan plan`` or
``apfplan swarm`` result folder):

1. :func:`simplify` reduces the flown trajectory (the ``dt``-spaced samples of
   ``trajectory.csv``) to few waypoints: every sample stays within ``tolerance`` m of the
   waypoint polyline, and, given the scenario's world, every new leg is clear of the
   static obstacles by the scenario's clearance (exact segment test).
2. :func:`build_mission` turns local waypoints into a MAVLink mission: home, take-off,
   a speed change, one ``MAV_CMD_NAV_WAYPOINT`` per waypoint, land or return to launch.
   Every limit of :class:`MissionLimits` (item count, altitudes, leg length, geofence)
   is checked here, so a mission that exists is one that may be written.
3. A writer: :func:`write_qgc_plan` (QGroundControl ``.plan``), :func:`write_wpl`
   (``QGC WPL 110`` text, what MAVProxy and Mission Planner load) or
   :func:`write_waypoint_csv` (a table for people and spreadsheets).

Coordinates: the scenario frame is local ENU, x = east, y = north, z = up, metres,
relative to a geodetic :class:`Origin` (degrees, metres). ``z = 0`` is taken to be the
ground: the vehicle's home is on the ground below the first waypoint, and mission
altitudes are relative to it. Geodesy is :mod:`pymap3d` (WGS84); the origin's altitude is
passed through as the ellipsoid height, which only shifts absolute altitudes (the home's)
by the local geoid offset, never the relative ones that the mission flies. ENU is the
tangent plane at the origin, so a point ``d`` m away sits about ``d**2 / (2 R)`` higher
above the ellipsoid than its ``z`` says (8 mm at 100 m, 8 cm at 1 km): mission altitudes
carry that, and the readers undo it exactly.

Every problem is raised as :class:`MissionError` (a ``ValueError``) before any file is
written.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np
import pymap3d  # type: ignore[import-untyped]
from numpy.typing import ArrayLike

from apfplan.core.errors import ScenarioError
from apfplan.core.geometry import FloatArray
from apfplan.core.world import World
from apfplan.io.resultdir import ResultDir, ResultDirError, Trajectory, check_scenario, read_result
from apfplan.scenario.types import Scenario

# --------------------------------------------------------------------------- MAVLink ids

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178

MAV_FRAME_GLOBAL = 0  # altitude AMSL (the home line of a WPL file)
MAV_FRAME_MISSION = 2  # no position (PX4 rejects RTL or a speed change in any other frame)
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3  # altitude above home

MAV_TYPE_QUADROTOR = 2

#: ``firmware`` name -> MAV_AUTOPILOT id (the ``.plan`` ``firmwareType``)
FIRMWARE_TYPES: dict[str, int] = {"px4": 12, "ardupilot": 3}
#: export format -> file suffix
FORMATS: dict[str, str] = {"qgc-plan": ".plan", "wpl": ".waypoints", "csv": ".csv"}
#: mission storage of each firmware, items (see :class:`MissionLimits`)
MAX_ITEMS: dict[str, int] = {"px4": 500, "ardupilot": 700}

Firmware = Literal["px4", "ardupilot"]
Land = bool | Literal["rtl"]

_NAN = math.nan
_WPL_HEADER = "QGC WPL 110"
CSV_HEADER = ("index", "command", "lat", "lon", "alt", "x", "y", "z")


class MissionError(ValueError):
    """A mission that cannot be built or written; the message says which item or leg,
    which limit and the value."""


# --------------------------------------------------------------------------- origin


def _finite(value: object, what: str) -> float:
    """``value`` as a float, or MissionError unless it is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise MissionError(f"{what} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise MissionError(f"{what} must be a finite number, got {out}")
    return out


def _check_latlon(lat: float, lon: float, what: str) -> None:
    if not -90.0 <= lat <= 90.0:
        raise MissionError(f"{what} latitude must be in [-90, 90] degrees, got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise MissionError(f"{what} longitude must be in [-180, 180] degrees, got {lon}")


@dataclass(frozen=True)
class Origin:
    """Geodetic position of the scenario frame's origin (x = y = z = 0).

    ``lat``, ``lon`` in degrees (WGS84), ``alt`` in metres above mean sea level: the
    ground level at the origin.

    >>> o = Origin(47.397742, 8.545594, 488.0)
    >>> lat, lon, alt = o.to_geodetic(100.0, 0.0, 0.0)
    >>> round(float(lon - o.lon), 6) > 0  # east is east
    True
    >>> bool(np.allclose(o.to_enu(lat, lon, alt), [100.0, 0.0, 0.0], atol=1e-6))
    True
    """

    lat: float
    lon: float
    alt: float

    def __post_init__(self) -> None:
        lat = _finite(self.lat, "origin lat")
        lon = _finite(self.lon, "origin lon")
        alt = _finite(self.alt, "origin alt")
        _check_latlon(lat, lon, "origin")
        object.__setattr__(self, "lat", lat)
        object.__setattr__(self, "lon", lon)
        object.__setattr__(self, "alt", alt)

    @classmethod
    def parse(cls, text: str) -> Origin:
        """``"LAT,LON,ALT"`` (degrees, degrees, metres AMSL), as given on a command line."""
        parts = [p.strip() for p in text.split(",")]
        if len(parts) != 3:
            raise MissionError(f"origin {text!r}: expected LAT,LON,ALT (3 numbers)")
        try:
            lat, lon, alt = (float(p) for p in parts)
        except ValueError:
            raise MissionError(f"origin {text!r}: expected LAT,LON,ALT (3 numbers)") from None
        return cls(lat, lon, alt)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], what: str = "origin") -> Origin:
        """``{lat, lon, alt}`` (a scenario's ``origin``)."""
        if not isinstance(data, Mapping):
            raise MissionError(f"{what} must be a mapping {{lat, lon, alt}}, got {data!r}")
        keys = {"lat", "lon", "alt"}
        if set(data) != keys:
            raise MissionError(
                f"{what} must have exactly the keys lat, lon, alt; got {', '.join(map(str, data))}"
            )
        return cls(
            _finite(data["lat"], f"{what}.lat"),
            _finite(data["lon"], f"{what}.lon"),
            _finite(data["alt"], f"{what}.alt"),
        )

    def to_geodetic(
        self, x: ArrayLike, y: ArrayLike, z: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Local ENU (m) -> latitude, longitude (degrees), altitude (m), element-wise."""
        lat, lon, alt = pymap3d.enu2geodetic(
            np.asarray(x, np.float64),
            np.asarray(y, np.float64),
            np.asarray(z, np.float64),
            self.lat,
            self.lon,
            self.alt,
        )
        return _f64(lat), _f64(lon), _f64(alt)

    def to_enu(
        self, lat: ArrayLike, lon: ArrayLike, alt: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Latitude, longitude (degrees), altitude (m) -> local ENU (m), element-wise."""
        e, n, u = pymap3d.geodetic2enu(
            np.asarray(lat, np.float64),
            np.asarray(lon, np.float64),
            np.asarray(alt, np.float64),
            self.lat,
            self.lon,
            self.alt,
        )
        return _f64(e), _f64(n), _f64(u)


def _f64(value: Any) -> FloatArray:
    return np.asarray(value, dtype=np.float64)


def as_origin(value: Origin | Mapping[str, Any] | str) -> Origin:
    """An :class:`Origin` from itself, a ``{lat, lon, alt}`` mapping or ``"LAT,LON,ALT"``."""
    if isinstance(value, Origin):
        return value
    if isinstance(value, str):
        return Origin.parse(value)
    return Origin.from_mapping(value)


# --------------------------------------------------------------------------- limits


@dataclass(frozen=True)
class FenceCircle:
    """Inclusion geofence: a circle, centre in degrees, ``radius`` in metres."""

    center_lat: float
    center_lon: float
    radius: float

    def __post_init__(self) -> None:
        lat = _finite(self.center_lat, "geofence center_lat")
        lon = _finite(self.center_lon, "geofence center_lon")
        radius = _finite(self.radius, "geofence radius")
        _check_latlon(lat, lon, "geofence centre")
        if radius <= 0:
            raise MissionError(f"geofence radius must be > 0 m, got {radius}")
        object.__setattr__(self, "center_lat", lat)
        object.__setattr__(self, "center_lon", lon)
        object.__setattr__(self, "radius", radius)


@dataclass(frozen=True)
class FencePolygon:
    """Inclusion geofence: a simple polygon of ``(lat, lon)`` vertices, degrees (>= 3)."""

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        out: list[tuple[float, float]] = []
        for i, v in enumerate(self.vertices):
            if not isinstance(v, Sequence) or isinstance(v, str) or len(v) != 2:
                raise MissionError(f"geofence vertex {i} must be (lat, lon), got {v!r}")
            lat = _finite(v[0], f"geofence vertex {i} lat")
            lon = _finite(v[1], f"geofence vertex {i} lon")
            _check_latlon(lat, lon, f"geofence vertex {i}")
            out.append((lat, lon))
        if len(out) < 3:
            raise MissionError(f"a geofence polygon needs at least 3 vertices, got {len(out)}")
        object.__setattr__(self, "vertices", tuple(out))


Geofence = FenceCircle | FencePolygon
#: what :class:`MissionLimits` accepts as ``geofence`` (normalised to :data:`Geofence`)
GeofenceLike = Geofence | Mapping[str, float] | Sequence[Sequence[float]]


def parse_geofence(value: object) -> Geofence | None:
    """A geofence from ``{center_lat, center_lon, radius}`` or ``[(lat, lon), ...]``."""
    if value is None or isinstance(value, FenceCircle | FencePolygon):
        return value
    if isinstance(value, Mapping):
        value = cast(Mapping[str, Any], value)
        keys = {"center_lat", "center_lon", "radius"}
        if set(value) != keys:
            raise MissionError(
                "a circle geofence needs exactly the keys center_lat, center_lon, radius; "
                f"got {', '.join(map(str, value))}"
            )
        return FenceCircle(value["center_lat"], value["center_lon"], value["radius"])
    if isinstance(value, Sequence) and not isinstance(value, str):
        return FencePolygon(tuple(cast(Sequence[tuple[float, float]], value)))
    raise MissionError(
        "geofence must be a circle {center_lat, center_lon, radius} or a polygon "
        f"[[lat, lon], ...], got {value!r}"
    )


#: a geofence file larger than this is refused unread, bytes
MAX_GEOFENCE_BYTES = 1024**2


def load_geofence(text: str) -> Geofence:
    """A geofence from inline JSON (``text`` starts with ``{`` or ``[``) or from a JSON or
    YAML file named by ``text``: a circle ``{center_lat, center_lon, radius}`` (degrees,
    m), a polygon ``[[lat, lon], ...]`` (degrees), or either in the scenario file's form
    ``{circle: {...}}`` / ``{polygon: [...]}``. Raises :class:`MissionError` naming the
    file (or ``inline JSON``)."""
    import yaml

    inline = text.lstrip().startswith(("{", "["))
    where = "inline JSON" if inline else text
    if inline:
        source = text
    else:
        path = Path(text)
        try:
            if path.is_dir():
                raise MissionError(f"{where}: a folder, not a geofence file")
            if not path.is_file():
                raise MissionError(f"{where}: no such file")
            if path.stat().st_size > MAX_GEOFENCE_BYTES:
                raise MissionError(f"{where}: more than {MAX_GEOFENCE_BYTES} bytes")
            source = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise MissionError(f"{where}: cannot read: {exc}") from None
    try:
        value = json.loads(source) if inline else yaml.safe_load(source)
    except json.JSONDecodeError as exc:
        raise MissionError(
            f"{where}: line {exc.lineno}, column {exc.colno}: not valid JSON ({exc.msg})"
        ) from None
    except (yaml.YAMLError, RecursionError) as exc:
        problem = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise MissionError(f"{where}: not valid JSON or YAML ({problem})") from None
    if isinstance(value, Mapping) and len(value) == 1:
        (key, inner), *_ = value.items()
        if key in ("circle", "polygon"):  # the scenario file's form
            value = inner
    try:
        fence = parse_geofence(value)
    except MissionError as exc:
        raise MissionError(f"{where}: {exc}") from None
    if fence is None:
        raise MissionError(f"{where}: empty; expected a circle or a polygon")
    return fence


@dataclass(frozen=True)
class MissionLimits:
    """What a mission may not exceed; :func:`build_mission` refuses to build one that does.

    Attributes
    ----------
    max_items : most mission items the vehicle stores, counting the home position. PX4
        stores 500; ArduPilot about 700 (board dependent), and ArduPilot, when uploaded
        more than it can store, silently overwrites the last waypoint with the next, so
        the mission it flies is not the one planned: that is why we refuse instead.
        :meth:`for_firmware` gives each firmware's number.
    min_alt, max_alt : allowed altitude of take-off and every waypoint above home, m
        (120 m is the usual legal ceiling for small UAVs).
    max_leg : longest allowed leg between consecutive waypoints, m (None: unlimited).
    geofence : None, or an inclusion fence: a circle ``{center_lat, center_lon, radius}``
        or a polygon ``[(lat, lon), ...]``. Every position of the mission (home,
        waypoints, landing) and every leg between them must lie inside; legs are checked
        exactly in the local ENU plane (a polygon: both ends inside and no edge crossed).
    """

    max_items: int = 500
    min_alt: float = 0.0
    max_alt: float = 120.0
    max_leg: float | None = None
    geofence: GeofenceLike | None = None

    def __post_init__(self) -> None:
        if isinstance(self.max_items, bool) or not isinstance(self.max_items, int):
            raise MissionError(f"max_items must be an integer, got {self.max_items!r}")
        if self.max_items < 1:
            raise MissionError(f"max_items must be >= 1, got {self.max_items}")
        lo, hi = _finite(self.min_alt, "min_alt"), _finite(self.max_alt, "max_alt")
        if not lo < hi:
            raise MissionError(f"min_alt ({lo} m) must be < max_alt ({hi} m)")
        object.__setattr__(self, "min_alt", lo)
        object.__setattr__(self, "max_alt", hi)
        if self.max_leg is not None:
            leg = _finite(self.max_leg, "max_leg")
            if leg <= 0:
                raise MissionError(f"max_leg must be > 0 m, got {leg}")
            object.__setattr__(self, "max_leg", leg)
        object.__setattr__(self, "geofence", parse_geofence(self.geofence))

    @property
    def fence(self) -> Geofence | None:
        """The normalised geofence."""
        return cast("Geofence | None", self.geofence)

    @classmethod
    def for_firmware(cls, firmware: str, **overrides: Any) -> MissionLimits:
        """Defaults with the firmware's ``max_items`` (PX4 500, ArduPilot 700)."""
        _check_firmware(firmware)
        return cls(**{"max_items": MAX_ITEMS[firmware], **overrides})


def _check_firmware(firmware: str) -> None:
    if firmware not in FIRMWARE_TYPES:
        raise MissionError(
            f"unknown firmware {firmware!r}; expected one of {', '.join(FIRMWARE_TYPES)}"
        )


# --------------------------------------------------------------------------- simplify


def _segment_distance(q: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """(K,) distance from points ``q`` (K, 3) to the segment ``a``-``b``."""
    d = b - a
    den = float(d @ d)
    if den == 0.0:
        return np.asarray(np.linalg.norm(q - a, axis=1), dtype=np.float64)
    t = np.clip(((q - a) @ d) / den, 0.0, 1.0)
    return np.asarray(np.linalg.norm(q - (a + t[:, None] * d), axis=1), dtype=np.float64)


def polyline_distance(points: ArrayLike, polyline: ArrayLike) -> FloatArray:
    """(K,) distance from each point to the nearest leg of ``polyline`` (M, 3), m."""
    q = np.atleast_2d(np.asarray(points, dtype=np.float64))
    p = np.atleast_2d(np.asarray(polyline, dtype=np.float64))
    if len(p) == 1:
        return np.asarray(np.linalg.norm(q - p[0], axis=1), dtype=np.float64)
    a, b = p[:-1], p[1:]  # (L, 3)
    d = b - a
    den = np.sum(d * d, axis=1)
    rel = q[:, None, :] - a[None, :, :]  # (K, L, 3)
    t = np.divide(
        np.sum(rel * d[None], axis=2), den[None], out=np.zeros((len(q), len(a))), where=den > 0
    )
    t = np.clip(t, 0.0, 1.0)
    near = a[None] + t[..., None] * d[None]
    return np.asarray(np.min(np.linalg.norm(q[:, None, :] - near, axis=2), axis=1))


def _rdp(p: FloatArray, lo: int, hi: int, tolerance: float) -> list[int]:
    """Ramer-Douglas-Peucker on ``p[lo..hi]``: sorted kept indices, ``lo`` and ``hi`` included.

    Every sample between two kept indices is within ``tolerance`` of their segment.
    """
    kept = {lo, hi}
    stack = [(lo, hi)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        dist = _segment_distance(p[a + 1 : b], p[a], p[b])
        k = int(np.argmax(dist))
        if dist[k] > tolerance:
            m = a + 1 + k
            kept.add(m)
            stack += [(a, m), (m, b)]
    return sorted(kept)


def simplify(
    trajectory: ArrayLike,
    tolerance: float,
    world: World | None = None,
    *,
    max_leg: float | None = None,
) -> FloatArray:
    """Waypoints (M, 3) for a flown ``trajectory`` (N, 3), a subset of its samples.

    Every sample of ``trajectory`` lies within ``tolerance`` m of the returned polyline
    (Ramer-Douglas-Peucker); the first and last samples are always kept. With ``world``,
    every leg of the result also passes ``world.segments_free`` (in bounds, farther than
    the world's clearance from every obstacle, exact): a leg that fails is split by
    keeping more samples. Likewise legs longer than ``max_leg`` m are split (down to
    consecutive samples). Raises :class:`MissionError` when the trajectory itself (two
    consecutive samples) is not clear, since then no waypoint polyline can be.

    >>> t = [[0, 0, 1], [1, 0.01, 1], [2, 0, 1], [2, 1, 1]]
    >>> simplify(t, 0.05).tolist()
    [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 1.0, 1.0]]
    """
    p = np.asarray(trajectory, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise MissionError(f"trajectory must be an (N, 3) array with N >= 1, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise MissionError("trajectory has non-finite coordinates")
    tol = _finite(tolerance, "tolerance")
    if tol < 0:
        raise MissionError(f"tolerance must be >= 0 m, got {tol}")
    leg = math.inf if max_leg is None else _finite(max_leg, "max_leg")
    if leg <= 0:
        raise MissionError(f"max_leg must be > 0 m, got {leg}")
    if len(p) == 1:
        if world is not None and not world.points_free(p)[0]:
            raise MissionError(f"the trajectory's only sample {p[0].tolist()} is not clear")
        return p.copy()
    keep = np.array(_rdp(p, 0, len(p) - 1, tol), dtype=np.intp)
    if world is not None or math.isfinite(leg):
        keep = _split_legs(p, keep, tol, world, leg)
    return p[keep].copy()


def _split_legs(
    p: FloatArray,
    keep: np.ndarray[Any, np.dtype[np.intp]],
    tol: float,
    world: World | None,
    max_leg: float,
) -> np.ndarray[Any, np.dtype[np.intp]]:
    """Split the legs between kept samples until every leg is clear (with ``world``) and
    at most ``max_leg`` long where samples allow it (batched checks)."""
    while True:
        a, b = keep[:-1], keep[1:]
        free = world.segments_free(p[a], p[b]) if world is not None else np.ones(len(a), bool)
        span = b - a
        stuck = np.flatnonzero(~free & (span == 1))
        if world is not None and len(stuck):
            i = int(a[stuck[0]])
            raise MissionError(
                f"the flown trajectory itself is not clear between samples {i} and {i + 1} "
                f"({p[i].tolist()} -> {p[i + 1].tolist()}): out of bounds or within the "
                f"clearance {world.clearance:g} m of an obstacle; no mission can follow it"
            )
        long = np.linalg.norm(p[b] - p[a], axis=1) > max_leg
        bad = np.flatnonzero((~free | long) & (span > 1))
        if not len(bad):
            return keep
        new = set(keep.tolist())
        for j in bad:
            lo, hi = int(a[j]), int(b[j])
            dist = _segment_distance(p[lo + 1 : hi], p[lo], p[hi])
            k = int(np.argmax(dist))
            mid = lo + 1 + k if dist[k] > 0 else (lo + hi) // 2
            new.update(_rdp(p, lo, mid, tol))
            new.update(_rdp(p, mid, hi, tol))
        keep = np.array(sorted(new), dtype=np.intp)


# --------------------------------------------------------------------------- mission


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (``MISSION_ITEM_INT`` fields).

    ``lat``, ``lon`` in degrees and ``alt`` in metres: relative to home in frame
    ``MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3); all 0 in ``MAV_FRAME_MISSION`` (2).
    ``params`` are param1..param4; NaN means "unused / keep the vehicle's default"
    (written as ``null`` in ``.plan`` files and as 0 in WPL files).
    """

    command: int
    frame: int
    params: tuple[float, float, float, float]
    lat: float = 0.0
    lon: float = 0.0
    alt: float = 0.0
    autocontinue: bool = True

    @property
    def has_position(self) -> bool:
        """True for items flown to a position (take-off, waypoint, land)."""
        return self.frame != MAV_FRAME_MISSION

    @property
    def params7(self) -> tuple[float, ...]:
        """param1..param7 as in MAVLink (x, y, z = lat, lon, alt)."""
        return (*self.params, self.lat, self.lon, self.alt)


@dataclass(frozen=True, eq=False)
class Mission:
    """A built mission: what the writers write.

    Attributes
    ----------
    items : the mission items in upload order (home is not one of them).
    home : planned home position: latitude, longitude (degrees), altitude AMSL (m).
    origin : geodetic origin of the local frame.
    waypoints : (M, 3) the ``MAV_CMD_NAV_WAYPOINT`` positions in local ENU, m.
    cruise_speed : horizontal speed between waypoints, m/s.
    acceptance_radius : waypoint acceptance radius, m.
    limits : the limits the mission was checked against (its geofence is written too).
    """

    items: tuple[MissionItem, ...]
    home: tuple[float, float, float]
    origin: Origin
    waypoints: FloatArray
    cruise_speed: float
    acceptance_radius: float
    limits: MissionLimits = field(default_factory=MissionLimits)


def build_mission(
    waypoints_enu: ArrayLike,
    origin: Origin,
    *,
    cruise_speed: float,
    acceptance_radius: float,
    takeoff_alt: float | None = None,
    land: Land = True,
    limits: MissionLimits | None = None,
    set_speed: bool = True,
) -> Mission:
    """A mission flying ``waypoints_enu`` (M, 3), local ENU metres about ``origin``.

    Items: ``MAV_CMD_NAV_TAKEOFF`` above home to ``takeoff_alt`` (default: the first
    waypoint's altitude), ``MAV_CMD_DO_CHANGE_SPEED`` to ``cruise_speed`` (ground speed;
    with ``set_speed``), one ``MAV_CMD_NAV_WAYPOINT`` per waypoint (hold 0 s, the
    acceptance radius, altitude relative to home), then ``MAV_CMD_NAV_LAND`` at the last
    waypoint (``land=True``), ``MAV_CMD_NAV_RETURN_TO_LAUNCH`` (``land="rtl"``) or nothing
    (``False``: the vehicle holds at the last waypoint). Home is on the ground (z = 0)
    below the first waypoint.

    Raises :class:`MissionError` when an argument is invalid or a limit is exceeded.
    """
    limits = limits if limits is not None else MissionLimits()
    wp = np.asarray(waypoints_enu, dtype=np.float64)
    if wp.ndim != 2 or wp.shape[1] != 3 or len(wp) == 0:
        raise MissionError(f"waypoints must be an (M, 3) array with M >= 1, got shape {wp.shape}")
    if not np.all(np.isfinite(wp)):
        raise MissionError("waypoints have non-finite coordinates")
    speed = _finite(cruise_speed, "cruise_speed")
    radius = _finite(acceptance_radius, "acceptance_radius")
    if speed <= 0:
        raise MissionError(f"cruise_speed must be > 0 m/s, got {speed}")
    if radius <= 0:
        raise MissionError(f"acceptance_radius must be > 0 m, got {radius}")
    if not (land is True or land is False or land == "rtl"):
        raise MissionError(f"land must be True, False or 'rtl', got {land!r}")

    h_lat, h_lon, h_alt = (float(v) for v in origin.to_geodetic(wp[0, 0], wp[0, 1], 0.0))
    lat, lon, alt = origin.to_geodetic(wp[:, 0], wp[:, 1], wp[:, 2])
    rel = alt - h_alt  # altitude above home
    t_alt = float(rel[0]) if takeoff_alt is None else _finite(takeoff_alt, "takeoff_alt")

    items: list[MissionItem] = [
        MissionItem(
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, _NAN),
            h_lat,
            h_lon,
            t_alt,
        )
    ]
    if set_speed:
        items.append(
            MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, (1.0, speed, -1.0, 0.0))
        )
    first_wp = len(items)
    items += [
        MissionItem(
            MAV_CMD_NAV_WAYPOINT,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            (0.0, radius, 0.0, _NAN),
            float(la),
            float(lo),
            float(al),
        )
        for la, lo, al in zip(lat, lon, rel, strict=True)
    ]
    if land is True:
        items.append(
            MissionItem(
                MAV_CMD_NAV_LAND,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                (0.0, 0.0, 0.0, _NAN),
                float(lat[-1]),
                float(lon[-1]),
                0.0,
            )
        )
    elif land == "rtl":
        items.append(
            MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, (0.0, 0.0, 0.0, 0.0))
        )

    mission = Mission(
        items=tuple(items),
        home=(h_lat, h_lon, h_alt),
        origin=origin,
        waypoints=wp.copy(),
        cruise_speed=speed,
        acceptance_radius=radius,
        limits=limits,
    )
    check_limits(mission, first_wp=first_wp, rtl=land == "rtl")
    return mission


def check_limits(mission: Mission, *, first_wp: int | None = None, rtl: bool | None = None) -> None:
    """Raise :class:`MissionError` for the first limit of ``mission.limits`` exceeded.

    Item numbers in messages are mission sequence numbers: home is 0, the take-off 1
    (as in WPL files and QGroundControl's list).
    """
    lim = mission.limits
    items = mission.items
    wp = mission.waypoints
    if first_wp is None:
        first_wp = next(i for i, it in enumerate(items) if it.command == MAV_CMD_NAV_WAYPOINT)
    if rtl is None:
        rtl = any(it.command == MAV_CMD_NAV_RETURN_TO_LAUNCH for it in items)
    count = len(items) + 1
    if count > lim.max_items:
        raise MissionError(
            f"mission has {count} items (home, {len(wp)} waypoints and "
            f"{count - 1 - len(wp)} other items), more than max_items {lim.max_items}; "
            "raise the simplification tolerance"
        )
    for seq, it in enumerate(items, start=1):
        if it.command not in (MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT):
            continue
        what = _item_name(seq, first_wp)
        if it.command == MAV_CMD_NAV_TAKEOFF and not it.alt > 0:
            raise MissionError(f"{what}: take-off altitude {it.alt:.3f} m above home must be > 0")
        if not lim.min_alt <= it.alt <= lim.max_alt:
            side = (
                f"below min_alt {lim.min_alt:g}"
                if it.alt < lim.min_alt
                else f"above max_alt {lim.max_alt:g}"
            )
            raise MissionError(f"{what}: altitude {it.alt:.3f} m above home is {side} m")
    if lim.max_leg is not None and len(wp) > 1:
        length = np.linalg.norm(np.diff(wp, axis=0), axis=1)
        over = np.flatnonzero(length > lim.max_leg)
        if len(over):
            k = int(over[0])
            raise MissionError(
                f"leg {_item_name(first_wp + 1 + k, first_wp)} -> "
                f"{_item_name(first_wp + 2 + k, first_wp)}: {length[k]:.3f} m long, more "
                f"than max_leg {lim.max_leg:g} m"
            )
    if lim.fence is not None:
        _check_fence(mission, lim.fence, first_wp, rtl)


def _item_name(seq: int, first_wp: int) -> str:
    """``item 5 (waypoint 3)``: sequence number and, for waypoints, the 0-based index."""
    k = seq - 1 - first_wp
    return f"item {seq} (waypoint {k})" if k >= 0 else f"item {seq} (take-off)"


# --------------------------------------------------------------------------- geofence


def _fence_enu(fence: Geofence, origin: Origin) -> FloatArray:
    """Circle: [cx, cy] (1, 2); polygon: vertices (V, 2), local ENU metres."""
    if isinstance(fence, FenceCircle):
        e, n, _ = origin.to_enu(fence.center_lat, fence.center_lon, origin.alt)
        return np.array([[float(e), float(n)]])
    v = np.array(fence.vertices)
    e, n, _ = origin.to_enu(v[:, 0], v[:, 1], np.full(len(v), origin.alt))
    return np.column_stack([e, n])


def _inside_polygon(q: FloatArray, poly: FloatArray) -> np.ndarray[Any, np.dtype[np.bool_]]:
    """(K,) even-odd rule: points ``q`` (K, 2) inside polygon ``poly`` (V, 2)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    qx, qy = q[:, 0:1], q[:, 1:2]
    straddle = (a[None, :, 1] > qy) != (b[None, :, 1] > qy)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[None, :, 0] + (qy - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1]
        )
    hits = straddle & (qx < x_cross)
    return np.asarray(np.sum(hits, axis=1) % 2 == 1)


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """z of (a - o) x (b - o), broadcasting over leading axes."""
    return np.asarray(
        (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1])
        - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])
    )


def _legs_cross_edges(
    p: FloatArray, q: FloatArray, poly: FloatArray
) -> np.ndarray[Any, np.dtype[np.bool_]]:
    """(L,) True where leg ``p[l]``-``q[l]`` (2D) meets any polygon edge (touching counts)."""
    a = poly[None, :, :]
    b = np.roll(poly, -1, axis=0)[None, :, :]
    p2, q2 = p[:, None, :], q[:, None, :]
    d1, d2 = _cross(a, b, p2), _cross(a, b, q2)
    d3, d4 = _cross(p2, q2, a), _cross(p2, q2, b)
    proper = (d1 * d2 <= 0) & (d3 * d4 <= 0)
    # collinear pieces: the orientation test says "meets" for any collinear pair; keep
    # only those whose bounding boxes overlap
    lo_l, hi_l = np.minimum(p2, q2), np.maximum(p2, q2)
    lo_e, hi_e = np.minimum(a, b), np.maximum(a, b)
    overlap = np.all((lo_l <= hi_e) & (lo_e <= hi_l), axis=2)
    return np.asarray(np.any(proper & overlap, axis=1))


def _check_fence(mission: Mission, fence: Geofence, first_wp: int, rtl: bool) -> None:
    origin = mission.origin
    wp = mission.waypoints[:, :2]
    home = wp[:1]  # home is on the ground below the first waypoint
    # the horizontal path: home (take-off climbs vertically), the waypoints, and for RTL
    # the way back home; landing descends vertically at the last waypoint
    path = np.vstack([home, wp, home]) if rtl else np.vstack([home, wp])
    names = ["home"] + [_item_name(first_wp + 1 + k, first_wp) for k in range(len(wp))]
    names += ["home"] if rtl else []
    shape = _fence_enu(fence, origin)
    if isinstance(fence, FenceCircle):
        dist = np.linalg.norm(path - shape[0], axis=1)
        out = np.flatnonzero(dist > fence.radius)
        if len(out):
            i = int(out[0])
            raise MissionError(
                f"{names[i]} is outside the geofence: {dist[i]:.3f} m from the circle's "
                f"centre, radius {fence.radius:g} m"
            )
        # the disc is convex: a leg with both ends inside stays inside
        return
    inside = _inside_polygon(path, shape)
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        raise MissionError(
            f"{names[i]} at ({path[i, 0]:.3f}, {path[i, 1]:.3f}) m ENU is outside the "
            "geofence polygon"
        )
    if len(path) > 1:
        crossing = _legs_cross_edges(path[:-1], path[1:], shape)
        if crossing.any():
            i = int(np.flatnonzero(crossing)[0])
            raise MissionError(
                f"leg {names[i]} -> {names[i + 1]} leaves the geofence polygon (crosses an "
                "edge) although both ends are inside"
            )


# --------------------------------------------------------------------------- writers


def _json_num(value: float) -> float | None:
    """JSON value of a MAVLink float: NaN (unused) -> null."""
    v = float(value)
    return v if math.isfinite(v) else None


def _fence_plan(fence: Geofence | None, origin: Origin) -> dict[str, Any]:
    """The ``.plan`` ``geoFence`` object (inclusion fences)."""
    circles: list[dict[str, Any]] = []
    polygons: list[dict[str, Any]] = []
    if isinstance(fence, FenceCircle):
        circles.append(
            {
                "circle": {"center": [fence.center_lat, fence.center_lon], "radius": fence.radius},
                "inclusion": True,
                "version": 1,
            }
        )
    elif isinstance(fence, FencePolygon):
        verts = list(fence.vertices)
        xy = _fence_enu(fence, origin)
        area2 = float(np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1]))
        if area2 > 0:  # counter-clockwise seen from above; QGroundControl wants clockwise
            verts.reverse()
        polygons.append({"inclusion": True, "polygon": [list(v) for v in verts], "version": 1})
    return {"circles": circles, "polygons": polygons, "version": 2}


def plan_dict(
    mission: Mission, firmware: str = "px4", vehicle_type: int = MAV_TYPE_QUADROTOR
) -> dict[str, Any]:
    """The QGroundControl ``.plan`` document of ``mission`` (plain data, no NaN)."""
    _check_firmware(firmware)
    items: list[dict[str, Any]] = []
    for k, it in enumerate(mission.items, start=1):
        item: dict[str, Any] = {}
        if it.has_position:
            item.update({"AMSLAltAboveTerrain": None, "Altitude": it.alt, "AltitudeMode": 1})
        item.update(
            {
                "autoContinue": it.autocontinue,
                "command": it.command,
                "doJumpId": k,
                "frame": it.frame,
                "params": [_json_num(v) for v in it.params7],
                "type": "SimpleItem",
            }
        )
        items.append(item)
    return {
        "fileType": "Plan",
        "geoFence": _fence_plan(mission.limits.fence, mission.origin),
        "groundStation": "apfplan",
        "mission": {
            "cruiseSpeed": mission.cruise_speed,
            "firmwareType": FIRMWARE_TYPES[firmware],
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": mission.cruise_speed,
            "items": items,
            "plannedHomePosition": list(mission.home),
            "vehicleType": int(vehicle_type),
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def write_qgc_plan(
    mission: Mission,
    path: str | Path,
    firmware: str = "px4",
    vehicle_type: int = MAV_TYPE_QUADROTOR,
) -> Path:
    """Write ``mission`` as a QGroundControl ``.plan`` file (JSON; unused params null).

    ``firmware`` is ``"px4"`` or ``"ardupilot"`` (the plan's ``firmwareType``);
    ``vehicle_type`` a MAV_TYPE (2: quadrotor).
    """
    text = json.dumps(plan_dict(mission, firmware, vehicle_type), indent=2, allow_nan=False)
    out = Path(path)
    out.write_text(text + "\n", encoding="utf-8")
    return out


def _wpl_num(value: float) -> str:
    """A WPL number: ``repr`` (reads back exactly); NaN -> 0, ArduPilot's "unused"."""
    v = float(value)
    return repr(v) if math.isfinite(v) else "0.0"


def wpl_lines(mission: Mission) -> list[str]:
    """The lines of the ``QGC WPL 110`` text of ``mission`` (no line ends)."""
    lat, lon, alt = mission.home
    rows = [[0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, 0.0, lat, lon, alt, 1]]
    rows += [
        [k, 0, it.frame, it.command, *it.params7, int(it.autocontinue)]
        for k, it in enumerate(mission.items, start=1)
    ]
    lines = [_WPL_HEADER]
    for row in rows:
        ints = [str(int(v)) for v in row[:4]]
        floats = [_wpl_num(v) for v in row[4:11]]
        lines.append("\t".join([*ints, *floats, str(int(row[11]))]))
    return lines


def write_wpl(mission: Mission, path: str | Path) -> Path:
    """Write ``mission`` as ``QGC WPL 110`` text (MAVProxy ``wp load``, Mission Planner).

    Tab-separated, 12 fields a line: ``index current frame command p1 p2 p3 p4 lat lon
    alt autocontinue``. Line 0 is home (current 1, frame 0, altitude AMSL); the others
    are the mission items. Numbers are written with ``repr`` so that they read back
    exactly; unused (NaN) params are written as 0, which is what ArduPilot and its
    ground stations use for "unused".
    """
    out = Path(path)
    out.write_text("\n".join(wpl_lines(mission)) + "\n", encoding="utf-8")
    return out


def write_waypoint_csv(mission: Mission, path: str | Path) -> Path:
    """Write ``index,command,lat,lon,alt,x,y,z`` rows: home (index 0) and every item.

    ``alt`` is metres above home (0 for home), ``x, y, z`` local ENU metres; the
    position cells are empty for items without a position (speed change, RTL).
    """
    out = Path(path)
    h_alt = mission.home[2]
    with out.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_HEADER)
        rows: list[tuple[int, int, MissionItem | None]] = [(0, MAV_CMD_NAV_WAYPOINT, None)]
        rows += [(k, it.command, it) for k, it in enumerate(mission.items, start=1)]
        for k, command, it in rows:
            if it is not None and not it.has_position:
                writer.writerow([k, command, "", "", "", "", "", ""])
                continue
            lat, lon, rel = (
                (mission.home[0], mission.home[1], 0.0) if it is None else (it.lat, it.lon, it.alt)
            )
            e, n, u = (float(v) for v in mission.origin.to_enu(lat, lon, h_alt + rel))
            writer.writerow([k, command, *(repr(float(v)) for v in (lat, lon, rel, e, n, u))])
    return out


# --------------------------------------------------------------------------- readers


def _to_enu_rows(
    origin: Origin, rows: list[tuple[float, float, float]], home_alt: float
) -> FloatArray:
    """(M, 3) ENU of ``(lat, lon, alt above home)`` rows."""
    if not rows:
        return np.zeros((0, 3))
    r = np.array(rows, dtype=np.float64)
    e, n, u = origin.to_enu(r[:, 0], r[:, 1], home_alt + r[:, 2])
    return np.column_stack([e, n, u])


def read_qgc_plan(path: str | Path, origin: Origin) -> FloatArray:
    """The ``MAV_CMD_NAV_WAYPOINT`` positions (M, 3) of a ``.plan`` file, local ENU m."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise MissionError(f"{path}: not a QGroundControl plan (fileType is not 'Plan')")
    mission = data["mission"]
    home_alt = float(mission["plannedHomePosition"][2])
    rows: list[tuple[float, float, float]] = []
    for item in mission["items"]:
        if item.get("type") != "SimpleItem" or item["command"] != MAV_CMD_NAV_WAYPOINT:
            continue
        lat, lon, alt = (float(v) for v in item["params"][4:7])
        if item["frame"] == MAV_FRAME_GLOBAL:
            alt -= home_alt
        rows.append((lat, lon, alt))
    return _to_enu_rows(origin, rows, home_alt)


def read_wpl(path: str | Path, origin: Origin) -> FloatArray:
    """The ``MAV_CMD_NAV_WAYPOINT`` positions (M, 3) of a WPL file (not home), local ENU m."""
    lines = [ln for ln in Path(path).read_text(encoding="utf-8").splitlines() if ln.strip()]
    if not lines or lines[0].strip() != _WPL_HEADER:
        raise MissionError(f"{path}: not a {_WPL_HEADER} file")
    fields = [ln.split("\t") for ln in lines[1:] if not ln.startswith("#")]
    for i, f in enumerate(fields):
        if len(f) != 12:
            raise MissionError(f"{path}: line {i + 2} has {len(f)} fields, expected 12")
    home = [f for f in fields if int(f[0]) == 0]
    if not home:
        raise MissionError(f"{path}: no home line (index 0)")
    home_alt = float(home[0][10])
    rows: list[tuple[float, float, float]] = []
    for f in fields:
        if int(f[0]) == 0 or int(f[3]) != MAV_CMD_NAV_WAYPOINT:
            continue
        lat, lon, alt = float(f[8]), float(f[9]), float(f[10])
        if int(f[2]) == MAV_FRAME_GLOBAL:
            alt -= home_alt
        rows.append((lat, lon, alt))
    return _to_enu_rows(origin, rows, home_alt)


# --------------------------------------------------------------------------- result folders


def read_trajectories(result_dir: str | Path) -> list[FloatArray]:
    """Positions (N, 3) per UAV from a ``plan`` or ``swarm`` result folder's
    ``trajectory.csv`` (in UAV order), read and checked by
    :func:`apfplan.io.resultdir.read_result`; raises :class:`MissionError`."""
    traj = _read_run(Path(result_dir)).trajectories[0]
    return [traj.positions[:, j].copy() for j in range(traj.uavs)]


def _read_run(folder: Path) -> ResultDir:
    """The ``plan`` or ``swarm`` result folder ``folder``, checked; MissionError else."""
    try:
        run = read_result(folder)
    except ResultDirError as exc:
        raise MissionError(str(exc)) from None
    if run.kind == "compare":
        raise MissionError(
            f"{run.summary_path}: a `compare` result (one run per planner), not a `plan` "
            "or `swarm` result: run `apfplan plan` with the planner you want and export that"
        )
    return run


def _origin_of(origin: Origin | Mapping[str, Any] | str | None, scenario: Scenario) -> Origin:
    if origin is not None:
        return as_origin(origin)
    if scenario.origin is not None:
        return Origin(*scenario.origin)
    meta = scenario.meta.get("origin")
    if meta is None:
        raise MissionError(
            f"no geodetic origin for scenario {scenario.name!r}: give one with "
            "--origin LAT,LON,ALT (degrees, degrees, metres AMSL: where x = y = z = 0 is on "
            "the ground), or add `origin: {lat: ..., lon: ..., alt: ...}` to the scenario file"
        )
    return Origin.from_mapping(meta, "scenario meta.origin")


def _paths(out: Path, n: int, fleet: bool) -> list[Path]:
    if not fleet:
        return [out]
    width = max(2, len(str(n - 1)))
    return [out.with_name(f"{out.stem}-uav{k:0{width}d}{out.suffix}") for k in range(n)]


def export_result(
    result_dir: str | Path,
    fmt: str,
    out: str | Path | None = None,
    *,
    tolerance: float = 0.5,
    firmware: str = "px4",
    origin: Origin | Mapping[str, Any] | str | None = None,
    limits: MissionLimits | None = None,
    scenario: Scenario | str | None = None,
    cruise_speed: float | None = None,
    acceptance_radius: float = 0.5,
    takeoff_alt: float | None = None,
    land: Land = True,
    allow_unreached: bool = False,
    geofence: GeofenceLike | None = None,
) -> list[Path]:
    """Export the trajectories of an ``apfplan plan`` / ``swarm`` result folder as missions.

    Parameters
    ----------
    result_dir : folder holding ``trajectory.csv`` and ``result.json``.
    fmt : ``"qgc-plan"`` (``.plan``), ``"wpl"`` (``.waypoints``) or ``"csv"``.
    out : output file (default ``RESULT_DIR/mission.<suffix>``; an existing folder: that
        file name in it). A fleet writes one file per UAV, ``mission-uav03.plan`` etc.
    tolerance : largest distance of a flown sample from the waypoint polyline, m.
    firmware : ``"px4"`` or ``"ardupilot"``: the ``.plan`` firmware type and the
        default ``max_items``.
    origin : geodetic origin (``Origin``, ``{lat, lon, alt}`` or ``"LAT,LON,ALT"``);
        default: the scenario's ``meta.origin``.
    limits : mission limits; default ``MissionLimits.for_firmware(firmware)``.
    geofence : inclusion fence (see :class:`MissionLimits`); default ``limits.geofence``,
        else the scenario's ``geofence`` (or ``meta.geofence``): a fence the scenario
        gives is never dropped by giving other limits.
    scenario : the run's scenario (a Scenario, file or built-in name); default: loaded
        from what ``result.json`` names.
    cruise_speed : m/s; default the run's planner ``speed`` parameter.
    acceptance_radius, takeoff_alt, land : see :func:`build_mission`.
    allow_unreached : also export UAVs that did not reach their goal.

    The folder is read and checked by :func:`apfplan.io.resultdir.read_result` and
    :func:`apfplan.io.resultdir.check_scenario` (the trajectories must start at the
    scenario's starts and, for UAVs that reached their goal, end within the planner's
    ``goal_tolerance`` of it). Every mission is simplified, built and checked before
    the first file is written; raises :class:`MissionError` otherwise. Returns the
    written paths.
    """
    if fmt not in FORMATS:
        raise MissionError(f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}")
    _check_firmware(firmware)
    folder = Path(result_dir)
    run = _read_run(folder)
    flown = run.trajectories[0]
    fleet = run.kind == "fleet"
    statuses = flown.statuses
    failed = [k for k, s in enumerate(statuses) if s != "reached"]
    if failed and not allow_unreached:
        which = ", ".join(f"uav {k} ({statuses[k]})" for k in failed)
        raise MissionError(
            f"{run.summary_path}: not every UAV reached its goal: {which}; a mission would "
            "fly a failed run (--allow-unreached, in Python allow_unreached=True, to export "
            "it anyway)"
        )
    try:
        scen = run.scenario(scenario)
        check_scenario(run, scen)
    except (ResultDirError, ScenarioError) as exc:
        raise MissionError(str(exc)) from None
    trajectories = [flown.positions[:, j] for j in range(flown.uavs)]
    geo = _origin_of(origin, scen)
    fence = geofence
    if fence is None and limits is not None:
        fence = limits.geofence
    if fence is None:
        fence = scen.geofence if scen.geofence is not None else scen.meta.get("geofence")
    if limits is None:
        limits = MissionLimits.for_firmware(firmware, geofence=fence)
    elif fence is not limits.geofence:
        limits = dataclasses.replace(limits, geofence=fence)
    speed = cruise_speed if cruise_speed is not None else _run_speed(run.summary_path, flown)

    missions: list[Mission] = []
    for k, traj in enumerate(trajectories):
        try:
            wp = simplify(traj, tolerance, world=scen.world, max_leg=limits.max_leg)
            missions.append(
                build_mission(
                    wp,
                    geo,
                    cruise_speed=speed,
                    acceptance_radius=acceptance_radius,
                    takeoff_alt=takeoff_alt,
                    land=land,
                    limits=limits,
                )
            )
        except MissionError as exc:
            if not fleet:
                raise
            raise MissionError(f"uav {k}: {exc}") from None

    suffix = FORMATS[fmt]
    target = Path(out) if out is not None else folder / f"mission{suffix}"
    if target.is_dir():
        target = target / f"mission{suffix}"
    paths = _paths(target, len(missions), fleet)
    target.parent.mkdir(parents=True, exist_ok=True)
    for mission, path in zip(missions, paths, strict=True):
        if fmt == "qgc-plan":
            write_qgc_plan(mission, path, firmware=firmware)
        elif fmt == "wpl":
            write_wpl(mission, path)
        else:
            write_waypoint_csv(mission, path)
    return paths


def _run_speed(path: Path, flown: Trajectory) -> float:
    """The run's planner speed (m/s) from ``result.json`` (checked when read)."""
    if flown.speed is None:
        raise MissionError(
            f"{path}: parameters.speed: missing; give the cruise speed (--cruise-speed M/S, "
            "in Python cruise_speed)"
        )
    return flown.speed
