"""codegen/soa.py, ``blocked=True``: vehicles in blocks of ``lanes``, the values of the
plain structure-of-arrays loop bit for bit."""
import ctypes

import casadi as ca
import numpy as np
import pytest

from auvswarm.codegen import build, soa, swarm_kernel

pytestmark = pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")

LANES = 8


def _functions():
    x, k, dt = ca.SX.sym("x", 3), ca.SX.sym("k", 3), ca.SX.sym("dt")
    first = ca.Function("first", [x, k, dt], [x + dt / 2 * k], ["x", "k", "dt"], ["xs"])
    xs, y, p = ca.SX.sym("xs", 3), ca.SX.sym("y"), ca.SX.sym("p", 2)
    then = ca.Function("then", [xs, y, p],
                       [ca.vertcat(ca.sin(xs[0]) * y + p[0], xs[2] / (p[1] + xs[0]),
                                   ca.tanh(xs[1] * p[1])), xs[0] * ca.cos(p[0])],
                       ["xs", "y", "p"], ["o", "q"])
    return first, then


def _blocks(a: np.ndarray, rows: int) -> np.ndarray:
    """(rows, n) -> blocks of LANES: element r of vehicle v at
    [(v / LANES) rows LANES + r LANES + v % LANES]."""
    n = a.shape[1]
    return np.ascontiguousarray(a.reshape(rows, n // LANES, LANES).transpose(1, 0, 2)).ravel()


def _library(tmp_path, name: str, text: str, call: str) -> ctypes.CDLL:
    src = soa.PREAMBLE + text + call
    return ctypes.CDLL(str(build.build_sources(
        name, {f"{name}.c": src.encode()}, tmp_path, build.find_compiler(),
        build.CFLAGS + swarm_kernel.CFLAGS, swarm_kernel.LIBS).library))


def test_blocked_loop_is_the_plain_loop_bit_for_bit(tmp_path):
    """The fused loop and a plain loop of ``then`` on blocked arrays: each vehicle's
    values those of the plain layout; shared inputs read once, the block's rows in turn."""
    first, then = _functions()
    n, rng = 3 * LANES, np.random.default_rng(5)
    X, K = rng.uniform(0.1, 0.9, (3, n)), rng.uniform(-1, 1, (3, n))
    Y, DT, P = rng.uniform(size=(1, n)), np.array([0.05]), np.array([0.3, 1.7])
    plain, blocked = (soa.fused_loop(first, then, "k", ("dt", "p"), lanes=LANES,
                                     group_calls=True, blocked=b) for b in (False, True))
    assert "casadi_int b = 0; b < count; b += 8" in blocked and "*s+v" not in blocked
    assert "i4 = arg[4];" in blocked.split("for (casadi_int b")[0]   # p: shared, outside
    lib_p = _library(tmp_path, "plain", plain,
                     "void run(casadi_int n, const double* const* a, double* const* r) "
                     "{ k(n, n, a, r); }\n")
    lib_b = _library(tmp_path, "blocked", blocked,
                     "void run(casadi_int n, const double* const* a, const casadi_int* ir, "
                     "double* const* r, const casadi_int* orows, casadi_int ahead) "
                     "{ k(n, a, ir, r, orows, ahead); }\n")
    O, Q = np.zeros((3, n)), np.zeros((1, n))
    lib_p.run.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p]
    lib_p.run(n, (ctypes.c_void_p * 5)(*(a.ctypes.data for a in (X, K, DT, Y, P))),
              (ctypes.c_void_p * 2)(O.ctypes.data, Q.ctypes.data))
    assert "__builtin_prefetch(i0 + ahead * in_rows[0] + 16, 0, 3);" in blocked
    bx, bk, by = _blocks(X, 3), _blocks(K, 3), _blocks(Y, 1)
    in_rows = np.array([3, 3, 0, 1, 0], dtype=np.int64)
    out_rows = np.array([3, 1], dtype=np.int64)
    lib_b.run.argtypes = [ctypes.c_longlong] + [ctypes.c_void_p] * 4 + [ctypes.c_longlong]
    for ahead in (0, LANES):   # the prefetches change no value
        bo, bq = np.full(3 * n, -7.0), np.full(n, -7.0)
        lib_b.run(n, (ctypes.c_void_p * 5)(*(a.ctypes.data for a in (bx, bk, DT, by, P))),
                  in_rows.ctypes.data, (ctypes.c_void_p * 2)(bo.ctypes.data, bq.ctypes.data),
                  out_rows.ctypes.data, ahead)
        np.testing.assert_array_equal(bo, _blocks(O, 3))
        np.testing.assert_array_equal(bq, _blocks(Q, 1))
