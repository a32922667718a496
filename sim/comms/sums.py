"""Sums over one delivery's links into each receiver, link by link in edge order.

The network (sim/comms/network.py) adds each delivered sender's message rows into its
receivers' buffers. The sums are those of adding the links one by one in the order the
link model gave them (``np.add.at``), so that a run's numbers do not depend on how they
are formed; here as one product with the links' sparse matrix by receiver (CSR), whose
rows a stable sort keeps in edge order and whose product adds each row's entries in
their stored order from zero: the same sums, without a pass per summed row.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sps


def link_sums(values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Σ over the links ``src[e] → dst[e]`` into each receiver of the sender's column of
    ``values`` (k, n): (k, n), each sum in edge order."""
    n = values.shape[1]
    # a stable sort keeps each receiver's links in edge order; 16-bit keys sort by radix
    order = np.argsort(dst.astype(np.uint16) if n <= 1 << 16 else dst, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(dst, minlength=n), out=indptr[1:])
    A = sps.csr_matrix((np.ones(len(src)), src[order], indptr), shape=(n, n))
    return (A @ np.ascontiguousarray(values.T)).T
