"""Graphs as edge lists: a prescribed graph's links, one message round's links of the
sparse comms log (sim/comms/network.py) and whether they met Assumption 2, and the
undirected pairs the figures draw.

Nothing here builds an N × N array, so the labelled dataset (sim/output/dataset.py), the
viewer, the animation and the comms figure cost O(N + links) at any swarm size (at
N = 10,000 one dense graph is 800 MB of doubles).

An ``Edges`` holds 0-based follower indices: ``src[k] → dst[k]`` a follower link
(``dst`` hears ``src``: a_dst,src = 1) and ``leader`` the followers that hear the
leader (b_i = 1).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Sequence

import numpy as np

if TYPE_CHECKING:
    from auvswarm.sim.comms.topology import Topology

#: The comms log's edge-list keys (``CommsLog.arrays`` besides ``comms_t``).
COMMS_KEYS = ("comms_round", "comms_src", "comms_dst", "comms_leader_round", "comms_leader")
#: The prescribed graphs' edge-list keys (``graph_log``), ``*_graph`` the graph index.
GRAPH_KEYS = ("graph_link_graph", "graph_src", "graph_dst", "graph_leader_graph",
              "graph_leader")


class Edges(NamedTuple):
    """The links active at one instant (0-based follower indices)."""

    src: np.ndarray
    dst: np.ndarray
    leader: np.ndarray

    def pairs(self) -> np.ndarray:
        """(K, 2) undirected pairs i < j carried in at least one direction, sorted."""
        pairs = np.sort(np.stack([self.src, self.dst], axis=1), axis=1).reshape(-1, 2)
        return np.unique(pairs, axis=0)


def _empty() -> np.ndarray:
    return np.zeros(0, dtype=np.int32)


#: No link at all (a centralized method's follower graph; before the first round).
NONE = Edges(_empty(), _empty(), _empty())


def of_topology(top: Topology) -> Edges:
    """A prescribed graph's links from its sparse adjacency (CSR order: by receiver i,
    then sender j)."""
    rows, cols = top.coo()
    return Edges(cols.astype(np.int32), rows.astype(np.int32),
                 np.flatnonzero(top.b).astype(np.int32))


def _select(keys: np.ndarray, k: int) -> slice:
    """The run of ``k`` in the non-decreasing ``keys`` (the logs are written in order)."""
    return slice(int(np.searchsorted(keys, k, "left")), int(np.searchsorted(keys, k, "right")))


def of_round(log: dict[str, np.ndarray], r: int) -> Edges:
    """Round r's carried links of a sparse comms log (keys ``COMMS_KEYS``)."""
    f = _select(np.asarray(log["comms_round"]), r)
    lead = _select(np.asarray(log["comms_leader_round"]), r)
    return Edges(np.asarray(log["comms_src"])[f], np.asarray(log["comms_dst"])[f],
                 np.asarray(log["comms_leader"])[lead])


def of_graph(log: dict[str, np.ndarray], g: int) -> Edges:
    """Graph g's links of ``graph_log``'s arrays."""
    f = _select(np.asarray(log["graph_link_graph"]), g)
    lead = _select(np.asarray(log["graph_leader_graph"]), g)
    return Edges(np.asarray(log["graph_src"])[f], np.asarray(log["graph_dst"])[f],
                 np.asarray(log["graph_leader"])[lead])


def last_round(comms_t: np.ndarray, t: float) -> int:
    """Index of the last message round sent at or before ``t`` (−1: none yet)."""
    return int(np.searchsorted(np.asarray(comms_t), t, side="right")) - 1


def _stack(parts: Sequence[Edges]) -> tuple[np.ndarray, ...]:
    """The edge lists ``parts`` as one, each entry tagged with its part's index: (part of
    each link, src, dst, part of each leader link, leader), int32."""
    def cat(arrays):
        return np.concatenate([np.asarray(a) for a in arrays]).astype(np.int32) \
            if arrays else _empty()
    return (cat([np.full(len(e.src), k) for k, e in enumerate(parts)]),
            cat([e.src for e in parts]), cat([e.dst for e in parts]),
            cat([np.full(len(e.leader), k) for k, e in enumerate(parts)]),
            cat([e.leader for e in parts]))


def graph_log(topologies: Sequence[Topology]) -> dict[str, np.ndarray]:
    """The prescribed graphs as one edge list (keys ``GRAPH_KEYS``), graph by graph."""
    return dict(zip(GRAPH_KEYS, _stack([of_topology(g) for g in topologies])))


def from_dense(log: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A log of a run directory written before the sparse comms log, whose rounds are
    dense ``comms_A`` (R, N, N; a_ij: i hears j) and ``comms_b`` (R, N): the same
    rounds as ``COMMS_KEYS`` edge lists, the dense arrays left out. Other logs are
    returned as they are."""
    if "comms_A" not in log:
        return log
    A, b = np.asarray(log["comms_A"]), np.asarray(log["comms_b"])
    rounds = [Edges(*np.nonzero(A[r])[::-1], np.flatnonzero(b[r])) for r in range(len(A))]
    out = {k: v for k, v in log.items() if k not in ("comms_A", "comms_b")}
    return {**out, **dict(zip(COMMS_KEYS, _stack(rounds)))}


def assumption2(A, b: np.ndarray) -> bool:
    """Follower graph (dense or sparse) connected and at least one follower hears the
    leader."""
    from scipy.sparse.csgraph import connected_components   # here: the figures' import

    n_comp, _ = connected_components(A, directed=False)
    return n_comp == 1 and bool(np.any(b > 0))


def assumption2_rounds(log: dict[str, np.ndarray], n: int) -> np.ndarray:
    """Whether each message round of a sparse comms log (``CommsLog.arrays``) met
    Assumption 2 on the links it carried; (R,) bool.

    Every round at once: one graph of R·n nodes, round r's follower i the node r·n + i,
    whose components each lie within one round, so a round's follower graph is
    connected where it holds one component (one search instead of one a round, 500 for
    100 s at 5 Hz)."""
    import scipy.sparse as sps
    from scipy.sparse.csgraph import connected_components   # here: the figures' import

    R = len(log["comms_t"])
    if R == 0:
        return np.zeros(0, dtype=bool)
    base = np.asarray(log["comms_round"]).astype(np.int64) * n
    src, dst = (base + np.asarray(log[k]).astype(np.int64) for k in ("comms_src", "comms_dst"))
    A = sps.csr_matrix((np.ones(len(src)), (src, dst)), shape=(R * n, R * n))
    count, label = connected_components(A, directed=False)
    round_of = np.empty(count, dtype=np.int64)
    round_of[label] = np.arange(R * n) // n        # a component's nodes: all of one round
    components = np.bincount(round_of, minlength=R)
    heard = np.zeros(R, dtype=bool)     # at least one follower hears the leader
    heard[np.asarray(log["comms_leader_round"]).astype(np.int64)] = True
    return (components == 1) & heard
