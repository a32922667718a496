"""The swarm as deployed (model/onboard.py, model/deployed_swarm.py, sim/loop/deployed.py)."""
import numpy as np
import pytest

from auvswarm.sim.loop.metrics import summarize
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario

STEADY = ("EP_steady_max", "EP_steady_rms", "EV_steady_max", "EV_steady_rms",
          "ED_steady_max", "ED_steady_rms")


@pytest.fixture(scope="module")
def range_comms_20s():
    # eta_hat(0) = 0 (range-comms starts from the plan): the observer has something to close
    sc = load_scenario("range-comms").with_overrides(t_final=20.0).with_settings(
        {"startup.estimates": "zero"})
    return sc, {be: simulate(sc, backend=be, progress=False) for be in ("c", "casadi")}


def test_generated_and_interpreted_deployed_swarms_agree_message_for_message(range_comms_20s):
    _, runs = range_comms_20s
    c, ca_ = runs["c"].log, runs["casadi"].log
    assert runs["c"].meta["backend"] == "c" and runs["casadi"].meta["backend"] == "casadi"
    for key in ("comms_t", "comms_round", "comms_src", "comms_dst", "comms_leader_round",
                "comms_leader"):
        assert np.array_equal(c[key], ca_[key]), key       # same sends, same deliveries
    assert len(c["comms_t"]) == 21 and len(c["comms_src"]) > 0
    for key in ("p", "nu", "eta_hat", "nu_hat", "D_hat", "tau", "e_p", "deg", "b_link"):
        scale = max(np.abs(ca_[key]).max(), 1e-300)
        assert np.abs(c[key] - ca_[key]).max() / scale <= 1e-9, key


def test_deployed_run_converges_under_range_comms(range_comms_20s):
    sc, runs = range_comms_20s
    log = runs["c"].log
    assert np.isfinite(log["p"]).all()
    # the observer closes on the leader: E_eta from about 10 m to below 1 m in 20 s
    e = np.linalg.norm(log["eta_hat"] - log["eta"], axis=2)
    assert e[0].min() > 5.0 and e[-1].max() < 1.0


@pytest.fixture(scope="module")
def prescribed_dy2():
    sc = load_scenario("paper-dy2")
    return summarize(simulate(sc, progress=False), sc)


def _deployed_dy2(rate: float) -> dict:
    sc = load_scenario("paper-dy2-deployed").with_settings(
        {"control.rate": rate, "comms.period": 1.0 / rate})
    return summarize(simulate(sc, progress=False), sc)


def test_ideal_network_reproduces_the_prescribed_run(prescribed_dy2):
    """paper-dy2-deployed (every tick, no delay, no loss, σ(t)) with ticks at the
    prescribed run's step (200 Hz) vs paper-dy2: within 10 % on every steady metric,
    follower by follower."""
    ref, dep = prescribed_dy2, _deployed_dy2(200.0)
    for key in (*STEADY, "Eeta_steady_max"):
        a, b = np.array(ref[key]), np.array(dep[key])
        assert np.all(np.abs(b - a) <= 0.10 * np.abs(a)), key


def test_ideal_network_at_100_hz(prescribed_dy2):
    """The scenario as it is (100 Hz): E_P, E_V, E_D within 10 %; E_η within 2x, not
    10 %: (K_η + β_η/ε) T = 2 puts the onboard Euler step of Eq. (12) at its stability
    limit inside the sign's boundary layer, and η̂ alternates tick by tick at the ε
    scale (docs/results.md). Before the course rates (model/onboard.py ``course_rate``) E_η
    was 24x the prescribed run's."""
    ref, dep = prescribed_dy2, _deployed_dy2(100.0)
    for key in STEADY:
        a, b = np.array(ref[key]), np.array(dep[key])
        assert np.all(np.abs(b - a) <= 0.10 * np.abs(a)), key
    a, b = np.array(ref["Eeta_steady_max"]), np.array(dep["Eeta_steady_max"])
    assert np.all(b <= 2.0 * a)


def test_deployed_kernels_are_built_from_the_vehicle_description():
    """A vehicle of the test's own (actuator states) runs deployed on the generated C."""
    from test_registry import LAGGED
    sc = load_scenario("range-comms").with_overrides(t_final=3.0)
    runs = {be: simulate(sc, backend=be, vehicle=LAGGED, progress=False, keep_state=True)
            for be in ("c", "casadi")}
    c, ca_ = runs["c"].log["X"], runs["casadi"].log["X"]
    assert runs["c"].meta["backend"] == "c" and c.shape[2] == 13 + 33
    assert np.abs(c - ca_).max() <= 1e-9 * np.abs(ca_).max()
    lagged = c[:, :, 10:13]
    assert np.abs(lagged - runs["c"].log["tau_cmd"]).max() > 1.0   # the actuators lag


def test_a_diverging_deployed_run_stops_at_the_first_bad_tick():
    sc = load_scenario("range-comms").with_overrides(t_final=5.0).with_settings(
        {"gains.observer.K_eta": [1e5] * 6})      # K_eta T >> 2: the Euler step explodes
    r = simulate(sc, progress=False)
    d = r.divergence
    assert d is not None and d.quantity.startswith("eta_hat") and 0.3 < d.t < 5.0
    assert r.log["t"][-1] == pytest.approx(d.t - 0.01)   # logged up to the tick before
    assert np.isfinite(r.log["p"]).all() and np.isfinite(r.log["eta_hat"]).all()


def test_leader_messages_of_a_block_of_ticks_are_those_tick_by_tick():
    """The loop's leader messages, evaluated 1,000 ticks per call, equal one call per
    tick bit for bit, across the blocks' boundaries and after a jump ahead."""
    from auvswarm.model import onboard
    from auvswarm.sim.loop.deployed import _Ticks
    from auvswarm.sim.loop.runner import leader_parameters

    lp = np.asarray(leader_parameters(load_scenario("remus-6")), dtype=float).ravel()
    lead, T = onboard.leader_message(), 0.01
    ticks = _Ticks(lead, lp, T)
    for k in [*range(0, 1003, 7), 999, 1000, 5000, 5999, 6000, 15000]:
        msg, p0 = ticks.at(k)
        want = [np.array(v).ravel() for v in lead(k * T, lp)]
        assert np.array_equal(msg, want[0]) and np.array_equal(p0, want[1]), k


def test_the_plans_lines_of_a_block_of_ticks_are_those_tick_by_tick():
    """The network's plan lines [p0 − t v0; v0] (``recovery.extrapolate: plan``),
    evaluated 1,000 ticks per call, equal one call per send time bit for bit, across
    the blocks' boundaries, after a jump ahead and off the ticks; a line handed out is
    the caller's own."""
    from auvswarm.model import leader
    from auvswarm.sim.loop.deployed import _PlanLines, _Ticks
    from auvswarm.sim.loop.runner import leader_parameters

    lp = np.asarray(leader_parameters(load_scenario("remus-acoustic-6")), dtype=float).ravel()
    lead, T = leader.leader_function(), 0.01
    lines = _PlanLines(_Ticks(lead, lp, T))
    for t in [k * T for k in (*range(0, 1003, 7), 999, 1000, 5000, 5999, 15000)] + [0.123456]:
        p0, v0 = (np.asarray(v, dtype=float).ravel() for v in lead(t, lp)[:2])
        got = lines(t)
        assert np.array_equal(got, np.concatenate([p0 - t * v0, v0])), t
        got[:] = np.nan
        assert np.isfinite(lines(t)).all()
