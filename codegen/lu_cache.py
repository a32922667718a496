"""The sparse LU factors of H_σ, cached by the graph's content (codegen/swarm_binding.py).

A run factors each of its topologies once (scipy's SuperLU); importing scipy.sparse
costs more than stepping the whole 100 s paper run, so the factors of a graph
are kept beside the kernels, keyed by the SHA-256 of the graph's CSR arrays, b, and the
version of scipy that factored them, and a later run reads them back without importing
scipy. A damaged or unreadable entry is refactored (and rewritten); a cache that
cannot be written only costs the import. The factors are the same arrays either way,
so results do not depend on the cache.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import zipfile
from importlib.metadata import version
from pathlib import Path

import numpy as np

from auvswarm.codegen import build

#: Sub-folder of the cache (``build.cache_root``) holding the factors.
FOLDER = "lu"
#: The factorization's settings, in the key: a change of them is a new entry.
RECIPE = b"splu MMD_AT_PLUS_A diag_pivot_thresh=0 SymmetricMode v1"
FACTORS = ("l_ptr", "l_col", "l_val", "u_ptr", "u_col", "u_val", "u_diag", "perm_r",
           "perm_c")


def factorer() -> bytes:
    """What factors a graph: ``RECIPE`` and scipy's version (read from its metadata;
    a run with several graphs asks once, ``factors``'s ``by``)."""
    return RECIPE + version("scipy").encode()


def key(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, b: np.ndarray,
        by: bytes | None = None) -> str:
    """The entry's name: SHA-256 of the CSR arrays, b and ``by`` (default ``factorer()``)."""
    h = hashlib.sha256(factorer() if by is None else by)
    for a in (indptr.astype(np.int64), indices.astype(np.int64), data.astype(float),
              b.astype(float)):
        h.update(np.ascontiguousarray(a).tobytes())
        h.update(b"|")
    return h.hexdigest()


def factor(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, b: np.ndarray
           ) -> dict[str, np.ndarray]:
    """P_r H P_c = L U of H_σ = L_σ + B_σ (A symmetric, as CSR arrays), the strict
    triangles in CSR and U's diagonal apart, as the driver takes them."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu
    n = len(indptr) - 1
    A = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    H = (sp.diags(np.asarray(A.sum(axis=0)).ravel() + b) - A).tocsc()
    lu = splu(H, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
              options={"SymmetricMode": True})
    L = sp.tril(lu.L, -1, format="csr")
    U = lu.U.tocsr()
    Us = sp.triu(U, 1, format="csr")
    return {"l_ptr": L.indptr, "l_col": L.indices, "l_val": L.data,
            "u_ptr": Us.indptr, "u_col": Us.indices, "u_val": Us.data,
            "u_diag": U.diagonal(), "perm_r": lu.perm_r, "perm_c": lu.perm_c}


def factors(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, b: np.ndarray,
            root: Path | None = None, by: bytes | None = None) -> dict[str, np.ndarray]:
    """The LU factors of the graph, from the cache ``root`` (default
    ``build.cache_root()``) when it holds them whole, else factored and recorded;
    ``by``: ``factorer()``, if the caller has it."""
    name = key(indptr, indices, data, b, by)
    path = (root or build.cache_root()) / FOLDER / f"{name}.npz"
    found = _read(path)
    if found is not None:
        return found
    made = factor(indptr, indices, data, b)
    _write(path, made)
    return made


def _read(path: Path) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            got = {k: z[k] for k in FACTORS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None       # absent, damaged or foreign: factor again
    return got


def _write(path: Path, arrays: dict[str, np.ndarray]) -> None:
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem[:16]}.",
                                   suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)    # atomic: a reader sees no entry or a whole one
    except OSError:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
