"""State sharing between UAVs: broadcasts, latency, loss and range.

Each UAV broadcasts (position, velocity, flying?) at ``rate_hz`` (every step when
None). A message reaches another UAV ``latency_s`` later, unless it is lost (probability
``loss``, drawn from the generator passed in) or the receiver was farther than ``range``
when it was sent. A UAV plans with the latest state it received from each other UAV,
extrapolated at constant velocity to the present; it never reads another UAV's true
state. Beliefs older than ``stale_s`` are dropped.

``Network`` holds the belief tables as (N, N) arrays indexed ``[receiver, sender]`` and
the messages in flight in a ring of slots (latency is constant, so messages arrive in
the order they were sent); the per-pair work runs in compiled kernels
(``_kernels.comms_*``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from apfplan._engine import kernels as K
from apfplan.core.geometry import FloatArray
from apfplan.scenario.specs import Comms


@dataclass
class Network:
    """Belief tables of N UAVs about each other (see module docstring)."""

    comms: Comms
    n: int
    dt: float
    stale_s: float = field(init=False)
    period: float = field(init=False)
    time: NDArray[np.float64] = field(init=False)
    position: FloatArray = field(init=False)
    velocity: FloatArray = field(init=False)
    flying: NDArray[np.bool_] = field(init=False)
    next_send: float = field(init=False, default=0.0)
    # messages in flight: ring of slots
    slot_deliver: NDArray[np.float64] = field(init=False)
    slot_sent: NDArray[np.float64] = field(init=False)
    slot_reach: NDArray[np.bool_] = field(init=False)
    slot_pos: FloatArray = field(init=False)
    slot_vel: FloatArray = field(init=False)
    slot_fly: NDArray[np.bool_] = field(init=False)
    head: int = field(init=False, default=0)
    count: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        c, n = self.comms, self.n
        self.period = self.dt if c.rate_hz is None else 1.0 / c.rate_hz
        # a belief survives five missed broadcasts, at least half a second
        self.stale_s = max(0.5, 5.0 * self.period) + c.latency_s
        self.time = np.full((n, n), -np.inf)
        self.position = np.zeros((n, n, 3))
        self.velocity = np.zeros((n, n, 3))
        self.flying = np.zeros((n, n), dtype=bool)
        slots = math.ceil(c.latency_s / self.period + 1e-9) + 2
        self.slot_deliver = np.full(slots, np.inf)
        self.slot_sent = np.zeros(slots)
        self.slot_reach = np.zeros((slots, n, n), dtype=bool)
        self.slot_pos = np.zeros((slots, n, 3))
        self.slot_vel = np.zeros((slots, n, 3))
        self.slot_fly = np.zeros((slots, n), dtype=bool)

    def exchange(
        self,
        t: float,
        position: FloatArray,
        velocity: FloatArray,
        flying: NDArray[np.bool_],
        alive: NDArray[np.bool_],
        rng: np.random.Generator,
    ) -> None:
        """Broadcast (when due) the true states at time ``t`` and deliver what has arrived.

        ``alive`` UAVs send and receive (crashed ones are silent); ``flying`` is sent
        along so that receivers know who has arrived. One (N, N) array of uniform draws
        is taken per broadcast, whatever the loss rate, so runs stay comparable.
        """
        c = self.comms
        eps = 1e-9 * max(1.0, abs(t))
        if t + eps >= self.next_send:
            kept = rng.random((self.n, self.n)) >= c.loss
            slots = len(self.slot_deliver)
            if self.count == slots:
                raise RuntimeError("comms ring overflow")  # sized from latency: cannot happen
            s = (self.head + self.count) % slots
            K.comms_send(
                s, t, t + c.latency_s, position, velocity, flying, alive, kept, c.range,
                self.slot_deliver, self.slot_sent, self.slot_reach, self.slot_pos,
                self.slot_vel, self.slot_fly,
            )  # fmt: skip
            self.count += 1
            self.next_send = (math.floor((t + eps) / self.period) + 1) * self.period
        while self.count and self.slot_deliver[self.head] <= t + eps:
            K.comms_deliver(
                self.head, self.slot_sent, self.slot_reach, self.slot_pos, self.slot_vel,
                self.slot_fly, self.time, self.position, self.velocity, self.flying,
            )  # fmt: skip
            self.slot_deliver[self.head] = np.inf
            self.head = (self.head + 1) % len(self.slot_deliver)
            self.count -= 1

    def beliefs(self, t: float) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
        """(believed positions extrapolated to ``t`` (N, N, 3), valid (N, N), flying (N, N))."""
        pos, valid, fly = K.comms_beliefs(
            t, self.stale_s, self.time, self.position, self.velocity, self.flying
        )
        return pos, valid, fly


def true_beliefs(
    position: FloatArray, flying: NDArray[np.bool_], alive: NDArray[np.bool_]
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
    """Centralised "beliefs": every UAV reads every other's true state."""
    n = len(position)
    pos = np.broadcast_to(position[None, :, :], (n, n, 3)).copy()
    valid = np.broadcast_to(alive[None, :], (n, n)).copy()
    np.fill_diagonal(valid, False)
    return pos, valid, valid & flying[None, :]
