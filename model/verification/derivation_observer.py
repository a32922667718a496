"""Derivation checks of the distributed observer (Eqs. (11), (12), (37)-(39)): the
stacked neighbourhood error and its error dynamics, on a fixed test topology.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import observer
from auvswarm.model.verification.common import (Check, derivation_check, derivation_status, fmt,
    symbolic_parameters, time_derivative, worst_residual)
from auvswarm.model.verification.flows import R_ANG, R_POS, R_RATE, R_VEL

#: A fixed test topology for the observer identities (4 followers, a path F1-F2-F3-F4
#: plus the cycle edge F4-F1, leader at F2 and F3): nothing in the identities depends on it.
_A_TEST = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 1], [1, 0, 1, 0]], dtype=float)
_B_TEST = np.array([0.0, 1.0, 1.0, 0.0])


def _observer_setup(prm: np.ndarray, A: np.ndarray = _A_TEST, b: np.ndarray = _B_TEST) -> dict:
    """Symbols of n followers' observers on the graph (A, b): μ of Eq. (11) and the rate
    dη̂ of Eq. (12), with H = L + B."""
    P = symbolic_parameters(prm)
    n = A.shape[0]
    Eh = ca.SX.sym("eta_hat", 6, n)
    Pp, Pd = ca.SX.sym("p", 3, n), ca.SX.sym("p_dot", 3, n)
    p0, p0d, s0, s0d = (ca.SX.sym(k, 3) for k in ("p0", "p0_dot", "s0", "s0_dot"))
    mus, gs = [], []
    for i in range(n):
        nbr_eta = sum((A[i, j] * Eh[:, j] for j in range(n)), ca.SX.zeros(6))
        nbr_rel = sum((A[i, j] * (Pp[:, i] - Pp[:, j]) for j in range(n)), ca.SX.zeros(3))
        mu = observer.mu(Eh[:, i], nbr_eta, nbr_rel, float(A[i].sum()), float(b[i]),
                         Pp[:, i] - p0, s0)
        mus.append(mu)
        gs.append(observer.drive(mu, P["K_eta"], P["beta_eta"], P["sign_eps"]))
    H = np.diag(A.sum(axis=1) + b) - A
    G = ca.horzcat(*gs)
    Eh_dot = ca.mtimes(G, ca.DM(np.linalg.inv(H)))   # H dη̂ = g, as model/swarm.py
    return dict(P=P, n=n, Eh=Eh, Pp=Pp, Pd=Pd, p0=p0, p0d=p0d, s0=s0, s0d=s0d,
                mu=ca.horzcat(*mus), Eh_dot=Eh_dot, H=H, A=A, b=b)


def check_eq38(prm: np.ndarray) -> Check:
    """Eq. (38): μ̇_i = −K_η μ_i + M_ηi − β_η sign(μ_i), M_ηi of Eq. (39), along Eq. (12)."""
    O = _observer_setup(prm)
    P, A, b, n = O["P"], O["A"], O["b"], O["n"]
    mu_dot = time_derivative(O["mu"], [O["Eh"], O["Pp"], O["p0"], O["s0"]],
                             [O["Eh_dot"], O["Pd"], O["p0d"], O["s0d"]])
    cols = []
    for i in range(n):
        Mp = sum((A[i, j] * (O["Pd"][:, j] - O["Pd"][:, i]) for j in range(n)),
                 ca.SX.zeros(3)) + b[i] * (O["p0d"] - O["Pd"][:, i])
        M = ca.vertcat(Mp, -b[i] * O["s0d"])
        mu = O["mu"][:, i]
        cols.append(-P["K_eta"] * mu + M - P["beta_eta"] * observer.sgn(mu, P["sign_eps"]))
    syms = [O["Eh"], O["Pp"], O["Pd"], O["p0"], O["p0d"], O["s0"], O["s0d"]]
    res = worst_residual(mu_dot - ca.horzcat(*cols), syms, [R_POS, R_POS, R_VEL, R_POS, R_VEL,
                                                              R_ANG, R_RATE])
    return derivation_check(
        "eq38-observer-error", "(38), (39)", res,
        "μ̇ along Eq. (12) (H_σ dη̂ = g) vs −K_η μ + M_η − β_η sign(μ) with M_η of "
        "Eq. (39) (M_s = −b_i ṡ0), 4 followers")


def check_eq37_I6(prm: np.ndarray) -> Check:
    """Eq. (37): μ_η = (H_σ ⊗ I_6) η̃0; the print has I_5, but η has 6 components."""
    O = _observer_setup(prm)
    eta = ca.vertcat(O["Pp"] - ca.repmat(O["p0"], 1, O["n"]), ca.repmat(O["s0"], 1, O["n"]))
    et = ca.vec(O["Eh"] - eta)
    mu_stacked = ca.mtimes(ca.DM(np.kron(O["H"], np.eye(6))), et)
    syms = [O["Eh"], O["Pp"], O["p0"], O["s0"]]
    res = worst_residual(ca.vec(O["mu"]) - mu_stacked, syms, [R_POS, R_POS, R_POS, R_ANG])
    n = O["n"]
    return Check("eq37-kron-I6", "(37)", "derivation", derivation_status(res, float("inf")),
                 f"μ_η of Eq. (11) vs (H_σ ⊗ I_6) η̃0: worst residual {fmt(res)}; printed "
                 f"P_σ = H_σ ⊗ I_5 is {5 * n}×{5 * n} and cannot multiply η̃0 ∈ R^{6 * n} "
                 "(η = [p_e, χ0, υ0, U0] has 6 components): read I_6.", res,
                 {"residual": res, "printed_residual": "not conformable"})
