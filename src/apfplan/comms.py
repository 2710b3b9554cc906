"""State sharing between UAVs: broadcasts, latency, loss and range.

Each UAV broadcasts (position, velocity, flying?) at ``rate_hz`` (every step when
None). A message reaches another UAV ``latency_s`` later, unless it is lost (probability
``loss``, drawn from the generator passed in) or the receiver was farther than ``range``
when it was sent. A UAV plans with the latest state it received from each other UAV,
extrapolated at constant velocity to the present; it never reads another UAV's true
state. Beliefs older than ``stale_s`` are dropped.

``Network`` holds the belief tables as (N, N) arrays indexed ``[receiver, sender]`` and
the messages in flight; it is advanced by its methods with the time passed in.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from apfplan.fleet import Comms
from apfplan.geometry import FloatArray


@dataclass
class _Message:
    deliver_at: float
    sent_at: float
    reach: NDArray[np.bool_]  # (N, N) [receiver, sender]
    position: FloatArray  # (N, 3) sender states
    velocity: FloatArray
    flying: NDArray[np.bool_]


@dataclass
class Network:
    """Belief tables of N UAVs about each other (see module docstring)."""

    comms: Comms
    n: int
    dt: float
    stale_s: float = field(init=False)
    time: NDArray[np.float64] = field(init=False)
    position: FloatArray = field(init=False)
    velocity: FloatArray = field(init=False)
    flying: NDArray[np.bool_] = field(init=False)
    next_send: float = field(init=False, default=0.0)
    in_flight: deque[_Message] = field(init=False, default_factory=deque)

    def __post_init__(self) -> None:
        period = self.dt if self.comms.rate_hz is None else 1.0 / self.comms.rate_hz
        # a belief survives five missed broadcasts, at least half a second
        self.stale_s = max(0.5, 5.0 * period) + self.comms.latency_s
        self.time = np.full((self.n, self.n), -np.inf)
        self.position = np.zeros((self.n, self.n, 3))
        self.velocity = np.zeros((self.n, self.n, 3))
        self.flying = np.zeros((self.n, self.n), dtype=bool)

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
        along so that receivers know who has arrived.
        """
        c = self.comms
        eps = 1e-9 * max(1.0, abs(t))
        if t + eps >= self.next_send:
            gap = np.linalg.norm(position[:, None, :] - position[None, :, :], axis=2)
            reach = (gap <= c.range) & alive[:, None] & alive[None, :]
            np.fill_diagonal(reach, False)
            kept = rng.random((self.n, self.n)) >= c.loss
            self.in_flight.append(
                _Message(
                    t + c.latency_s,
                    t,
                    reach & kept,
                    position.copy(),
                    velocity.copy(),
                    flying.copy(),
                )
            )
            period = self.dt if c.rate_hz is None else 1.0 / c.rate_hz
            self.next_send = (math.floor((t + eps) / period) + 1) * period
        while self.in_flight and self.in_flight[0].deliver_at <= t + eps:
            msg = self.in_flight.popleft()
            newer = msg.reach & (msg.sent_at > self.time)
            rcv, snd = np.nonzero(newer)
            self.time[rcv, snd] = msg.sent_at
            self.position[rcv, snd] = msg.position[snd]
            self.velocity[rcv, snd] = msg.velocity[snd]
            self.flying[rcv, snd] = msg.flying[snd]

    def beliefs(self, t: float) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
        """(believed positions extrapolated to ``t`` (N, N, 3), valid (N, N), flying (N, N))."""
        age = t - self.time
        valid = age <= self.stale_s
        age0 = np.where(valid, age, 0.0)
        pos = self.position + self.velocity * age0[..., None]
        return pos, valid, self.flying & valid


def true_beliefs(
    position: FloatArray, flying: NDArray[np.bool_], alive: NDArray[np.bool_]
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
    """Centralised "beliefs": every UAV reads every other's true state."""
    n = len(position)
    pos = np.broadcast_to(position[None, :, :], (n, n, 3)).copy()
    valid = np.broadcast_to(alive[None, :], (n, n)).copy()
    np.fill_diagonal(valid, False)
    return pos, valid, valid & flying[None, :]
