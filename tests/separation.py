"""Inter-UAV forces over the safe distance interval [d_min, d_max] (paper 5.2).

The numpy reference of the formulas the fleet simulation evaluates in its compiled step
(``_kernels.fleet_step``): pure vectorised functions, which ``tests/test_swarm.py``
checks the engine against.

* Repulsion below ``d_min``: ``U = k_rep (1/g - 1/G)^2`` with ``g = d - d_c`` the gap
  beyond the hard collision distance ``d_c`` and ``G = d_min - d_c``; the force
  ``2 k_rep (1/g - 1/G) / g^2`` grows as the UAVs close (capped at ``g = floor``) and
  vanishes at ``d_min``.
* Attraction beyond ``d_max``, only on the edges of the relative neighbourhood graph
  (RNG) of the UAVs still flying: i and j are neighbours when no third UAV is closer
  than ``d_ij`` to both. A spring ``k_att (d - d_max)``, capped at ``cap``, zero at
  ``d_max``. The RNG contains the minimum spanning tree, so pulling along its edges keeps
  the fleet connected, yet it is sparse (a UAV's long links are cut by any UAV between
  them), so a fleet spread wider than ``d_max`` does not collapse: every-pair attraction
  would pull a 10 x 10 grid into a ball, and nearest-neighbour attraction lets two
  clusters drift apart. Each UAV decides its own edges from its beliefs by that local
  test, with no global tree to agree on.
* Nothing inside ``[d_min, d_max]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfplan.core.geometry import FloatArray


def repulsion_magnitude(
    d: ArrayLike, d_min: float, d_collision: float, k_rep: float, floor: float
) -> FloatArray:
    """Inter-UAV repulsion magnitude at centre distance ``d`` (m); zero at and beyond d_min.

    >>> float(repulsion_magnitude(1.5, 2.0, 1.0, 1.0, 0.01))  # g = 0.5, G = 1
    8.0
    """
    g_full = d_min - d_collision
    g = np.maximum(np.asarray(d, dtype=np.float64) - d_collision, floor)
    mag = 2.0 * k_rep * (1.0 / g - 1.0 / g_full) / (g * g)
    return np.where(np.asarray(d) < d_min, mag, 0.0)


def attraction_magnitude(d: ArrayLike, d_max: float, k_att: float, cap: float) -> FloatArray:
    """Inter-UAV attraction magnitude at centre distance ``d`` (m): k_att (d - d_max), capped.

    >>> attraction_magnitude([5.0, 7.0, 100.0], 6.0, 2.0, 10.0).tolist()
    [0.0, 2.0, 10.0]
    """
    d = np.asarray(d, dtype=np.float64)
    return np.where(d > d_max, np.minimum(k_att * (d - d_max), cap), 0.0)


def rng_adjacency(points: ArrayLike, active: ArrayLike | None = None) -> NDArray[np.bool_]:
    """Symmetric (N, N) adjacency of the relative neighbourhood graph of ``active`` points.

    (i, j) is an edge when no other active k has ``max(d_ik, d_jk) < d_ij``.

    >>> rng_adjacency([[0, 0, 0], [1, 0, 0], [3, 0, 0]]).astype(int).tolist()
    [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    dist = np.linalg.norm(p[:, None] - p[None], axis=2)
    # witness[i, j, k]: k is closer than d_ij to both i and j
    witness = np.maximum(dist[:, None, :], dist[None, :, :]) < dist[:, :, None]
    witness &= act[None, None, :]
    adj = ~witness.any(axis=2) & act[:, None] & act[None, :]
    np.fill_diagonal(adj, False)
    return np.asarray(adj, dtype=bool)


def interval_force(
    p: ArrayLike,
    others: ArrayLike,
    pull: ArrayLike,
    d_min: float,
    d_max: float,
    d_collision: float,
    k_rep: float,
    k_att: float,
    cap: float,
    floor: float,
) -> FloatArray:
    """Resultant inter-UAV force (3,) on a UAV at ``p`` from ``others`` (K, 3).

    ``pull`` (K,) marks the others that may attract it (its RNG neighbours still flying).

    >>> interval_force([0, 0, 0], [[1.5, 0, 0], [10, 0, 0]], [False, True],
    ...                2.0, 6.0, 1.0, 1.0, 1.0, 100.0, 0.01).tolist()
    [-4.0, 0.0, 0.0]
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.atleast_2d(np.asarray(others, dtype=np.float64))
    if len(q) == 0:
        return np.zeros(3)
    rel = p - q
    d = np.linalg.norm(rel, axis=1)
    unit = rel / np.maximum(d, 1e-12)[:, None]
    push = repulsion_magnitude(d, d_min, d_collision, k_rep, floor)
    att = np.where(np.asarray(pull, dtype=bool), attraction_magnitude(d, d_max, k_att, cap), 0.0)
    return np.asarray((push - att) @ unit)


def closest_approach(a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike) -> FloatArray:
    """Minimum distance (K,) between points moving linearly a0 -> a1 and b0 -> b1 over a step.

    Closed form: the relative position ``r(t) = r0 + t (r1 - r0)``, t in [0, 1], is
    closest at ``t* = clip(-r0.dr / |dr|^2, 0, 1)``.

    >>> closest_approach([[0, 0, 0]], [[2, 0, 0]], [[2, 0, 0]], [[0, 0, 0]]).tolist()
    [0.0]
    """
    a0, a1 = np.atleast_2d(a0).astype(np.float64), np.atleast_2d(a1).astype(np.float64)
    b0, b1 = np.atleast_2d(b0).astype(np.float64), np.atleast_2d(b1).astype(np.float64)
    r0 = a0 - b0
    dr = (a1 - b1) - r0
    den = np.sum(dr * dr, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(den > 1e-300, -np.sum(r0 * dr, axis=-1) / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.asarray(np.linalg.norm(r0 + t[..., None] * dr, axis=-1))
