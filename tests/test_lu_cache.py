"""The LU factors of H_σ cached by the graph's content (codegen/lu_cache.py)."""
from __future__ import annotations

import subprocess
import sys

import numpy as np

from auvswarm.codegen import lu_cache, swarm_binding
from auvswarm.sim.scenario import load_scenario


def _graph():
    top = load_scenario("swarm-100").schedule.active(0.0)
    return top.indptr, top.indices, np.ones(len(top.indices)), np.asarray(top.b, float)


def test_cached_factors_are_the_factored_ones_and_a_damaged_entry_is_refactored(tmp_path):
    ptr, col, val, b = _graph()
    made = lu_cache.factor(ptr, col, val, b)
    first = lu_cache.factors(ptr, col, val, b, tmp_path)      # factored and written
    (entry,) = (tmp_path / lu_cache.FOLDER).glob("*.npz")
    again = lu_cache.factors(ptr, col, val, b, tmp_path)      # read back
    entry.write_bytes(b"not a zip")
    mended = lu_cache.factors(ptr, col, val, b, tmp_path)     # damaged: factored again
    for k in lu_cache.FACTORS:
        assert np.array_equal(first[k], made[k])
        assert np.array_equal(again[k], made[k])
        assert np.array_equal(mended[k], made[k])
    assert np.load(entry)["u_diag"].shape == (100,)            # and rewritten whole


def test_the_key_changes_with_the_graph():
    ptr, col, val, b = _graph()
    b2 = b.copy()
    b2[np.flatnonzero(b == 0)[0]] = 1.0
    assert lu_cache.key(ptr, col, val, b) != lu_cache.key(ptr, col, val, b2)
    assert len(lu_cache.key(ptr, col, val, b)) == 64
    # and with what factors it: the default is factorer(), which a run asks once
    assert lu_cache.key(ptr, col, val, b, lu_cache.factorer()) == lu_cache.key(ptr, col, val, b)
    assert lu_cache.key(ptr, col, val, b, b"other") != lu_cache.key(ptr, col, val, b)


def test_a_graph_from_csr_equals_one_from_scipy_and_a_hit_imports_no_scipy(tmp_path):
    ptr, col, val, b = _graph()
    top = load_scenario("swarm-100").schedule.active(0.0)
    dense = swarm_binding.Graph.of(top.adjacency, top.b)
    sparse = swarm_binding.Graph.csr(ptr, col, None, b, tmp_path)
    assert all(np.array_equal(dense.arrays[k], sparse.arrays[k])
               and dense.arrays[k].dtype == sparse.arrays[k].dtype for k in dense.arrays)
    np.savez(tmp_path / "graph.npz", ptr=ptr, col=col, b=b)
    code = ("import sys, pathlib, numpy as np; from auvswarm.codegen import swarm_binding as s; "
            f"d = pathlib.Path({str(tmp_path)!r}); g = np.load(d / 'graph.npz'); "
            "s.Graph.csr(g['ptr'], g['col'], None, g['b'], d); "
            "print(any(m.startswith('scipy') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False"]
