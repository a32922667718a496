"""Derivation checks of the cascaded ESOs: their model terms (Eqs. (13), (14), (18)),
their error dynamics against the printed L and N (Eqs. (48), (51), (52)) and the
reading of Table I's gains (Kp3).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import eso
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import (Check, derivation_check, fmt, symbolic_parameters,
    time_derivative, worst_residual)
from auvswarm.model.verification.eso_matrices import eso_error_dynamics, eso_matrix
from auvswarm.model.verification.flows import plant_flow


def check_eso_model(which: str, prm: np.ndarray, lp: np.ndarray) -> Check:
    """Eqs. (13), (14), (18): at zero error the ESO reproduces the observed derivative.

    For Eq. (14) the printed model term −q̂ ξ_r is evaluated beside the implemented
    −q̂ ψ sin θ (d/dt ψ cos θ = r − q ψ sin θ by Eq. (35)).
    """
    E = eso_error_dynamics(which, prm, lp)
    syms, ranges = E["syms"], E["ranges"]
    res = worst_residual(E["model_residual"], syms, ranges)
    eq = {"q": "(13)", "r": "(14)", "p": "(18)"}[which]
    what = {"q": "pitch ESO at (θ̂, q̂, D̂q) = (θ, q, Dq) vs (θ̇, q̇) of Eqs. (35), (1)",
            "r": "yaw ESO at (ξ̂r, r̂, D̂r) = (ξr, r, Dr), q̂ = q, vs (ξ̇r, ṙ)",
            "p": "translational ESO at the truth, η̂ = η, vs (ξ̇p, ν̇_B) of Eq. (16)"}[which]
    if which != "r":
        return derivation_check(f"eq{eq[1:3]}-eso-model", eq, res, what)
    F = plant_flow(prm)
    x = F.x
    xi = eso.xi_r(x[layout.THETA], x[layout.PSI])
    printed = x[layout.R] - x[layout.Q] * xi               # Eq. (14) as printed
    res_p = worst_residual(printed - time_derivative(xi, [x], [F.x_dot]), [x], [layout.X_BOX])
    return derivation_check(
        "eq14-eso-model", eq, res, what, res_p,
        "ξ̇r = r − q ξr = r − q ψ cos θ (derived: r − q ψ sin θ)")


def check_eso_error(which: str, prm: np.ndarray, lp: np.ndarray) -> Check:
    """Eqs. (48), (51), (52): π̇ = L π + N, L the Jacobian, against the printed L and N."""
    E = eso_error_dynamics(which, prm, lp)
    P = E["P"]
    k = {"q": P["kq"], "r": P["kr"]}.get(which)
    if which == "p":
        Ks = [P["Kp1"], P["Kp2"], P["Kp3"]]
        I3 = ca.SX.eye(3)
        Lp = ca.vertcat(ca.horzcat(-ca.diag(Ks[0]), I3, ca.SX(3, 3)),
                        ca.horzcat(-ca.diag(Ks[1]), ca.SX(3, 3), I3),
                        ca.horzcat(-ca.diag(Ks[2]), ca.SX(3, 6)))
    else:
        Lp = ca.vertcat(ca.horzcat(-k[0], 1, 0), ca.horzcat(-k[1], 0, 1), ca.horzcat(-k[2], 0, 0))
    pi = E["pi"]
    res_L = worst_residual(E["L"] - Lp, E["syms"], E["ranges"])
    res = worst_residual(E["pi_dot"] - ca.mtimes(Lp, pi) - E["N_derived"], E["syms"],
                         E["ranges"])
    res_p = worst_residual(E["pi_dot"] - ca.mtimes(Lp, pi) - E["N_printed"], E["syms"],
                           E["ranges"])
    eq = {"q": "(48)", "r": "(51)", "p": "(52)"}[which]
    what = (f"ESO error dynamics π̇_{which} = L_{which} π_{which} + N_{which} "
            f"(Jacobian vs printed L_{which}: residual {fmt(res_L)}; derived N")
    if which == "q":
        return derivation_check(
            "eq48-eso-pitch-error", eq, max(res, res_L, res_p),
            what + " = printed N_q = [0, 0, −Ḋq])")
    if which == "r":
        return derivation_check(
            "eq51-eso-yaw-error", eq, max(res, res_L), what +
            " = [−q̃ ψ sin θ, 0, −Ḋr]; the print also writes L_r π_qi for L_r π_ri)",
            res_p, "N_r = [−q̃ ξr, 0, −Ḋr]")
    return derivation_check(
        "eq52-eso-translational-error", eq, max(res, res_L), what +
        " = [g_p + Kp1 (ξ^e_p − ξp), Kp2 (ξ^e_p − ξp), Kp3 (ξ^e_p − ξp) − Ḋp]: the "
        "innovation of Eq. (18) is ξ̂p − ξ^e_p, not ξ̂p − ξp; the print also writes "
        "L_p π_qi for L_p π_pi)", res_p,
        "N_p = [g_p, 0, −Ḋp] (exact only when η̃_p = 0)")


def check_table1_Kp3(prm: np.ndarray, lp: np.ndarray) -> Check:
    """Table I lists "Kp1" twice; the second (diag 1200) can only be Kp3 of Eq. (18)."""
    P = symbolic_parameters(prm)
    k = [float(ca.evalf(P[n][0])) for n in ("Kp1", "Kp2", "Kp3")]
    eig = np.linalg.eigvals(eso_matrix("p", prm, lp))
    hurwitz = bool(np.all(eig.real < 0))
    # Read literally, Kp1 = 1200 overrides 60 and Kp3 is undefined: no L_p can be formed.
    status = "differs_from_print" if hurwitz else "fail"
    return Check("table1-Kp3", "Table I", "derivation", status,
                 f"Table I's second 'Kp1 = diag(1200, ...)' read as Kp3: (Kp1, Kp2, Kp3) = "
                 f"({k[0]:g}, {k[1]:g}, {k[2]:g}); L_p Hurwitz: {hurwitz} (max Re λ = "
                 f"{fmt(eig.real.max())}, k1 k2 − k3 = {fmt(k[0] * k[1] - k[2])}); read "
                 "literally Kp3 is missing and L_p of Eq. (52) cannot be formed.",
                 float(eig.real.max()), {"gains": k, "max_real_eig": float(eig.real.max())})
