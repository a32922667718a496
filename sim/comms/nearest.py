"""The K nearest heard senders of each follower: the safety filter's slots of its buffer.

What a vehicle's comms stack can do with the messages it hears (sim/comms/network.py): keep,
per sender, the latest message (its position as a line in time, its velocity, its send
time), and hand the onboard program the K senders nearest by their received positions
extrapolated to now (``onboard.RX_LAYOUT`` block ``nearest``; model/safety.py). Unlike
the sums of the buffer, a sender's entry outlives the round it came in (a neighbour that
has not yet spoken in the new round is still there, its age growing) until it is older
than ``max_age`` or displaced by nearer ones. The leader is a sender too (index N).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvswarm.model import safety

_P, _V, _VALID, _T, _SHARE = (sum(k for _, k in safety.SLOT_LAYOUT[:i]) for i in range(5))


@dataclass
class Nearest:
    """The slots of N followers, (``safety.NSLOT`` · K, N) as the buffer holds them, and
    the sender of each slot (K, N; −1 empty, N the leader)."""

    n: int
    max_age: float

    def __post_init__(self) -> None:
        self.rows = np.zeros((safety.NSLOT * safety.K, self.n))
        self.sender = np.full((safety.K, self.n), -1)

    def _entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(receiver, sender, rows (NSLOT, E)) of the slots in use."""
        slots = self.rows.reshape(safety.K, safety.NSLOT, self.n)
        k, recv = np.nonzero(self.sender >= 0)
        return recv, self.sender[k, recv], slots[k, :, recv].T

    def add(self, t_now: float, sent: float, P: np.ndarray, dst: np.ndarray,
            src: np.ndarray, lines: np.ndarray) -> None:
        """Messages sent at ``sent`` heard at ``t_now``: receiver ``dst``, sender ``src``
        (N: the leader), ``lines`` (6, E) their [p − t v; v]; ``P`` (3, N) the
        receivers' own positions, by which the nearest K are kept."""
        recv, sender, rows = self._entries()
        new = np.zeros((safety.NSLOT, len(dst)))
        new[_P:_P + 6] = lines
        new[_VALID], new[_T] = 1.0, sent
        new[_SHARE] = np.where(src == self.n, safety.LEADER_SHARE, safety.FOLLOWER_SHARE)
        self._keep(t_now, P, np.concatenate([recv, dst]), np.concatenate([sender, src]),
                   np.concatenate([rows, new], axis=1))

    def expire(self, t_now: float, P: np.ndarray) -> None:
        """Drop the entries older than ``max_age``."""
        self._keep(t_now, P, *self._entries())

    def _keep(self, t_now: float, P: np.ndarray, recv: np.ndarray, sender: np.ndarray,
              rows: np.ndarray) -> None:
        fresh = t_now - rows[_T] <= self.max_age
        recv, sender, rows = recv[fresh], sender[fresh], rows[:, fresh]
        # one entry per (receiver, sender): its latest message
        order = np.lexsort((-rows[_T], sender, recv))
        recv, sender, rows = recv[order], sender[order], rows[:, order]
        first = np.ones(len(recv), dtype=bool)
        first[1:] = (recv[1:] != recv[:-1]) | (sender[1:] != sender[:-1])
        recv, sender, rows = recv[first], sender[first], rows[:, first]
        # the K nearest by the received positions, extrapolated to now
        where = rows[_P:_P + 3] + t_now * rows[_V:_V + 3]
        dist = np.linalg.norm(P[:, recv] - where, axis=0)
        order = np.lexsort((sender, dist, recv))
        recv, sender, rows = recv[order], sender[order], rows[:, order]
        start = np.searchsorted(recv, recv, side="left")
        rank = np.arange(len(recv)) - start
        keep = rank < safety.K
        self.rows[:] = 0.0
        self.sender[:] = -1
        slots = self.rows.reshape(safety.K, safety.NSLOT, self.n)
        slots[rank[keep], :, recv[keep]] = rows[:, keep].T
        self.sender[rank[keep], recv[keep]] = sender[keep]
