"""Sums over one delivery's links into each receiver, link by link in edge order.

The network (sim/comms/network.py) adds each delivered sender's message rows into its
receivers' buffers. The sums are those of adding the links one by one in the order the
link model gave them (``np.add.at``), so that a run's numbers do not depend on how they
are formed. Up to ``ADD_AT_LINKS`` links they are that: one ``np.add.at`` over the
elements, each receiver's row entry taking its links in edge order from zero. Above,
where ``np.add.at`` costs more per link than building a sparse matrix costs once, they
are one product with the links' sparse matrix by receiver (CSR), whose rows a stable
sort keeps in edge order and whose product adds each row's entries in their stored
order from zero: the same sums, without a pass per summed row.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sps

#: Links up to which the sums are one ``np.add.at`` (a few acoustic or optical links a
#: delivery, about a sixth of the sparse matrix's fixed cost), above which the product.
ADD_AT_LINKS = 1024


def link_sums(values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Σ over the links ``src[e] → dst[e]`` into each receiver of the sender's column of
    ``values`` (k, n): (k, n), each sum in edge order."""
    if len(src) <= ADD_AT_LINKS:
        return added(values, src, dst)
    return product(values, src, dst)


def added(values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """``link_sums`` as one ``np.add.at`` over the (receiver, row) elements, C-ordered
    (n, k) as one line: each element's additions in edge order."""
    k, n = values.shape
    out = np.zeros(n * k)
    np.add.at(out, (dst[:, None] * k + np.arange(k)).ravel(), values.T[src].ravel())
    return out.reshape(n, k).T


def product(values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """``link_sums`` as one product with the links' CSR matrix by receiver."""
    n = values.shape[1]
    # a stable sort keeps each receiver's links in edge order; 16-bit keys sort by radix
    order = np.argsort(dst.astype(np.uint16) if n <= 1 << 16 else dst, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(dst, minlength=n), out=indptr[1:])
    A = sps.csr_matrix((np.ones(len(src)), src[order], indptr), shape=(n, n))
    return (A @ np.ascontiguousarray(values.T)).T
