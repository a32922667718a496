"""Method 1 on the paper's scenarios: the bands of Figs. 4d, 5 and 6.

Each full 100 s run is long on the CasADi interpreter, so both scenarios run once
per test session.
"""
import numpy as np
import pytest

from auvswarm.sim.loop.metrics import summarize, tracking_errors
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def dy2():
    sc = load_scenario("paper-dy2")
    result = simulate(sc, progress=False)
    return sc, result, summarize(result, sc)


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("paper")
    result = simulate(sc, progress=False)
    return sc, result, summarize(result, sc)


def test_dy2_runs_to_the_end(dy2):
    _, result, s = dy2
    assert result.divergence is None and s["diverged"] is None
    assert result.log["t"][-1] == pytest.approx(100.0)


def test_dy2_every_follower_converges(dy2):
    _, _, s = dy2
    assert all(t is not None and t < 60.0 for t in s["convergence_time"])


def test_dy2_steady_tracking_error_within_fig4d_band(dy2):
    assert max(dy2[2]["EP_steady_max"]) <= 0.1


def test_dy2_steady_estimation_errors_within_fig6_bands(dy2):
    s = dy2[2]
    assert max(s["Eeta_steady_max"]) <= 0.01
    assert max(s["EV_steady_max"]) <= 0.04
    # E_D is bounded by the disturbance itself: 5 channels of σ = 0.2/3 white noise at
    # 100 Hz that no ESO of this bandwidth can follow; 3σ·√5 ≈ 0.45.
    assert max(s["ED_steady_max"]) <= 3 * 0.2 / 3 * np.sqrt(5)


def test_dy2_torques_and_pitch_rate_within_permitted_ranges(dy2):
    m = dy2[2]["max_abs"]
    assert max(m["tau_u"] + m["tau_q"] + m["tau_r"]) <= 800.0
    assert max(m["q"]) <= 0.5
    assert max(m["r"]) <= 0.5
    assert max(m["u"]) <= 4.0


def test_paper_dy20_tracking_error_decreases_steadily(paper):
    _, result, s = paper
    t = result.log["t"]
    E_P = tracking_errors(result.log)["E_P"]
    at = [E_P[np.searchsorted(t, tk)] for tk in (30.0, 50.0, 70.0, 100.0)]
    for earlier, later in zip(at, at[1:]):
        assert np.all(later < earlier)
    # Δy = 20: a lateral time constant near Δy / U0 = 40 s; still far from 0.1 m at 70 s
    assert min(s["EP_at"]["70.0"]) > 0.3
    assert max(s["EP_at"]["100.0"]) < max(s["EP_at"]["70.0"])


def test_same_scenario_and_seed_give_identical_logs():
    sc = load_scenario("paper-dy2").with_overrides(t_final=1.0)
    a, b = simulate(sc, progress=False), simulate(sc, progress=False)
    for key in a.log:
        assert np.array_equal(a.log[key], b.log[key]), key
    c = simulate(sc.with_overrides(seed=2), progress=False)
    assert not np.array_equal(a.log["D"], c.log["D"])


def test_method2_has_higher_steady_error_than_method1(dy2):
    """Fig. 4d-e ordering: the improved LOS and compensators lower the steady error."""
    sc, _, s1 = dy2
    s2 = summarize(simulate(sc, method="M2", progress=False), sc)
    assert s2["method"] == "M2"
    assert max(s1["EP_steady_max"]) < max(s2["EP_steady_max"])
    assert np.mean(s1["EP_steady_rms"]) < np.mean(s2["EP_steady_rms"])


def test_method2_shares_the_observer_and_eso_functions(monkeypatch):
    """Method 2 is Method 1's layers with two switched off, not a copy of them."""
    from auvswarm.model import eso, observer, protocol
    calls = []
    for mod, name in ((observer, "drive"), (eso, "eso_translational"), (eso, "eso_pitch")):
        original = getattr(mod, name)
        monkeypatch.setattr(mod, name, lambda *a, _f=original, _n=name: calls.append(_n) or _f(*a))
    protocol.follower_function(protocol.method1)
    protocol.follower_function(protocol.method2)
    assert sorted(calls) == sorted(["drive", "eso_translational", "eso_pitch"] * 2)


def test_under_a_cross_current_method1_compensates_the_sideslip_method2_cannot(tmp_path):
    """Sec. IV-B: the improved LOS law exists for non-zero attack and sideslip angles."""
    path = tmp_path / "current.yaml"
    path.write_text("base: paper-dy2\nname: paper-dy2-current\n"
                    "current: {V0: [0.0, 0.2, 0.0], amplitude: [0.05, 0.05, 0.0], omega: 0.05}\n")
    sc = load_scenario(str(path))
    s1 = summarize(simulate(sc, method="M1", progress=False), sc)
    s2 = summarize(simulate(sc, method="M2", progress=False), sc)
    assert max(s1["EP_steady_max"]) <= 0.1
    assert min(s2["EP_steady_max"]) > 5 * max(s1["EP_steady_max"])


def test_runner_errors_are_the_eq34_errors_of_its_log(paper):
    _, result, _ = paper
    again = tracking_errors(result.log)
    assert set(result.errors) == set(again)
    for key, E in again.items():
        np.testing.assert_array_equal(result.errors[key], E)


def test_progress_bar_changes_no_number(paper, capsys):
    sc, result, _ = paper
    shown = simulate(sc.with_overrides(t_final=2.0), progress=True)
    capsys.readouterr()
    n = len(shown.log["t"])
    for key, values in shown.log.items():
        np.testing.assert_array_equal(values, result.log[key][:n])
