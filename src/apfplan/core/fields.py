"""Potential fields of the paper (eqs 1-10) as pure vectorised functions.

The formulas the roll-outs use (the attraction, eta, lambda, the repulsion's magnitude,
the approach factor, the goal shield, the walls' force and the resultants) are computed
by the engine's scalar helpers (``apfplan._engine.kernels``, applied to arrays by
``apfplan._engine.fieldmath``), so these functions and the compiled flight share one
implementation; only the potentials, which no flight needs, are numpy here. Their numpy
references are in ``tests/reference_maths.py``.

Notation (see ``docs/model.md`` for every reading of the paper):

* ``d``   -- distance from the UAV to an obstacle's *inflated* surface, m
  (signed distance to the real surface minus the clearance; negative inside);
* ``n``   -- outward unit normal of that surface at the UAV, shape (..., 3);
* ``d_g`` -- distance to the current attractor (goal or waypoint), m.

Forces are per unit mass and have no physical unit of their own: the vehicle models use
only their direction (gradient kinematics) or their normal component (heading
kinematics). Repulsion is evaluated at ``max(d, floor)`` with ``floor = force_floor *
rho0``: the force is finite (capped) and still continuous, since the magnitude is
monotone in ``d``.

References: Traditional APF, eqs 1-5; improved coefficients, eqs 7-10.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from apfplan.core.geometry import FloatArray


def _vec3(x: ArrayLike) -> FloatArray:
    """``x`` as the contiguous float64 3-vector the engine takes."""
    return np.ascontiguousarray(x, dtype=np.float64).reshape(3)


def _shaped(flat: FloatArray, like: FloatArray) -> FloatArray:
    """The engine's values of the flattened ``like``, in the shape of ``like``."""
    return np.asarray(flat).reshape(like.shape)


def attractive_potential(p: ArrayLike, goal: ArrayLike, k_att: float) -> FloatArray:
    """Traditional attraction U_att = k_att d_g^2 (eq 1), for points (..., 3).

    >>> float(attractive_potential([3.0, 4.0, 0.0], [0, 0, 0], 5.0))
    125.0
    """
    diff = np.asarray(p, dtype=np.float64) - np.asarray(goal, dtype=np.float64)
    return np.asarray(k_att * np.sum(diff * diff, axis=-1))


def attractive_force(p: ArrayLike, goal: ArrayLike, k_att: float) -> FloatArray:
    """Traditional attraction force F_att = -grad U_att = 2 k_att (X_g - X_u) (eq 2).

    >>> attractive_force([1.0, 0, 0], [0, 0, 0], 5.0).tolist()
    [-10.0, 0.0, 0.0]
    """
    from apfplan._engine import fieldmath

    x = np.asarray(p, dtype=np.float64)
    flat = fieldmath.attraction(np.ascontiguousarray(x.reshape(-1, 3)), _vec3(goal), float(k_att))
    return np.asarray(flat).reshape(x.shape)


def repulsive_potential(d: ArrayLike, k_rep: float, rho0: float) -> FloatArray:
    """Traditional repulsion U_rep = k_rep (1/d - 1/rho0)^2 for 0 < d < rho0, else 0 (eq 3).

    >>> float(repulsive_potential(0.25, 3.0, 0.5))
    12.0
    """
    d = np.asarray(d, dtype=np.float64)
    with np.errstate(divide="ignore"):
        u = k_rep * (1.0 / d - 1.0 / rho0) ** 2
    return np.where((d > 0) & (d < rho0), u, 0.0)


def repulsive_magnitude(d: ArrayLike, k_rep: float, rho0: float, floor: float) -> FloatArray:
    """|F_rep| = -dU_rep/dd = 2 k_rep (1/d - 1/rho0) / d^2 for d < rho0 (eq 4), capped.

    ``d`` is clamped to ``floor`` (m) from below, which caps the magnitude; zero at and
    beyond ``rho0``.

    >>> float(repulsive_magnitude(0.25, 3.0, 0.5, 0.025))
    192.0
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d, dtype=np.float64)
    return _shaped(fieldmath.rep_mag(x.ravel(), float(k_rep), float(rho0), float(floor)), x)


def eta(d: ArrayLike, rho0: float) -> FloatArray:
    """Dynamic attraction factor eta (eq 8, read with the obstacle distance ``d``).

    0 inside the inflated obstacle (no-attraction zone), ``1/2 [sin(pi d / rho0 - pi/2)
    + 1]`` on the transition ``0 <= d < rho0``, 1 beyond. Continuous, in [0, 1].

    >>> eta([-0.1, 0.0, 0.25, 0.5, 2.0], 0.5).round(12).tolist()
    [0.0, 0.0, 0.5, 1.0, 1.0]
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d, dtype=np.float64)
    return _shaped(fieldmath.eta(x.ravel(), float(rho0)), x)


def lam(d: ArrayLike, rho0: float) -> FloatArray:
    """Dynamic repulsion factor lambda (eq 10, read with the obstacle distance ``d``).

    1 for ``d < rho0``, ``1/2 [cos(pi (d - rho0) / rho0) + 1]`` on ``rho0 <= d <= rho1 =
    2 rho0`` (the repulsion transition zone), 0 beyond. Continuous, in [0, 1].

    >>> lam([0.1, 0.5, 0.75, 1.0, 3.0], 0.5).round(12).tolist()
    [1.0, 1.0, 0.5, 0.0, 0.0]
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d, dtype=np.float64)
    return _shaped(fieldmath.lam(x.ravel(), float(rho0)), x)


def improved_repulsive_potential(d: ArrayLike, k_rep: float, rho0: float) -> FloatArray:
    """Base of the improved repulsion: k_rep (1/d - 1/rho1)^2 for 0 < d < rho1 = 2 rho0.

    The paper's eq 9 keeps ``1/rho0`` inside the square, which grows again past rho0
    and would pull the UAV towards the obstacle in the transition zone; this base
    decreases monotonically to zero at rho1 instead (see docs/model.md).

    >>> float(improved_repulsive_potential(0.5, 3.0, 0.5))
    3.0
    """
    return repulsive_potential(d, k_rep, 2.0 * rho0)


def improved_repulsive_magnitude(
    d: ArrayLike, k_rep: float, rho0: float, floor: float
) -> FloatArray:
    """|F_rep| of the improved field: lambda(d) * 2 k_rep (1/d - 1/rho1) / d^2 (eqs 9-10).

    lambda is a gain schedule (not differentiated). Zero for ``d >= rho1``, continuous
    everywhere, capped by clamping ``d`` to ``floor`` (m).

    >>> float(improved_repulsive_magnitude(0.5, 3.0, 0.5, 0.025))
    24.0
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d, dtype=np.float64)
    flat = fieldmath.rep_weight(x.ravel(), True, float(k_rep), float(rho0), float(floor))
    return _shaped(flat, x)


def approach_factor(
    d: ArrayLike, normals: ArrayLike, heading: ArrayLike, rho0: float
) -> FloatArray:
    """Scale of each obstacle's improved repulsion by how the UAV approaches it (K,).

    ``a = min(1, max(-u . n, 1 - d / rho0, 0))`` with ``u`` the UAV's unit heading,
    ``n`` the obstacle's outward normal at the UAV (K, 3) and ``d`` (K,) its distance to
    the inflated surface, m: full repulsion head-on, none along or away from a surface
    ``rho0`` or farther, and a floor growing to full at the surface, so a UAV flying
    along a wall is still pushed off it before it touches (docs/model.md, Reading 18).
    A coefficient like eta and lambda: not differentiated.

    >>> approach_factor([1.0, 1.0, 0.25], [[-1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]],
    ...                 [1.0, 0, 0], 0.5).tolist()
    [1.0, 0.0, 0.5]
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d, dtype=np.float64)
    n = np.ascontiguousarray(np.asarray(normals, dtype=np.float64).reshape(-1, 3))
    u = np.ascontiguousarray(heading, dtype=np.float64)
    return _shaped(fieldmath.approach(x.ravel(), n, u, float(rho0)), x)


def goal_shield(d_g: ArrayLike, radius: float) -> FloatArray:
    """Repulsion scale near the goal: min(1, d_g / radius)^2 (Ge & Cui style).

    Makes the goal the field's minimum even when an obstacle sits near it.

    >>> goal_shield([0.0, 0.5, 1.0, 4.0], 1.0).tolist()
    [0.0, 0.25, 1.0, 1.0]
    """
    from apfplan._engine import fieldmath

    x = np.asarray(d_g, dtype=np.float64)
    return _shaped(fieldmath.goal_shield(x.ravel(), float(radius)), x)


def wall_force(
    p: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    k_rep: float,
    radius: float,
    floor: float,
) -> FloatArray:
    """Repulsion (3,) from the six faces of the flight bounds.

    The bounds are the flight volume (a geofence), not obstacles: each face repels only
    within ``radius`` (m) of it, with the traditional shape of eqs 3-4 at the UAV's
    distance to the face, for every planner. The planners pass the vehicle's scale L
    (the traditional rho0): that is enough to turn a UAV whose turning radius is below
    L (the default is L / 2) and leaves small rooms mostly free of it. ``floor`` (m)
    caps the force as in eq 4.

    >>> wall_force(np.array([0.25, 5, 5]), np.zeros(3), np.full(3, 10.0),
    ...            3.0, 0.5, 0.025).tolist()
    [192.0, 0.0, 0.0]
    """
    from apfplan._engine import fieldmath

    out: FloatArray = fieldmath.wall_force(
        _vec3(p), _vec3(lo), _vec3(hi), float(k_rep), float(radius), float(floor)
    )
    return out


def traditional_force(
    p: FloatArray,
    attractor: FloatArray,
    d: FloatArray,
    normals: FloatArray,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
    walls: FloatArray | None = None,
) -> FloatArray:
    """Resultant traditional force (eq 5) at ``p`` (3,), obstacles ``d`` (K,), ``normals`` (K, 3).

    ``walls``: the repulsion of the bounds' faces (:func:`wall_force`), added last.

    >>> traditional_force(np.zeros(3), np.array([1.0, 0, 0]), np.array([0.25]),
    ...                   np.array([[0.0, 1, 0]]), 5.0, 3.0, 0.5, 0.025).tolist()
    [10.0, 192.0, 0.0]
    """
    return _resultant(
        False, p, attractor, attractor, d, normals, k_att, k_rep, rho0, floor, None, walls, None
    )


def _resultant(
    improved: bool,
    p: ArrayLike,
    attractor: ArrayLike,
    goal: ArrayLike,
    d: ArrayLike,
    normals: ArrayLike,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
    shield: float | None,
    walls: ArrayLike | None,
    approach: ArrayLike | None,
) -> FloatArray:
    """:func:`traditional_force` or :func:`improved_force` by the engine
    (``fieldmath.resultant``, the flight's own composition)."""
    from apfplan._engine import fieldmath

    dist = np.ascontiguousarray(d, dtype=np.float64).reshape(-1)
    k = len(dist)
    out: FloatArray = fieldmath.resultant(
        improved, _vec3(p), _vec3(attractor), _vec3(goal), dist,
        np.ascontiguousarray(normals, dtype=np.float64).reshape(k, 3),
        float(k_att), float(k_rep), float(rho0), float(floor),
        -1.0 if shield is None else float(shield),
        np.zeros(3) if walls is None else _vec3(walls),
        np.ones(k) if approach is None else np.ascontiguousarray(approach, dtype=np.float64),
    )  # fmt: skip
    return out


def improved_force(
    p: FloatArray,
    attractor: FloatArray,
    goal: FloatArray,
    d: FloatArray,
    normals: FloatArray,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
    shield: float | None,
    walls: FloatArray | None = None,
    approach: FloatArray | None = None,
) -> FloatArray:
    """Resultant improved force at ``p`` (3,): eta-scaled attraction plus limited repulsion.

    F = eta(d_min) k_att (X_a - X_u)  (from U_att = 1/2 k_att eta d_g^2, eq 7, with eta a
    coefficient) + goal_shield(d_goal) * sum_i a_i lambda(d_i) |F_rep,i| n_i  (eqs 9-10).
    ``d_min`` is the distance to the nearest inflated surface; ``walls`` (the bounds'
    faces, :func:`wall_force`) are shielded like obstacles but do not enter eta;
    ``approach`` (K,): the factors ``a_i`` of :func:`approach_factor` (None: all 1);
    ``shield`` None: no goal shield (eqs 9-10 alone, the ``paper`` planner's field).

    >>> improved_force(np.zeros(3), np.array([2.0, 0, 0]), np.array([2.0, 0, 0]),
    ...                np.array([5.0]), np.array([[0.0, 1, 0]]),
    ...                5.0, 3.0, 0.5, 0.025, 1.0).tolist()
    [10.0, 0.0, 0.0]
    """
    return _resultant(
        True, p, attractor, goal, d, normals, k_att, k_rep, rho0, floor, shield, walls, approach
    )


def traditional_field(
    points: FloatArray,
    goal: FloatArray,
    sd: FloatArray,
    normals: FloatArray,
    k_att: float,
    k_rep: float,
    rho0: float,
    floor: float,
) -> tuple[FloatArray, FloatArray]:
    """Traditional potential (N,) and force (N, 3) at many points (eqs 1-5).

    ``sd`` (N, M) and ``normals`` (N, M, 3): distance from every point to every inflated
    obstacle surface and its outward normal. The potential uses the same floor as the
    force (``max(d, floor)``), so it stays finite inside obstacles.

    >>> u, f = traditional_field(np.zeros((1, 3)), np.array([1.0, 0, 0]),
    ...                          np.array([[0.25]]), np.array([[[0.0, 1, 0]]]),
    ...                          5.0, 3.0, 0.5, 0.025)
    >>> float(u[0]), f[0].tolist()
    (17.0, [10.0, 192.0, 0.0])
    """
    de = np.maximum(sd, floor)
    u = attractive_potential(points, goal, k_att) + np.sum(
        repulsive_potential(de, k_rep, rho0), axis=1
    )
    from apfplan._engine import fieldmath

    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    dist = np.ascontiguousarray(sd, dtype=np.float64).reshape(len(pts), -1)
    f = fieldmath.traditional_forces(
        pts, _vec3(goal), dist,
        np.ascontiguousarray(normals, dtype=np.float64).reshape(len(pts), dist.shape[1], 3),
        float(k_att), float(k_rep), float(rho0), float(floor),
    )  # fmt: skip
    return np.asarray(u), np.asarray(f)
