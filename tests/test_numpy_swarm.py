"""The plain NumPy swarm against the CasADi model: an independent oracle."""
import numpy as np
import pytest

from auvswarm.model import params, protocol, swarm
from auvswarm.sim.loop import numpy_swarm as ns
from auvswarm.sim.loop.runner import leader_parameters, model_parameters
from auvswarm.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario("paper-dy2")
    return sc, model_parameters(sc), leader_parameters(sc)


def _random_args(sc, rng, k):
    n = sc.n_followers
    X = rng.standard_normal((swarm.NXF, n))
    X[3] *= 0.4                                  # pitch well inside ±π/2
    topo = sc.schedule.topologies[k % len(sc.schedule.topologies)]
    return (X, rng.uniform(0, 100), topo.A, topo.b.reshape(1, -1),
            np.linalg.inv(topo.H), 0.2 * rng.standard_normal((5, n)), sc.offsets.T)


def _with_current(prm: np.ndarray) -> np.ndarray:
    """The parameters with a non-zero, time-varying ocean current."""
    out, k = prm.copy(), 0
    for name, size in params.LAYOUT:
        if name == "vc0":
            out[k:k + size] = [0.3, -0.2, 0.05]
        elif name == "vc_amp":
            out[k:k + size] = [0.1, 0.05, 0.02]
        elif name == "vc_omega":
            out[k] = 0.2
        k += size
    return out


@pytest.mark.parametrize("method,current", [(protocol.M1, False), (protocol.M2, False),
                                            (protocol.M1, True)])
def test_rhs_and_outputs_match_casadi(setup, method, current):
    sc, prm, lp = setup
    if current:
        prm = _with_current(prm)
    F = swarm.swarm_functions(sc.n_followers, method)
    layers = method.layers
    P = ns.unpack(prm)
    rng = np.random.default_rng(7)
    for k in range(10):
        X, t, A, b, Hinv, d, D_off = _random_args(sc, rng, k)
        ref = np.array(F["rhs"](X, t, lp, A, b, Hinv, d, D_off, prm))
        got = ns.rhs(X, t, lp, A, b, Hinv, d, D_off, P, layers)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
        outs = F["outputs"](X, t, lp, A, b, Hinv, d, D_off, prm)
        mine = ns.outputs(X, t, lp, A, b, Hinv, d, D_off, P, layers)
        for name, o in zip(F["outputs"].name_out(), outs):
            o = np.array(o)
            np.testing.assert_allclose(mine[name], o, rtol=1e-10,
                                       atol=1e-10 * max(np.abs(o).max(), 1), err_msg=name)


def test_step_matches_casadi(setup):
    sc, prm, lp = setup
    F = swarm.swarm_functions(sc.n_followers)
    rng = np.random.default_rng(3)
    X, t, A, b, Hinv, d, D_off = _random_args(sc, rng, 0)
    ref = np.array(F["step"](X, t, lp, A, b, Hinv, d, D_off, prm, 0.005))
    got = ns.step(X, t, lp, A, b, Hinv, d, D_off, ns.unpack(prm), 0.005)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)
