"""Planner parameters: the flat input, the groups, and the one resolution.

A user gives :class:`PlannerParams`: flat, every field optional (``None``: not given),
ranges checked on creation; it is what a scenario file's ``planner:`` block and
``--set key=value`` build. :func:`resolve` (the only place defaults are filled in) makes
of it, of a planner's :class:`Profile` (its row of defaults and factors) and of the world
a :class:`ResolvedParams`: frozen groups (:class:`FieldParams`, :class:`VehicleParams`,
:class:`GuidanceParams`, :class:`PreplanParams`, :class:`StuckParams`,
:class:`BudgetParams`) with every value concrete, so that the same defaults serve a 10 m
room and a 1 km city (see ``docs/model.md``, "Defaults"). Code downstream of resolution
takes a :class:`ResolvedParams`; its :meth:`~ResolvedParams.to_dict` is the flat mapping
result files record.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from apfplan.core.world import World

Vehicle = Literal["gradient", "heading"]
VEHICLES: tuple[str, ...] = ("gradient", "heading")
RRTMethod = Literal["connect", "rrt"]
RRT_METHODS: tuple[str, ...] = ("connect", "rrt")

#: the most steps one flight may take (its trajectory, 2 x 240 MB, is allocated up
#: front); a fleet's budget is its duration over dt when that is smaller
MAX_STEPS = 10**7
#: largest length a parameter (or a scenario coordinate) may have, m: 10 000 km
MAX_LENGTH = 1e7
#: largest value of any other real parameter (gains, speed, time step, turn rate)
MAX_REAL = 1e9


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the APF planners and of their RRT pre-planner, as a user gives them.

    Flat, and every field optional: ``None`` (the default) is "not given", and
    :func:`resolve` fills it from the planner's :class:`Profile`, else from
    :data:`DEFAULTS`, else derives it from the world as said below. Each field belongs to
    one group of :class:`ResolvedParams` (in brackets).

    Attributes
    ----------
    k_att : [field] attraction gain (paper: 5), 1/s^2 per metre of force unit.
    scale : [vehicle] the vehicle's length scale L, m: how far the fields reach, and what speed,
        time step, turn rate, waypoint spacing and repulsion gain derive from. None:
        ``rho0`` when that is given, else max(0.5, E/40) with E the largest side of the
        bounds (distances are already to the inflated surface, so the clearance does
        not enlarge it).
    k_rep : [field] repulsion gain (paper: 3). None: 3 (L / 0.5 m)^3 (E / 10 m), the paper's
        value carried to other scales so that repulsion at the edge of the zone keeps
        the same ratio to the attraction across the map (repulsion ~ k_rep / L^3,
        attraction ~ k_att E), times the planner's factor: 1 for the paper's fields
        and for fleets, 1/10 for the improved planner's single UAV, which follows a
        certified route and rounds its corners closer with the weaker push
        (docs/model.md, Reading 20).
    rho0 : [field] obstacle influence radius rho0, m (paper: 0.5). None: L times the planner's
        factor: L for the traditional fields, L / 2 for the improved ones, whose limited
        zone rho1 = 2 rho0 then reaches L too (docs/model.md, Reading 17).
    speed : [vehicle] constant UAV speed v, m/s. None: 2 L per second.
    dt : [vehicle] time step, s. None: L / (10 v), so the field is sampled ten times across the
        fields' reach.
    max_turn_rate : [vehicle] heading kinematics turn-rate limit, rad/s. None: 2 v / L (turning
        radius L / 2, inside the repulsion zone).
    vehicle : [vehicle] kinematics, "gradient" or "heading"; None: the planner's default
        (``VehicleParams.kinematics`` once resolved).
    goal_tolerance : [guidance] reached when within this distance of the goal, m.
    max_steps : [budget] step budget before ``timeout``. None: 10 sqrt(3) E / (v dt).
    stuck_window : [stuck] path length over which progress is judged, m. None: 4 L.
    stuck_progress : [stuck] a window is "no progress" when the distance to the attractor shrank
        by less than this fraction of the path flown in it.
    stuck_retries : [stuck] guided planners: a run that ends ``stuck`` flies the same pre-plan
        again with half the influence radius (the same vehicle: ``scale`` and what
        derives from it stay), up to this many times (0: never).
    escape_reach : [stuck] on a shock, the farthest waypoint in plain sight within this many
        waypoints either side of the next one becomes the attractor. None: all of them
        (in a cup trap the visible one can be far back along the path; resolved as
        :data:`ALL_WAYPOINTS`). 0: the next one itself, as in the paper.
    follow_waypoints : [guidance] guided planners: True follows the RRT waypoints from take-off and
        turns to the goal once the line to it is clear of every influence zone; False
        (the paper) flies to the goal and uses the waypoints only after a shock. None:
        the planner's (True for the improved planner, False for the guided one and
        fleets).
    follow_lookahead : [guidance] waypoints ahead examined by the string-pulling of
        ``follow_waypoints`` (default 8).
    approach_repulsion : [field] improved fields: scale each static obstacle's repulsion by how
        the UAV approaches it (full head-on, none flying along or away from it beyond
        rho0; :func:`apfplan.core.fields.approach_factor`). A flight that collides or leaves
        the bounds with it is flown again as the earlier defaults fly it (the paper's
        gain, taking off for the goal; Readings 20-21), then without it. None: on for
        one UAV, off for fleets (docs/model.md, Reading 18).
    goal_homing : [vehicle] heading kinematics: with the goal as the attractor and no obstacle
        within the influence radius, turn at the full rate (not the proportional
        ``|F_perp| / v``), and fly out of the turning circle until the goal is a step
        outside it (docs/model.md, Reading 19). False: the proportional turn everywhere,
        which can orbit a goal it passed within two turning radii.
    takeoff_along_route : [guidance] a flight that follows the waypoints from take-off takes off
        heading for the first waypoint, along its route, rather than for the goal
        (docs/model.md, Reading 21). False: for the goal, as before. None: on for one
        UAV, off for fleets.
    apf_probe : [preplan] guided planners with ``rrt_method`` "connect": before any tree is grown,
        fly the planner's own field goal first, with no waypoints and ``probe_dt_factor``
        times the time step, for at most ``probe_reach`` times the start-goal distance;
        when that probe reaches, its trajectory, shortcut, is a candidate route, kept
        without growing a tree when it is within the detour limit (``rrt_detour``).
        RRT-Connect is grown only where the field alone fails (docs/model.md, Reading
        23). And where the first tree was hard (``rrt_hard_samples``), from each interior
        vertex of the route kept the probe flies to the goal, and the route up to that
        vertex plus the probe's route, where shorter pulled taut, is the route (the
        probe's finish, Reading 25). None: the planner's (on for the improved planner's
        single UAV, off for the guided one and for fleets).
    probe_dt_factor : [preplan] the probe's time step over the flight's (default 4): a
        route finder, not a flight, so the vehicle's own sampling of the field is not
        needed.
    probe_reach : [preplan] the probe flies at most this many times the start-goal
        distance (default 2).
    overflight : [preplan] guided planners with ``rrt_method`` "connect", where the probe's route
        was not kept: the route straight up from the start to the transit altitude (the
        bounds' top less the fields' reach), level, and straight down onto the goal;
        where its three edges are free, pulled taut (``overflight_taut`` rounds of corner
        cutting) it is a candidate, kept with no tree
        grown when within the detour limit (docs/model.md, Reading 24). None: the
        planner's (on for the improved planner's single UAV, off for the guided one and
        for fleets).
    overflight_taut : [preplan] corner-cutting rounds that pull the overflight taut
        (default 2).
    force_floor : [field] repulsion is evaluated at max(d, force_floor * rho0): caps the force.
    goal_shield : [field] improved planner only: repulsion is scaled by min(1, d_g / goal_shield)^2
        so obstacles near the goal cannot make it unreachable, m. None: 2 rho0.
    goal_shielding : [field] improved fields: apply the goal shield (``goal_shield``). False: the
        repulsion of eqs 9-10 acts unscaled up to the goal, as in the paper.
    bounds_repulsion : [field] the six faces of the flight bounds repel within ``scale`` of
        them, like obstacle surfaces (docs/model.md, Reading 12). False: no walls, as
        in the paper (a UAV turned towards a face flies out of the bounds).
    goal_capture : [vehicle] heading kinematics: fly straight while the goal lies inside the
        turning circle, so the turn that follows meets it (docs/model.md, Reading 15).
        False: the heading always turns by the force, as in the paper.
    backward_turn : [vehicle] heading kinematics: a force with a backward component turns the
        heading at the full rate, an exactly opposed one towards a fixed perpendicular
        (docs/model.md, Reading 9). False: only the force's normal component turns it,
        at ``|F_perp| / v``, as the paper says (an opposed force does not turn it).
    rrt_method : [preplan] pre-planner: "connect" (bidirectional RRT-Connect: two trees, from the
        start and from the goal) or "rrt" (the paper's Steps 1-8, one tree).
    rrt_step : [preplan] RRT extension step Delta, m. None: max(L, E / 5) (long steps: fewer
        nodes; OMPL's RRT default range is a fifth of the diagonal).
    rrt_goal_bias : [preplan] probability of sampling the goal itself.
    rrt_goal_range : [preplan] RRT stops when a new node is this close to the goal, m.
        None: rrt_step.
    rrt_max_iter : [budget] RRT iteration budget (samples drawn).
    rrt_batch : [preplan] samples extended per vectorised batch.
    rrt_tries : [preplan] at most this many RRT-Connect pre-plans, grown one after the other from
        the run's generator; the shortest (refined) path is kept. 1: a single tree. A
        candidate route from ``apf_probe`` or ``overflight`` that was not kept outright
        counts as one of them.
    rrt_detour : [preplan] another pre-plan is grown only while the shortest so far is longer than
        (1 + rrt_detour) times the straight start-goal distance (0: until one is
        straight, i.e. all ``rrt_tries`` of them): a second tree where the route
        detours, none where it is nearly straight (docs/model.md, Defaults).
    rrt_refine : [preplan] densify-and-shortcut rounds after the greedy shortcut (0: the greedy
        shortcut only), pulling the path taut (:func:`apfplan.planning.rrt.shortcut_path`).
    rrt_hard_samples : [preplan] with ``rrt_tries`` > 1, a first RRT-Connect tree that drew at
        least this many samples (a narrow passage: the bug trap, the stacked floors)
        raises the tree budget to ``rrt_hard_tries``, the trees' routes (and the detour
        test) then compared by their length pulled taut with ``rrt_hard_taut`` rounds of
        corner cutting (:func:`apfplan.planning.rrt.taut_length`), not by their refined
        length; the route flown is still the refined one (docs/model.md, Reading 22).
        0: never.
    rrt_hard_tries : [preplan] the tree budget after such a hard first tree (the detour limit
        still stops early).
    rrt_hard_taut : [preplan] the taut gauge's rounds after such a hard first tree
        (default 2; 0: by the refined length).
    waypoint_spacing : [guidance] spacing of the waypoints cut from the RRT path, m. None: 2 L.
    """

    k_att: float | None = None
    scale: float | None = None
    k_rep: float | None = None
    rho0: float | None = None
    speed: float | None = None
    dt: float | None = None
    max_turn_rate: float | None = None
    vehicle: Vehicle | None = None
    goal_tolerance: float | None = None
    max_steps: int | None = None
    stuck_window: float | None = None
    stuck_progress: float | None = None
    stuck_retries: int | None = None
    escape_reach: int | None = None
    follow_waypoints: bool | None = None
    approach_repulsion: bool | None = None
    goal_homing: bool | None = None
    takeoff_along_route: bool | None = None
    apf_probe: bool | None = None
    overflight: bool | None = None
    force_floor: float | None = None
    goal_shield: float | None = None
    goal_shielding: bool | None = None
    bounds_repulsion: bool | None = None
    goal_capture: bool | None = None
    backward_turn: bool | None = None
    rrt_method: RRTMethod | None = None
    rrt_step: float | None = None
    rrt_goal_bias: float | None = None
    rrt_goal_range: float | None = None
    rrt_max_iter: int | None = None
    rrt_batch: int | None = None
    rrt_refine: int | None = None
    rrt_tries: int | None = None
    rrt_detour: float | None = None
    rrt_hard_samples: int | None = None
    rrt_hard_tries: int | None = None
    waypoint_spacing: float | None = None
    follow_lookahead: int | None = None
    rrt_hard_taut: int | None = None
    probe_dt_factor: float | None = None
    probe_reach: float | None = None
    overflight_taut: int | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if f.name in _BOOLEAN:
                if not isinstance(value, bool):
                    raise ParameterError(f.name, "must be true or false")
                continue
            if f.name == "vehicle":
                if value not in VEHICLES:
                    raise ParameterError(f.name, f"must be one of {', '.join(VEHICLES)}")
                continue
            if f.name == "rrt_method":
                if value not in RRT_METHODS:
                    raise ParameterError(f.name, f"must be one of {', '.join(RRT_METHODS)}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                got = repr(value) if isinstance(value, str | bool) else type(value).__name__
                raise ParameterError(f.name, f"must be a number, got {got[:40]}")
            if not math.isfinite(value):
                raise ParameterError(f.name, "must be finite")
            if f.name in _INTEGER and (not float(value).is_integer()):
                raise ParameterError(f.name, "must be an integer")
            lo, lo_open = _RANGES.get(f.name, (0.0, True))
            if value < lo or (lo_open and value == lo):
                raise ParameterError(f.name, f"must be {'>' if lo_open else '>='} {lo:g}")
            if f.name in _PROBABILITY and value > 1:
                raise ParameterError(f.name, "must be <= 1")
            top = _CEILINGS.get(f.name, MAX_LENGTH if f.name in _LENGTHS else MAX_REAL)
            if value > top:
                raise ParameterError(f.name, f"must be <= {top:g}, got {value:g}")
            if f.name in _INTEGER:
                object.__setattr__(self, f.name, int(value))

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every parameter name."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> PlannerParams:
        """Build from a mapping, rejecting unknown names with a did-you-mean hint (and a
        removed parameter with what replaced it)."""
        known = cls.names()
        for key in values:
            if key in REMOVED:
                raise ParameterError(key, f"removed parameter: {REMOVED[key]}")
            if key not in known:
                raise ParameterError(key, "unknown planner parameter" + did_you_mean(key, known))
        return cls(**values)

    def with_overrides(self, values: dict[str, Any]) -> PlannerParams:
        """A copy with ``values`` replaced (validated like :meth:`from_mapping`)."""
        merged = {**asdict(self), **values}
        return PlannerParams.from_mapping(merged)

    def given(self) -> dict[str, Any]:
        """The fields given (not None), by name."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (None: not given)."""
        return asdict(self)


#: parameters that no longer exist, and what to do instead (a scenario file naming one
#: is refused with this message)
REMOVED: Mapping[str, str] = MappingProxyType({
    "fly_both": "the pre-plan is flown one way (follow_waypoints says which); flying both "
    "ways doubled the roll-out time and was off by default",
    "rrt_taut": "trees are compared by their refined length, and pulled taut with "
    "rrt_hard_taut rounds after a hard first tree (rrt_hard_samples)",
    "probe_finish": "the probe finishes a hard tree's route whenever apf_probe is on",
})  # fmt: skip

#: the value of ``escape_reach`` that searches every waypoint (larger than any path)
ALL_WAYPOINTS = 2**31


def _key(f: dataclasses.Field[Any]) -> str:
    """The flat parameter name of a group field (its own name unless it says)."""
    return str(f.metadata.get("key", f.name))


@dataclass(frozen=True)
class FieldParams:
    """The potential fields (:class:`PlannerParams` documents each; units: m, gains).

    Attributes: ``k_rep``, ``rho0`` (m), ``goal_shield`` (m), ``approach_repulsion``,
    ``k_att``, ``force_floor`` (of ``rho0``), ``goal_shielding``, ``bounds_repulsion``.
    """

    k_rep: float
    rho0: float
    goal_shield: float
    approach_repulsion: bool
    k_att: float = 5.0
    force_floor: float = 0.05
    goal_shielding: bool = True
    bounds_repulsion: bool = True


@dataclass(frozen=True)
class VehicleParams:
    """The vehicle: its scale L (m), speed (m/s), time step (s), turn limit (rad/s), its
    kinematics (``kinematics``, the flat key ``vehicle``) and the heading kinematics'
    rules beyond the paper (``goal_homing``, ``goal_capture``, ``backward_turn``)."""

    scale: float
    speed: float
    dt: float
    max_turn_rate: float
    kinematics: Vehicle = dataclasses.field(metadata={"key": "vehicle"})
    goal_homing: bool = True
    goal_capture: bool = True
    backward_turn: bool = True


@dataclass(frozen=True)
class GuidanceParams:
    """Where the flight heads: the waypoints (``waypoint_spacing``, m), following them
    from take-off (``follow_waypoints``, ``follow_lookahead`` waypoints ahead), taking
    off along the route (``takeoff_along_route``), and the goal's reach
    (``goal_tolerance``, m)."""

    waypoint_spacing: float
    follow_waypoints: bool
    takeoff_along_route: bool
    goal_tolerance: float = 0.2
    follow_lookahead: int = 8


@dataclass(frozen=True)
class PreplanParams:
    """The pre-plan: the RRT (``rrt_*``; ``rrt_step`` and ``rrt_goal_range`` in m), the
    APF probe (``apf_probe``, ``probe_dt_factor``, ``probe_reach``) and the overflight
    (``overflight``, ``overflight_taut``)."""

    rrt_step: float
    rrt_goal_range: float
    apf_probe: bool
    overflight: bool
    rrt_method: RRTMethod = "connect"
    rrt_goal_bias: float = 0.05
    rrt_batch: int = 16
    rrt_refine: int = 3
    rrt_tries: int = 2
    rrt_detour: float = 0.1
    rrt_hard_samples: int = 500
    rrt_hard_tries: int = 6
    rrt_hard_taut: int = 2
    probe_dt_factor: float = 4.0
    probe_reach: float = 2.0
    overflight_taut: int = 2


@dataclass(frozen=True)
class StuckParams:
    """The shock test (``stuck_window``, m; ``stuck_progress``) and what follows a shock:
    the escape waypoint (``escape_reach``, :data:`ALL_WAYPOINTS` for all of them) and the
    retries of a stuck flight (``stuck_retries``)."""

    stuck_window: float
    escape_reach: int
    stuck_progress: float = 0.1
    stuck_retries: int = 1


@dataclass(frozen=True)
class BudgetParams:
    """What a run may spend: flight steps (``max_steps``) and RRT samples
    (``rrt_max_iter``)."""

    max_steps: int
    rrt_max_iter: int = 5000


@dataclass(frozen=True)
class ResolvedParams:
    """Every planner parameter with a concrete value, in groups; made by :func:`resolve`.

    >>> from apfplan.core.world import Bounds, World
    >>> room = World(Bounds((0, 0, 0), (10, 10, 10)), (), 0.1)
    >>> row = Profile("demo", {**PLANNER_DEFAULTS, "vehicle": "heading"})
    >>> p = resolve(PlannerParams(), row, room)
    >>> p.vehicle.scale, p.field.rho0, p.vehicle.speed, p.vehicle.dt, p.guidance.waypoint_spacing
    (0.5, 0.5, 1.0, 0.05, 1.0)
    >>> p.to_dict()["speed"], p.replace(speed=2.0).vehicle.speed
    (1.0, 2.0)
    """

    field: FieldParams
    vehicle: VehicleParams
    guidance: GuidanceParams
    preplan: PreplanParams
    stuck: StuckParams
    budget: BudgetParams

    @staticmethod
    def groups() -> dict[str, type[Any]]:
        """Group name -> its class, in order."""
        return dict(_GROUPS)

    def to_dict(self) -> dict[str, Any]:
        """The flat mapping of every parameter (the keys of :class:`PlannerParams`, in its
        order): what result files record."""
        return {key: getattr(getattr(self, g), name) for key, (g, name) in _WHERE.items()}

    def replace(self, **values: Any) -> ResolvedParams:
        """A copy with the flat parameters ``values`` replaced (no checks: for variants of
        resolved parameters, such as the probe's or a fallback flight's)."""
        by_group: dict[str, dict[str, Any]] = {}
        for key, value in values.items():
            if key not in _WHERE:
                raise ParameterError(key, "unknown planner parameter")
            group, name = _WHERE[key]
            by_group.setdefault(group, {})[name] = value
        return dataclasses.replace(
            self, **{g: dataclasses.replace(getattr(self, g), **v) for g, v in by_group.items()}
        )

    def check_budget(self, steps: float | None = None, what: str = "max_steps") -> None:
        """Refuse a run too large to allocate: its step budget (``steps``, default
        ``max_steps``; ``what`` names the field it came from) or its stuck window over
        :data:`MAX_STEPS`. Raises :class:`ParameterError`."""
        budget = self.budget.max_steps if steps is None else steps
        dt, speed = self.vehicle.dt, self.vehicle.speed
        if not budget <= MAX_STEPS:
            raise ParameterError(
                what,
                f"a flight of {budget:.3g} steps of dt {dt:g} s is more than the "
                f"{MAX_STEPS:.0e} one run may take",
            )
        stuck_window = self.stuck.stuck_window
        window = stuck_window / (speed * dt)
        if not window <= MAX_STEPS:
            raise ParameterError(
                "stuck_window",
                f"{stuck_window:g} m is {window:.3g} steps of speed x dt, more than "
                f"{MAX_STEPS:.0e}",
            )


_GROUPS: dict[str, type[Any]] = {
    f.name: cls
    for f, cls in zip(
        fields(ResolvedParams),
        (FieldParams, VehicleParams, GuidanceParams, PreplanParams, StuckParams, BudgetParams),
        strict=True,
    )
}
#: flat parameter name -> (group, field)
_WHERE: dict[str, tuple[str, str]] = {}

#: the parameters whose default is the planner's own: every :class:`Profile` sets them
PLANNER_DEFAULTS: Mapping[str, Any] = MappingProxyType({
    "follow_waypoints": False,
    "takeoff_along_route": True,
    "approach_repulsion": False,
    "apf_probe": False,
    "overflight": False,
})  # fmt: skip
PROFILE_KEYS = ("vehicle", *PLANNER_DEFAULTS)


@dataclass(frozen=True)
class Profile:
    """A planner's row of defaults: the parameter values it starts from (flat names,
    under the user's; every name of :data:`PROFILE_KEYS` among them), the default
    ``rho0`` over the scale L (``rho0_factor``) and the default ``k_rep`` over the
    paper's gain carried to the map's scale (``k_rep_factor``); see :func:`resolve`."""

    name: str
    defaults: Mapping[str, Any]
    rho0_factor: float = 1.0
    k_rep_factor: float = 1.0

    def __post_init__(self) -> None:
        PlannerParams.from_mapping(self.defaults)  # names and values checked
        missing = [k for k in PROFILE_KEYS if self.defaults.get(k) is None]
        if missing:
            raise ValueError(f"profile {self.name!r} must set {', '.join(missing)}")
        object.__setattr__(self, "defaults", MappingProxyType(dict(self.defaults)))


def resolve(given: PlannerParams, profile: Profile, world: World) -> ResolvedParams:
    """The parameters a planner flies: ``given`` (the user's, None: not given), else
    ``profile``'s, else :data:`DEFAULTS`, and the rest derived from ``world`` -- the one
    place defaults are filled in.

    Derived (L the scale, E the largest side of the bounds, m): ``scale`` L = ``rho0``
    when that is given, else max(0.5, E / 40); ``rho0`` = ``rho0_factor`` L; ``k_rep`` =
    ``k_rep_factor`` 3 (L / 0.5 m)^3 (E / 10 m); ``speed`` = 2 L per s; ``dt`` = L / (10
    v); ``max_turn_rate`` = 2 v / L; ``max_steps`` = 10 sqrt(3) E / (v dt);
    ``stuck_window`` = 4 L; ``goal_shield`` = 2 rho0; ``rrt_step`` = max(L, E / 5);
    ``rrt_goal_range`` = ``rrt_step``; ``waypoint_spacing`` = 2 L; ``escape_reach`` =
    :data:`ALL_WAYPOINTS`. Raises :class:`ParameterError` when a step is too short to
    cross the map.

    >>> from apfplan.core.world import Bounds, World
    >>> room = World(Bounds((0, 0, 0), (10, 10, 10)), (), 0.1)
    >>> row = {**PLANNER_DEFAULTS, "vehicle": "heading"}
    >>> p = resolve(PlannerParams(), Profile("a", row), room)
    >>> p.vehicle.scale, p.field.k_rep, p.field.rho0, p.preplan.rrt_step
    (0.5, 3.0, 0.5, 2.0)
    >>> city = World(Bounds((0, 0, 0), (40, 40, 40)), (), 0.1)
    >>> q = resolve(PlannerParams(), Profile("b", row, rho0_factor=0.5), city)
    >>> q.vehicle.scale, q.field.rho0, q.vehicle.speed, q.vehicle.max_turn_rate  # same vehicle
    (1.0, 0.5, 2.0, 4.0)
    >>> round(resolve(PlannerParams(), Profile("c", row, k_rep_factor=0.1), room).field.k_rep, 12)
    0.3
    """
    row = {k: x for k, x in profile.defaults.items() if x is not None}
    v: dict[str, Any] = {**DEFAULTS, **row, **given.given()}
    extent = world.bounds.extent
    if v.get("scale") is not None:
        scale = v["scale"]
    elif v.get("rho0") is not None:
        scale = v["rho0"]
    else:
        scale = max(0.5, extent / 40.0)
    rho0 = v["rho0"] if v.get("rho0") is not None else profile.rho0_factor * scale
    paper_k_rep = 3.0 * (scale / 0.5) ** 3 * extent / 10.0
    k_rep = v["k_rep"] if v.get("k_rep") is not None else profile.k_rep_factor * paper_k_rep
    speed = v["speed"] if v.get("speed") is not None else 2.0 * scale
    dt = v["dt"] if v.get("dt") is not None else scale / (10.0 * speed)
    rrt_step = v["rrt_step"] if v.get("rrt_step") is not None else max(scale, extent / 5.0)
    step_len = speed * dt
    if v.get("max_steps") is not None:
        max_steps = v["max_steps"]
    else:  # a float first: a tiny step must not overflow math.ceil
        steps = 10.0 * math.sqrt(3.0) * extent / step_len if step_len > 0 else math.inf
        if not steps <= 2**62:
            raise ParameterError(
                "dt", f"a step of speed x dt = {step_len:g} m is too short to cross the map"
            )
        max_steps = math.ceil(steps)
    derived = {
        "scale": scale,
        "k_rep": k_rep,
        "rho0": rho0,
        "speed": speed,
        "dt": dt,
        "max_turn_rate": 2.0 * speed / scale,
        "max_steps": max_steps,
        "stuck_window": 4.0 * scale,
        "goal_shield": 2.0 * rho0,
        "rrt_step": rrt_step,
        "rrt_goal_range": rrt_step,
        "waypoint_spacing": 2.0 * scale,
        "escape_reach": ALL_WAYPOINTS,
    }
    for key, value in derived.items():
        if v.get(key) is None:
            v[key] = value
    groups: dict[str, dict[str, Any]] = {g: {} for g in _GROUPS}
    for key, (group, name) in _WHERE.items():
        value = v[key]
        groups[group][name] = float(value) if key in _REAL else value
    return ResolvedParams(**{g: cls(**groups[g]) for g, cls in _GROUPS.items()})


class ParameterError(ValueError):
    """An invalid planner parameter: ``field`` names it, ``problem`` says what is wrong."""

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.problem = problem


def did_you_mean(word: str, choices: tuple[str, ...] | list[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest choice, or an empty string.

    >>> did_you_mean("radus", ["radius", "center"])
    " (did you mean 'radius'?)"
    """
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _annotated(kind: str) -> frozenset[str]:
    """The parameters annotated ``kind`` or ``kind | None`` (the annotations are strings
    under ``from __future__ import annotations``)."""
    return frozenset(f.name for f in fields(PlannerParams) if str(f.type).split(" ")[0] == kind)


# the switches and the counts, read off the annotations so a new field needs no entry
_BOOLEAN = _annotated("bool")
_INTEGER = _annotated("int")
_PROBABILITY = {"rrt_goal_bias", "stuck_progress", "force_floor"}
# upper limits of the counts: each sizes an array or a loop
_CEILINGS: dict[str, float] = {
    "max_steps": float(2**62),  # the budget in effect is checked by check_budget
    "rrt_max_iter": 1e6,
    "rrt_batch": 1e4,
    "rrt_hard_samples": 1e6,
    "escape_reach": float(ALL_WAYPOINTS),
    "rrt_tries": 1000,
    "rrt_hard_tries": 1000,
    "rrt_refine": 1000,
    "rrt_hard_taut": 1000,
    "overflight_taut": 1000,
    "follow_lookahead": 1e6,
    "stuck_retries": 1000,
}
# the lengths, m (MAX_LENGTH); every other real is bounded by MAX_REAL
_LENGTHS = {
    "scale", "rho0", "goal_tolerance", "stuck_window", "goal_shield", "rrt_step",
    "rrt_goal_range", "waypoint_spacing",
}  # fmt: skip
# (lower limit, exclusive?) -- everything else must be > 0
_RANGES: dict[str, tuple[float, bool]] = {
    "k_att": (0.0, False),
    "k_rep": (0.0, False),
    "rrt_goal_bias": (0.0, False),
    "rrt_refine": (0.0, False),
    "rrt_hard_taut": (0.0, False),
    "overflight_taut": (0.0, False),
    "rrt_hard_samples": (0.0, False),
    "rrt_detour": (0.0, False),
    "stuck_retries": (0.0, False),
    "stuck_progress": (0.0, False),
    "escape_reach": (0.0, False),
}


def _flat_names() -> dict[str, tuple[str, str]]:
    """Flat parameter name -> (group, field), in :class:`PlannerParams`' order; raises
    at import when a parameter is in no group, in two, or a group field is no parameter."""
    where: dict[str, tuple[str, str]] = {}
    for group, cls in _GROUPS.items():
        for f in fields(cls):
            if _key(f) in where:
                raise TypeError(f"parameter {_key(f)} is in two groups")
            where[_key(f)] = (group, f.name)
    if set(where) != set(PlannerParams.names()):
        raise TypeError(
            f"groups and PlannerParams differ: {set(where) ^ set(PlannerParams.names())}"
        )
    return {name: where[name] for name in PlannerParams.names()}


_WHERE.update(_flat_names())
# the real parameters: floats once resolved
_REAL = _annotated("float")
#: the defaults that depend neither on the planner nor on the world, by flat name
DEFAULTS: Mapping[str, Any] = MappingProxyType({
    _key(f): f.default
    for cls in _GROUPS.values()
    for f in fields(cls)
    if f.default is not dataclasses.MISSING
})  # fmt: skip
