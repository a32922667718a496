"""Communication topologies and the switching signal sigma(t) (Sec. II-A).

A topology is the augmented graph of Sec. II-A: an undirected follower graph with
adjacency matrix A and the leader links b (B = diag(b)). Followers are numbered 1..N in
scenario files and messages, 0..N-1 in arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple, Sequence

import numpy as np

from auvswarm.sim.errors import TopologyError

#: Absolute tolerance (s) for locating switching instants: accumulated float round-off in
#: t = k * dt must not move a switch by a step.
TIME_TOL = 1e-9


class Topology:
    """One augmented communication graph (compared by identity, immutable).

    The adjacency is held sparse, as the CSR arrays ``indptr`` and ``indices`` (NumPy
    only: building a scenario imports no scipy), so a graph of N followers costs
    O(N + edges); ``adjacency`` is the same as a scipy CSR matrix and ``A``, ``B``,
    ``laplacian`` and ``H`` the dense matrices, each made on first use (the dense ones
    for the interpreters and the verification, small N).

    Parameters
    ----------
    name : str
        Graph name, e.g. ``"G1"``.
    adjacency : numpy.ndarray or scipy.sparse matrix
        (N, N) symmetric 0/1 adjacency matrix A of the follower graph, zero diagonal.
    b : numpy.ndarray
        (N,) 0/1 leader links: ``b[i] = 1`` if follower i+1 hears the leader.
    """

    name: str
    #: CSR row pointers (N + 1,) and column indices (edges,), sorted within each row.
    indptr: np.ndarray
    indices: np.ndarray
    b: np.ndarray

    def __init__(self, name: str, adjacency: object, b: np.ndarray) -> None:
        rows, cols, data, shape = _entries(adjacency)
        b = np.array(b, dtype=float)
        n = b.shape[0] if b.ndim == 1 else -1
        if n < 1 or shape != (n, n):
            raise TopologyError(
                name, f"A must be N x N and b of length N >= 1, got A {shape}, b {b.shape}")
        if not ((data == 1.0).all() and np.isin(b, (0.0, 1.0)).all()):
            raise TopologyError(name, "A and b must contain only 0 and 1")
        order = np.lexsort((cols, rows))
        rows, cols = rows[order], cols[order]
        if (rows == cols).any() or not np.array_equal(
                rows * n + cols, np.sort(cols * n + rows)):
            raise TopologyError(name, "A must be symmetric (undirected graph) with a zero diagonal")
        indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))])
        # Read-only: an immutable graph should not be mutable through its arrays.
        for key, arr in (("indptr", indptr), ("indices", cols), ("b", b)):
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "name", name)

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"Topology is immutable: cannot set {key!r}")

    def __repr__(self) -> str:
        return f"Topology(name={self.name!r}, n={self.n}, edges={len(self.indices) // 2})"

    @cached_property
    def adjacency(self):
        """A as a scipy CSR matrix (read-only arrays; imports scipy on first use)."""
        import scipy.sparse as sp

        A = sp.csr_matrix((np.ones(len(self.indices)), self.indices, self.indptr),
                          shape=(self.n, self.n))
        for arr in (A.data, A.indices, A.indptr):
            arr.flags.writeable = False
        return A

    def coo(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of A's entries in CSR order (by row i, then column j)."""
        return np.repeat(np.arange(self.n), np.diff(self.indptr)), self.indices

    @classmethod
    def from_edges(
        cls, name: str, n: int, leader: Sequence[int], edges: Sequence[Sequence[int]]
    ) -> Topology:
        """Build a topology from 1-based follower indices.

        Parameters
        ----------
        name : str
            Graph name.
        n : int
            Number of followers N.
        leader : sequence of int
            Followers (1..N) that hear the leader.
        edges : sequence of pairs of int
            Undirected follower edges (i, j), 1 <= i, j <= N, i != j, each pair once.

        Raises
        ------
        TopologyError
            On an index out of range, a repeated leader link, a self-loop or a duplicate
            edge; ``field`` names the entry, e.g. ``"G2.edges[3]"``.
        """
        b = np.zeros(n)
        for k, i in enumerate(leader):
            field = f"{name}.leader[{k}]"
            _check_index(field, i, n)
            if b[i - 1]:
                raise TopologyError(field, f"follower {i} is listed twice")
            b[i - 1] = 1.0
        seen: set[tuple[int, int]] = set()
        for k, edge in enumerate(edges):
            field = f"{name}.edges[{k}]"
            if len(edge) != 2:
                raise TopologyError(field, f"must be a pair [i, j], got {list(edge)}")
            i, j = edge
            _check_index(field, i, n)
            _check_index(field, j, n)
            if i == j:
                raise TopologyError(field, f"self-loop [{i}, {j}] is not allowed")
            key = (min(i, j), max(i, j))
            if key in seen:
                raise TopologyError(field, f"duplicate edge [{i}, {j}] (edges are undirected)")
            seen.add(key)
        rows = np.array([i - 1 for i, _ in seen] + [j - 1 for _, j in seen], dtype=np.int64)
        cols = np.array([j - 1 for _, j in seen] + [i - 1 for i, _ in seen], dtype=np.int64)
        return cls(name, _Entries(rows, cols, n), b)

    @property
    def n(self) -> int:
        """Number of followers N."""
        return self.b.shape[0]

    @cached_property
    def A(self) -> np.ndarray:
        """The dense adjacency matrix (read-only; O(N²) memory: small N only)."""
        A = np.zeros((self.n, self.n))
        A[self.coo()] = 1.0
        A.flags.writeable = False
        return A

    @property
    def B(self) -> np.ndarray:
        """Leader adjacency matrix B = diag(b)."""
        return np.diag(self.b)

    @property
    def degree(self) -> np.ndarray:
        """Follower degrees, the row sums of A."""
        return np.diff(self.indptr).astype(float)

    @property
    def laplacian(self) -> np.ndarray:
        """Laplacian L = diag(degree) - A of the follower graph."""
        return np.diag(self.degree) - self.A

    @property
    def H(self) -> np.ndarray:
        """H = L + B, symmetric positive definite under Assumption 2."""
        return self.laplacian + self.B

    @property
    def alpha(self) -> np.ndarray:
        """alpha_i = sum_j a_ij + b_i, the normalization of the observer Eq. (12)."""
        return self.degree + self.b

    @property
    def lambda_min_H(self) -> float:
        """Smallest eigenvalue of H."""
        return float(np.linalg.eigvalsh(self.H)[0])

    def components(self) -> list[list[int]]:
        """Connected components of the follower graph, as sorted 1-based indices, in
        the order of their lowest follower."""
        labels = _roots(self.n, *self.coo())
        parts: dict[int, list[int]] = {}
        for i, label in enumerate(labels.tolist()):
            parts.setdefault(label, []).append(i + 1)
        return sorted(parts.values())

    def check_assumption2(self) -> None:
        """Check Assumption 2: connected follower graph and at least one leader link.

        Raises
        ------
        TopologyError
            Naming the graph and every part of the assumption that fails.
        """
        problems = []
        parts = self.components()
        if len(parts) > 1:
            listing = "; ".join("{" + ", ".join(f"F{i}" for i in p) + "}" for p in parts)
            problems.append(f"follower subgraph is not connected, components: {listing}")
        if not self.b.any():
            problems.append("no follower has a leader link (b = 0)")
        if problems:
            raise TopologyError(self.name, "violates Assumption 2: " + " and ".join(problems))


class _Entries(NamedTuple):
    """The entries of a 0/1 N x N matrix (row, column pairs), as ``Topology`` takes them."""

    rows: np.ndarray
    cols: np.ndarray
    n: int


def _entries(adjacency: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
    """(rows, cols, values, shape) of the nonzero entries of a dense array, a scipy
    sparse matrix (duplicates summed, as scipy does) or an ``_Entries``."""
    if isinstance(adjacency, _Entries):
        rows, cols = np.asarray(adjacency.rows, np.int64), np.asarray(adjacency.cols, np.int64)
        return rows, cols, np.ones(len(rows)), (adjacency.n, adjacency.n)
    if hasattr(adjacency, "tocsr"):   # scipy sparse: already imported by the caller
        coo = adjacency.tocsr().tocoo()
        keep = coo.data != 0
        return (coo.row[keep].astype(np.int64), coo.col[keep].astype(np.int64),
                np.asarray(coo.data[keep], dtype=float), tuple(coo.shape))
    A = np.asarray(adjacency, dtype=float)
    if A.ndim != 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), A.shape
    rows, cols = np.nonzero(A)
    return rows.astype(np.int64), cols.astype(np.int64), A[rows, cols], A.shape


def _roots(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """A label per vertex, equal within and distinct across the connected components of
    the undirected graph with edges (rows, cols), both directions listed.

    Vectorized union-find: each round hooks every root onto the smallest root across
    its edges, then jumps pointers to the roots; a vertex's parent never exceeds it, so
    there are no cycles, and every round with an edge across two roots removes a root.
    """
    parent = np.arange(n)
    while True:
        np.minimum.at(parent, parent[rows], parent[cols])
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
        if np.array_equal(parent[rows], parent[cols]):
            return parent


def _check_index(field: str, i: object, n: int) -> None:
    if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 1 <= i <= n:
        raise TopologyError(field, f"follower indices must be integers in 1..{n}, got {i!r}")


class ScheduleEntry(NamedTuple):
    """One entry of sigma(t): ``graph`` (a topology name) is active for ``duration`` s."""

    graph: str
    duration: float


@dataclass(frozen=True)
class SwitchingSchedule:
    """The switching signal sigma(t) of Sec. II-A.

    Parameters
    ----------
    topologies : tuple of Topology
        All graphs; ``index_at`` returns positions in this tuple.
    entries : tuple of ScheduleEntry
        Consecutive intervals starting at t = 0.
    repeat : bool
        True: the entries repeat forever. False: the last graph holds after them.
    dwell_min : float
        The dwell time tau: every duration must be at least this long.

    Raises
    ------
    TopologyError
        On an empty schedule, an unknown graph name, a non-positive duration or one
        shorter than ``dwell_min`` (``field`` is ``"schedule[k]"``).
    """

    topologies: tuple[Topology, ...]
    entries: tuple[ScheduleEntry, ...]
    repeat: bool
    dwell_min: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "topologies", tuple(self.topologies))
        object.__setattr__(self, "entries", tuple(ScheduleEntry(*e) for e in self.entries))
        if not self.dwell_min > 0:
            raise TopologyError("dwell_min", f"must be a positive number, got {self.dwell_min}")
        if not self.entries:
            raise TopologyError("schedule", "must list at least one {graph, duration} entry")
        for k, (graph, duration) in enumerate(self.entries):
            if graph not in self.names:
                raise TopologyError(
                    f"schedule[{k}].graph", f"unknown graph {graph!r}; defined: {', '.join(self.names)}")
            if not duration > 0 or duration < self.dwell_min:
                raise TopologyError(
                    f"schedule[{k}].duration",
                    f"must be positive and at least the dwell time dwell_min = {self.dwell_min}, got {duration}",
                )

    @cached_property
    def _ends(self) -> np.ndarray:
        return np.cumsum([e.duration for e in self.entries])

    @cached_property
    def _order(self) -> np.ndarray:
        return np.array([self.names.index(e.graph) for e in self.entries])

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the topologies, in the order of ``topologies``."""
        return tuple(top.name for top in self.topologies)

    @property
    def period(self) -> float:
        """Total duration of one pass through the entries."""
        return float(self._ends[-1])

    def _entry_at(self, t: float) -> int:
        if t < -TIME_TOL:
            raise ValueError(f"sigma(t) is defined for t >= 0, got t = {t}")
        if self.repeat:
            t = t - np.floor((t + TIME_TOL) / self.period) * self.period
        # Entry k is active on [end_{k-1}, end_k); shifting the ends by the tolerance
        # makes a time a hair before a switch (round-off) already see the new graph.
        k = int(np.searchsorted(self._ends - TIME_TOL, t, side="right"))
        return min(k, len(self.entries) - 1)

    def index_at(self, t: float) -> int:
        """Index into ``topologies`` of the graph active at time t (new graph at a switch)."""
        return int(self._order[self._entry_at(t)])

    def active(self, t: float) -> Topology:
        """The topology active at time t."""
        return self.topologies[self.index_at(t)]

    def switch_times(self, t_final: float) -> np.ndarray:
        """All instants in (0, t_final) at which the active graph changes.

        Boundaries between consecutive entries naming the same graph are not switches.
        """
        passes = int(np.ceil(t_final / self.period)) + 1 if self.repeat else 1
        bounds = (np.arange(passes)[:, None] * self.period + self._ends[None, :]).ravel()
        bounds = bounds[(bounds > TIME_TOL) & (bounds < t_final - TIME_TOL)]
        return np.array([t for t in bounds if self.index_at(t) != self.index_at(t - 2 * TIME_TOL)])
