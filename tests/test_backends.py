"""The C backend against the CasADi one: kernels on random inputs, and a short run."""
import numpy as np
import pytest

from auvswarm.codegen import binding, build, generate, swarm_binding, swarm_kernel
from auvswarm.sim.loop import backends
from auvswarm.model import swarm
from auvswarm.model.registry import METHODS
from auvswarm.sim.loop.runner import BACKENDS, simulate
from auvswarm.sim.scenario import load_scenario

pytestmark = pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One compiled cache for the module (compiling is the slow part)."""
    root = tmp_path_factory.mktemp("auvswarm-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("AUVSWARM_CACHE", str(root))
        yield root


@pytest.fixture(scope="module")
def swarm_c(cache):
    """Method 1's swarm kernel, compiled once for the module."""
    return build.build(swarm_kernel.swarm_kernel(METHODS["M1"])).library


def _chain(n, every=10):
    A = np.zeros((n, n))
    for i in range(n - 1):
        A[i, i + 1] = A[i + 1, i] = 1.0
    b = np.zeros(n)
    b[::every] = 1.0
    return A, b


def _graphs():
    sc = load_scenario("paper")
    return [(t.A, t.b) for t in sc.schedule.topologies] + [_chain(33), _chain(7, 3),
                                                            _chain(150, 7)]


def _rel_err(got, ref):
    return np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1e-300)


@pytest.mark.parametrize("graph", range(6))
def test_swarm_kernel_equals_the_interpreter_after_one_step(swarm_c, graph):
    """One RK4 step and the logged outputs on random states: the generated loops, the
    sparse sums and the LU solve against model/swarm.py (dense H⁻¹, CasADi SX). N = 33
    and 7 run vehicles through the vector body and the scalar remainder, N = 150 across
    three of the driver's tiles of 64."""
    A, b = _graphs()[graph]
    n = len(b)
    sc = load_scenario("paper")
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    lp, prm = leader_parameters(sc), model_parameters(sc)
    rng = np.random.default_rng(graph)
    D_off = rng.standard_normal((3, n))
    X = rng.standard_normal((swarm.NXF, n))
    X[3] *= 0.4
    d = 0.2 * rng.standard_normal((5, n))
    k = swarm_binding.SwarmKernel(swarm_c, n, lp, D_off, prm)
    k.use(swarm_binding.Graph.of(A, b))
    F = swarm.swarm_functions(n)
    H = np.diag(A.sum(axis=0) + b) - A
    args = (X, 3.7, lp, A, b.reshape(1, -1), np.linalg.inv(H), d, D_off, prm)
    ref = np.array(F["step"](*args, 0.005))
    one = np.zeros(1, np.int64)
    assert _rel_err(k.run(X, np.array([3.7]), d[None], one, 1, 1, 0.005, log=False)[0],
                    ref) <= 1e-12
    named = k.split(*k.outputs(X, 3.7, d))
    for name, r in zip(F["outputs"].name_out(), F["outputs"](*args)):
        r = np.array(r)
        assert _rel_err(named[name].reshape(r.shape), r) <= 1e-12, name


def test_block_equals_its_steps(swarm_c):
    """L intervals of m steps in one call: the steps one by one and the outputs at each
    interval's start; a draw held over steps (row) is the one each step reads."""
    sc = load_scenario("paper")
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    n, L, m = 6, 3, 2
    k = swarm_binding.SwarmKernel(swarm_c, n, leader_parameters(sc), sc.offsets.T,
                                  model_parameters(sc))
    top = sc.schedule.topologies[0]
    k.use(swarm_binding.Graph.of(top.A, top.b))
    rng = np.random.default_rng(3)
    X0 = np.array(swarm.initial_function(n)(np.asarray(sc.initial, dtype=float).T))
    ts = 0.005 * np.arange(L * m)
    ds = 0.2 * rng.standard_normal((4, 5, n))
    row = np.array([0, 0, 1, 3, 3, 2])      # held, changed between log instants and not
    X_next, X_log, out, lead = k.run(X0, ts, ds, row, L, m, 0.005)
    X = X0
    for q in range(L * m):
        if q % m == 0:
            np.testing.assert_array_equal(X_log[q // m], X)
            o, ld = k.outputs(X, ts[q], ds[row[q]])
            np.testing.assert_array_equal(out[q // m], o)
            np.testing.assert_array_equal(lead[q // m], ld)
        X = k.run(X, ts[q:q + 1], ds[row[q]][None], np.zeros(1, np.int64), 1, 1, 0.005,
                  log=False)[0]
    np.testing.assert_array_equal(X_next, X)
    with pytest.raises(ValueError, match="row: draws 0..3, got 0..4"):
        k.run(X0, ts, ds, np.minimum(np.arange(6), 4), L, m, 0.005)


def test_graph_factors_solve_the_coupling():
    """P_r H P_c = L U as the driver applies it: equal to the dense solve."""
    for A, b in _graphs():
        g = swarm_binding.Graph.of(A, b)
        H = np.diag(A.sum(axis=0) + b) - A
        rhs = np.random.default_rng(0).standard_normal(len(b))
        a = g.arrays
        n = len(b)
        y = np.empty(n)
        y[a["perm_r"]] = rhs
        for i in range(n):
            sl = slice(a["l_ptr"][i], a["l_ptr"][i + 1])
            y[i] -= a["l_val"][sl] @ y[a["l_col"][sl]]
        for i in reversed(range(n)):
            sl = slice(a["u_ptr"][i], a["u_ptr"][i + 1])
            y[i] = (y[i] - a["u_val"][sl] @ y[a["u_col"][sl]]) / a["u_diag"][i]
        assert _rel_err(y[a["perm_c"]], np.linalg.solve(H, rhs)) <= 1e-12


def test_kernel_refuses_a_graph_of_another_size(swarm_c):
    sc = load_scenario("paper")
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    k = swarm_binding.SwarmKernel(swarm_c, 6, leader_parameters(sc), sc.offsets.T,
                                  model_parameters(sc))
    with pytest.raises(ValueError, match="graph of 7 followers for a kernel of 6"):
        k.use(swarm_binding.Graph.of(*_chain(7, 3)))


def test_onboard_kernel_equals_casadi(cache):
    k = generate.onboard_kernel()
    f = k.functions[0]
    c = binding.load(build.build(k).library, k.functions)[f.name()]
    rng = np.random.default_rng(5)
    sc = load_scenario("paper")
    from auvswarm.sim.loop.runner import model_parameters
    for _ in range(5):
        args = [rng.standard_normal(f.size_in(i)) for i in range(f.n_in())]
        args[f.index_in("prm")] = model_parameters(sc).reshape(-1, 1)
        args[f.index_in("deg")] = np.array([[2.0]])
        args[f.index_in("b")] = np.array([[1.0]])
        args[f.index_in("dt")] = np.array([[0.005]])
        for name, r, g in zip(f.name_out(), f.call(args), c.evaluate(*args)):
            assert _rel_err(g, np.array(r)) <= 1e-12, name


def test_backends_listed():
    assert BACKENDS == ("c", "casadi", "numpy")


@pytest.fixture(scope="module")
def runs(cache):
    """2.5 s of paper-dy2 (a block boundary not at the end) on each backend."""
    sc = load_scenario("paper-dy2").with_overrides(t_final=2.515)
    return {b: simulate(sc, backend=b, progress=False) for b in ("c", "casadi")}


def test_short_run_c_equals_casadi(runs):
    a, b = runs["c"], runs["casadi"]
    assert a.divergence is None and b.divergence is None
    assert a.meta["backend"] == "c" and b.meta["backend"] == "casadi"
    assert a.log.keys() == b.log.keys()
    for key in a.log:
        assert a.log[key].shape == b.log[key].shape and a.log[key].dtype == b.log[key].dtype
        assert _rel_err(a.log[key], b.log[key]) <= 1e-9, key
    assert a.log["t"][-1] == pytest.approx(2.515)


def test_run_across_a_switch_c_equals_casadi(cache):
    """A switch at 5 s inside what would be a block: the driver splits there."""
    sc = load_scenario("paper").with_overrides(t_final=5.6)
    a = simulate(sc, backend="c", progress=False)
    b = simulate(sc, backend="casadi", progress=False)
    np.testing.assert_array_equal(a.log["sigma"], b.log["sigma"])
    assert set(a.log["sigma"]) == {0, 1}
    for key in a.log:
        assert _rel_err(a.log[key], b.log[key]) <= 1e-9, key


def test_numpy_backend_runs_like_c(cache):
    sc = load_scenario("paper-dy2").with_overrides(t_final=0.5)
    a = simulate(sc, backend="c", progress=False)
    b = simulate(sc, backend="numpy", progress=False)
    for key in a.log:
        assert _rel_err(b.log[key], a.log[key]) <= 1e-9, key


def test_divergence_is_located_like_step_by_step(cache):
    """A non-finite block is replayed step by step: same divergence as the interpreter."""
    sc = load_scenario("paper-dy2").with_overrides(t_final=1.0)
    results = {}
    for name in ("c", "casadi"):
        # NaN in the initial pitch ESO state of follower 3: every backend must stop at once
        orig = swarm.initial_function

        def poisoned(n, method, veh, orig=orig):
            f = orig(n, method, veh)
            import casadi as ca
            P = ca.MX.sym("pose", 5, n)
            X0 = f(P)
            mask = np.zeros((swarm.NXF, n))
            mask[12, 2] = np.nan
            return ca.Function("poisoned", [P], [X0 + ca.DM(mask)])

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(swarm, "initial_function", poisoned)
            results[name] = simulate(sc, backend=name, progress=False)
    da, db = results["c"].divergence, results["casadi"].divergence
    assert da is not None and da == db
    assert results["c"].log["t"].shape == results["casadi"].log["t"].shape


def test_threads_give_the_serial_result_bit_for_bit(cache):
    """Two and three threads (and the adaptive choice): every follower's arithmetic is
    its own, whichever thread's range holds its tile or takes it from another's."""
    lib = build.build(swarm_kernel.swarm_kernel(METHODS["M1"])).library
    sc = load_scenario("paper")
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    n = 2100     # 33 tiles: threaded with 2 (16 tiles a thread); with 3 adaptive, serial
    A, b = _chain(n, 7)
    rng = np.random.default_rng(8)
    X = rng.standard_normal((swarm.NXF, n))
    X[3] *= 0.4
    D_off = rng.standard_normal((3, n))
    ds = 0.2 * rng.standard_normal((4, 5, n))
    res = []
    for threads, adaptive in ((1, False), (2, False), (2, True), (3, False), (3, True)):
        k = swarm_binding.SwarmKernel(lib, n, leader_parameters(sc), D_off,
                                      model_parameters(sc), threads, adaptive)
        k.use(swarm_binding.Graph.of(A, b))
        res.append(k.run(X, 0.005 * np.arange(4), ds, np.arange(4), 2, 2, 0.005))
        if adaptive:   # serial below AUVSWARM_MIN_TILES = 16 tiles a thread (3 threads)
            assert sum(k.thread_steps()) == 4 and (k.thread_steps()[1] == 0) == (threads == 3)
    for other in res[1:]:
        for a, c in zip(res[0], other):
            np.testing.assert_array_equal(a, c)


def test_the_progress_bar_appears_only_after_its_delay(capsys):
    from auvswarm.sim.loop import prescribed

    quick = prescribed._LateBar(100, "quick", delay=3600.0)
    quick.update(40)
    quick.close()
    assert quick.bar is None and capsys.readouterr().err == ""
    slow = prescribed._LateBar(100, "slow", delay=0.0)
    slow.update(40)
    slow.update(10)
    assert slow.bar is not None and slow.bar.n == 50 and slow.done == 50
    slow.close()
    assert "slow" in capsys.readouterr().err


def test_log_buffers_are_written_again_and_the_recorder_keeps_its_copy(swarm_c):
    """The kernel's log buffers serve the next call of the same L (no fresh pages a
    block); the recorder copies a block, so the next block leaves the log be."""
    from auvswarm.sim.loop.recorder import Recorder, log_rows
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    sc = load_scenario("paper")
    n = 6
    args = (leader_parameters(sc), sc.offsets.T, model_parameters(sc))
    k = swarm_binding.SwarmKernel(swarm_c, n, *args)
    top = sc.schedule.topologies[0]
    k.use(swarm_binding.Graph.of(top.A, top.b))
    X0 = np.array(swarm.initial_function(n)(np.asarray(sc.initial, dtype=float).T))
    ds, row = np.zeros((1, 5, n)), np.zeros(4, np.int64)
    first = k.run(X0, 0.005 * np.arange(4), ds, row, 2, 2, 0.005)
    kept = [b.copy() for b in first[1:]]
    second = k.run(first[0], 0.005 * np.arange(4, 8), ds, row, 2, 2, 0.005)
    assert all(a is b for a, b in zip(first[1:], second[1:]))
    assert not np.array_equal(second[1], kept[0])
    const = backends.Constants(*args, sc.schedule.topologies)
    be = backends.CBackend(n, 2, const, METHODS["M1"], k)
    topo = be.topology(top)
    rec = Recorder(log_rows(METHODS["M1"], swarm.PLANT), instants=2)
    X1, X_log, outs = be.block(X0, 0.005 * np.arange(4), ds, row, topo, 0.005)
    outs = {key: (v.T if key in swarm.LEADER_OUTPUTS else v.transpose(1, 2, 0))
            for key, v in outs.items()}      # as the prescribed loop hands them on
    rec.add_block(np.array([0.0, 0.01]), np.zeros(2, int), X_log.transpose(1, 2, 0), outs)
    held = {key: v.copy() for key, v in rec.log().items()}
    be.block(X1, 0.005 * np.arange(4, 8), ds, row, topo, 0.005)
    for key, v in rec.log().items():
        np.testing.assert_array_equal(v, held[key])
