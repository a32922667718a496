"""The Lyapunov terms in their error coordinates, built with the model's own functions,
and the text of ``auvswarm lyapunov TERM`` (V, V̇, the matrices, the conditions of
Theorems 1-4 for V̇ < 0 outside the ultimate bound; Eqs. (42), (50), (55)-(59),
(60)-(61), (70)).
"""
from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from auvswarm.model import controller, observer
from auvswarm.model.verification.common import Check, numeric, symbolic_parameters
from auvswarm.model.verification.conditions import hurwitz_check, theorem3, theorem4
from auvswarm.model.verification.eso_matrices import lyapunov_matrix
from auvswarm.model.verification.latex import to_latex
from auvswarm.model.verification.layout import CHANNEL_INERTIA, CHANNELS
from auvswarm.model.verification.lyapunov_terms import (CHANNEL, DESCRIPTIONS, EQUATIONS,
    ESO_BLOCK, check_term, family, term_eso_matrix)


def _met(checks: list[Check]) -> list[tuple[str, bool]]:
    """The conditions of a term as (text, met) from condition records."""
    return [(c.detail, c.status == "pass") for c in checks]


def _observer(term: str, prm: np.ndarray) -> dict:
    """Theorem 1: V = ½ μᵀ μ, μ̇ = g + M (Eqs. (12), (38))."""
    Pn, P = numeric(prm), symbolic_parameters(prm)
    mu, M = ca.SX.sym("mu", 6), ca.SX.sym("M", 6)
    # The drive is the model's observer.drive.
    mu_dot = observer.drive(mu, P["K_eta"], P["beta_eta"], P["sign_eps"]) + M
    conds = [(f"K_η ≻ 0 (λmin = {Pn['K_eta'].min():g})", bool(Pn["K_eta"].min() > 0)),
             (f"β_η = {Pn['beta_eta'][0]:g} > γ_M = sup‖M_ηi‖_∞: needs a simulation "
              "(auvswarm verify, check theorem1-beta-gamma)", True)]
    return {"V": 0.5 * ca.dot(mu, mu), "Vdot": ca.dot(mu, mu_dot),
            "symbols": "μ_i (neighbourhood error, Eq. (11)), M_i (Eq. (39))",
            "matrices": {"K_eta": np.diag(Pn["K_eta"])}, "conditions": conds}


def _eso(term: str, prm: np.ndarray) -> dict:
    """Theorem 2: V = πᵀ Q π, V̇ = πᵀ(LᵀQ + QL)π + 2πᵀQN (Eq. (50))."""
    _, k, which = ESO_BLOCK[term]
    L = term_eso_matrix(term, prm)
    Q = lyapunov_matrix(L)
    pi, N = ca.SX.sym("pi", k), ca.SX.sym("N", k)
    # LᵀQ + QL = −P up to round-off, shown rounded to 1e-9.
    LQ = np.round(L.T @ Q + Q @ L, 9) + 0.0
    Vdot = ca.dot(pi, ca.mtimes(ca.DM(LQ), pi)) + 2 * ca.dot(pi, ca.mtimes(ca.DM(Q), N))
    return {"V": ca.dot(pi, ca.mtimes(ca.DM(Q), pi)), "Vdot": Vdot,
            "symbols": "π (estimation error), N (the remainder of Eqs. (48), (51), (52))",
            "matrices": {"L": L, "Q": Q, "P": np.eye(k)},
            "conditions": _met([hurwitz_check(which, L)])}


def _dynamic(term: str, prm: np.ndarray) -> dict:
    """Theorem 3: V = (s² + φ² + φτ²)/2 with ṡ of Eqs. (27), (53) and the model's
    compensators (Eqs. (30)-(32))."""
    Pn, P = numeric(prm), symbolic_parameters(prm)
    j = CHANNEL[term]
    c, m = P["c_" + CHANNELS[j]], P[CHANNEL_INERTIA[j]]
    s, phi, phit, rt, Dt = (ca.SX.sym(n) for n in ("s", "phi", "phit", "rt", "Dt"))
    rd, rdd, D = ca.SX.sym("rho_d"), ca.SX.sym("rho_d_dot"), ca.SX.sym("D")
    rbar = ca.SX.sym("rho_bar")
    rho = rd + s - phi
    # φ̇ exactly as the model's compensator builds it (Δ = sat(ρ_d) − ρ_d inside).
    phi_dot, _ = controller.velocity_compensator(phi, rd, rbar, P["w1"], P["w2"])
    tau, _ = controller.dynamic(rho + rt, rd, rdd, D + Dt, phi, phi_dot, phit, c, m)
    # φ̇τ and Δτ = sat(τ) − τ exactly as the model's torque compensator builds them.
    phit_dot, dtau = controller.torque_compensator(phit, tau, ca.SX.sym("tau_bar"),
                                                   P["l1"], P["l2"], m)
    s_dot = (tau + dtau) / m + D - rdd + phi_dot           # Eqs. (27), (53)
    cv = float(ca.DM(c))
    L_rho = np.diag([cv, Pn["w1"][0] - (Pn["w2"][0] + cv) / 2,
                     Pn["l1"][0] - (Pn["l2"][0] + cv) / 2])
    return {"V": 0.5 * (s**2 + phi**2 + phit**2),
            "Vdot": ca.simplify(s * s_dot + phi * phi_dot + phit * phit_dot),
            "symbols": ("s = ρ − ρ_d + φ (Eq. (27)), φ, φτ, ρ̃ = ρ̂ − ρ, D̃ = D̂ − D, ρ_d, ρ̇_d, "
                        "D, the designed bounds ρ̄, τ̄ (Eq. (32))"),
            "matrices": {"L_rho": L_rho}, "conditions": _met(theorem3(prm)[j:j + 1])}


def _angle(term: str, prm: np.ndarray) -> dict:
    """Theorem 4, step 1: V_a = (e_θ² + e_ψ²)/2 along the kinematic law (Eq. (60))."""
    Pn, P = numeric(prm), symbolic_parameters(prm)
    e_th, e_ps, e_q, e_r, th = (ca.SX.sym(n) for n in ("e_theta", "e_psi", "e_q", "e_r",
                                                         "theta"))
    thc, psc, thcd, pscd = (ca.SX.sym(n) for n in ("theta_c", "psi_c", "theta_c_dot",
                                                  "psi_c_dot"))
    qd, rd, _, _ = controller.kinematic(th, psc + e_ps, 0, 0, ca.vertcat(th - e_th, thcd),
                                        0, ca.vertcat(psc, pscd), 0, P["b_theta"],
                                        P["b_psi"])
    Vdot = e_th * (qd + e_q - thcd) + e_ps * ((rd + e_r) / ca.cos(th) - pscd)   # Eq. (60)
    return {"V": 0.5 * (e_th**2 + e_ps**2), "Vdot": ca.simplify(Vdot),
            "symbols": "e_θ = θ − θ_c, e_ψ = ψ − ψ_c, e_q = q − q_d, e_r = r − r_d",
            "matrices": {"L_a": np.diag([Pn["b_theta"][0], Pn["b_psi"][0]])},
            "conditions": _met(theorem4(prm))}


def _position(term: str, prm: np.ndarray) -> dict:
    """Theorem 4, step 2: V_p = e_pᵀ e_p / 2, ė_p = −L_p e_p + M_p (Eq. (70))."""
    Pn, P = numeric(prm), symbolic_parameters(prm)
    e, Mp = ca.SX.sym("e", 3), ca.SX.sym("Mp", 3)
    U, Dz, Di = ca.SX.sym("U"), ca.SX.sym("Delta_z"), ca.SX.sym("Delta_i")
    Lp = ca.vertcat(P["b_x"], U / Dz, U / (Di * P["Delta_y"]))
    return {"V": 0.5 * ca.dot(e, e), "Vdot": ca.dot(e, -Lp * e + Mp),          # Eq. (70)
            "symbols": "e_p (Eq. (2)), M_p (Eq. (70)), U, Δz, Δi (Eqs. (21), (26))",
            "matrices": {"L_p": np.array([[Pn["b_x"][0]]])},
            "conditions": _met(theorem4(prm))}


def _builder(term: str) -> Callable[[str, np.ndarray], dict]:
    """The function that builds ``term`` in its error coordinates."""
    return {"observer": _observer, "eso": _eso, "dynamic": _dynamic, "angle": _angle,
            "position": _position}[family(term)]


def form(term: str, prm: np.ndarray) -> dict:
    """V, V̇ of a term in its error coordinates, built with the model's functions.

    Returns the SX ``V`` and ``Vdot``, the text of their ``symbols``, the ``matrices``
    by name and the ``conditions`` as (text, met).
    """
    return _builder(check_term(term))(term, prm)


def describe(term: str, prm: np.ndarray, sc: object | None = None, latex: bool = False) -> str:
    """The text of ``auvswarm lyapunov TERM`` (``sc``: the scenario, for its name)."""
    check_term(term)
    F = form(term, prm)
    show = to_latex if latex else (lambda x: str(x))
    lines = [f"{term}: {DESCRIPTIONS[term]}  [Eq. {EQUATIONS[term]}]"]
    if sc is not None:
        lines.append(f"scenario: {sc.name}")
    lines.append(f"symbols: {F['symbols']}")
    lines.append(f"V = {show(F['V'])}")
    lines.append(f"dV/dt = {show(F['Vdot'])}")
    for name, Mx in F["matrices"].items():
        with np.printoptions(precision=4, suppress=True, linewidth=120):
            lines.append(f"{name} =\n{np.array2string(np.asarray(Mx))}")
    lines.append("conditions for dV/dt < 0 outside the ultimate bound:")
    for text, ok in F["conditions"]:
        lines.append(f"  [{'met' if ok else 'NOT met'}] {text}")
    return "\n".join(lines)
