"""The C backend against the CasADi one: kernels on random inputs, and a short run."""
import numpy as np
import pytest

from auvswarm.codegen import binding, build, generate
from auvswarm.model import kernels, swarm
from auvswarm.sim.runner import BACKENDS, simulate
from auvswarm.sim.scenario import load_scenario

pytestmark = pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One compiled cache for the module (the N = 6 kernel compiles in ~2 s)."""
    root = tmp_path_factory.mktemp("auvswarm-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("AUVSWARM_CACHE", str(root))
        yield root


@pytest.fixture(scope="module")
def kernel(cache):
    """The paper's sparse swarm kernel, compiled, and the model's dense functions."""
    sc = load_scenario("paper")
    k = generate.swarm_kernel(6, 2, patterns=generate.topology_patterns(
        sc.schedule.topologies))
    # random states do not stay finite for 1000 steps: the blocks up to L = 10 (the
    # larger ones chain the same interval function; the runs below cover them)
    pairs = [(f, kernels.block_function(6, 2, L)) for f, L in zip(k.functions, k.params["L"])
             if L <= 10]
    pairs += [(k.functions[-2], kernels.step_function(6)),
              (k.functions[-1], kernels.outputs_function(6))]
    return k, binding.load(build.build(k).library, k.functions), pairs


def _random_inputs(f, rng, topo_index=1):
    sc = load_scenario("paper")
    from auvswarm.sim.runner import leader_parameters, model_parameters
    vals = {"lp": leader_parameters(sc), "prm": model_parameters(sc),
            "D_off": sc.offsets.T, "dt": np.array(0.005)}
    topo = sc.schedule.topologies[topo_index]
    vals.update(A=topo.A, b=topo.b.reshape(1, -1), Hinv=np.linalg.inv(topo.H))
    out = {}
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name in vals:
            out[name] = np.asarray(vals[name], dtype=float).reshape(f.size_in(i))
        elif name == "t":
            out[name] = np.sort(rng.uniform(0, 100, f.size_in(i)), axis=1)
        else:
            v = rng.standard_normal(f.size_in(i))
            if name == "X":
                v[3] *= 0.4
            out[name] = 0.2 * v if name == "dist" else v
    out["LH"] = np.linalg.cholesky(topo.H)
    return out


def _rel_err(got, ref):
    return np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1e-300)


def test_sparse_c_kernels_equal_the_model_on_random_inputs(kernel):
    """The generated kernels (sparse coupling, C) against model/swarm.py (dense, CasADi)."""
    k, bound, pairs = kernel
    rng = np.random.default_rng(11)
    for f, ref_f in pairs:
        for topo_index in range(3):
            vals = _random_inputs(ref_f, rng, topo_index)
            ref = [np.array(o) for o in ref_f.call([vals[n] for n in ref_f.name_in()])]
            got = bound[f.name()].evaluate(*[vals[n] for n in f.name_in()])
            for name, r, g in zip(f.name_out(), ref, got):
                assert np.isfinite(r).all()
                assert _rel_err(g, r) <= 1e-12, (f.name(), name, _rel_err(g, r))


def test_dense_c_kernel_equals_its_casadi_function(cache):
    """Without graphs the kernel is the model's own dense step: equal to round-off."""
    f = kernels.step_function(6)   # the single step: the dense blocks are not needed
    c = binding.load(build.build(generate.Kernel("dense_step", (f,), {})).library, (f,))
    rng = np.random.default_rng(2)
    vals = _random_inputs(f, rng)
    args = [vals[n] for n in f.name_in()]
    ref = np.array(f.call(args)[0])
    assert _rel_err(c[f.name()].evaluate(*args)[0], ref) <= 1e-12


def test_onboard_kernel_equals_casadi(cache):
    k = generate.onboard_kernel()
    f = k.functions[0]
    c = binding.load(build.build(k).library, k.functions)[f.name()]
    rng = np.random.default_rng(5)
    sc = load_scenario("paper")
    from auvswarm.sim.runner import model_parameters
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


def test_openmp_sparse_step_equals_the_model(cache):
    """N = 32 (OpenMP loops over followers, a chain graph): the model's dense step."""
    n = 32
    A = np.zeros((n, n))
    for i in range(n - 1):
        A[i, i + 1] = A[i + 1, i] = 1.0
    b = np.zeros(n)
    b[::10] = 1.0
    H = np.diag(A.sum(axis=0) + b) - A
    patterns = (generate._sparsity(A != 0), generate._sparsity(np.linalg.cholesky(H) != 0))
    f = kernels.step_function(n, patterns=patterns, parallel=True)
    c = binding.load(build.build(generate.Kernel("omp_step", (f,), {}, ("-fopenmp",))).library,
                     (f,))[f.name()]
    ref_f = swarm.swarm_functions(n)["step"]
    sc = load_scenario("paper")
    from auvswarm.sim.runner import leader_parameters, model_parameters
    rng = np.random.default_rng(4)
    X = rng.standard_normal((swarm.NXF, n))
    X[3] *= 0.4
    d = 0.2 * rng.standard_normal((5, n))
    D_off = rng.standard_normal((3, n))
    common = (leader_parameters(sc), A, b.reshape(1, -1))
    ref = np.array(ref_f(X, 3.0, *common, np.linalg.inv(H), d, D_off, model_parameters(sc),
                         0.005))
    got = c.evaluate(X, 3.0, *common, np.linalg.cholesky(H), d, D_off, model_parameters(sc),
                     0.005)[0]
    assert _rel_err(got, ref) <= 1e-12
