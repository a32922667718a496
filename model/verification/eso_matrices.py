"""The error dynamics of the three ESOs along the plant (Eqs. (13), (14), (18) →
(48), (51), (52)), their matrices L = ∂π̇/∂π and the Lyapunov matrix Q of Eq. (49).

The ESO runs on the estimate = truth + π, fed with the other layers' estimates
(q̂ = q + q̃, r̂ = r + r̃, η̂ = η + η̃); the exact π̇ is the ESO's right-hand side minus
the derivative of what it observes.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.linalg

from auvswarm.model import eso
from auvswarm.model.frames import R_IB, S_BI
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import time_derivative
from auvswarm.model.verification.flows import (R_D, R_ERR, R_T, R_TAU, PlantFlow, leader_flow,
    plant_flow)

#: The ESO of each error-dynamics equation: "q" Eq. (13) → (48), "r" Eq. (14) → (51),
#: "p" Eq. (18) → (52).
ESOS = ("q", "r", "p")

#: Sampling ranges of the plant's symbols x, τ, d.
_PLANT_RANGES = [layout.X_BOX, R_TAU, R_D]


def _plant_symbols(F: PlantFlow) -> list[ca.SX]:
    """The plant's free symbols x, τ, d, in the order of ``_PLANT_RANGES``."""
    return [F.x, F.tau, F.d]


def _pitch(F: PlantFlow) -> dict:
    """Eq. (13) → (48): π_q = [θ̃, q̃, D̃q], remainder N_q = [0, 0, −Ḋq] as printed."""
    x, D, D_dot = F.x, F.D, F.D_dot
    pi = ca.SX.sym("pi_q", 3)
    theta = x[layout.THETA]
    N = ca.vertcat(0, 0, -D_dot[layout.D_Q])
    truth = ca.vertcat(theta, x[layout.Q], D[layout.D_Q])
    return {"pi": pi, "truth": truth,
            "truth_dot": ca.vertcat(F.x_dot[layout.THETA], F.x_dot[layout.Q],
                                    D_dot[layout.D_Q]),
            "N_derived": N, "N_printed": N, "syms": _plant_symbols(F),
            "ranges": _PLANT_RANGES, "errs": [],
            "rhs": eso.eso_pitch(truth + pi, theta, F.tau[layout.TAU_Q], F.P["kq"], F.P["m55"])}


def _yaw(F: PlantFlow) -> dict:
    """Eq. (14) → (51): π_r = [ξ̃r, r̃, D̃r], fed with q̂ = q + q̃."""
    x, D, D_dot = F.x, F.D, F.D_dot
    pi, qt = ca.SX.sym("pi_r", 3), ca.SX.sym("q_tilde")
    theta, psi = x[layout.THETA], x[layout.PSI]
    xi = eso.xi_r(theta, psi)
    truth = ca.vertcat(xi, x[layout.R], D[layout.D_R])
    return {"pi": pi, "truth": truth,
            "truth_dot": ca.vertcat(time_derivative(xi, [x], [F.x_dot]), F.x_dot[layout.R],
                                    D_dot[layout.D_R]),
            "rhs": eso.eso_yaw(truth + pi, theta, psi, x[layout.Q] + qt, F.tau[layout.TAU_R],
                               F.P["kr"], F.P["m66"]),
            "N_derived": ca.vertcat(-qt * psi * ca.sin(theta), 0, -D_dot[layout.D_R]),
            "N_printed": ca.vertcat(-qt * xi, 0, -D_dot[layout.D_R]),   # Eq. (51): −q̃ ξ_r
            "syms": _plant_symbols(F) + [qt], "ranges": _PLANT_RANGES + [R_ERR], "errs": [qt]}


def _translational(F: PlantFlow, lp: np.ndarray) -> dict:
    """Eq. (18) → (52): π_p = [ξ̃p, ν̃_B, D̃p], fed with η̂ = η + η̃, q̂, r̂."""
    x, P = F.x, F.P
    t, p0, p0_dot, s0, _ = leader_flow(lp)
    pi = ca.SX.sym("pi_p", 9)
    eta_t, qt, rt = ca.SX.sym("eta_tilde", 6), ca.SX.sym("q_tilde"), ca.SX.sym("r_tilde")
    theta, psi, q, r = x[layout.THETA], x[layout.PSI], x[layout.Q], x[layout.R]
    R_BI = R_IB(psi, theta).T
    xi = ca.mtimes(R_BI, x[layout.POSITION] - p0)
    p_e_hat = x[layout.POSITION] - p0 + eta_t[0:3]
    s_hat = s0 + eta_t[3:6]
    xi_e = ca.mtimes(R_BI, p_e_hat)
    g_p = (ca.mtimes(S_BI(r + rt, q + qt, theta), xi_e) - ca.mtimes(S_BI(r, q, theta), xi)
           - ca.mtimes(R_BI, eso.p0_dot_hat(s_hat) - p0_dot))
    N_printed = ca.vertcat(g_p, ca.SX.zeros(3), -F.D_dot[layout.D_P])   # Eq. (52)
    # The innovation is ξ̂ − ξ^e, not ξ̂ − ξ: every row also carries K_k (ξ^e − ξ).
    dxi = xi_e - xi
    truth = ca.vertcat(xi, x[layout.NU_B], F.D[layout.D_P])
    return {"pi": pi, "truth": truth,
            "truth_dot": ca.vertcat(time_derivative(xi, [x, t], [F.x_dot, ca.SX(1)]),
                                    F.x_dot[layout.NU_B], F.D_dot[layout.D_P]),
            "rhs": eso.eso_translational(truth + pi, psi, theta, p_e_hat, s_hat, q + qt, r + rt,
                                         F.tau[layout.TAU_U], P["Kp1"], P["Kp2"], P["Kp3"],
                                         P["m11"]),
            "N_derived": N_printed + ca.vertcat(P["Kp1"] * dxi, P["Kp2"] * dxi, P["Kp3"] * dxi),
            "N_printed": N_printed, "syms": [t] + _plant_symbols(F) + [eta_t, qt, rt],
            "ranges": [R_T] + _PLANT_RANGES + [(-0.5, 0.5), R_ERR, R_ERR],
            "errs": [eta_t, qt, rt]}


def eso_error_dynamics(which: str, prm: np.ndarray, lp: np.ndarray) -> dict:
    """Exact error dynamics π̇ of one ESO along the plant, as CasADi expressions.

    Parameters
    ----------
    which : ``"q"`` (Eq. (13) → (48)), ``"r"`` (Eq. (14) → (51)) or ``"p"``
        (Eq. (18) → (52)).
    prm, lp : the model's and the leader's parameters.

    Returns
    -------
    dict with the symbols and their ranges, π, π̇, its Jacobian L = ∂π̇/∂π (the matrix
    of Eqs. (48), (51), (52)), the derived remainder N = π̇ − L π and the printed N, the
    model term (the ESO at π = 0 against the derivative of what it observes) and the
    parameters ``P``.
    """
    F = plant_flow(prm)
    builders = {"q": _pitch, "r": _yaw, "p": lambda F_: _translational(F_, lp)}
    if which not in builders:
        raise ValueError(f"which: unknown ESO {which!r}, allowed: q, r, p")
    E = builders[which](F)
    pi, truth, truth_dot, rhs = E["pi"], E["truth"], E["truth_dot"], E["rhs"]
    pi_dot = rhs - truth_dot
    # Model term: the first two thirds of the ESO (output and velocity rows) at zero error.
    n2 = truth.numel() * 2 // 3
    zero = ca.vertcat(pi, *E["errs"])
    model_res = ca.substitute(rhs[0:n2] - truth_dot[0:n2], zero, ca.SX.zeros(zero.numel()))
    return {"pi": pi, "pi_dot": pi_dot, "L": ca.jacobian(pi_dot, pi),
            "N_derived": E["N_derived"], "N_printed": E["N_printed"], "syms": E["syms"] + [pi],
            "ranges": E["ranges"] + [R_ERR], "model_residual": model_res, "P": F.P}


def eso_matrix(which: str, prm: np.ndarray, lp: np.ndarray) -> np.ndarray:
    """L_q, L_r or L_p as the (constant) Jacobian of the ESO error dynamics."""
    E = eso_error_dynamics(which, prm, lp)
    L = E["L"]
    if ca.depends_on(L, ca.vertcat(*[ca.vec(s) for s in E["syms"]])):
        raise ValueError(f"L_{which} is not constant: the error dynamics are not linear in π")
    return np.array(ca.DM(ca.evalf(L)))


def lyapunov_matrix(L: np.ndarray, P: np.ndarray | None = None) -> np.ndarray:
    """Q of Lᵀ Q + Q L = −P (Eq. (49)); P = I when not given."""
    P = np.eye(L.shape[0]) if P is None else P
    return scipy.linalg.solve_continuous_lyapunov(L.T, -P)
