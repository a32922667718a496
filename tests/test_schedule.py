"""codegen/schedule.py: the order by math calls keeps every statement and every value."""
import ctypes
import re

import casadi as ca
import numpy as np
import pytest

from auvswarm.codegen import build, schedule, soa, swarm_kernel


def _function() -> ca.Function:
    """Calls at three levels (sin of an input; tanh of a product with it; atan2 of that),
    arithmetic read before and after each, a value only an output reads, a shared input."""
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p")
    a = x[0] * p + x[1]
    s = ca.sin(a) + ca.cos(x[2])
    early = x[1] * x[2] - p           # read only after the last call
    t = ca.tanh(s * x[0])
    u = ca.atan2(t, a) * early
    return ca.Function("f", [x, p], [ca.vertcat(u, s, x[2] / p, early + t)], ["x", "p"], ["o"])


def _body(text: str) -> list[str]:
    return [ln.strip() for ln in text.split("#pragma omp simd", 1)[1].split("\n")[2:-3]]


def test_by_calls_keeps_the_statements_and_groups_each_level():
    plain = _body(soa.vector_loop(_function(), "k", ("p",)))
    ordered = schedule.by_calls(plain)
    assert sorted(ordered) == sorted(plain)
    body = {st.split(" = ")[0][len("const double "):] for st in plain if st.startswith("const")}
    defined: set[str] = set()
    for st in ordered:   # every name of the body defined before it is read (w1: hoisted)
        lhs, expr = st.split(" = ", 1)
        assert all(u in defined for u in re.findall(r"\bw\d+\b", expr) if u in body), st
        if lhs.startswith("const double "):
            defined.add(lhs[len("const double "):])
    at = {key: next(k for k, st in enumerate(ordered) if key in st)
          for key in ("sin(", "cos(", "tanh(", "atan2(", "-", "/")}
    assert at["cos("] == at["sin("] + 1          # level 1's calls together
    assert at["tanh("] < at["-"] < at["atan2("]  # x1 x2 - p: after tanh, before its reader
    assert at["/"] < at["sin("]                  # x2 / p, read by an output only: at once


@pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")
def test_group_calls_gives_the_plain_loop_bit_for_bit(tmp_path):
    f = _function()
    n, rng = 16, np.random.default_rng(7)
    X, P = rng.uniform(0.05, 0.95, (3, n)), np.array([0.7])
    got = {}
    for grouped in (False, True):
        src = soa.PREAMBLE + soa.vector_loop(f, "k", ("p",), lanes=8, group_calls=grouped) + (
            "void probe(casadi_int n, const double* const* a, double* const* r) "
            "{ k(n, n, a, r); }\n")
        name = f"grouped{int(grouped)}"
        built = build.build_sources(name, {f"{name}.c": src.encode()}, tmp_path,
                                    build.find_compiler(), build.CFLAGS + swarm_kernel.CFLAGS,
                                    swarm_kernel.LIBS)
        lib = ctypes.CDLL(str(built.library))
        lib.probe.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p]
        O = np.zeros((f.size1_out(0), n))
        lib.probe(n, (ctypes.c_void_p * 2)(X.ctypes.data, P.ctypes.data),
                  (ctypes.c_void_p * 1)(O.ctypes.data))
        got[grouped] = O
    np.testing.assert_array_equal(got[True], got[False])
    ref = np.hstack([np.array(f(X[:, v], P)) for v in range(n)])
    np.testing.assert_allclose(got[True], ref, rtol=4e-15, atol=1e-300)   # libmvec: a few ulp
