"""codegen/soa.py, ``blocked=True``: vehicles in blocks of ``lanes``, the values of the
plain structure-of-arrays loop bit for bit."""
import ctypes

import casadi as ca
import numpy as np
import pytest

from auvswarm.codegen import build, schedule, soa, swarm_kernel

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


def test_after_reads_moves_a_store_after_the_reads_of_its_element():
    body = ["const double a0 = i0[1*8+v];", "const double a1 = (a0*2.);", "o1[0*8+v] = a1;",
            "const double a2 = i0[0*8+v];", "const double a3 = (a2+a1);", "o1[1*8+v] = a3;"]
    got = schedule.after_reads(body, "o1", "i0")
    assert got == body[:2] + [body[3], body[2]] + body[4:]   # o1[0] after the read of i0[0]
    assert schedule.after_reads(body, "o0", "i0") == body   # another array: unchanged


def test_alias_updates_in_place_bit_for_bit(tmp_path):
    """alias=(1, 0): g's result over the input x itself (the pointers not restrict, each
    store after the body's reads of its element): the values of separate arrays."""
    x, k, dt = ca.SX.sym("x", 2), ca.SX.sym("k", 2), ca.SX.sym("dt")
    first = ca.Function("first", [x, k, dt], [x + dt * k], ["x", "k", "dt"], ["xs"])
    xs = ca.SX.sym("xs", 2)
    # row 0's rate needs no x[0], which only a third call reads: grouped by calls, the
    # stage's read of x[0] would follow the store of g's row 0
    rate = ca.vertcat(ca.sin(xs[1]), ca.cos(ca.sin(ca.sin(xs[1])) + xs[0]))
    then = ca.Function("then", [xs], [rate], ["xs"], ["o"])
    kk = ca.SX.sym("kk", 2)
    g = ca.Function("g", [x, k, kk, dt], [x + dt / 6 * (k + kk)], ["x", "k", "kk", "dt"], ["xn"])
    text = soa.fused_loop(first, then, "k", ("dt",), after=(g, "kk", [0, 1], [0, 1]),
                          lanes=LANES, group_calls=True, blocked=True, alias=(1, 0))
    assert "const double* i0 = " in text and "double* o1 = " in text
    lib = _library(tmp_path, "alias", text,
                   "void run(casadi_int n, const double* const* a, const casadi_int* ir, "
                   "double* const* r, const casadi_int* orows) { k(n, a, ir, r, orows, 0); }\n")
    n, rng = 2 * LANES, np.random.default_rng(6)
    X, K, DT = rng.uniform(0.1, 0.9, (2, n)), rng.uniform(-1, 1, (2, n)), np.array([0.05])
    bx, bk = _blocks(X, 2), _blocks(K, 2)
    rows = np.array([2, 2, 0], dtype=np.int64)
    lib.run.argtypes = [ctypes.c_longlong] + [ctypes.c_void_p] * 4
    got = {}
    for inplace in (False, True):
        xin, rate, xn = bx.copy(), np.zeros(2 * n), np.zeros(2 * n)
        out = xin if inplace else xn
        lib.run(n, (ctypes.c_void_p * 3)(xin.ctypes.data, bk.ctypes.data, DT.ctypes.data),
                rows.ctypes.data, (ctypes.c_void_p * 2)(rate.ctypes.data, out.ctypes.data),
                rows.ctypes.data)
        got[inplace] = out
    np.testing.assert_array_equal(got[True], got[False])
    ref = np.hstack([np.array(g(X[:, v], K[:, v], then(first(X[:, v], K[:, v], DT)), DT))
                     for v in range(n)])
    np.testing.assert_allclose(got[False], _blocks(ref, 2), rtol=1e-14)
