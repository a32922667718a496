"""``auvswarm verify``: derivation, Hurwitz, condition and structure checks.

Every derivation check is a test of its status and its number; every finding where the
print differs from the derivation also asserts that the printed form's residual is large
while the implemented one is at round-off. The structure checks get broken closed loops
that must make them fail. One short simulation (module fixture) supplies the
trajectory-based numbers.
"""
from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from auvswarm.model import params, protocol, swarm, vehicle
from auvswarm.model.verification import conditions, structure
from auvswarm.model.verification.common import TOL, Check, symbolic_parameters, worst_residual
from auvswarm.model.verification.derivation_eso import (check_eso_error, check_eso_model,
                                                        check_table1_Kp3)
from auvswarm.model.verification.derivation_frames import (check_eq4, check_eq5, check_eq7_8,
                                                           check_eq16_17)
from auvswarm.model.verification.derivation_guidance import (check_eq22_67, check_eq24_25,
                                                             check_eq26_Delta, check_eq69)
from auvswarm.model.verification.derivation_observer import check_eq37_I6, check_eq38
from auvswarm.model.verification.derivation_plant import (check_eq1_Dw, check_eq36, kirchhoff_F,
                                                          printed_F36)
from auvswarm.model.verification.eso_matrices import eso_error_dynamics, eso_matrix
from auvswarm.model.verification.layout import X_BOX
from auvswarm.sim.cli import main as cli
from auvswarm.sim.studies import verify
from auvswarm.sim.loop.runner import leader_parameters, model_parameters
from auvswarm.sim.scenario import load_scenario

T_SHORT = 12.0     # covers G1 -> G2 -> G3 (switches at 5 and 10 s)


@pytest.fixture(scope="module")
def sc():
    return load_scenario("paper-dy2")


@pytest.fixture(scope="module")
def prm(sc):
    return model_parameters(sc)


@pytest.fixture(scope="module")
def lp(sc):
    return leader_parameters(sc)


@pytest.fixture(scope="module")
def short(sc):
    return sc.with_overrides(t_final=T_SHORT)


@pytest.fixture(scope="module")
def traj(short):
    return verify.record(short, every_s=0.05)


@pytest.fixture(scope="module")
def swarm_fns(sc):
    return swarm.swarm_functions(sc.n_followers)


# --- derivations that agree with the print ---------------------------------------------

@pytest.mark.parametrize("make", [
    lambda prm, lp: check_eq4(),
    lambda prm, lp: check_eq5(lp),
    lambda prm, lp: check_eq7_8(lp)[0],
    lambda prm, lp: check_eq7_8(lp)[1],
    lambda prm, lp: check_eq16_17(lp, prm),
    lambda prm, lp: check_eso_model("q", prm, lp),
    lambda prm, lp: check_eso_model("p", prm, lp),
    lambda prm, lp: check_eq22_67(prm),
    lambda prm, lp: check_eq24_25(),
    lambda prm, lp: check_eq26_Delta(prm),
    lambda prm, lp: check_eq69(),
    lambda prm, lp: check_eq38(prm),
    lambda prm, lp: check_eso_error("q", prm, lp),
], ids=["eq4", "eq5", "eq7", "eq8", "eq16-17", "eq13", "eq18", "eq22-67", "eq24-25",
        "eq26-Delta", "eq69", "eq38", "eq48"])
def test_derivation_passes(make, prm, lp):
    c = make(prm, lp)
    assert c.kind == "derivation"
    assert c.status == "pass", c.detail
    assert c.value < TOL


# --- derivations where the print differs: implemented tiny, printed large --------------

@pytest.mark.parametrize("make, printed_min", [
    (lambda prm, lp: check_eq1_Dw(prm), 1.0),                   # ẇ = D_v
    (lambda prm, lp: check_eso_model("r", prm, lp), 0.5),       # −q̂ ξ_r
    (lambda prm, lp: check_eq36(prm), 1.0),                     # (m11 − m22) u w
    (lambda prm, lp: check_eso_error("r", prm, lp), 0.5),       # N_r = −q̃ ξ_r
    (lambda prm, lp: check_eso_error("p", prm, lp), 1.0),       # N_p without K ξ̄
], ids=["eq1-Dw", "eq14", "eq36", "eq51", "eq52"])
def test_printed_form_differs(make, printed_min, prm, lp):
    c = make(prm, lp)
    assert c.status == "differs_from_print", c.detail
    assert c.numbers["residual"] < TOL
    assert c.numbers["printed_residual"] > printed_min


def test_eq36_printed_yaw_term_is_the_only_difference(prm):
    """Only the yaw row differs: the other rows of the print match the derivation."""
    P = symbolic_parameters(prm)
    x = ca.SX.sym("x", vehicle.NX)
    diff = printed_F36(x, P) - kirchhoff_F(x, P)
    rows = [worst_residual(diff[k], [x], [X_BOX]) for k in range(5)]
    assert max(rows[:4]) < TOL and rows[4] > 1.0


def test_eq52_printed_N_exact_when_observer_has_converged(prm, lp):
    """The K-terms missing from the printed N_p vanish with η̃_p = 0 (Theorem 1)."""
    E = eso_error_dynamics("p", prm, lp)
    L = ca.DM(eso_matrix("p", prm, lp))
    eta_t = E["syms"][4]
    assert eta_t.numel() == 6 and eta_t[0].name().startswith("eta_tilde")
    gap = ca.vertcat(E["pi_dot"] - ca.mtimes(L, E["pi"]) - E["N_printed"])
    zero_p = ca.substitute(gap, eta_t[0:3], ca.SX.zeros(3))
    assert worst_residual(zero_p, E["syms"], E["ranges"]) < TOL


def test_eq37_reads_I6(prm):
    c = check_eq37_I6(prm)
    assert c.status == "differs_from_print" and c.value < TOL
    assert "I_5" in c.detail and "not conformable" == c.numbers["printed_residual"]


def test_table1_kp3(prm, lp):
    c = check_table1_Kp3(prm, lp)
    assert c.status == "differs_from_print"
    assert c.numbers["gains"] == [60.0, 400.0, 1200.0] and c.value < 0


# --- Hurwitz and Lyapunov equations ----------------------------------------------------

@pytest.mark.parametrize("which", ["q", "r", "p"])
def test_eso_matrices_are_jacobians_and_hurwitz(which, prm, lp):
    L = eso_matrix(which, prm, lp)
    c = conditions.hurwitz_check(which, L, N_bar=1.0)
    assert c.status == "pass", c.detail
    assert c.numbers["eig_real_max"] < 0 and c.numbers["Q_lambda_min"] > 0
    assert c.numbers["lyapunov_residual"] < 1e-8
    assert c.numbers["bound"] == pytest.approx(2 * c.numbers["Q_norm"])


def test_pitch_eso_triple_pole(prm, lp):
    """kq = (60, 1200, 8000): s³ + 60 s² + 1200 s + 8000 = (s + 20)³."""
    eig = np.linalg.eigvals(eso_matrix("q", prm, lp))
    assert np.allclose(eig.real, -20, atol=1e-3)


def test_non_hurwitz_gains_fail(prm, lp):
    """k1 k2 < k3 makes L_q unstable (Routh-Hurwitz) and the check must fail."""
    bad = prm.copy()
    bad[_offset("kq"):_offset("kq") + 3] = [1.0, 1.0, 8000.0]
    c = conditions.hurwitz_check("q", eso_matrix("q", bad, lp))
    assert c.status == "fail" and c.value > 0


# --- conditions of the theorems --------------------------------------------------------

def test_theorem1_H_and_dwell(sc):
    c = conditions.theorem1_H(sc.schedule.topologies)
    assert c.status == "pass" and c.value == pytest.approx(0.0581, abs=1e-3)
    d = conditions.theorem1_dwell([e.duration for e in sc.schedule.entries],
                                  sc.schedule.dwell_min)
    assert d.status == "pass" and d.value == 0.0


def test_theorem1_H_fails_for_a_leaderless_graph(sc):
    class Top:
        name = "no-leader"
        H = np.array([[1.0, -1.0], [-1.0, 1.0]])     # L only: singular
    assert conditions.theorem1_H([Top()]).status == "fail"


def test_theorem1_beta_against_gamma(traj, short):
    """Table I's β_η = 0.1 is far below γ_M during the transient (honest fail)."""
    series = verify.lyapunov_series(traj, ["observer"])["observer"][1]
    gam = series["pert"][:, 0]
    c = conditions.theorem1_beta(0.1, traj.t, gam, short.steady_window)
    assert gam.max() > 1.0
    assert c.status == "fail" and c.numbers["gamma_M_max"] == pytest.approx(gam.max())
    big = conditions.theorem1_beta(10 * gam.max(), traj.t, gam, short.steady_window)
    assert big.status == "pass" and big.numbers["last_violation_t"] is None


def test_theorem3_margins(prm):
    cs = {c.id: c for c in conditions.theorem3(prm)}
    assert all(c.status == "pass" for c in cs.values())
    assert cs["theorem3-u"].numbers["w"] == pytest.approx(4.5)
    assert cs["theorem3-q"].numbers["l"] == pytest.approx(1.5)


def test_theorem3_fails_when_w1_too_small(prm):
    bad = prm.copy()
    bad[_offset("w1")] = 20.0          # (w2 + c)/2 ≥ 25.5 > 20 on every channel
    assert all(c.status == "fail" for c in conditions.theorem3(bad))


def _offset(name: str) -> int:
    k = 0
    for n_, size in params.LAYOUT:
        if n_ == name:
            return k
        k += size
    raise KeyError(name)


def test_theorem4(prm):
    gains, h = conditions.theorem4(prm)
    assert gains.status == "pass" and gains.value == pytest.approx(0.2)
    assert h.status == "pass"
    assert h.numbers["sup_commanded"] == pytest.approx(2 / np.pi, abs=1e-6)
    assert 0.72 < h.numbers["sup_global"] < 0.73


# --- structure: velocity-free, distributed, relative positioning ------------------------

def test_velocity_free(swarm_fns, sc):
    c = structure.velocity_free(swarm_fns["rhs"], swarm_fns["outputs"], sc.n_followers)
    assert c.status == "pass" and c.value == 0 and c.numbers["total"] > 0


def _broken(fns, n: int, tamper) -> tuple[ca.Function, ca.Function]:
    """Closed-loop functions whose τ_cmd is tampered with by ``tamper(X)`` (1 × n → 3 × n)."""
    rhs, outputs = fns["rhs"], fns["outputs"]
    S = {k: ca.MX.sym(k, *rhs.size_in(i)) for i, k in enumerate(rhs.name_in())}
    args = [S[k] for k in rhs.name_in()]
    outs = list(outputs(*args))
    i = outputs.name_out().index("tau_cmd")
    outs[i] = outs[i] + tamper(S["X"])
    return rhs, ca.Function("broken", args, outs, rhs.name_in(), outputs.name_out())


def test_velocity_free_fails_on_a_law_that_reads_velocity(swarm_fns, sc):
    n = sc.n_followers
    # A "law" that damps with the true surge u: τ_u += −10 u.
    rhs, out = _broken(swarm_fns, n, lambda X: ca.vertcat(-10 * X[5, :], ca.MX.zeros(2, n)))
    c = structure.velocity_free(rhs, out, n)
    assert c.status == "fail" and c.value == n


def test_velocity_free_fails_on_a_broken_follower_law(sc):
    """A law wrapping protocol.method1 that smuggles a true velocity through its input."""
    def law(att, c, nbr_eta, nbr_rel, deg, b, rel0, s0, d, P):
        out = protocol.method1(att, c, nbr_eta, nbr_rel, deg, b, rel0, s0, d, P)
        return {**out, "tau_cmd": out["tau_cmd"] + ca.vertcat(att[1], 0, 0)}

    n = sc.n_followers
    smuggler = dataclasses.replace(protocol.M1, law=law,
                                   follower=lambda: protocol.follower_function(law))
    fns = swarm.swarm_functions(n, smuggler)
    # att = [θ, ψ] is measured, so this law is still velocity-free: the check passes ...
    assert structure.velocity_free(fns["rhs"], fns["outputs"], n).status == "pass"
    # ... and the same law fed ψ̇-proportional r instead fails it.
    rhs, out = _broken(fns, n, lambda X: ca.vertcat(ca.MX.zeros(2, n), X[9, :]))
    assert structure.velocity_free(rhs, out, n).status == "fail"


def test_distributed(swarm_fns, sc):
    c = structure.distributed(swarm_fns["rhs"], swarm_fns["outputs"], sc.schedule.topologies)
    assert c.status == "pass", c.detail
    assert c.numbers == {"non_neighbour": 0, "non_leader": 0}


def test_distributed_fails_on_a_non_neighbour_link(swarm_fns, sc):
    n = sc.n_followers
    # F1 reads F4's position: F1-F4 is an edge of G2 only, so G1 and G3 must flag it.
    rhs, out = _broken(swarm_fns, n, lambda X: ca.vertcat(
        ca.horzcat(X[0, 3], ca.MX.zeros(1, n - 1)), ca.MX.zeros(2, n)))
    c = structure.distributed(rhs, out, sc.schedule.topologies)
    assert c.status == "fail" and c.numbers["non_neighbour"] == 2


def test_relative_positioning(swarm_fns, traj):
    samples = [traj.inputs(k) for k in range(0, len(traj.t), 40)]
    c = structure.translation_invariant(swarm_fns["rhs"], swarm_fns["outputs"], samples)
    assert c.status == "pass" and c.value < 1e-8


def test_relative_positioning_fails_on_absolute_position(swarm_fns, traj, sc):
    n = sc.n_followers
    rhs, out = _broken(swarm_fns, n, lambda X: ca.vertcat(1e-3 * X[0, :], ca.MX.zeros(2, n)))
    samples = [traj.inputs(k) for k in range(0, len(traj.t), 80)]
    c = structure.translation_invariant(rhs, out, samples)
    assert c.status == "fail" and c.value == pytest.approx(1e-3)


# --- the report and the command line ---------------------------------------------------

def test_check_rejects_unknown_status():
    with pytest.raises(ValueError):
        Check("x", "(1)", "derivation", "ok", "")


def test_report_json_and_exit_code(short, tmp_path, capsys):
    path = tmp_path / "report.json"
    code = cli.main(["verify", str(short.source), "--t-final", str(T_SHORT),
                     "--json", str(path)])
    out, err = capsys.readouterr()
    rows = json.loads(path.read_text())
    assert {r["kind"] for r in rows} == {"derivation", "hurwitz", "condition", "lyapunov",
                                         "structure"}
    assert all(set(r) >= {"id", "equation", "kind", "status", "detail"} for r in rows)
    fails = [r["id"] for r in rows if r["status"] == "fail"]
    assert code == (1 if fails else 0)
    assert fails == ["theorem1-beta-gamma"]          # β_η = 0.1 < γ_M: reported, not hidden
    assert len(out.strip().splitlines()) == len(rows) + 1
    assert "differ from print" in out.splitlines()[-1]


def test_verify_bad_scenario(capsys):
    code = cli.main(["verify", "no-such-scenario"])
    _, err = capsys.readouterr()
    assert code == 2 and "auvswarm: error:" in err and "Traceback" not in err


def test_verify_refuses_a_vehicle_other_than_the_design_model(capsys):
    """The API and the command line refuse paper-6dof with the same ScenarioError line,
    before any check runs (the checks are of the design model)."""
    import auvswarm as aw

    with pytest.raises(aw.ScenarioError, match=r"^vehicle.model: must be paper-5dof") as api_err:
        aw.verify("paper-6dof")
    with pytest.raises(aw.ScenarioError):
        verify.run_checks(load_scenario("paper-6dof"))
    code = cli.main(["verify", "paper-6dof"])
    out, err = capsys.readouterr()
    assert (code, out, err) == (2, "", f"auvswarm: error: {api_err.value}\n")
