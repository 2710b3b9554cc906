"""Cooperative planning for many UAVs with moving obstacles (paper section 5).

All UAVs take off together; each runs the improved planner towards its own goal with
its own RRT pre-plan over the static map, plus

* the inter-UAV interval forces (``fleet.Separation``; the numpy reference of their
  formulas is ``tests/separation.py``) computed from what it *believes* of the others
  (:mod:`apfplan.fleet.comms`), never from their true state;
* repulsion from the moving obstacles within its sensing range (static obstacles are
  known from the map).

One step computes every UAV's forces in one compiled call (``_kernels.fleet_step``);
collisions are continuous: each UAV's step is checked exactly against the static map,
against every moving obstacle in the obstacle's frame, and every pair of UAVs by their
closed-form closest approach under linear relative motion.

Randomness: ``SeedSequence(seed).spawn(N + 2)`` gives one generator per UAV's RRT, one
for the communication losses and one for the moving obstacles, so the streams do not
interleave; the same seed gives the same run bit for bit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfplan._engine import kernels as K
from apfplan.core.geometry import FloatArray
from apfplan.core.params import (
    MAX_STEPS,
    PLANNER_DEFAULTS,
    ParameterError,
    Profile,
    ResolvedParams,
)
from apfplan.core.result import RRTResult, Status, plain_fields
from apfplan.core.world import edge_grid
from apfplan.fleet.comms import Network
from apfplan.fleet.moving import MovingState, advance, initial_state, model_of
from apfplan.planning.planners import Strategy, kernel_params, prepare, preplan
from apfplan.planning.rrt import path_length
from apfplan.scenario.specs import Separation
from apfplan.scenario.types import Scenario

#: the fleet's row: the improved planner's code (guided, improved fields), with its own
#: defaults. rho0 = L (not the single improved UAV's L / 2): the wider zone keeps the
#: UAVs further apart (docs/model.md, Reading 17), and the paper's gain carried to the
#: scale. The paper's way by default (waypoints after a shock): following them from
#: take-off lowered swarm-large's median arrivals (benchmarks/readings.py); with the
#: full repulsion: a fleet has no fallback flight (Reading 18); taking off for the goal:
#: along the route cost fleets that follow their waypoints separation
#: (benchmarks/readings.py --fleets, Reading 21); and with trees for their pre-plans:
#: the probe and the overflight are a single UAV's (Readings 23-24)
FLEET = Strategy(
    "fleet",
    True,
    True,
    Profile("fleet", {**PLANNER_DEFAULTS, "vehicle": "heading", "takeoff_along_route": False}),
)

_CODES = {
    K.REACHED: Status.REACHED,
    K.STUCK: Status.STUCK,
    K.COLLIDED: Status.COLLIDED,
    K.OUT_OF_BOUNDS: Status.OUT_OF_BOUNDS,
}


@dataclass(frozen=True)
class SeparationGains:
    """Resolved inter-UAV interval parameters (m, and force gains)."""

    d_min: float
    d_max: float
    collision: float
    k_rep: float
    k_att: float
    cap: float
    floor: float

    def to_dict(self) -> dict[str, float]:
        """Plain-data form."""
        return dict(self.__dict__)


class InfeasibleSeparation(ValueError):
    """The safe interval is too tight for the vehicle to keep (an input error)."""


def resolve_separation(
    sep: Separation | None, params: ResolvedParams, extent: float, clearance: float
) -> SeparationGains:
    """Fill the derived interval gains and check the vehicle can honour the interval.

    ``k_rep`` (None): halfway between the collision distance and ``d_min`` the
    repulsion equals the strongest goal attraction the map allows (``k_att`` times the
    bounds' diagonal). ``k_att`` (None): the goal gain; the pull is capped at
    ``k_att d_max / 2``, half the goal attraction at distance ``d_max``. Without a
    ``separation`` block (a fleet of one) the interval is inert.

    Feasibility: two UAVs meeting head-on close the gap ``G = d_min - collision`` at
    ``2 v``; turning at ``omega`` each moves sideways by about ``v omega tau^2 / 2`` in the
    time ``tau = G / (2 v)``, and together they must clear the collision distance
    ``d_c``. That needs ``G >= 2 sqrt(r d_c)`` with the turning radius ``r = v / omega``;
    a tighter interval raises :class:`InfeasibleSeparation` saying what would do.
    """
    if sep is None:
        return SeparationGains(1e-9, math.inf, 5e-10, 0.0, 0.0, 0.0, 1e-12)
    d_c = sep.collision_distance(clearance)
    gap = sep.d_min - d_c
    speed, turn = params.vehicle.speed, params.vehicle.max_turn_rate
    radius = speed / turn
    need = 2.0 * math.sqrt(radius * d_c)
    if gap < need:
        raise InfeasibleSeparation(
            f"separation: d_min - collision = {gap:.3g} m is too tight for a UAV at "
            f"{speed:.3g} m/s turning at most {turn:.3g} rad/s "
            f"(turning radius {radius:.3g} m): a head-on pair needs {need:.3g} m; raise d_min "
            f"to {d_c + need:.3g} m, lower the collision distance, or raise max_turn_rate to "
            f"{4 * speed * d_c / gap**2:.3g} rad/s"
        )
    diag = math.sqrt(3.0) * extent
    goal_gain = params.field.k_att
    k_att = sep.k_att if sep.k_att is not None else goal_gain
    k_rep = sep.k_rep if sep.k_rep is not None else goal_gain * diag * gap**3 / 8.0
    return SeparationGains(
        sep.d_min, sep.d_max, d_c, k_rep, k_att, 0.5 * goal_gain * sep.d_max, 0.05 * gap
    )


@dataclass(frozen=True)
class FleetMetrics:
    """Figures of a fleet run.

    Attributes
    ----------
    reached : UAVs that reached their goal.
    min_separation : smallest distance between two UAVs over the run (continuous), m.
    separation_violations : pair-steps whose closest approach was below d_min.
    uav_collisions : pairs of UAVs that came closer than the collision distance.
    obstacle_collisions : UAVs that hit an obstacle (static or moving).
    moving_collisions : of those, UAVs that hit a moving obstacle.
    time_in_interval : mean over UAVs of the fraction of their flying time during which
        their nearest other UAV was within [d_min, d_max].
    arrival_times : per UAV, s (None: did not arrive).
    path_lengths : per UAV, m.
    total_path_length : m.
    planning_time : wall time of the RRT pre-plans, s, less numba's one-off work in it.
    simulation_time : wall time of the simulation loop, s, less numba's one-off work in it.
    uav_steps : flying UAV-steps simulated.
    jit_time : wall time numba spent in those two clocks compiling kernels or loading
        them from its cache, s (0 once they are in memory).
    """

    reached: int
    min_separation: float
    separation_violations: int
    uav_collisions: int
    obstacle_collisions: int
    moving_collisions: int
    time_in_interval: float
    arrival_times: tuple[float | None, ...]
    path_lengths: tuple[float, ...]
    total_path_length: float
    planning_time: float
    simulation_time: float
    uav_steps: int
    jit_time: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (infinities become None)."""
        return plain_fields(self)


@dataclass(frozen=True)
class FleetResult:
    """Outcome of a fleet simulation (T samples, N UAVs, M moving obstacles).

    Attributes
    ----------
    statuses : per UAV.
    times : (T,) s.
    positions, velocities : (T, N, 3), m and m/s (zero velocity once stopped).
    obstacle_positions : (T, M, 3) moving obstacle centres, m.
    obstacle_radius : (M,) bounding radius of each moving obstacle, m.
    rrt : per UAV pre-plan.
    metrics : fleet figures.
    params : resolved planner parameters (shared by all UAVs).
    separation : resolved interval parameters.
    seed : the seed used.
    scenario : scenario name.
    """

    statuses: tuple[Status, ...]
    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    obstacle_positions: FloatArray
    obstacle_radius: FloatArray
    rrt: tuple[RRTResult, ...]
    metrics: FleetMetrics
    params: ResolvedParams
    separation: SeparationGains
    seed: int
    scenario: str
    notes: tuple[str, ...] = field(default=())
    scenario_source: str = ""


def simulate(
    scenario: Scenario,
    seed: int | None = None,
    duration: float | None = None,
    swirl: float = 1.0,
    **overrides: Any,
) -> FleetResult:
    """Fly the scenario's fleet (a single-UAV scenario flies as a fleet of one).

    Parameters
    ----------
    scenario : the problem; its ``uavs``, ``separation``, ``moving_obstacles``,
        ``sensing`` and ``comms`` are used.
    seed : root seed (None: the scenario's seed, or 0).
    duration : simulated time limit, s (None: ``max_steps * dt``).
    overrides : planner parameters on top of the scenario's ``planner:`` block.
    """
    world = scenario.world
    strategy = FLEET
    params = strategy.resolve(scenario.planner_params(**overrides), world)
    # the step budget: the duration's steps when given (whatever max_steps says), checked
    # before anything is planned or allocated
    if duration is None:
        steps = float(params.budget.max_steps)
    else:
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a number of seconds > 0, got {duration!r}")
        steps = duration / params.vehicle.dt - 1e-9
        if not steps <= MAX_STEPS:
            raise ParameterError(
                "duration",
                f"{duration:g} s is {steps:.3g} steps of dt {params.vehicle.dt:g} s, more than "
                f"the {MAX_STEPS:.0e} one run may take",
            )
    params.check_budget(steps, "max_steps" if duration is None else "duration")
    max_steps = math.ceil(steps)
    sep = resolve_separation(scenario.separation, params, world.bounds.extent, world.clearance)
    run_seed = seed if seed is not None else (scenario.seed if scenario.seed is not None else 0)
    fleet = scenario.fleet
    n = len(fleet)
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(run_seed).spawn(n + 2)]
    comms_rng, moving_rng = streams[n], streams[n + 1]
    starts = np.array([u.start for u in fleet], dtype=np.float64)
    goals = np.array([u.goal for u in fleet], dtype=np.float64)

    prepare(world)
    # the clocks leave numba's one-off work out (compiling kernels, loading them from its
    # cache), reported as jit_time, as plan()'s do
    from apfplan._engine.jit import jit_seconds

    jit0 = jit_seconds()
    t0 = time.perf_counter()
    pre = tuple(preplan(world, starts[i], goals[i], params, streams[i]) for i in range(n))
    jit_plan = jit_seconds() - jit0
    planning_time = time.perf_counter() - t0 - jit_plan
    wp_off = np.concatenate([[0], np.cumsum([len(r.waypoints) for r in pre])]).astype(np.intp)
    wps = np.concatenate([r.waypoints.reshape(-1, 3) for r in pre]).reshape(-1, 3)
    # per waypoint, the shape that hid it at the last string-pull (the kernel's hint)
    wblock = np.full(len(wps), -1, dtype=np.int64)

    dt, speed = params.vehicle.dt, params.vehicle.speed
    prm = kernel_params(params, strategy, world)
    window = int(prm[K.P_WINDOW])
    F, Z, CAND = K.new_uav_state(starts, goals, len(world.shapes), window)
    # views into the fleet's state
    P, H = F[:, K.F_P : K.F_P + 3], F[:, K.F_H : K.F_H + 3]
    K.start_following(F, Z, wps, wp_off, prm)
    grid = edge_grid(world)
    status: list[Status | None] = [None if r.success else Status.NO_PREPLAN for r in pre]
    flying = np.array([s is None for s in status])
    present = flying.copy()  # in the air (flying or hovering at the goal)
    specs = scenario.moving_obstacles
    mstate: MovingState = initial_state(specs)
    mmodel = model_of(specs, dt)
    sense = scenario.sensing.range if scenario.sensing is not None else math.inf
    sep_vec = np.array(
        [
            sep.d_min,
            sep.d_max,
            sep.collision,
            sep.k_rep,
            sep.k_att,
            sep.cap,
            sep.floor,
            sense,
            swirl,
        ]
    )
    network = Network(scenario.comms, n, dt) if scenario.comms is not None else None

    edges = np.zeros((n, n), dtype=bool)
    # belief tables [receiver, sender]: (time sent, position, velocity, flying)
    no_tables = (np.zeros((n, n)), np.zeros((n, n, 3)), np.zeros((n, n, 3)), np.zeros((n, n), bool))
    topology_steps = max(1, round(1.0 / dt))  # pulling pairs re-chosen every second
    pos_log = [P.copy()]
    velocity = np.where(flying[:, None], speed * H, 0.0)
    vel_log = [velocity]
    obs_log = [mstate.center.copy()]
    arrival: list[float | None] = [None] * n
    min_sep, violations, hits, obstacle_hits, moving_hits = math.inf, 0, 0, 0, 0
    in_interval = np.zeros(n)
    fly_count = np.zeros(n)
    uav_steps = 0
    jit1 = jit_seconds()
    t_sim = time.perf_counter()
    k = 0
    while k < max_steps and flying.any():
        t = k * dt
        alive = present.copy()
        flying_start = flying.copy()
        if network is not None:
            network.exchange(t, P, velocity, flying, alive, comms_rng)
            tables = (network.time, network.position, network.velocity, network.flying)
            stale = network.stale_s
        else:
            tables, stale = no_tables, 0.0
        mnext = advance(mstate, mmodel, world.bounds, moving_rng)
        codes, p_new, h_new, hit_moving = K.fleet_step(
            k, F, Z, CAND, flying, wps, wblock, wp_off, world.geo, *grid, prm,
            mstate.center, mnext.center, mstate.half, mstate.rounding,
            t, network is None, alive, *tables, stale, edges, k % topology_steps == 0, sep_vec,
        )  # fmt: skip
        uav_steps += int(flying.sum())
        # the step was taken unless it left the bounds or hit something
        moved = flying & (codes <= K.STUCK) & ~hit_moving
        p_prev = P.copy()
        P[moved] = p_new[moved]
        H[flying] = h_new[flying]
        for i in np.flatnonzero(flying & (codes != K.FLYING)):
            status[i] = _CODES[int(codes[i])]
            flying[i] = False
            if status[i] is Status.REACHED:
                arrival[i] = t + float(np.linalg.norm(P[i] - p_prev[i])) / speed
            elif status[i] is Status.COLLIDED:
                present[i] = False
                obstacle_hits += 1
                moving_hits += int(hit_moving[i])
            elif status[i] is Status.OUT_OF_BOUNDS:
                present[i] = False
        # every UAV in the air at the start of the step, over its motion in the step
        dmin, below, pair_hits, hit, nearest = K.pair_separation(
            p_prev, P, alive, sep.d_min, sep.collision
        )
        min_sep = min(min_sep, dmin)
        violations += below
        if pair_hits:
            hits += pair_hits
            for i in np.flatnonzero(hit & present):
                if status[i] in (None, Status.REACHED, Status.STUCK):
                    status[i] = Status.COLLIDED
                    arrival[i] = None
                flying[i] = False
                present[i] = False
        in_interval += flying_start & (nearest >= sep.d_min) & (nearest <= sep.d_max)
        fly_count += flying_start
        mstate = mnext
        k += 1
        pos_log.append(P.copy())
        velocity = np.where(flying[:, None], speed * H, 0.0)
        vel_log.append(velocity)
        obs_log.append(mstate.center.copy())
    jit_sim = jit_seconds() - jit1
    simulation_time = time.perf_counter() - t_sim - jit_sim
    final = tuple(s if s is not None else Status.TIMEOUT for s in status)
    positions = np.array(pos_log)
    lengths = tuple(float(path_length(positions[:, i])) for i in range(n))
    flying_steps = np.maximum(fly_count, 1)
    metrics = FleetMetrics(
        reached=sum(s is Status.REACHED for s in final),
        min_separation=float(min_sep),
        separation_violations=int(violations),
        uav_collisions=int(hits),
        obstacle_collisions=obstacle_hits,
        moving_collisions=moving_hits,
        time_in_interval=float(np.mean(in_interval / flying_steps)) if n > 1 else 1.0,
        arrival_times=tuple(arrival),
        path_lengths=lengths,
        total_path_length=float(sum(lengths)),
        planning_time=planning_time,
        simulation_time=simulation_time,
        uav_steps=uav_steps,
        jit_time=jit_plan + jit_sim,
    )
    radius = np.linalg.norm(mstate.half, axis=1) + mstate.rounding
    return FleetResult(
        statuses=final,
        times=np.arange(len(pos_log), dtype=np.float64) * dt,
        positions=positions,
        velocities=np.array(vel_log),
        obstacle_positions=np.array(obs_log).reshape(len(pos_log), len(specs), 3),
        obstacle_radius=radius,
        rrt=pre,
        metrics=metrics,
        params=params,
        separation=sep,
        seed=run_seed,
        scenario=scenario.name,
        scenario_source=scenario.source_ref,
    )
