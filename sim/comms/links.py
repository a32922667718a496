"""Link models of the communication model: who hears whom, when, in one message round.

A link model is a small description (``LinkModel``) registered in ``LINK_MODELS``; the
scenario's ``comms.model`` names one. A new one is one file (its draw, optionally its
send slots) and one entry here. Every ``comms.period`` seconds a *round* begins; each
follower sends its message at its slot in the round (``slots``; default: all at the
round's start) and the leader at the start and at any further slots of its own
(``leader_slots``; the acoustic super-frame, sim/comms/acoustic.py). At each send instant
the network (sim/comms/network.py) asks the model which links carry the messages just sent:
``links(params, rnd) -> Links``, from the true positions, the comms parameters and the
run's seeded generator (drawn in a fixed order, so runs are reproducible). Each link
says its own delay, so a model with propagation delays (distance / sound speed), slot
timing or distance-dependent loss needs nothing else: the network delivers every
link at its own instant and a follower runs on the messages of the latest round it
heard (sim/comms/network.py).

Everything is sparse: links are edge lists (directed, sender → receiver), neighbours
are found with a k-d tree (``scipy.spatial.cKDTree``), never all pairs.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from types import MappingProxyType
from typing import Any

import numpy as np

from auvswarm.sim.comms.acoustic import acoustic_links, leader_slots, tdma_slots
from auvswarm.sim.comms.optical import optical_links


@dataclass(frozen=True)
class Round:
    """What a link model sees at one send instant.

    ``t`` the send time, ``P`` (3, N) the followers' true positions, ``p0`` (3,) the
    leader's, ``senders`` the followers sending now (indices), ``leader`` whether the
    leader sends now, ``rng`` the run's generator, ``graph(t) -> (A, b)`` the prescribed
    schedule's graph (A sparse or dense, for the ``schedule`` model).
    """

    t: float
    P: np.ndarray
    p0: np.ndarray
    senders: np.ndarray
    leader: bool
    rng: np.random.Generator
    graph: Callable[[float], tuple[Any, np.ndarray]]   # (A sparse or dense, b)


@dataclass(frozen=True)
class Links:
    """The links that carry one send instant's messages, each with its delay (s).

    ``src``, ``dst`` (E,) follower indices (sender → receiver), ``delay`` (E,);
    ``leader`` the followers that hear the leader, ``leader_delay`` theirs.
    """

    src: np.ndarray
    dst: np.ndarray
    delay: np.ndarray
    leader: np.ndarray
    leader_delay: np.ndarray


@dataclass(frozen=True)
class LinkModel:
    """One link model: its scenario name, a line for reports, its draw and its slots.

    ``links(params, rnd) -> Links``: ``params`` the comms parameters (range,
    leader_range, drop, period, delay, ...), ``rnd`` the ``Round``. ``slots(params, n)
    -> (N,)``: each follower's send offset in [0, period) (None: all at the start).
    ``leader_slots(params, n) -> (L,)``: the leader's offsets, 0 first (None: [0]).
    """

    name: str
    description: str
    links: Callable[[Any, Round], Links]
    slots: Callable[[Any, int], np.ndarray] | None = None
    leader_slots: Callable[[Any, int], np.ndarray] | None = None


def undirected(pairs: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(src, dst) of the kept undirected pairs (K, 2), both directions."""
    i, j = pairs[keep, 0], pairs[keep, 1]
    return np.concatenate([i, j]), np.concatenate([j, i])


def range_links(params: Any, rnd: Round) -> Links:
    """Links within ``range`` (``leader_range`` to the leader), each lost with
    probability ``drop``, independently per undirected link and round; every link
    delivers ``delay`` after the send (all followers send at once)."""
    from scipy.spatial import cKDTree   # here: a run without it never imports scipy

    n = rnd.P.shape[1]
    pairs = cKDTree(rnd.P.T).query_pairs(params.range, output_type="ndarray")
    # a fixed order for the draw: by i, then j (i < j < n), as one sorted key
    key = np.sort(pairs[:, 0].astype(np.int64) * n + pairs[:, 1])
    pairs = np.stack([key // n, key % n], axis=1)
    src, dst = undirected(pairs, rnd.rng.random(len(pairs)) >= params.drop)
    heard = ((np.linalg.norm(rnd.P - rnd.p0[:, None], axis=0) <= params.leader_range)
             & (rnd.rng.random(n) >= params.drop))
    leader = np.flatnonzero(heard) if rnd.leader else np.zeros(0, dtype=int)
    return Links(src, dst, np.full(len(src), params.delay), leader,
                 np.full(len(leader), params.delay))


def schedule_links(params: Any, rnd: Round) -> Links:
    """The prescribed schedule's graph σ(t) at the send time, no loss, ``delay`` after
    the send: the ideal network of the paper's setting (Sec. III), as messages."""
    import scipy.sparse as sps   # here: a run without it never imports scipy

    A, b = rnd.graph(rnd.t)
    # A is sparse (Topology.adjacency, O(N + edges)); undirected, so every pair is
    # listed both ways, in the row-major order np.nonzero gives on a dense A
    src, dst = _nonzero(A if isinstance(A, sps.csr_matrix) else sps.csr_matrix(A))
    leader = np.flatnonzero(np.asarray(b)) if rnd.leader else np.zeros(0, dtype=int)
    return Links(src, dst, np.full(len(src), params.delay), leader,
                 np.full(len(leader), params.delay))


def _nonzero(A) -> tuple[np.ndarray, np.ndarray]:
    """``A.nonzero()`` of a CSR matrix (rows, columns in its stored order, the index
    dtype its COO form takes) without building that form: asked at every send."""
    rows = np.repeat(np.arange(A.shape[0], dtype=A.indices.dtype), np.diff(A.indptr))
    nz = A.data != 0
    return rows[nz], A.indices[nz]


RANGE = LinkModel("range", "range-limited links, each lost with a fixed probability",
                  range_links)
SCHEDULE = LinkModel("schedule", "the prescribed switching graphs sigma(t), lossless",
                     schedule_links)

def _drawn(draw: Callable[[Any, Round], tuple[np.ndarray, ...]], params: Any,
           rnd: Round) -> Links:
    """A channel model's draw (sim/comms/acoustic.py, sim/comms/optical.py: ``(src, dst, delay,
    leader, leader_delay)`` arrays) as ``Links``: those files import nothing from here."""
    return Links(*draw(params, rnd))


ACOUSTIC = LinkModel("acoustic", "a shared acoustic channel: TDMA slots, sound-speed "
                     "delays, loss rising with distance", partial(_drawn, acoustic_links),
                     tdma_slots, leader_slots)
OPTICAL = LinkModel("optical", "short-range optical links: Mbit/s, loss rising with "
                    "distance and turbidity", partial(_drawn, optical_links))

#: The registered link models, by scenario name (``comms.model``).
LINK_MODELS: Mapping[str, LinkModel] = MappingProxyType(
    {m.name: m for m in (RANGE, SCHEDULE, ACOUSTIC, OPTICAL)})
#: The model of a ``comms`` section that names none.
DEFAULT_LINK_MODEL = RANGE.name
