"""The planners of the paper's Figure 5 and apfplan's own, behind one interface.

* ``traditional`` -- traditional fields to the goal only, ``gradient`` kinematics.
* ``guided``      -- traditional fields plus the RRT waypoints, ``gradient`` kinematics.
* ``paper``       -- the paper's improved method as written: the one-tree RRT (Steps
  1-8), shortcut and cut into waypoints that act only after a shock, the fields of eqs
  7-10 (repulsion limited to rho1 = 2 rho0), ``heading`` kinematics turning by the
  force's normal component; every mechanism beyond the paper off (:data:`PAPER_PROFILE`,
  docs/model.md "What the paper lacks").
* ``improved``    -- apfplan's: guided plus the dynamic coefficients (eta, lambda, goal
  shield), ``heading`` kinematics, and the mechanisms below.

Local minimum ("shock", paper section 4): over the last ``stuck_window`` metres of
flight the distance to the attractor shrank by less than ``stuck_progress`` times the
distance flown. On a shock the guided planners switch the attraction to the waypoint
ahead of the nearest one (or, already following waypoints, to the next one), follow
waypoints while they are reached, and return to the goal as soon as the straight line to
it is clear of every obstacle's influence zone (so no repulsion acts along it).

Beyond the paper (``docs/model.md``, Readings 13-18): the pre-plan is a compiled
RRT-Connect by default (``rrt_method``); the improved planner follows the waypoints
from take-off, string-pulled (``follow_waypoints``); a constant-speed UAV flies straight
while its goal is inside its turning circle (goal capture); a guided run that ends
``stuck`` flies the same pre-plan again with half the influence radius
(``stuck_retries``); the improved field reaches as far as the traditional one, the
vehicle's scale ``L`` (Reading 17); and its repulsion acts on the approach
(``approach_repulsion``, with a full-repulsion flight when that one crashes, Reading 18).
Before any tree, the improved single UAV's pre-plan asks its own field: a goal-first
probe that reaches gives the route (``apf_probe``, Reading 23); then the overflight,
straight up, level and down, where free (``overflight``, Reading 24); and the probe
finishes a hard map's route where that is shorter (with ``apf_probe``, Reading 25).

Each planner is one row, a :class:`Strategy`: what its code does (guided, improved
fields) and its :class:`~apfplan.core.params.Profile` of defaults, from which
:func:`~apfplan.core.params.resolve` makes the :class:`~apfplan.core.params.ResolvedParams`
everything below takes.

A run ends with a :class:`~apfplan.core.result.Status`; a ``reached`` trajectory has passed
the exact segment check with the clearance on every step.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, TypeAlias

import numpy as np

from apfplan.core.geometry import FloatArray
from apfplan.core.metrics import compute_metrics
from apfplan.core.params import PLANNER_DEFAULTS, PlannerParams, Profile, ResolvedParams, resolve
from apfplan.core.result import PlanResult, RRTResult, Status
from apfplan.core.world import World, edge_grid
from apfplan.planning.rrt import (
    Flight,
    FlyArgs,
    connect_flown,
    cut_waypoints,
    rrt,
    rrt_connect_measured,
    shortcut_path,
    straight_free,
    taut_length,
)
from apfplan.planning.rrt import prepare as prepare_preplan
from apfplan.scenario.types import Scenario


@dataclass(frozen=True)
class Strategy:
    """What distinguishes the planners: what their code does, and their row of defaults
    (``profile``: the vehicle, the switches whose default is the planner's, the factors
    of rho0 and k_rep; docs/model.md)."""

    name: str
    guided: bool
    improved_fields: bool
    profile: Profile

    def resolve(self, params: PlannerParams, world: World) -> ResolvedParams:
        """``params`` with every default filled in for this planner on ``world``: its
        profile's, then the derived ones (:func:`apfplan.core.params.resolve`)."""
        return resolve(params, self.profile, world)

    def full_repulsion_gain(self, given: PlannerParams, resolved: ResolvedParams) -> float:
        """The repulsion gain of the flights after a crash (Reading 18's fallback, both
        of them): the paper's gain carried to the scale where ``k_rep`` is derived
        (undoing this planner's ``k_rep_factor``, Reading 20), the given one where
        ``given`` sets it."""
        k_rep = resolved.field.k_rep
        return k_rep if given.k_rep is not None else k_rep / self.profile.k_rep_factor


#: the ``paper`` planner's profile: every mechanism the paper does not have, off (the
#: table "What the paper lacks" of docs/model.md lists each with its group and reason;
#: tests/test_paper.py checks the two agree)
PAPER_PROFILE: Mapping[str, Any] = MappingProxyType({
    # pre-plan: the one-tree RRT of Steps 1-8, uniform samples one at a time, the
    # greedy shortcut only; no probe (nor its finish), overflight or second tree
    "rrt_method": "rrt",
    "rrt_goal_bias": 0.0,
    "rrt_batch": 1,
    "rrt_refine": 0,
    "rrt_tries": 1,
    "rrt_hard_samples": 0,
    "apf_probe": False,
    "overflight": False,
    # guidance: the goal first, the waypoints only after a shock
    "follow_waypoints": False,
    "takeoff_along_route": False,
    # stuck: the waypoint after the nearest one, no plain-sight search, no retry
    "escape_reach": 0,
    "stuck_retries": 0,
    # field: eqs 7-10 alone
    "approach_repulsion": False,
    "goal_shielding": False,
    "bounds_repulsion": False,
    # vehicle: the turn by the force's normal component alone
    "goal_homing": False,
    "goal_capture": False,
    "backward_turn": False,
})  # fmt: skip

#: the planners, each one row: what its code does (guided, improved fields) and its
#: profile of defaults (the parameters not listed take :data:`PLANNER_DEFAULTS` and
#: :data:`apfplan.core.params.DEFAULTS`)
PLANNERS: dict[str, Strategy] = {
    "traditional": Strategy(
        "traditional", False, False,
        Profile("traditional", {**PLANNER_DEFAULTS, "vehicle": "gradient"}),
    ),
    "guided": Strategy(
        "guided", True, False, Profile("guided", {**PLANNER_DEFAULTS, "vehicle": "gradient"})
    ),
    # rho0 = L / 2, so that the improved zone rho1 = 2 rho0 reaches L (Reading 17), and a
    # tenth of the paper's gain: the single UAV follows a certified route, and the
    # weaker push rounds its corners closer (Reading 20)
    "improved": Strategy(
        "improved", True, True,
        Profile(
            "improved",
            {**PLANNER_DEFAULTS, "vehicle": "heading", "follow_waypoints": True,
             "approach_repulsion": True, "apf_probe": True, "overflight": True},
            rho0_factor=0.5, k_rep_factor=0.1,
        ),
    ),
    # the paper's single rho0 (rho1 = 2 rho0) and its gain carried to the scale
    "paper": Strategy(
        "paper", True, True, Profile("paper", {"vehicle": "heading", **PAPER_PROFILE})
    ),
}  # fmt: skip


#: the rules of the heading kinematics beyond the paper (docs/model.md, group "vehicle")
VEHICLE_RULES = ("backward_turn", "goal_capture", "goal_homing")


def as_written(scenario: Scenario, **overrides: Any) -> dict[str, Any]:
    """Overrides that fly any planner of :data:`PLANNERS` with the paper's mechanisms
    alone: :data:`PAPER_PROFILE` under ``scenario``'s ``planner:`` block and
    ``overrides``, stacked as :func:`~apfplan.core.params.resolve` stacks a profile
    (``apfplan compare`` flies the paper's traditional and RRT-guided planners so)."""
    return {**PAPER_PROFILE, **scenario.planner, **overrides}


def vehicle_model(params: ResolvedParams) -> str:
    """The vehicle model ``params`` fly: ``gradient``; ``heading``, the paper's turn by
    the force's normal component alone; ``heading+`` with every rule of
    :data:`VEHICLE_RULES` on (apfplan's: Readings 9, 15, 19), or ``heading+`` and the
    names of those on.

    >>> from apfplan.scenario.schema import load_scenario
    >>> room = load_scenario("paper")
    >>> p = PLANNERS["improved"].resolve(PlannerParams(), room.world)
    >>> vehicle_model(p), vehicle_model(p.replace(goal_homing=False))
    ('heading+', 'heading+backward_turn,goal_capture')
    """
    if params.vehicle.kinematics != "heading":
        return str(params.vehicle.kinematics)
    on = [name for name in VEHICLE_RULES if getattr(params.vehicle, name)]
    if not on:
        return "heading"
    return "heading+" if len(on) == len(VEHICLE_RULES) else "heading+" + ",".join(on)


def plan(
    scenario: Scenario,
    planner: str = "improved",
    seed: int | None = None,
    **overrides: Any,
) -> PlanResult:
    """Plan a path for ``scenario`` with ``planner``.

    Parameters
    ----------
    scenario : the problem (see :func:`apfplan.load_scenario`).
    planner : a key of :data:`PLANNERS`: "traditional", "guided", "improved" or "paper".
    seed : seed of the run's ``numpy.random.Generator``; None: the scenario's seed, or 0.
    overrides : planner parameters (:class:`~apfplan.core.params.PlannerParams` fields) on
        top of the scenario's ``planner:`` block, itself on top of the planner's
        profile (:func:`~apfplan.core.params.resolve`).

    Returns
    -------
    PlanResult with status, trajectory, RRT pre-plan and metrics.
    """
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner '{planner}' (choose from {', '.join(PLANNERS)})")
    strategy = PLANNERS[planner]
    world = scenario.world
    given = scenario.planner_params(**overrides)
    params = strategy.resolve(given, world)
    params.check_budget()
    full_k_rep = strategy.full_repulsion_gain(given, params)
    run_seed = seed if seed is not None else (scenario.seed if scenario.seed is not None else 0)
    rng = np.random.default_rng(run_seed)
    prepare(world)
    # the problem's input, like the map's preprocessing, is made before the clock starts
    start, goal = scenario.start_array, scenario.goal_array
    waypoints = np.zeros((0, 3))
    # and so is the compiled kernels' parameter vector (the setup, as OMPL's is outside
    # its clock); flights with other parameters (fallback, retry) pack theirs
    prm = kernel_params(params, strategy, world)
    probe = _probe_setup(world, start, goal, params, strategy)
    # numba's one-off work in the call (compiling kernels, loading them from its cache)
    # is timed apart: the planning clock is the call's time with warm kernels
    from apfplan._engine.jit import jit_seconds

    jit0 = jit_seconds()
    t0 = time.perf_counter()
    pre: RRTResult | None = None
    flown: Flight | None = None
    if strategy.guided:
        # the pre-plan, and its flight when flown in the growth's last compiled call
        pre, flown = _preplan(world, start, goal, params, rng, prm, strategy, probe)
        waypoints = pre.waypoints
    if pre is not None and not pre.success:
        # no flight: one sample at the start, heading for the goal at the cruise speed
        heading = goal - start
        norm = float(np.linalg.norm(heading))
        heading = heading / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
        speed = params.vehicle.speed
        status, pos, vel = Status.NO_PREPLAN, start[None].copy(), speed * heading[None]
    notes: list[str] = []
    if pre is None or pre.success:
        status, pos, vel, params = _fly(
            world, start, goal, waypoints, params, strategy, notes, prm, flown, full_k_rep
        )
    retries = 0
    while status is Status.STUCK and pre is not None and retries < params.stuck.stuck_retries:
        # a passage narrower than the influence zone: fly the same pre-plan again with
        # half the influence radius and the same vehicle (scale, speed, turn rate,
        # waypoints)
        retries += 1
        notes.append(f"stuck with rho0 = {params.field.rho0:g} m; flown again with half of it")
        smaller = {
            "rho0": params.field.rho0 / 2.0,
            "scale": params.vehicle.scale,
            "follow_waypoints": params.guidance.follow_waypoints,
            "approach_repulsion": params.field.approach_repulsion,
        }
        params = strategy.resolve(scenario.planner_params(**{**overrides, **smaller}), world)
        status, pos, vel, params = _fly(
            world, start, goal, waypoints, params, strategy, notes, full_k_rep=full_k_rep
        )
    elapsed = time.perf_counter() - t0
    jit = jit_seconds() - jit0
    # the roll-out checks every step exactly; this re-check (not timed, like the
    # benchmark's certification of other planners) guards the guarantee itself
    if status is Status.REACHED and not world.path_free(pos):
        status = Status.COLLIDED
        notes.append("certification failed: a segment violates the clearance")
    dt = params.vehicle.dt
    times = np.arange(len(pos), dtype=np.float64) * dt
    if status is Status.REACHED and len(pos) > 1:
        # the last step may be partial: its time follows from the distance at speed v
        last = float(np.linalg.norm(pos[-1] - pos[-2]))
        times[-1] = times[-2] + last / params.vehicle.speed
    metrics = compute_metrics(world, pos, elapsed - jit, jit)
    return PlanResult(
        status=status,
        planner=planner,
        times=times,
        positions=pos,
        velocities=vel,
        rrt=pre,
        metrics=metrics,
        params=params,
        seed=run_seed,
        scenario=scenario.name,
        notes=tuple(notes),
        scenario_source=scenario.source_ref,
    )


def _fly(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    waypoints: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
    notes: list[str],
    prm: FloatArray | None = None,
    flown: Flight | None = None,
    full_k_rep: float | None = None,
) -> tuple[Status, FloatArray, FloatArray, ResolvedParams]:
    """One roll-out, flown again while it collides or leaves the bounds with the
    approach factor: first as the defaults before Readings 20 and 21 fly it (the
    paper's gain ``full_k_rep``, taking off for the goal) when that differs, then also
    without the factor (Reading 18's full repulsion); returns the parameters flown.
    ``prm``: ``params``' kernel vector, when already made; ``flown``: that roll-out,
    when already flown (:func:`_preplan`); ``full_k_rep``: the gain of the fallback
    flights (:meth:`Strategy.full_repulsion_gain`; None: ``params.k_rep``)."""
    if flown is not None:
        status, pos, vel = _STATUS_CODES[flown[0]], flown[1], flown[2]
    else:
        status, pos, vel = rollout(world, start, goal, waypoints, params, strategy, prm=prm)
    if not (_crashed(status) and approach_active(params, strategy)):
        return status, pos, vel, params
    earlier = params.replace(
        k_rep=params.field.k_rep if full_k_rep is None else full_k_rep,
        takeoff_along_route=False,
    )
    if earlier != params:
        # so that the defaults of Readings 20-21 lose no run the earlier ones reached
        notes.append(f"{status.value}; flown again with the earlier defaults")
        params = earlier
        status, pos, vel = rollout(world, start, goal, waypoints, params, strategy)
        if not _crashed(status):
            return status, pos, vel, params
    notes.append(f"{status.value} with approach_repulsion; flown again with the full repulsion")
    params = params.replace(approach_repulsion=False)
    status, pos, vel = rollout(world, start, goal, waypoints, params, strategy)
    return status, pos, vel, params


def _crashed(status: Status) -> bool:
    """Whether a flight ended against an obstacle or out of the bounds."""
    return status in (Status.COLLIDED, Status.OUT_OF_BOUNDS)


def approach_active(params: ResolvedParams, strategy: Strategy) -> bool:
    """Whether the improved repulsion is scaled by the approach factor (Reading 18)."""
    return strategy.improved_fields and params.field.approach_repulsion


def prepare(world: World) -> None:
    """One-off map preprocessing for the compiled kernels (packed shapes, the edge-test
    grid), kept with the world: :func:`plan` does it before its clock starts, so
    planning time counts planning only (docs/benchmarks.md)."""
    world.geo  # noqa: B018 -- built and kept with the world
    world.scene_size  # noqa: B018
    prepare_preplan(world)  # the roll-out tests edges on the same grid


def preplan(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    rng: np.random.Generator,
    planner: str = "improved",
) -> RRTResult:
    """The RRT pre-plan (shortcut, cut into waypoints) with the resolved ``params``;
    with ``params.apf_probe``, the probe flies ``planner``'s field first, and with
    ``params.overflight`` the overflight is tried (Readings 23-24)."""
    strategy = PLANNERS[planner]
    probe = _probe_setup(world, start, goal, params, strategy)
    return _preplan(world, start, goal, params, rng, None, strategy, probe)[0]


#: the probe's parameters and their kernel vector
ProbeArgs: TypeAlias = tuple[ResolvedParams, FloatArray]


def probe_params(params: ResolvedParams, start: FloatArray, goal: FloatArray) -> ResolvedParams:
    """The parameters of the APF probe from ``start`` to ``goal`` (m): goal first with no
    waypoints, taking off for the goal, ``probe_dt_factor`` times the time step and at
    most ``probe_reach`` times the start-goal distance of flight (and no more steps than
    ``max_steps``)."""
    dt = params.vehicle.dt * params.preplan.probe_dt_factor
    step = params.vehicle.speed * dt
    steps = math.ceil(params.preplan.probe_reach * math.dist(start, goal) / step)
    return params.replace(
        dt=dt,
        max_steps=max(1, min(params.budget.max_steps, steps)),
        follow_waypoints=False,
        takeoff_along_route=False,
    )


def _probe_setup(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
) -> ProbeArgs | None:
    """The probe's arguments for :func:`_preplan` when ``params`` fly one (None: no
    probe): its parameters and their kernel vector (made before a plan's clock starts,
    as the flight's own is)."""
    pre = params.preplan
    if not (strategy.guided and pre.apf_probe and pre.rrt_method == "connect"):
        return None
    pp = probe_params(params, start, goal)
    return pp, kernel_params(pp, strategy, world)


def _probe(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    probe: ProbeArgs,
    fly: FlyArgs | None,
) -> tuple[RRTResult | None, float, Flight | None]:
    """The APF probe (Reading 23): the field of ``probe``'s kernel vector (its
    planner's, :func:`_probe_setup`) flown goal first with ``probe``'s parameters;
    when it reaches (and its end sees the goal), its trajectory plus the goal, greedily
    shortcut, is a route, cut into waypoints at ``params.waypoint_spacing``. Returns
    that pre-plan (None: the probe failed), its route's length (m) and, with ``fly``,
    the flight of its waypoints when the route is no longer than ``fly[0]`` (flown in
    the probe's compiled call)."""
    from apfplan._engine import rrt_kernels as RK

    pp, pprm = probe
    spacing = params.guidance.waypoint_spacing
    flight: Flight | None = None
    limit, prm, max_steps = (-1.0, pprm, 0) if fly is None else fly
    found, traj, route, wps, length, code, pos, vel = RK.probe_flown(
        start, goal, spacing, world.geo, *edge_grid(world), pprm, pp.budget.max_steps,
        limit, prm, max_steps,
    )  # fmt: skip
    if code >= 0:
        flight = (int(code), pos, vel)
    if not found:
        return None, 0.0, None
    parents = np.arange(-1, len(traj) - 1, dtype=np.intp)
    return RRTResult(True, traj, parents, traj, route, wps, 0, "apf-probe"), float(length), flight


def _finished_by_probe(
    world: World,
    goal: FloatArray,
    params: ResolvedParams,
    probe: ProbeArgs,
    route: RRTResult,
    gauge: float,
    taut: int,
) -> RRTResult:
    """A tree's route finished by the APF probe (Reading 25): from each interior
    vertex of ``route.path`` in turn the probe flies to ``goal``; where it reaches, the
    route up to that vertex plus the probe's route from it, greedily shortcut, is a
    candidate, gauged pulled taut with ``taut`` rounds. Returns the shortest candidate
    shorter than ``gauge`` (the route's own gauge, m), or ``route``."""
    pprm = probe[1]  # its kernel vector holds no step budget: the same from any vertex
    path = route.path
    best, best_gauge = route, gauge
    for k in range(1, len(path) - 1):
        at_k = probe_params(params, path[k], goal)
        probed, _, _ = _probe(world, path[k], goal, params, (at_k, pprm), None)
        if probed is None:
            continue
        joined = shortcut_path(world, np.vstack([path[:k], probed.path]))
        length = taut_length(world, joined, taut)
        if length < best_gauge:
            wps = cut_waypoints(joined, params.guidance.waypoint_spacing)
            best = dataclasses.replace(route, path=joined, waypoints=wps, source="rrt+apf-probe")
            best_gauge = length
    return best


def _overflight(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
    fly: FlyArgs | None,
) -> tuple[RRTResult | None, float, Flight | None]:
    """The overflight (Reading 24): straight up from ``start`` to the transit altitude
    (the bounds' top less the fields' reach: ``2 rho0`` for the improved fields,
    ``rho0`` for the others, so the level leg is out of the ceiling's repulsion), level
    to above ``goal``, straight down onto it. Where the three edges are free, pulled
    taut (``overflight_taut`` rounds) and cut into waypoints, it is a pre-plan. Returns
    it (None: blocked, or an end at or above that altitude), its pulled length (m) and,
    with ``fly``, its flight when no longer than ``fly[0]``."""
    from apfplan._engine import rrt_kernels as RK

    reach = params.field.rho0 * (2.0 if strategy.improved_fields else 1.0)
    level = world.bounds.hi[2] - reach
    if level <= max(start[2], goal[2]):
        return None, 0.0, None
    spacing = params.guidance.waypoint_spacing
    line = np.array([start, [start[0], start[1], level], [goal[0], goal[1], level], goal])
    flight: Flight | None = None
    limit, prm, max_steps = (-1.0, np.zeros(0), 0) if fly is None else fly
    found, route, wps, length, code, pos, vel = RK.overflight_flown(
        start, goal, float(level), params.preplan.overflight_taut, spacing, world.geo,
        *edge_grid(world), limit, prm, max_steps,
    )  # fmt: skip
    if code >= 0:
        flight = (int(code), pos, vel)
    if not found:
        return None, 0.0, None
    parents = np.arange(-1, len(line) - 1, dtype=np.intp)
    result = RRTResult(True, line, parents, line, route, wps, 0, "overflight")
    return result, float(length), flight


def _preplan(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    params: ResolvedParams,
    rng: np.random.Generator,
    prm: FloatArray | None,
    strategy: Strategy,
    probe: ProbeArgs | None,
) -> tuple[RRTResult, Flight | None]:
    """:func:`preplan` and, with ``prm`` (the improved flight's kernel vector,
    RRT-Connect), the roll-out of the route it keeps when the growth's last
    compiled call knows that tree is the one kept -- the only tree, or one within the
    detour limit -- and flies it there: a compiled call less per plan. None: not flown
    (an earlier tree was kept, or none succeeded, or no ``prm``). Unless the straight
    segment is free, with ``probe`` (:func:`_probe_setup`) the APF probe flies
    ``strategy``'s field first (Reading 23), then with ``overflight`` the
    overflight is tried (Reading 24): a route of theirs within the detour limit is kept
    with no tree grown (and flown in its call); the shorter longer one is a candidate
    the trees are compared with, and counts as one route of ``rrt_tries``. A hard first
    tree (``rrt_hard_samples``) raises the budget to ``rrt_hard_tries`` trees compared
    pulled taut (``rrt_hard_taut``, Reading 22), and with ``probe`` the probe finishes
    the route kept (Reading 25)."""
    pre = params.preplan
    if pre.rrt_method != "connect":
        return rrt(
            world,
            start,
            goal,
            rng,
            step=pre.rrt_step,
            goal_bias=pre.rrt_goal_bias,
            goal_range=pre.rrt_goal_range,
            max_iter=params.budget.rrt_max_iter,
            batch=pre.rrt_batch,
            spacing=params.guidance.waypoint_spacing,
            refine=pre.rrt_refine,
        ), None
    # up to rrt_tries trees from the same generator, one after the other, another one
    # only while the shortest route so far detours by more than rrt_detour: keep the
    # shortest (the first of equals), measured as refined. A tree flown in its call is
    # the one kept: its refined length is within the limit, and so is its taut one
    # (never longer). A first tree that drew rrt_hard_samples samples or more (a narrow
    # passage) raises the budget to rrt_hard_tries trees, compared pulled taut with
    # rrt_hard_taut rounds -- what the flight makes of it (Reading 22); taut 0: refined
    single = pre.rrt_tries == 1
    limit = math.inf if single else (1.0 + pre.rrt_detour) * math.dist(start, goal)
    fly = None if prm is None else (limit, prm, params.budget.max_steps)
    best: RRTResult | None = None
    best_length = math.inf
    tries, taut = pre.rrt_tries, 0
    # the probe and the overflight first, but not where the straight segment is free:
    # the trees' first test keeps it, the shortest route, with no sample
    wanted = probe is not None or pre.overflight
    candidates = wanted and not straight_free(world, start, goal)
    if candidates and probe is not None:
        probed, length, probe_flight = _probe(world, start, goal, params, probe, fly)
        if probed is not None:
            if taut > 0:
                length = taut_length(world, probed.path, taut)
            if length <= limit:
                return probed, probe_flight
            best, best_length = probed, length
    if candidates and pre.overflight:
        over, length, over_flight = _overflight(world, start, goal, params, strategy, fly)
        if over is not None:
            if length <= limit:
                return over, over_flight
            if length < best_length:
                best, best_length = over, length
    # a candidate kept from those two counts as one route of the rrt_tries budget
    grown_so_far = 0
    candidate = 0 if best is None else 1
    hard = False
    while candidate + grown_so_far < tries:
        grown = (world, start, goal, rng, pre.rrt_step, params.budget.rrt_max_iter)
        tree = (params.guidance.waypoint_spacing, True, pre.rrt_refine)
        flight: Flight | None = None
        if fly is None:
            found, length = rrt_connect_measured(*grown, *tree)
        else:
            found, length, flight = connect_flown(*grown, *tree, fly)
        if single:
            return found, flight  # no length to compare
        if grown_so_far == 0 and 0 < pre.rrt_hard_samples <= found.iterations:
            hard = True
            tries = max(tries, pre.rrt_hard_tries)
            if best is not None and best.source == "apf-probe" and taut < pre.rrt_hard_taut:
                # the probe's route, gauged as the trees now are
                best_length = taut_length(world, best.path, pre.rrt_hard_taut)
            taut = max(taut, pre.rrt_hard_taut)
        grown_so_far += 1
        if found.success:
            if taut > 0:
                length = taut_length(world, found.path, taut)
            if length <= limit:
                return found, flight  # the earlier ones were all longer than the limit
            if length < best_length:  # inf until a tree succeeds
                best, best_length = found, length
        elif best is None:
            best = found
    assert best is not None
    if hard and best.source == "rrt" and probe is not None:
        # a hard map's route, finished by the field where it can (Reading 25)
        best = _finished_by_probe(world, goal, params, probe, best, best_length, taut)
    return best, None


_STATUS_CODES = (
    Status.REACHED,
    Status.STUCK,
    Status.COLLIDED,
    Status.OUT_OF_BOUNDS,
    Status.TIMEOUT,
)


def rollout(
    world: World,
    start: FloatArray,
    goal: FloatArray,
    waypoints: FloatArray,
    params: ResolvedParams,
    strategy: Strategy,
    prm: FloatArray | None = None,
) -> tuple[Status, FloatArray, FloatArray]:
    """Fly the field from ``start`` until an outcome; returns (status, positions, velocities).

    Velocities have norm ``speed`` at every sample.
    The compiled roll-out (``_kernels.rollout``; its numpy reference, which takes the
    same steps, is ``tests/reference.py``). ``prm``: the compiled kernels' vector of
    ``params`` (:func:`kernel_params`), when already made.
    """
    from apfplan._engine import kernels as _kernels

    code, pos, vel = _kernels.rollout(
        start,
        goal,
        np.ascontiguousarray(waypoints, dtype=np.float64).reshape(-1, 3),
        world.geo,
        *edge_grid(world),
        kernel_params(params, strategy, world) if prm is None else prm,
        params.budget.max_steps,
    )
    return _STATUS_CODES[int(code)], pos, vel


def kernel_params(params: ResolvedParams, strategy: Strategy, world: World) -> FloatArray:
    """The parameter vector of the compiled kernels on ``world`` (layout in ``_kernels``),
    each slot filled by name from ``params``' groups."""
    from apfplan._engine import kernels as K

    field, vehicle, guidance, stuck = params.field, params.vehicle, params.guidance, params.stuck
    rho0 = field.rho0
    speed, dt = vehicle.speed, vehicle.dt
    lo, hi = world.bounds.min, world.bounds.max  # tuples: no array per call
    follows = follows_from_start(params, strategy)
    return K.pack_params(
        {
            "k_att": field.k_att,
            "k_rep": field.k_rep,
            "rho0": rho0,
            "floor": field.force_floor * rho0,
            "shield": field.goal_shield,
            "speed": speed,
            "dt": dt,
            "turn": vehicle.max_turn_rate,
            "goal_tol": guidance.goal_tolerance,
            "window": max(2, math.ceil(stuck.stuck_window / (speed * dt))),
            "progress": stuck.stuck_progress,
            "reach_wp": 0.5 * guidance.waypoint_spacing,
            "improved": float(strategy.improved_fields),
            "guided": float(strategy.guided),
            "heading": float(vehicle.kinematics == "heading"),
            "escape": float(stuck.escape_reach),
            "follow": float(guidance.follow_lookahead) if follows else 0.0,
            "lo": lo,
            "hi": hi,
            "clear": float(world.clearance),
            # the pad of the exact tests' quick accept (``_kernels._exact_clear``)
            "qpad": 1e-5 * (1.0 + world.scene_size),
            "scale": vehicle.scale,
            "approach": float(approach_active(params, strategy)),
            "homing": float(vehicle.goal_homing),
            "cruise": 1.0,
            "takeoff": float(guidance.takeoff_along_route),
            "walls": float(field.bounds_repulsion),
            "shielding": float(field.goal_shielding),
            "capture": float(vehicle.goal_capture),
            "backward": float(vehicle.backward_turn),
        }
    )


def follows_from_start(params: ResolvedParams, strategy: Strategy) -> bool:
    """Whether the UAV follows the waypoints from take-off (``follow_waypoints``; the
    guided planners only)."""
    return strategy.guided and params.guidance.follow_waypoints
