"""Sums over one delivery's links into each receiver, link by link in edge order.

The network (sim/comms/network.py) adds each delivered sender's message rows into its
receivers' buffers. The sums are those of adding the links one by one in the order the
link model gave them (``np.add.at``), so that a run's numbers do not depend on how they
are formed; here as a product with the links' sparse matrix by receiver (CSR), whose
rows a stable sort keeps in edge order and whose product adds each row's entries in
their stored order from zero: the same sums, without one Python-level pass per row.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps


@dataclass(frozen=True)
class Into:
    """Links ``src[e] → dst[e]`` among n followers, by receiver in edge order."""

    n: int
    senders: np.ndarray      # the links' senders, receiver by receiver
    indptr: np.ndarray       # receiver i's links: senders[indptr[i]:indptr[i + 1]]

    @classmethod
    def of(cls, src: np.ndarray, dst: np.ndarray, n: int) -> Into:
        """The links (src, dst), 0-based follower indices."""
        # a stable sort keeps each receiver's links in edge order; 16-bit keys sort by radix
        key = dst.astype(np.uint16) if n <= 1 << 16 else dst
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(dst, minlength=n), out=indptr[1:])
        return cls(n, src[np.argsort(key, kind="stable")], indptr)

    def sums(self, values: np.ndarray, weight: np.ndarray | None = None) -> np.ndarray:
        """Σ over each receiver's links of the sender's column of ``values`` (k, n),
        times the sender's ``weight`` (n,) where given: (k, n)."""
        data = np.ones(len(self.senders)) if weight is None else weight[self.senders]
        A = sps.csr_matrix((data, self.senders, self.indptr), shape=(self.n, self.n))
        return (A @ np.ascontiguousarray(values.T)).T
