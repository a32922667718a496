"""Derivation checks of the leader frame and the formation error (Eqs. (3)-(8)) and of
the body-frame position ξ_p (Eqs. (15)-(17)): each recomputed with CasADi from the
model's own functions and compared with the implemented and the printed form.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import leader, vehicle
from auvswarm.model.frames import R_FI, R_IB, S_BI, S_FI, Rzy
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import (Check, derivation_check, derivation_status, fmt,
    time_derivative, worst_residual)
from auvswarm.model.verification.flows import R_ANG, R_PITCH, R_POS, R_RATE, R_T, R_VEL, leader_flow

def check_eq4() -> Check:
    """Eq. (4): Ṙ^F_I = S^F_I R^F_I for R^F_I(χ0(t), υ0(t)), against both forms."""
    chi, ups, chid, upsd = (ca.SX.sym(k) for k in ("chi", "ups", "chid", "upsd"))
    R = R_FI(chi, ups)
    R_dot = time_derivative(R, [chi, ups], [chid, upsd])
    S_derived = ca.mtimes(R_dot, R.T)
    res = worst_residual(S_derived - S_FI(chid, ups, upsd), [chi, ups, chid, upsd],
                         [R_ANG, R_PITCH, R_RATE, R_RATE])
    c, s = ca.cos(ups), ca.sin(ups)
    printed = ca.vertcat(ca.horzcat(0, chid * c, -upsd), ca.horzcat(-chid * c, 0, -chid * s),
                         ca.horzcat(upsd, chid * s, 0))
    res_p = worst_residual(S_derived - printed, [chi, ups, chid, upsd],
                           [R_ANG, R_PITCH, R_RATE, R_RATE])
    st = derivation_status(max(res, res_p))
    return Check("eq4-S_FI", "(4)", "derivation", st,
                 f"S^F_I = Ṙ^F_I (R^F_I)ᵀ for R^F_I(χ0, υ0): implemented residual {fmt(res)}, "
                 f"printed matrix residual {fmt(res_p)}.", max(res, res_p),
                 {"residual": res, "printed_residual": res_p})


def _formation_setup(lp: np.ndarray) -> dict:
    """Symbols and the exact ė_p of Eq. (2) along the plant's kinematics Eq. (35)."""
    t, p0, p0_dot, s0, s0_dot = leader_flow(lp)
    p, d, nu = ca.SX.sym("p", 3), ca.SX.sym("d", 3), ca.SX.sym("nu", 3)
    theta, psi = ca.SX.sym("theta"), ca.SX.sym("psi")
    e = leader.formation_error(p, p0, d, s0)
    p_dot = vehicle.kinematics(ca.vertcat(p, theta, psi), ca.vertcat(nu, 0, 0))[layout.POSITION]
    e_dot = time_derivative(e, [p, t], [p_dot, ca.SX(1)])
    syms = [t, p, d, nu, theta, psi]
    ranges = [R_T, R_POS, R_POS, R_VEL, R_PITCH, R_ANG]
    return dict(t=t, p0=p0, p0_dot=p0_dot, s0=s0, s0_dot=s0_dot, p=p, d=d, nu=nu,
                theta=theta, psi=psi, e=e, p_dot=p_dot, e_dot=e_dot, syms=syms,
                ranges=ranges)


def check_eq5(lp: np.ndarray) -> Check:
    """Eq. (5): ė_p = S^F_I e_p + R^F_I ṗ − ν0, and R^F_I ṗ0 = [U0, 0, 0] (Eq. (3))."""
    F = _formation_setup(lp)
    S = S_FI(F["s0_dot"][0], F["s0"][1], F["s0_dot"][1])
    R = R_FI(F["s0"][0], F["s0"][1])
    nu0 = ca.vertcat(F["s0"][2], 0, 0)
    form5 = ca.mtimes(S, F["e"]) + ca.mtimes(R, F["p_dot"]) - nu0
    res = worst_residual(ca.vertcat(F["e_dot"] - form5, ca.mtimes(R, F["p0_dot"]) - nu0),
                         F["syms"], F["ranges"])
    return derivation_check(
        "eq5-formation-error-rate", "(5)", res,
        "ė_p of Eq. (2) along Eq. (35) and the leader path vs S^F_I e_p + R^F_I ṗ_i − ν0")


def _wind_angles(R_FB_full: ca.SX) -> tuple[ca.SX, ca.SX]:
    """ψ_e, θ_e of Eq. (7): the body x axis in {F} is [cψe cθe, sψe cθe, −sθe]."""
    x = R_FB_full[:, 0]
    return ca.atan2(x[1], x[0]), ca.asin(-x[2])


def check_eq7_8(lp: np.ndarray) -> tuple[Check, Check]:
    """Eqs. (7), (8): ė_p = S e + R^F_B(ψe, θe) ν_W − ν0 + f_p and its components.

    R^F_I R^I_B has three degrees of freedom and is in general not Rz(ψe) Ry(θe); only
    its first column enters R^F_B ν_W (ν_W = [U, 0, 0]), so Eq. (7) holds with ψe, θe
    taken from the body x axis in {F}. The detail reports the matrix mismatch too.
    """
    F = _formation_setup(lp)
    chi, ups, U0 = F["s0"][0], F["s0"][1], F["s0"][2]
    chid, upsd = F["s0_dot"][0], F["s0_dot"][1]
    R = R_FI(chi, ups)
    RB = R_IB(F["psi"], F["theta"])
    RFB = ca.mtimes(R, RB)
    psi_e, theta_e = _wind_angles(RFB)
    U = ca.norm_2(F["nu"])
    nu_W = ca.vertcat(U, 0, 0)
    f_p = ca.mtimes(RFB, F["nu"] - nu_W)
    S = S_FI(chid, ups, upsd)
    nu0 = ca.vertcat(U0, 0, 0)
    form7 = ca.mtimes(S, F["e"]) + ca.mtimes(Rzy(psi_e, theta_e), nu_W) - nu0 + f_p
    res7 = worst_residual(F["e_dot"] - form7, F["syms"], F["ranges"])
    mismatch = worst_residual(Rzy(psi_e, theta_e) - RFB, F["syms"], F["ranges"])
    ex, ey, ez = F["e"][0], F["e"][1], F["e"][2]
    form8 = ca.vertcat(
        ey * chid * ca.cos(ups) - ez * upsd + U * ca.cos(psi_e) * ca.cos(theta_e) - U0 + f_p[0],
        -ex * chid * ca.cos(ups) - ez * chid * ca.sin(ups)
        + U * ca.sin(psi_e) * ca.cos(theta_e) + f_p[1],
        ex * upsd + ey * chid * ca.sin(ups) - U * ca.sin(theta_e) + f_p[2])
    res8 = worst_residual(F["e_dot"] - form8, F["syms"], F["ranges"])
    c7 = derivation_check(
        "eq7-wind-frame", "(7)", res7,
        "ė_p vs S e_p + R^F_B(ψe, θe) ν_W − ν0 + f_p, ψe, θe from the body x axis in {F} "
        f"(the full matrices R^F_B(ψe, θe) and R^F_I R^I_B differ by up to {fmt(mismatch)}: "
        "only their first columns agree, which is all Eq. (7) uses)")
    c8 = derivation_check(
        "eq8-componentwise", "(8)", res8,
        "ė_p vs the printed componentwise Eq. (8) with f_p, U, ψe, θe")
    return c7, c8


def check_eq16_17(lp: np.ndarray, prm: np.ndarray) -> Check:
    """Eqs. (15)-(17): ξ̇p = S^B_I(r, q, θ) ξp + ν_B − R^B_I ṗ0 along Eq. (35)."""
    t, p0, p0_dot, _, _ = leader_flow(lp)
    x = ca.SX.sym("x", layout.NX)
    theta, psi, q, r = x[layout.THETA], x[layout.PSI], x[layout.Q], x[layout.R]
    R_BI = R_IB(psi, theta).T
    xi = ca.mtimes(R_BI, x[layout.POSITION] - p0)
    nu = x[layout.NU]
    # ξ_p depends on the pose only: the velocity rows of ẋ do not enter.
    x_dot = ca.vertcat(vehicle.kinematics(x[layout.POSE], nu), ca.SX.zeros(nu.numel()))
    xi_dot = time_derivative(xi, [x, t], [x_dot, ca.SX(1)])
    form16 = ca.mtimes(S_BI(r, q, theta), xi) + x[layout.NU_B] - ca.mtimes(R_BI, p0_dot)
    # Eq. (17) as printed, typed in.
    tt = r * ca.tan(theta)
    printed17 = ca.vertcat(ca.horzcat(0, r, -q), ca.horzcat(-r, 0, -tt), ca.horzcat(q, tt, 0))
    syms, ranges = [t, x], [R_T, layout.X_BOX]
    res16 = worst_residual(xi_dot - form16, syms, ranges)
    res17 = worst_residual(S_BI(r, q, theta) - printed17, syms, ranges)
    res = max(res16, res17)
    return derivation_check(
        "eq16-17-xi_p", "(16), (17)", res,
        f"ξ̇p of Eq. (15) along Eq. (35) vs Eq. (16) with S^B_I (residual {fmt(res16)}); "
        f"implemented S^B_I vs printed Eq. (17) (residual {fmt(res17)})")
