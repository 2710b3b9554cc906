"""OMPL's RRT, RRTConnect, RRT* and Informed RRT* on apfplan's exact collision geometry.

The benchmark compares apfplan with OMPL on the same scenarios and the same clearance,
so OMPL is given apfplan's own collision checks, not an approximation of them:

* **states**: the state validity checker (:class:`StateChecker`) is :meth:`World.points_free
  <apfplan.core.world.World.points_free>` (in bounds and farther than ``clearance`` from
  every obstacle surface, exact);
* **motions (edges)**: the motion validator is :class:`ExactMotionValidator`, a Python
  subclass of ``ompl.base.MotionValidator`` whose ``checkMotion(s1, s2)`` is
  :meth:`World.segments_free <apfplan.core.world.World.segments_free>` (exact
  segment-to-obstacle distance, no sampling). Both compute the very same predicate as
  those methods from the same distance queries, only with the bounds test done on
  plain floats (``Bounds.contains`` allocates arrays and would make a callback ~4x
  slower); a test checks they agree. The validator replaces OMPL's default
  ``DiscreteMotionValidator``, which only tests states spaced by the validity-checking
  resolution (1 % of the space's diagonal by default) and so can step over thin walls.
  OMPL 2.0.1's Python trampoline routes the other C++ overload,
  ``checkMotion(s1, s2, lastValid)``, to the same Python method (``lastValid`` is then
  left as the caller set it); RRT, RRTConnect, RRT*, Informed RRT* and the path
  simplifier only use the two-state form. Every solution is therefore free by
  apfplan's own exact test, and the benchmark certifies it again anyway.

The search space is ``RealVectorStateSpace(3)`` with the scenario's bounds; start and
goal are single states (goal threshold: machine epsilon), so a solution path starts
and ends exactly at the scenario's start and goal.

Timing. ``planning_time`` is ``time.perf_counter()`` around ``SimpleSetup.solve`` --
what a Python user of OMPL pays, including the cost of the Python collision callbacks
(``SimpleSetup.setup`` is done before). The solve is given
``timedPlannerTerminationCondition(time_limit)``, which reads the clock inline; OMPL's
own ``Planner::solve(seconds)`` does that only below 1 s and from 1 s on polls the
clock in a helper thread, which costs about 1 ms per run -- as much as a whole
RRTConnect run here. RRT and RRTConnect stop at their first solution, so
``planning_time`` is their time to the first solution; RRT* and Informed RRT* optimise
path length (``PathLengthOptimizationObjective``, no cost threshold) for the whole
``time_limit``. Path simplification (``SimpleSetup.simplifySolution()``, i.e.
``PathSimplifier.simplifyMax``: vertex reduction, shortcutting, B-spline smoothing,
all through the same exact checks) runs after the timed solve and is reported as
``post_time``.

Seeding and reproducibility. OMPL draws every RNG's seed from one process-wide seed
generator. ``ompl.util.RNG.setSeed`` is documented as effective only before the first
RNG exists (later calls log "Random number generation already started"), but in OMPL
2.0.1 it still re-seeds that generator. :func:`solve` calls it (with ``seed + 1``:
OMPL ignores 0) with that message silenced, *before* it builds any OMPL object, so
every RNG of the run (samplers, planner, nearest-neighbour structure, simplifier)
gets the same seed for the same ``seed``. What this gives:

* RRT and RRTConnect runs that finish before ``time_limit`` are reproducible: the same
  ``scenario``, ``seed`` and ``range_`` give the same path, in this process and in
  another one (same OMPL build). Runs cut by ``time_limit`` depend on machine load.
* The simplifier is seeded too: simplifying the same raw path gives the same result.
* RRT* and Informed RRT* are time-limited, so how many iterations they run -- hence
  their path -- depends on the machine and its load: *not* reproducible, only their
  random stream is. Pass ``edge_budget`` to :func:`solve` to stop them after a fixed
  number of exact edge checks instead (reproducible, like the first-solution planners).
* Not reproducible across OMPL versions or builds, and only if nothing else calls
  ``RNG.setSeed`` or draws OMPL seeds concurrently in another thread of the process.

OMPL's console logging is limited to warnings and errors while a problem is built,
solved and simplified (the previous level is restored after each step).

Nothing here imports OMPL at import time: this module imports without OMPL installed,
and :func:`ompl_missing` says whether OMPL can be used.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import numpy as np

from apfplan.bench.outcome import Outcome
from apfplan.core.geometry import FloatArray

if TYPE_CHECKING:
    from apfplan.core.world import World
    from apfplan.scenario.types import Scenario

#: benchmark planner name -> OMPL planner class (in ``ompl.geometric``)
OMPL_PLANNERS: dict[str, str] = {
    "ompl-rrt": "RRT",
    "ompl-rrtconnect": "RRTConnect",
    "ompl-rrtstar": "RRTstar",
    "ompl-informedrrtstar": "InformedRRTstar",
}

#: OMPL planners that optimise path length until the time limit (the others stop at the
#: first solution)
OPTIMISING: frozenset[str] = frozenset({"RRTstar", "InformedRRTstar"})

_INSTALL_HINT = "OMPL is not installed: pip install 'apfplan[ompl]'"
#: OMPL ignores seed 0, so OMPL's seed is ``seed + 1``; it is an unsigned 32-bit number
_MAX_SEED = 2**32 - 2


def ompl_missing() -> str | None:
    """None when OMPL can be used, else a one-line reason (for error messages)."""
    try:
        import ompl.base
        import ompl.geometric
        import ompl.util  # noqa: F401
    except ModuleNotFoundError as exc:
        if exc.name is not None and exc.name.split(".")[0] == "ompl":
            return _INSTALL_HINT
        return f"OMPL cannot be imported: {exc}"
    except ImportError as exc:
        return f"OMPL cannot be imported: {exc}"
    return None


def planner_class(planner: str) -> str:
    """OMPL class name of ``planner`` (a key of :data:`OMPL_PLANNERS` or a class name)."""
    if planner in OMPL_PLANNERS:
        return OMPL_PLANNERS[planner]
    if planner in OMPL_PLANNERS.values():
        return planner
    names = ", ".join(OMPL_PLANNERS)
    raise ValueError(f"unknown OMPL planner '{planner}' (choose from {names})")


class StateChecker:
    """OMPL state validity callback: :meth:`World.points_free` of one state.

    Computes exactly ``world.points_free([state])[0]`` -- inside the closed bounds and
    signed distance to every real obstacle > ``clearance`` -- with the bounds compared
    on plain floats (``Bounds.contains`` builds arrays on every call, which would
    triple the cost of a callback) and the distance from :meth:`World.signed_distance`.

    Attributes
    ----------
    world : the world whose clearance-inflated obstacles are checked.
    calls : number of states checked so far.
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self.calls = 0
        self._p = np.empty((1, 3))
        self._inside = _inside_test(world)
        self._signed_distance = world.signed_distance
        self._clearance = float(world.clearance)

    def __call__(self, state: Any) -> bool:
        """True when ``state`` (x, y, z in m) is in bounds and clear of every obstacle."""
        self.calls += 1
        x, y, z = state[0], state[1], state[2]
        if not self._inside(x, y, z):
            return False
        p = self._p
        p[0, 0], p[0, 1], p[0, 2] = x, y, z
        return bool(self._signed_distance(p)[0][0] > self._clearance)


def _inside_test(world: World) -> Callable[[float, float, float], bool]:
    """``Bounds.contains`` of one point on floats (closed box; NaN is outside)."""
    (x0, y0, z0), (x1, y1, z1) = world.bounds.min, world.bounds.max

    def inside(x: float, y: float, z: float) -> bool:
        return x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1

    return inside


_VALIDATOR_CLASS: type[Any] | None = None


def exact_motion_validator(si: Any, world: World) -> Any:
    """An :class:`ExactMotionValidator` for the OMPL ``SpaceInformation`` ``si``.

    The class subclasses ``ompl.base.MotionValidator``, so it is created on first use
    (OMPL is imported then). Install it with ``si.setMotionValidator(validator)``.
    """
    global _VALIDATOR_CLASS
    if _VALIDATOR_CLASS is None:
        _VALIDATOR_CLASS = _make_validator_class()
    return _VALIDATOR_CLASS(si, world)


def _make_validator_class() -> type[Any]:
    from ompl import base as ob

    class ExactMotionValidator(ob.MotionValidator):  # type: ignore[misc]
        """OMPL motion validator: the exact segment test :meth:`World.segments_free`.

        ``checkMotion(s1, s2)`` is True when the straight segment between the two
        states (m) stays in bounds and farther than ``clearance`` from every obstacle,
        s2 included -- no sampling. It computes exactly
        ``world.segments_free([s1], [s2])[0]`` (both ends inside the closed bounds,
        :meth:`World.segment_distances` > ``clearance``), with the bounds compared on
        plain floats. ``calls`` and ``rejected`` count the motions checked and the
        ones found not free. The validator keeps no reference to ``si`` (which owns
        it), so the pair is freed with the problem.
        """

        def __init__(self, si: Any, world: World) -> None:
            super().__init__(si)
            self.world = world
            self.calls = 0
            self.rejected = 0
            self._a = np.empty((1, 3))
            self._b = np.empty((1, 3))
            self._inside = _inside_test(world)
            self._segment_distances = world.segment_distances
            self._clearance = float(world.clearance)

        def checkMotion(self, s1: Any, s2: Any) -> bool:  # OMPL's method name
            self.calls += 1
            x1, y1, z1 = s1[0], s1[1], s1[2]
            x2, y2, z2 = s2[0], s2[1], s2[2]
            free = self._inside(x1, y1, z1) and self._inside(x2, y2, z2)
            if free:
                a, b = self._a, self._b
                a[0, 0], a[0, 1], a[0, 2] = x1, y1, z1
                b[0, 0], b[0, 1], b[0, 2] = x2, y2, z2
                free = bool(self._segment_distances(a, b)[0] > self._clearance)
            if not free:
                self.rejected += 1
            return free

    return ExactMotionValidator


@contextmanager
def _log_level(level_name: str, *, only_quieter: bool = True) -> Iterator[None]:
    """OMPL's console log level set to ``level_name`` (e.g. ``"LOG_WARN"``), then restored.

    With ``only_quieter`` a level already quieter than ``level_name`` is kept.
    """
    from ompl import util as ou

    previous = ou.getLogLevel()
    level = getattr(ou.LogLevel, level_name)
    change = not (only_quieter and previous.value >= level.value)
    if change:
        ou.setLogLevel(level)
    try:
        yield
    finally:
        if change:
            ou.setLogLevel(previous)


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's process-wide seed generator (OMPL seed ``seed + 1``; see above).

    Only RNGs created afterwards are affected: call it before building OMPL objects.
    """
    if not 0 <= seed <= _MAX_SEED:
        raise ValueError(f"seed must be in [0, {_MAX_SEED}]")
    from ompl import util as ou

    # OMPL logs an error when seeds were already drawn, yet re-seeds: silence it
    with _log_level("LOG_NONE"):
        ou.RNG.setSeed(seed + 1)


class OmplProblem:
    """One scenario set up for one OMPL planner, with apfplan's exact checks.

    Built fresh for every run (OMPL planners keep their trees). :func:`solve` is the
    one-call interface; this class exposes the steps (and the OMPL objects) for tests
    and diagnostics.

    Parameters
    ----------
    scenario : a single-UAV scenario (its ``start``, ``goal``, ``world``).
    planner : a key of :data:`OMPL_PLANNERS` or an OMPL class name.
    seed : OMPL seed (see the module notes), >= 0; None leaves OMPL's RNGs unseeded.
    range_ : the planner's maximum edge length (``setRange``), m; None: OMPL's
        default (20 % of the bounds' diagonal).

    Attributes
    ----------
    ss, si, planner : the OMPL ``SimpleSetup``, ``SpaceInformation`` and planner.
    checker : the :class:`StateChecker` installed as state validity checker.
    validator : the :class:`ExactMotionValidator` installed as motion validator.
    name : the OMPL planner class name.
    """

    def __init__(
        self,
        scenario: Scenario,
        planner: str,
        seed: int | None = None,
        range_: float | None = None,
    ) -> None:
        self.name = planner_class(planner)
        if range_ is not None and not range_ > 0:
            raise ValueError("range_ must be > 0 m")
        if seed is not None:
            seed_ompl(seed)  # before any OMPL object (and so any RNG) is built
        with _log_level("LOG_WARN"):
            self._build(scenario, range_)

    def _build(self, scenario: Scenario, range_: float | None) -> None:
        from ompl import base as ob
        from ompl import geometric as og

        world = scenario.world
        space = ob.RealVectorStateSpace(3)
        bounds = ob.RealVectorBounds(3)
        for i in range(3):
            bounds.setLow(i, float(world.bounds.min[i]))
            bounds.setHigh(i, float(world.bounds.max[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        self.checker = StateChecker(world)
        si.setStateValidityChecker(self.checker)
        self.validator = exact_motion_validator(si, world)
        si.setMotionValidator(self.validator)
        si.setup()
        ss = og.SimpleSetup(si)
        start, goal = space.allocState(), space.allocState()
        for i in range(3):
            start[i] = float(scenario.start[i])
            goal[i] = float(scenario.goal[i])
        ss.setStartAndGoalStates(start, goal)
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        self.planner = getattr(og, self.name)(si)
        if range_ is not None:
            self.planner.setRange(float(range_))
        ss.setPlanner(self.planner)
        ss.setup()
        self.space, self.si, self.ss = space, si, ss
        self._states = (start, goal)  # the problem definition holds copies; kept for safety

    def solve(self, time_limit: float, edge_budget: int | None = None) -> tuple[str, float]:
        """Run the planner; ``(status, seconds)`` of ``ss.solve`` (wall time, s).

        ``time_limit`` (s) bounds the run; ``edge_budget`` also stops it once that many
        edges were checked. ``status`` is "reached" (exact solution), "approximate"
        or "no_solution".
        """
        if not time_limit > 0:
            raise ValueError("time_limit must be > 0 s")
        from ompl import base as ob

        # OMPL's ss.solve(seconds) checks the clock in a helper thread when seconds >= 1,
        # which adds ~1 ms to every run: check it inline instead, as OMPL does below 1 s
        stop = ob.timedPlannerTerminationCondition(float(time_limit))
        if edge_budget is not None:
            if edge_budget < 1:
                raise ValueError("edge_budget must be >= 1")
            limit = self.validator.calls + int(edge_budget)
            validator = self.validator
            stop = ob.plannerOrTerminationCondition(
                stop, ob.PlannerTerminationCondition(lambda: validator.calls >= limit)
            )
        with _log_level("LOG_WARN"):
            t0 = time.perf_counter()
            self.ss.solve(stop)
            elapsed = time.perf_counter() - t0
        if self.ss.haveExactSolutionPath():
            return "reached", elapsed
        if self.ss.haveSolutionPath():
            return "approximate", elapsed
        return "no_solution", elapsed

    def path(self) -> FloatArray:
        """(N, 3) vertices of the current solution path, m ((0, 3) without one)."""
        if not self.ss.haveSolutionPath():
            return np.zeros((0, 3))
        states = self.ss.getSolutionPath().getStates()
        return np.array([(s[0], s[1], s[2]) for s in states], dtype=np.float64).reshape(-1, 3)

    def simplify(self) -> float:
        """Simplify the solution path in place (``ss.simplifySolution()``); wall time, s."""
        with _log_level("LOG_WARN"):
            t0 = time.perf_counter()
            self.ss.simplifySolution()
            return time.perf_counter() - t0


def solve(
    scenario: Scenario,
    planner: str,
    seed: int,
    time_limit: float = 1.0,
    simplify: bool = True,
    range_: float | None = None,
    edge_budget: int | None = None,
) -> Outcome:
    """Run one OMPL planner once on ``scenario`` with apfplan's exact collision checks.

    Parameters
    ----------
    scenario : a single-UAV scenario.
    planner : a key of :data:`OMPL_PLANNERS` (or the OMPL class name).
    seed : seed of OMPL's RNGs, >= 0 (see the module notes on what it reproduces).
    time_limit : wall-time limit of the search, s. RRT and RRTConnect stop at the
        first solution; RRT* and Informed RRT* optimise path length until the limit.
    simplify : run OMPL's path simplifier on an exact solution after the timed search
        (its time is ``post_time``).
    range_ : the planner's maximum edge length, m (None: OMPL's default, 20 % of the
        bounds' diagonal).
    edge_budget : also stop after this many exact edge checks (makes the optimising
        planners reproducible; None: time only).

    Returns
    -------
    Outcome : ``success`` when OMPL found an exact solution (an approximate one is a
        failure, with status "approximate" and its path); ``path`` the solution's
        vertices (N, 3), m; ``planning_time`` the wall time of ``ss.solve``, s;
        ``post_time`` the simplification's wall time, s.
    """
    problem = OmplProblem(scenario, planner, seed, range_)
    status, elapsed = problem.solve(time_limit, edge_budget)
    post = problem.simplify() if simplify and status == "reached" else 0.0
    path = problem.path()
    return Outcome(
        success=status == "reached",
        status=status,
        path=path,
        planning_time=elapsed,
        post_time=post,
    )


def reference(scenario: Scenario, seed: int, time_limit: float = 5.0) -> Outcome:
    """A long Informed RRT* run plus simplification: a near-optimal path length.

    Used as the reference for path-length ratios. ``time_limit`` is the search time, s
    (simplification comes on top, as ``post_time``). Time-limited, so its path is not
    reproducible run to run (see the module notes).
    """
    return solve(scenario, "InformedRRTstar", seed, time_limit=time_limit, simplify=True)
