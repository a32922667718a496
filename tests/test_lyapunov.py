"""The Lyapunov terms of Theorems 1-4 along the real closed loop
(model/verification/lyapunov_terms.py, lyapunov_bounds.py, lyapunov_forms.py).

One short paper-dy2 trajectory (module fixture) serves every test. V̇ is built with
CasADi from the closed loop's own right-hand side, so it is tested against finite
differences of V along a finely sampled piece of the trajectory.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from auvswarm.model.verification import lyapunov_terms as ly
from auvswarm.model.verification.eso_matrices import lyapunov_matrix
from auvswarm.model.verification.latex import to_latex
from auvswarm.model.verification.lyapunov_bounds import claimed_bound, lyapunov_check
from auvswarm.model.verification.lyapunov_forms import describe
from auvswarm.sim.cli import main as cli
from auvswarm.sim.studies import verify
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario

T_SHORT = 20.0


@pytest.fixture(scope="module")
def sc():
    return load_scenario("paper-dy2").with_overrides(t_final=T_SHORT)


@pytest.fixture(scope="module")
def traj(sc):
    return verify.record(sc, every_s=0.05)


@pytest.fixture(scope="module")
def series(traj):
    return verify.lyapunov_series(traj)


@pytest.fixture(scope="module")
def fine(sc):
    """Every step of the first 2 s: for finite differences of V."""
    return verify.record(sc.with_overrides(t_final=2.0), every_s=sc.dt)


def test_recorder_is_the_runners_trajectory(sc):
    short = sc.with_overrides(t_final=1.0)
    tr = verify.record(short, every_s=short.log_dt)
    res = simulate(short, backend="casadi", progress=False)
    assert np.allclose(tr.t, res.log["t"])
    assert np.abs(tr.X[:, 0:3, :].transpose(0, 2, 1) - res.log["p"]).max() < 1e-12


@pytest.mark.parametrize("term", ly.TERMS)
def test_V_nonnegative_and_check_passes(term, series, traj, sc):
    tf, s = series[term]
    assert np.all(s["V"] >= -1e-12) and np.all(np.isfinite(s["Vdot"]))
    c = lyapunov_check(term, s, traj.t, traj.prm, sc.steady_window, tf)
    assert c.kind == "lyapunov" and c.status == "pass", c.detail
    assert c.numbers["pointwise"]["n_outside"] > 0 or term.startswith("eso")
    assert 0.0 <= c.value <= 1.0


@pytest.mark.parametrize("term", ly.TERMS)
def test_Vdot_is_the_rate_of_V(term, fine):
    """Trapezoidal V̇ between consecutive steps inside one disturbance draw and topology
    equals the finite difference of V (the terms are exact along the closed loop)."""
    tf = ly.term_function(term, fine.X.shape[2], fine.prm)
    s = ly.evaluate(tf, (fine.inputs(k) for k in range(len(fine.t))))
    dt = np.diff(fine.t)
    same = (np.all(fine.dist[1:] == fine.dist[:-1], axis=(1, 2))
            & (fine.sigma[1:] == fine.sigma[:-1]) & (fine.t[:-1] > 0.5))
    fd = np.diff(s["V"], axis=0) / dt[:, None]
    trap = 0.5 * (s["Vdot"][1:] + s["Vdot"][:-1])
    err = np.abs(fd - trap)[same]
    scale = np.abs(trap[same]).max() + 1e-12
    assert same.sum() > 100
    assert err.max() < 0.02 * scale + 1e-9, (err.max(), scale)


def test_eso_bound_is_eq50(series, traj, sc):
    tf, s = series["eso-pitch"]
    B, how = claimed_bound("eso-pitch", s, traj.t, traj.prm, sc.steady_window, tf)
    assert B == pytest.approx(2 * np.linalg.norm(tf.m2, 2) * s["pert"].max())
    assert "2‖Q‖N̄" in how


def test_dynamic_bound_uses_theorem3_margin(series, traj, sc):
    tf, s = series["dynamic-q"]
    B, _ = claimed_bound("dynamic-q", s, traj.t, traj.prm, sc.steady_window, tf)
    assert ly.gain_matrix_min("dynamic-q", traj.prm) == pytest.approx(1.5)
    assert B == pytest.approx(s["pert"].max() / 1.5)


def test_observer_gamma_exceeds_beta_in_the_transient(series):
    _, s = series["observer"]
    assert s["pert"].max() > 0.1          # γ_M ≫ β_η = 0.1 right after the start


def test_lyapunov_matrix_solves_eq49():
    L = np.array([[-60.0, 1, 0], [-1200, 0, 1], [-8000, 0, 0]])
    Q = lyapunov_matrix(L)
    assert np.allclose(L.T @ Q + Q @ L, -np.eye(3), atol=1e-8)
    assert np.linalg.eigvalsh(Q)[0] > 0


def test_unknown_term():
    with pytest.raises(ly.TermError, match="terms: observer"):
        ly.check_term("nope")


def test_to_latex():
    x, y = ca.SX.sym("mu", 2)[0], ca.SX.sym("theta")
    assert to_latex(x / ca.cos(y)) == r"\frac{\mu_{1}}{\cos\left(\theta\right)}"
    assert to_latex(ca.fmin(x, 1) ** 2) == r"\min\left(\mu_{1}, 1\right)^{2}"


@pytest.mark.parametrize("term", ly.TERMS)
def test_describe(term, sc):
    text = describe(term, verify.model_parameters(sc), sc)
    assert "V =" in text and "dV/dt =" in text and "conditions" in text
    latex = describe(term, verify.model_parameters(sc), sc, latex=True)
    assert "\\" in latex.split("V =", 1)[1]


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_cli_list(capsys):
    code, out, _ = _run(capsys, "lyapunov", "--list")
    assert code == 0 and [line.split()[0] for line in out.splitlines()] == list(ly.TERMS)


def test_cli_term_latex(capsys):
    code, out, _ = _run(capsys, "lyapunov", "kinematic-angle", "paper", "--latex")
    assert code == 0 and r"e_{\theta}" in out and "[met]" in out


@pytest.mark.parametrize("argv, needle", [
    (("lyapunov", "nope"), "unknown Lyapunov term 'nope'"),
    (("lyapunov",), "name a term or use --list"),
    (("lyapunov", "observer", "no-such-scenario"), "no-such-scenario"),
])
def test_cli_bad_input(capsys, argv, needle):
    code, _, err = _run(capsys, *argv)
    assert code == 2 and err.startswith("auvswarm: error:") and needle in err
