"""The communication model (sim/comms/network.py): links, delays, rounds, modes, Assumption 2."""
import casadi as ca
import numpy as np
import pytest

from auvswarm.model import onboard
from auvswarm.sim.comms.links import Round, range_links
from auvswarm.sim.comms import edges
from auvswarm.sim.comms.edges import assumption2
from auvswarm.sim.comms.network import CommsModel, Mode, Network, modes_at
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario import load_scenario

T = 0.01
DEG, B = onboard.rx_offset("deg"), onboard.rx_offset("b")


def _net(n=3, rng=10.0, drop=0.0, period=1.0, delay=0.3, modes=None):
    model = CommsModel(range=rng, leader_range=rng, drop=drop, period=period, delay=delay,
                       seed=0)
    return Network(model, modes or (Mode(0.0, "global", "distributed"),), n, T)


def _msg(n, v=None, P=None, t=0.0):
    """Messages sent at t from positions P (``onboard.MSG_LAYOUT``, lines in time):
    η̂_j = column j of 0..6n with χ̂ = υ̂ = 0, Û0 = 0.5 (ṗ^e_0 = [0.5, 0, 0]) and a
    course held (ŝ' = 0), rate 1, velocity over ground v."""
    eta = np.arange(6 * n, dtype=float).reshape(6, n)
    eta[3:6] = [[0.0], [0.0], [0.5]]
    v = np.zeros((3, n)) if v is None else v
    P = np.zeros((3, n)) if P is None else P
    v_e = v - np.array([[0.5], [0.0], [0.0]])
    drift = np.vstack([v_e, np.zeros((3, n))])
    # w = 1 (no age weighting), information age 0 at t = 0 (model/recovery.py)
    return np.vstack([eta - t * drift, drift, np.ones((6, n)), P - t * v, v, np.ones((1, n)),
                      np.zeros((1, n))])


def _lead(p0=np.zeros(3), t=0.0):
    v0 = np.array([0.5, 0.0, 0.0])
    return np.concatenate([p0 - t * v0, v0, [0.0, 0.0, 0.5], np.zeros(3)])


def _round(net, k, P, p0=np.zeros(3), v=None, rx=None):
    """Send at tick k and deliver at every tick up to the delivery; the buffer."""
    rx = np.zeros((onboard.NRX, P.shape[1])) if rx is None else rx
    t = k * T
    net.send(k, _msg(P.shape[1], v, P, t), P, _lead(p0, t), p0)
    for j in range(k, k + int(round(net.model.delay / T)) + 1):
        net.deliver(j, rx, P, p0)
    return rx


def _links(P, rng=10.0, drop=0.0, seed=0):
    model = CommsModel(range=rng, leader_range=rng, drop=drop, period=1.0, delay=0.0, seed=0)
    n = P.shape[1]
    return range_links(model, Round(0.0, P, np.zeros(3), np.arange(n), True,
                                    np.random.default_rng(seed), None))


def test_links_exist_exactly_within_range():
    L = _links(np.array([[0.0, 9.999, 20.0], [0, 0, 0], [0, 0, 0]]))
    assert sorted(zip(L.src.tolist(), L.dst.tolist())) == [(0, 1), (1, 0)]   # 10.001, 20 m: out
    assert L.leader.tolist() == [0, 1]


def test_links_reform_when_vehicles_come_back_in_range():
    net = _net(rng=5.0)
    far = np.array([[0.0, 8.0, 16.0], [0, 0, 0], [0, 0, 0]])
    near = np.array([[0.0, 4.0, 8.0], [0, 0, 0], [0, 0, 0]])
    assert _round(net, 0, far)[DEG].sum() == 0
    assert _round(net, 100, near)[DEG].sum() == 4        # two undirected links


def test_messages_arrive_exactly_after_the_delay():
    net = _net(delay=0.3)
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    rx = np.zeros((onboard.NRX, 3))
    net.send(0, _msg(3, P=P), P, _lead(), np.zeros(3))
    for k in range(30):
        net.deliver(k, rx, P, np.zeros(3))
    assert rx[DEG].sum() == 0 and net.next_event(1) == 30
    net.deliver(30, rx, P, np.zeros(3))
    assert rx[DEG].tolist() == [2, 2, 2]


def test_received_estimates_are_extrapolated_with_the_senders_velocity():
    net = _net(delay=0.3)
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    v = np.full((3, 3), 0.2)
    rx = _round(net, 0, P, v=v)
    t, p = ca.SX.sym("t"), ca.SX.sym("p", 3)
    r = ca.SX.sym("rx", onboard.NRX)
    got = onboard.received(r, t, p)
    f = ca.Function("f", [r, t, p], [got["nbr_eta"], got["nbr_rate"], got["nbr_rel"]])
    nbr_eta, nbr_rate, nbr_rel = (np.array(o).ravel() for o in f(rx[:, 1], 0.5, P[:, 1]))
    # follower 2 (index 1) hears 1 and 3; p̂_ej moves at R_j ν̂_j − ṗ^e_0 = v − [0.5, 0, 0]
    rate = np.array([0.2 - 0.5, 0.2, 0.2, 0, 0, 0])
    eta = _msg(3)[0:6]          # sent at t = 0: the lines' values are the values
    assert np.allclose(nbr_eta, (eta[:, 0] + 0.5 * rate) + (eta[:, 2] + 0.5 * rate))
    assert np.allclose(nbr_rate, 2.0)                    # the transmitted rates, summed
    assert np.allclose(nbr_rel, 2 * P[:, 1] - (P[:, 0] + P[:, 2]) - 2 * 0.5 * 0.2)


def test_received_course_estimates_move_at_the_senders_course_rate():
    """The course rows of η̂_j are lines with j's estimate ŝ'_j of ṡ0, the leader's s0
    a line with ṡ0; the follower's own ŝ'_i = (b_i ṡ0 + Σ a_ij ŝ'_j) / α_i."""
    net = _net(delay=0.3)
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    msg, lead = _msg(3), _lead()
    r = onboard.msg_offset("eta_rate") + 3
    msg[r:r + 3] = [[0.1], [0.2], [0.3]]                  # ŝ'_j, sent at t = 0
    lead[9:12] = [0.01, 0.02, 0.03]                       # ṡ0
    rx = np.zeros((onboard.NRX, 3))
    net.send(0, msg, P, lead, np.zeros(3))
    for j in range(31):
        net.deliver(j, rx, P, np.zeros(3))
    t, p, sym = ca.SX.sym("t"), ca.SX.sym("p", 3), ca.SX.sym("rx", onboard.NRX)
    got = onboard.received(sym, t, p)
    f = ca.Function("f", [sym, t, p], [got["nbr_eta"], got["s0"], got["course_rate"]])
    nbr_eta, s0, course = (np.array(o).ravel() for o in f(rx[:, 1], 0.5, P[:, 1]))
    drift = np.array([0.1, 0.2, 0.3])
    assert np.allclose(nbr_eta[3:6], msg[3:6, 0] + msg[3:6, 2] + 2 * 0.5 * drift)
    assert np.allclose(s0, [0.005, 0.01, 0.5 + 0.015])
    assert np.allclose(course, (lead[9:12] + 2 * drift) / 3)


def test_a_follower_that_hears_nothing_of_a_round_is_cleared_when_it_closes():
    net = _net(rng=5.0, delay=0.3)
    near = np.array([[0.0, 4.0, 8.0], [0, 0, 0], [0, 0, 0]])
    far = np.array([[0.0, 40.0, 80.0], [0, 0, 0], [0, 0, 0]])
    rx = _round(net, 0, near)
    assert rx[DEG].tolist() == [1, 2, 1]
    rx = _round(net, 100, far, rx=rx)
    assert rx[DEG].sum() == 0 and rx[B].tolist() == [1, 0, 0]


def test_drop_probability_is_respected():
    P = np.random.default_rng(0).normal(size=(3, 40))
    kept = np.mean([len(_links(P, rng=1e6, drop=0.3, seed=k).src) / (40 * 39)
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
    rx = _round(net, 0, np.array([[0.0, 50.0, 100.0], [0, 0, 0], [0, 0, 0]]))
    assert rx[B].tolist() == [1, 1, 1] and rx[DEG].sum() == 0


def test_relative_positions_are_measured_when_the_message_arrives():
    net = _net(modes=(Mode(0.0, "relative", "distributed"),))
    P = np.array([[0.0, 1.0, 2.0], [0, 0, 0], [0, 0, 0]])
    rx = _round(net, 0, P, p0=np.array([-1.0, 0.0, 0.0]))
    m = onboard.rx_offset("rel_m")
    assert rx[onboard.rx_offset("relative")].tolist() == [1, 1, 1]
    assert rx[m, :].tolist() == [-3.0, 0.0, 3.0]           # Σ_j (p_i − p_j), along x
    assert rx[onboard.rx_offset("rel0_m"), :].tolist() == [1.0, 2.0, 3.0]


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


@pytest.mark.parametrize("text, field", [
    ("control: {rate: 150}\n", "control.rate"),             # 1/150 s is not a multiple of dt
    ("control: {rate: 50}\ncomms: {delay: 0.01}\n", "comms.delay"),
    ("control: {rate: -1}\n", "control.rate")])
def test_control_rate_must_fit_the_step_and_the_messages(tmp_path, text, field):
    p = tmp_path / "bad.yaml"
    p.write_text("base: range-comms\nname: bad\n" + text)
    with pytest.raises(ScenarioError, match=field):
        load_scenario(str(p))


def test_range_comms_runs_and_reports_assumption2():
    sc = load_scenario("range-comms").with_overrides(t_final=6.0)
    r = simulate(sc, progress=False)
    rep = r.meta["comms"]
    assert rep["periods"] == 7
    assert 0.0 <= rep["assumption2_broken_s"] <= 7.0
    log = r.log
    assert log["comms_t"].tolist() == [float(k) for k in range(7)]
    assert log["comms_src"].shape == log["comms_dst"].shape == log["comms_round"].shape
    assert rep["mean_degree"] == pytest.approx(len(log["comms_src"]) / 6 / 7)
    from auvswarm.sim.loop.metrics import summarize
    assert summarize(r, sc)["comms"] == rep
    assert np.isfinite(r.log["e_p"]).all()


# --- the interface a shared acoustic channel needs: slots and per-link delays ---------

def _tdma_slots(params, n):
    return np.arange(n) * params.period / n          # follower i sends in slot i


def _tdma_links(params, rnd):
    """Every follower hears every sender; delay = 0.05 s of bits + distance / 1500 m/s."""
    from auvswarm.sim.comms.links import Links
    src = np.repeat(rnd.senders, rnd.P.shape[1])
    dst = np.tile(np.arange(rnd.P.shape[1]), len(rnd.senders))
    keep = src != dst
    src, dst = src[keep], dst[keep]
    delay = 0.05 + np.linalg.norm(rnd.P[:, src] - rnd.P[:, dst], axis=0) / 1500.0
    leader = np.arange(rnd.P.shape[1]) if rnd.leader else np.zeros(0, dtype=int)
    return Links(src, dst, delay, leader, np.full(len(leader), 0.05))


def test_a_slotted_channel_with_propagation_delays_plugs_in():
    from auvswarm.sim.comms.links import LinkModel
    toy = LinkModel("tdma", "slots, bits and sound speed (test only)", _tdma_links,
                    _tdma_slots)
    model = CommsModel(range=1.0, leader_range=1.0, drop=0.0, period=0.3, delay=0.1, seed=0)
    net = Network(model, (Mode(0.0, "global", "distributed"),), 3, T, links=toy)
    P = np.array([[0.0, 150.0, 300.0], [0, 0, 0], [0, 0, 0]])   # 0.1 s of sound per 150 m
    rx = np.zeros((onboard.NRX, 3))
    sends, degrees = [], []
    for k in range(30):
        if net.sends_at(k) is not None:
            sends.append((k, net.sends_at(k)[0].tolist()))
            net.send(k, _msg(3, P=P, t=k * T), P, _lead(t=k * T), np.zeros(3))
        net.deliver(k, rx, P, np.zeros(3))
        degrees.append(rx[DEG].tolist())
    assert sends == [(0, [0]), (10, [1]), (20, [2])]           # one sender per slot
    # F1's message reaches F2 after 0.05 + 0.1 s, F3 after 0.05 + 0.2 s; at 0.25 s F3
    # has F1's and F2's (sent at 0.1 s, 150 m), F1 has F2's
    assert degrees[14] == [0, 0, 0] and degrees[15] == [0, 1, 0] and degrees[25] == [1, 1, 2]


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 40), r=st.floats(0.1, 50.0), seed=st.integers(0, 2**31),
       scale=st.floats(1.0, 100.0))
def test_range_links_are_exactly_the_pairs_in_range(n, r, seed, scale):
    """cKDTree's pairs equal the all-pairs distance test; links symmetric, no self-link."""
    P = np.random.default_rng(seed).uniform(-scale, scale, size=(3, n))
    L = _links(P, rng=r)
    got = set(zip(L.src.tolist(), L.dst.tolist()))
    dist = np.linalg.norm(P[:, :, None] - P[:, None, :], axis=0)
    want = {(i, j) for i in range(n) for j in range(n) if i != j and dist[i, j] <= r}
    assert got == want
    assert np.all(L.delay == 0.0) and len(L.leader_delay) == len(L.leader)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 8), rounds=st.integers(0, 30), seed=st.integers(0, 2**31))
def test_assumption2_per_round_is_each_rounds_own_graph(n, rounds, seed):
    """``edges.assumption2_rounds`` equals Assumption 2 tested on each round's links
    alone (``edges.of_round``, a dense A), graphs met again among them."""
    rng = np.random.default_rng(seed)
    pool = [(rng.random((n, n)) < 0.4, rng.random(n) < 0.3) for _ in range(3)]
    parts = {k: [] for k in ("comms_round", "comms_src", "comms_dst", "comms_leader_round",
                             "comms_leader")}
    for r in range(rounds):
        A, b = pool[rng.integers(3)]
        dst, src = np.nonzero(A & ~np.eye(n, dtype=bool))
        lead = rng.permutation(np.flatnonzero(b))     # the leader links in any order
        for key, v in zip(parts, (np.full(len(src), r), src, dst, np.full(len(lead), r),
                                  lead)):
            parts[key].append(v)
    log = {k: np.concatenate(v).astype(np.int32) if v else np.zeros(0, np.int32)
           for k, v in parts.items()}
    log["comms_t"] = np.arange(rounds, dtype=float)
    want = []
    for r in range(rounds):
        e = edges.of_round(log, r)
        A = np.zeros((n, n))
        A[e.src, e.dst] = 1.0
        want.append(assumption2(A, np.bincount(e.leader, minlength=n)))
    assert edges.assumption2_rounds(log, n).tolist() == want


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), seed=st.integers(0, 2**31))
def test_schedule_links_are_the_graphs_nonzeros(n, seed):
    """The schedule model's links from a CSR A (explicit zeros among its entries) are
    scipy's ``nonzero`` of it: the same pairs, order and index type."""
    import scipy.sparse as sps

    from auvswarm.sim.comms.links import schedule_links

    rng = np.random.default_rng(seed)
    A = sps.csr_matrix(rng.integers(0, 2, (n, n)) * (rng.random((n, n)) < 0.5))
    A.data[rng.random(A.nnz) < 0.2] = 0.0          # stored, but zero
    b = (rng.random(n) < 0.5).astype(float)
    model = CommsModel(1.0, 1.0, 0.0, 0.01, 0.0, 0, model="schedule")
    L = schedule_links(model, Round(0.0, np.zeros((3, n)), np.zeros(3), np.arange(n), True,
                                    rng, lambda t: (A, b)))
    src, dst = A.nonzero()
    assert np.array_equal(L.src, src) and np.array_equal(L.dst, dst)
    assert L.src.dtype == src.dtype and L.dst.dtype == dst.dtype
    assert L.leader.tolist() == np.flatnonzero(b).tolist()


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 40), links=st.integers(0, 300), seed=st.integers(0, 2**31))
def test_link_sums_are_those_of_adding_link_by_link(n, links, seed):
    """``sums.link_sums``: each receiver's sums bit for bit those of ``np.add.at`` in
    edge order (the same link met twice, values of mixed magnitudes, signed zeros),
    both ways it forms them (few links and many)."""
    from auvswarm.sim.comms import sums

    rng = np.random.default_rng(seed)
    src, dst = rng.integers(0, n, links), rng.integers(0, n, links)
    values = rng.standard_normal((5, n)) * 10.0 ** rng.integers(-8, 8, (5, n))
    values[rng.random((5, n)) < 0.1] = -0.0
    want = np.zeros((n, 5))
    np.add.at(want, dst, values[:, src].T)
    for way in (sums.link_sums, sums.added, sums.product):
        got = way(values, src, dst)
        assert np.array_equal(got, want.T) and not np.signbit(got[got == 0]).any()
