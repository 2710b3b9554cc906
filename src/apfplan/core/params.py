"""Planner parameters: one immutable object, units in the names' docs, ranges checked.

Fields left at ``None`` are *derived* from the world by :meth:`PlannerParams.resolve`
so that the same defaults serve a 10 m room and a 1 km city (see ``docs/model.md``,
"Defaults"). A resolved object has every field set.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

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
    """Parameters of the APF planners and of their RRT pre-planner.

    Attributes
    ----------
    k_att : attraction gain (paper: 5), 1/s^2 per metre of force unit.
    scale : the vehicle's length scale L, m: how far the fields reach, and what speed,
        time step, turn rate, waypoint spacing and repulsion gain derive from. None:
        ``rho0`` when that is given, else max(0.5, E/40) with E the largest side of the
        bounds (distances are already to the inflated surface, so the clearance does
        not enlarge it).
    k_rep : repulsion gain (paper: 3). None: 3 (L / 0.5 m)^3 (E / 10 m), the paper's
        value carried to other scales so that repulsion at the edge of the zone keeps
        the same ratio to the attraction across the map (repulsion ~ k_rep / L^3,
        attraction ~ k_att E), times the planner's factor: 1 for the paper's fields
        and for fleets, 1/10 for the improved planner's single UAV, which follows a
        certified route and rounds its corners closer with the weaker push
        (docs/model.md, Reading 20).
    rho0 : obstacle influence radius rho0, m (paper: 0.5). None: L times the planner's
        factor: L for the traditional fields, L / 2 for the improved ones, whose limited
        zone rho1 = 2 rho0 then reaches L too (docs/model.md, Reading 17).
    speed : constant UAV speed v, m/s. None: 2 L per second.
    dt : time step, s. None: L / (10 v), so the field is sampled ten times across the
        fields' reach.
    max_turn_rate : heading kinematics turn-rate limit, rad/s. None: 2 v / L (turning
        radius L / 2, inside the repulsion zone).
    vehicle : kinematics, "gradient" or "heading"; None: the planner's default.
    goal_tolerance : reached when within this distance of the goal, m.
    max_steps : step budget before ``timeout``. None: 10 sqrt(3) E / (v dt).
    stuck_window : path length over which progress is judged, m. None: 4 L.
    stuck_progress : a window is "no progress" when the distance to the attractor shrank
        by less than this fraction of the path flown in it.
    stuck_retries : guided planners: a run that ends ``stuck`` flies the same pre-plan
        again with half the influence radius (the same vehicle: ``scale`` and what
        derives from it stay), up to this many times (0: never).
    escape_reach : on a shock, the farthest waypoint in plain sight within this many
        waypoints either side of the next one becomes the attractor. None: all of them
        (in a cup trap the visible one can be far back along the path). 0: the next one
        itself, as in the paper.
    follow_waypoints : guided planners: True follows the RRT waypoints from take-off and
        turns to the goal once the line to it is clear of every influence zone; False
        (the paper) flies to the goal and uses the waypoints only after a shock. None:
        True for the improved planner, False for the guided one.
    fly_both : guided planners: fly the pre-plan both ways (following the waypoints from
        take-off, and goal first) and keep the shorter reached flight; about twice the
        roll-out time.
    approach_repulsion : improved fields: scale each static obstacle's repulsion by how
        the UAV approaches it (full head-on, none flying along or away from it beyond
        rho0; :func:`apfplan.core.fields.approach_factor`). A flight that collides or leaves
        the bounds with it is flown again as the earlier defaults fly it (the paper's
        gain, taking off for the goal; Readings 20-21), then without it. None: on for
        one UAV, off for fleets (docs/model.md, Reading 18).
    goal_homing : heading kinematics: with the goal as the attractor and no obstacle
        within the influence radius, turn at the full rate (not the proportional
        ``|F_perp| / v``), and fly out of the turning circle until the goal is a step
        outside it (docs/model.md, Reading 19). False: the proportional turn everywhere,
        which can orbit a goal it passed within two turning radii.
    takeoff_along_route : a flight that follows the waypoints from take-off takes off
        heading for the first waypoint, along its route, rather than for the goal
        (docs/model.md, Reading 21). False: for the goal, as before. None: on for one
        UAV, off for fleets.
    apf_probe : guided planners with ``rrt_method`` "connect": before any tree is grown,
        fly the planner's own field goal first, with no waypoints and four times the time
        step, for at most twice the start-goal distance; when that probe reaches, its
        trajectory, shortcut, is a candidate route, kept without growing a tree when it
        is within the detour limit (``rrt_detour``). RRT-Connect is grown only where the
        field alone fails (docs/model.md, Reading 23). None: on for the improved
        planner's single UAV, off for the guided one and for fleets.
    probe_finish : with ``apf_probe`` on, where the first tree was hard (``rrt_hard_samples``):
        from each interior vertex of the route kept, the probe flies to the goal, and the
        route up to that vertex plus the probe's route, where shorter pulled taut, is the
        route (docs/model.md, Reading 25).
    overflight : guided planners with ``rrt_method`` "connect", where the probe's route
        was not kept: the route straight up from the start to the transit altitude (the
        bounds' top less the fields' reach), level, and straight down onto the goal;
        where its three edges are free, pulled taut it is a candidate, kept with no tree
        grown when within the detour limit (docs/model.md, Reading 24). None: on for the
        improved planner's single UAV, off for the guided one and for fleets.
    force_floor : repulsion is evaluated at max(d, force_floor * rho0): caps the force.
    goal_shield : improved planner only: repulsion is scaled by min(1, d_g / goal_shield)^2
        so obstacles near the goal cannot make it unreachable, m. None: 2 rho0.
    goal_shielding : improved fields: apply the goal shield (``goal_shield``). False: the
        repulsion of eqs 9-10 acts unscaled up to the goal, as in the paper.
    bounds_repulsion : the six faces of the flight bounds repel within ``scale`` of
        them, like obstacle surfaces (docs/model.md, Reading 12). False: no walls, as
        in the paper (a UAV turned towards a face flies out of the bounds).
    goal_capture : heading kinematics: fly straight while the goal lies inside the
        turning circle, so the turn that follows meets it (docs/model.md, Reading 15).
        False: the heading always turns by the force, as in the paper.
    backward_turn : heading kinematics: a force with a backward component turns the
        heading at the full rate, an exactly opposed one towards a fixed perpendicular
        (docs/model.md, Reading 9). False: only the force's normal component turns it,
        at ``|F_perp| / v``, as the paper says (an opposed force does not turn it).
    rrt_method : pre-planner: "connect" (bidirectional RRT-Connect: two trees, from the
        start and from the goal) or "rrt" (the paper's Steps 1-8, one tree).
    rrt_step : RRT extension step Delta, m. None: max(L, E / 5) (long steps: fewer
        nodes; OMPL's RRT default range is a fifth of the diagonal).
    rrt_goal_bias : probability of sampling the goal itself.
    rrt_goal_range : RRT stops when a new node is this close to the goal, m. None: rrt_step.
    rrt_max_iter : RRT iteration budget (samples drawn).
    rrt_batch : samples extended per vectorised batch.
    rrt_tries : at most this many RRT-Connect pre-plans, grown one after the other from
        the run's generator; the shortest (refined) path is kept. 1: a single tree. A
        candidate route from ``apf_probe`` or ``overflight`` that was not kept outright
        counts as one of them.
    rrt_detour : another pre-plan is grown only while the shortest so far is longer than
        (1 + rrt_detour) times the straight start-goal distance (0: until one is
        straight, i.e. all ``rrt_tries`` of them): a second tree where the route
        detours, none where it is nearly straight (docs/model.md, Defaults).
    rrt_refine : densify-and-shortcut rounds after the greedy shortcut (0: the greedy
        shortcut only), pulling the path taut (:func:`apfplan.planning.rrt.shortcut_path`).
    rrt_taut : with ``rrt_tries`` > 1, the trees' routes are compared (and the detour
        test made) by their length pulled taut with up to this many rounds of corner
        cutting (:func:`apfplan.planning.rrt.taut_length`), not by their refined length; the
        route flown is still the refined one. 0 (default): by the refined length.
    rrt_hard_samples : with ``rrt_tries`` > 1, a first RRT-Connect tree that drew at
        least this many samples (a narrow passage: the bug trap, the stacked floors)
        raises the tree budget to ``rrt_hard_tries``, compared by the taut gauge with at
        least 2 rounds (docs/model.md, Reading 22). 0: never.
    rrt_hard_tries : the tree budget after such a hard first tree (the detour limit
        still stops early).
    waypoint_spacing : spacing of the waypoints cut from the RRT path, m. None: 2 L.
    """

    k_att: float = 5.0
    scale: float | None = None
    k_rep: float | None = None
    rho0: float | None = None
    speed: float | None = None
    dt: float | None = None
    max_turn_rate: float | None = None
    vehicle: Vehicle | None = None
    goal_tolerance: float = 0.2
    max_steps: int | None = None
    stuck_window: float | None = None
    stuck_progress: float = 0.1
    stuck_retries: int = 1
    escape_reach: int | None = None
    follow_waypoints: bool | None = None
    fly_both: bool = False
    approach_repulsion: bool | None = None
    goal_homing: bool = True
    takeoff_along_route: bool | None = None
    apf_probe: bool | None = None
    probe_finish: bool = True
    overflight: bool | None = None
    force_floor: float = 0.05
    goal_shield: float | None = None
    goal_shielding: bool = True
    bounds_repulsion: bool = True
    goal_capture: bool = True
    backward_turn: bool = True
    rrt_method: RRTMethod = "connect"
    rrt_step: float | None = None
    rrt_goal_bias: float = 0.05
    rrt_goal_range: float | None = None
    rrt_max_iter: int = 5000
    rrt_batch: int = 16
    rrt_refine: int = 3
    rrt_tries: int = 2
    rrt_taut: int = 0
    rrt_detour: float = 0.1
    rrt_hard_samples: int = 500
    rrt_hard_tries: int = 6
    waypoint_spacing: float | None = None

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
    def from_mapping(cls, values: dict[str, Any]) -> PlannerParams:
        """Build from a mapping, rejecting unknown names with a did-you-mean hint."""
        known = cls.names()
        for key in values:
            if key not in known:
                raise ParameterError(key, "unknown planner parameter" + did_you_mean(key, known))
        return cls(**values)

    def with_overrides(self, values: dict[str, Any]) -> PlannerParams:
        """A copy with ``values`` replaced (validated like :meth:`from_mapping`)."""
        merged = {**asdict(self), **values}
        return PlannerParams.from_mapping(merged)

    def resolve(
        self,
        extent: float,
        clearance: float,
        default_vehicle: Vehicle,
        rho0_factor: float = 1.0,
        k_rep_factor: float = 1.0,
    ) -> PlannerParams:
        """Every ``None`` replaced by its derived default.

        ``extent`` is the largest side of the flight bounds (m), ``clearance`` the
        scenario's free margin (m), ``rho0_factor`` the default influence radius as a
        fraction of the scale L (the improved planner: 0.5, so that its limited zone
        rho1 = 2 rho0 reaches L; ``PLANNERS[name].rho0_factor``), ``k_rep_factor`` the
        default repulsion gain over the paper's carried to this scale (the improved
        planner: 0.1, Reading 20; ``PLANNERS[name].k_rep_factor``).

        >>> p = PlannerParams().resolve(10.0, 0.1, "heading")
        >>> p.scale, p.k_rep, p.rho0, p.speed, p.dt, p.rrt_step, p.waypoint_spacing
        (0.5, 3.0, 0.5, 1.0, 0.05, 2.0, 1.0)
        >>> q = PlannerParams().resolve(40.0, 0.1, "heading", rho0_factor=0.5)
        >>> q.scale, q.rho0, q.speed, q.max_turn_rate, q.waypoint_spacing  # same vehicle
        (1.0, 0.5, 2.0, 4.0, 2.0)
        >>> round(PlannerParams().resolve(10.0, 0.1, "heading", k_rep_factor=0.1).k_rep, 12)
        0.3
        """
        if self.scale is not None:
            scale = self.scale
        elif self.rho0 is not None:
            scale = self.rho0
        else:
            scale = max(0.5, extent / 40.0)
        rho0 = self.rho0 if self.rho0 is not None else rho0_factor * scale
        paper_k_rep = 3.0 * (scale / 0.5) ** 3 * extent / 10.0
        k_rep = self.k_rep if self.k_rep is not None else k_rep_factor * paper_k_rep
        speed = self.speed if self.speed is not None else 2.0 * scale
        dt = self.dt if self.dt is not None else scale / (10.0 * speed)
        rrt_step = self.rrt_step if self.rrt_step is not None else max(scale, extent / 5.0)
        step_len = speed * dt
        if self.max_steps is not None:
            max_steps = self.max_steps
        else:  # a float first: a tiny step must not overflow math.ceil
            steps = 10.0 * math.sqrt(3.0) * extent / step_len if step_len > 0 else math.inf
            if not steps <= 2**62:
                raise ParameterError(
                    "dt", f"a step of speed x dt = {step_len:g} m is too short to cross the map"
                )
            max_steps = math.ceil(steps)
        return replace(
            self,
            scale=scale,
            k_rep=k_rep,
            rho0=rho0,
            speed=speed,
            dt=dt,
            max_turn_rate=self.max_turn_rate or 2.0 * speed / scale,
            vehicle=self.vehicle or default_vehicle,
            max_steps=max_steps,
            stuck_window=self.stuck_window or 4.0 * scale,
            goal_shield=self.goal_shield or 2.0 * rho0,
            rrt_step=rrt_step,
            rrt_goal_range=self.rrt_goal_range or rrt_step,
            waypoint_spacing=self.waypoint_spacing or 2.0 * scale,
        )

    def check_budget(self, steps: float | None = None, what: str = "max_steps") -> None:
        """Refuse a resolved run too large to allocate: its step budget (``steps``, default
        ``max_steps``; ``what`` names the field it came from) or its stuck window over
        :data:`MAX_STEPS`. Raises :class:`ParameterError`."""
        budget = _resolved(self.max_steps) if steps is None else steps
        dt = _resolved(self.dt)
        if not budget <= MAX_STEPS:
            raise ParameterError(
                what,
                f"a flight of {budget:.3g} steps of dt {dt:g} s is more than the "
                f"{MAX_STEPS:.0e} one run may take",
            )
        window = _resolved(self.stuck_window) / (_resolved(self.speed) * dt)
        if not window <= MAX_STEPS:
            raise ParameterError(
                "stuck_window",
                f"{_resolved(self.stuck_window):g} m is {window:.3g} steps of "
                f"speed x dt, more than {MAX_STEPS:.0e}",
            )

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (for result files)."""
        return asdict(self)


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
    "escape_reach": 1e6,
    "rrt_tries": 1000,
    "rrt_hard_tries": 1000,
    "rrt_refine": 1000,
    "rrt_taut": 1000,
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
    "rrt_taut": (0.0, False),
    "rrt_hard_samples": (0.0, False),
    "rrt_detour": (0.0, False),
    "stuck_retries": (0.0, False),
    "stuck_progress": (0.0, False),
    "escape_reach": (0.0, False),
}


def _resolved(value: float | None) -> float:
    """A field :meth:`PlannerParams.resolve` has set (never None after it)."""
    if value is None:
        raise ValueError("parameters are not resolved")
    return value
