"""The communication model (sim/network.py): links, delays, modes, Assumption 2."""
import numpy as np
import pytest

from auvswarm.sim.network import CommsModel, Mode, Network, assumption2, modes_at
from auvswarm.sim.runner import simulate
from auvswarm.sim.scenario import ScenarioError, load_scenario


def _net(n=3, rng=10.0, drop=0.0, period=1.0, delay=0.3, modes=None):
    model = CommsModel(range=rng, leader_range=rng, drop=drop, period=period, delay=delay,
                       seed=0)
    return Network(model, modes or (Mode(0.0, "global", "distributed"),), n)


def _send(net, t, P, p0=np.zeros(3), v=None):
    n = P.shape[1]
    eta = np.arange(6 * n, dtype=float).reshape(6, n)
    eta[3:6] = [[0.0], [0.0], [0.5]]          # χ̂ = υ̂ = 0, Û0 = 0.5: ṗ^e_0 = [0.5, 0, 0]
    v = np.zeros((3, n)) if v is None else v
    return net.broadcast(t, eta, np.ones((6, n)), P, v, p0, np.array([0.0, 0.0, 0.5]))


def test_links_exist_exactly_within_range():
    net = _net(rng=10.0)
    P = np.array([[0.0, 9.999, 20.0], [0, 0, 0], [0, 0, 0]])
    msg = _send(net, 0.0, P, p0=np.array([0.0, 0.0, 0.0]))
    assert msg.A[0, 1] == msg.A[1, 0] == 1
    assert msg.A[1, 2] == 0 and msg.A[0, 2] == 0     # 10.001 and 20 m: out of range
    assert list(msg.b) == [1, 1, 0]


def test_links_reform_when_vehicles_come_back_in_range():
    net = _net(rng=5.0)
    far = np.array([[0.0, 8.0, 16.0], [0, 0, 0], [0, 0, 0]])
    near = np.array([[0.0, 4.0, 8.0], [0, 0, 0], [0, 0, 0]])
    assert _send(net, 0.0, far).A.sum() == 0
    assert _send(net, 1.0, near).A.sum() == 4        # two undirected links


def test_messages_arrive_exactly_after_the_delay():
    net = _net(delay=0.3)
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    _send(net, 0.0, P)
    assert net.delivered(0.299) is None
    assert net.delivered(0.3).t == 0.0
    _send(net, 1.0, P)
    assert net.delivered(1.299).t == 0.0
    assert net.delivered(1.3).t == 1.0


def test_received_estimates_are_extrapolated_with_the_senders_velocity():
    net = _net(delay=0.3)
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    v = np.full((3, 3), 0.2)
    msg = _send(net, 0.0, P, v=v)
    inp = net.inputs(0.5, P, np.zeros(3))
    # follower 2 (index 1) hears 1 and 3; p̂_ej moves at R_j ν̂_j − ṗ^e_0 = v − [0.5, 0, 0]
    rate = np.array([0.2 - 0.5, 0.2, 0.2, 0, 0, 0])
    expected = (msg.eta[:, 0] + 0.5 * rate) + (msg.eta[:, 2] + 0.5 * rate)
    assert np.allclose(inp["nbr_eta"][:, 1], expected)
    assert np.allclose(inp["nbr_eta_dot"][:, 1], 2.0)       # the transmitted rates, summed
    # Σ_j (p_i − p_j(t)) with p_j extrapolated by 0.5 v
    assert np.allclose(inp["nbr_rel"][:, 1], 2 * P[:, 1] - (P[:, 0] + P[:, 2]) - 2 * 0.5 * 0.2)
    assert inp["deg"][0, 1] == 2


def test_drop_probability_is_respected():
    net = _net(n=40, rng=1e6, drop=0.3)
    P = np.random.default_rng(0).normal(size=(3, 40))
    kept = np.mean([_send(net, float(k), P).A[np.triu_indices(40, 1)].mean()
                    for k in range(20)])
    assert kept == pytest.approx(0.7, abs=0.02)


def test_decentralization_schedule_switches_at_the_right_times():
    modes = (Mode(0.0, "global", "distributed"), Mode(30.0, "relative", "star"),
             Mode(60.0, "global", "distributed", followers=(1,)))
    rel, star = modes_at(modes, 29.999, 3)
    assert not rel.any() and not star.any()
    rel, star = modes_at(modes, 30.0, 3)
    assert rel.all() and star.all()
    rel, star = modes_at(modes, 61.0, 3)
    assert list(rel) == [True, False, True] and list(star) == [True, False, True]


def test_star_mode_links_every_follower_to_the_leader_out_of_range():
    net = _net(rng=1.0, modes=(Mode(0.0, "global", "star"),))
    msg = _send(net, 0.0, np.array([[0.0, 50.0, 100.0], [0, 0, 0], [0, 0, 0]]))
    assert msg.b.tolist() == [1, 1, 1] and msg.A.sum() == 0


def test_assumption2_monitor():
    A = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=float)
    assert assumption2(A, np.array([1.0, 0, 0]))
    assert not assumption2(A, np.zeros(3))
    A[1, 2] = A[2, 1] = 0
    assert not assumption2(A, np.ones(3))


def test_comms_timing_must_fit_the_step(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("base: range-comms\nname: bad\ncomms: {period: 0.0031}\n")
    with pytest.raises(ScenarioError, match="comms.period"):
        load_scenario(str(p))


def test_range_comms_runs_and_reports_assumption2():
    sc = load_scenario("range-comms").with_overrides(t_final=6.0)
    r = simulate(sc, progress=False)
    rep = r.meta["comms"]
    assert rep["periods"] == 7
    assert 0.0 <= rep["assumption2_broken_s"] <= 7.0
    assert r.log["comms_A"].shape == (7, 6, 6)
    from auvswarm.sim.metrics import summarize
    assert summarize(r, sc)["comms"] == rep
    assert np.isfinite(r.log["e_p"]).all()


def test_isolated_follower_dead_reckons_with_the_prediction():
    """comms.predict: with no link, dη̂/dt = [R ν̂ − ṗ^e_0(ŝ); 0] (observer.prediction)."""
    import casadi as ca

    from auvswarm.model import protocol, swarm, vehicle
    from auvswarm.sim.runner import leader_parameters, model_parameters
    sc = load_scenario("range-comms")
    n = 1
    X = np.array(swarm.initial_function(n)(np.array([[0.0], [0.0], [0.0], [0.0], [0.0]])))
    c0 = vehicle.NX
    X[c0 + protocol.offset("eso_p") + 3] = 1.0          # û = 1 m/s, heading x
    X[c0 + protocol.offset("eta_hat") + 5] = 0.5        # Û0 = 0.5 m/s along x (χ̂ = υ̂ = 0)
    z = np.zeros
    args = (X, 0.0, leader_parameters(sc), z((6, n)), z((6, n)), z((3, n)), z((1, n)),
            z((1, n)), z((3, n)), z((3, n)), z((5, n)), z((3, n)), model_parameters(sc))
    dt = 1e-3
    for predict, rate in ((True, 0.5), (False, 0.0)):
        F = swarm.local_functions(n, predict=predict)
        X1 = np.array(F["step"](*args, dt))
        e = c0 + protocol.offset("eta_hat")
        assert (X1[e, 0] - X[e, 0]) / dt == pytest.approx(rate, abs=2e-3)   # ν̂ moves in the step
        out = dict(zip(F["outputs"].name_out(), F["outputs"](*args)))
        assert np.allclose(np.array(ca.DM(out["eta_hat_dot"])), 0.0)
