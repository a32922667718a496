"""Derivation checks of the guidance (Eqs. (20)-(26), (67), (69)): the LOS auxiliary
terms solve the compensation condition, the desired attitude inverts Eq. (23), Δ_i and
the resultant surge speed.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import guidance
from auvswarm.model.frames import R_FI, R_IB, Rzy
from auvswarm.model.verification.common import (Check, derivation_check, derivation_status, fmt,
    symbolic_parameters, worst_residual)
from auvswarm.model.verification.flows import R_ANG, R_POS


def _exact_guidance(prm: np.ndarray) -> dict[str, ca.SX]:
    """Guidance parameters with the project's regularizations switched off (U_ε = 0,
    |γ| ≤ 0.99) so that the algebra of Eqs. (21)-(22) is tested exactly."""
    P = dict(symbolic_parameters(prm))
    P["U_eps"] = ca.SX(0.0)
    P["gamma_max"] = ca.SX(0.99)
    return P


def check_eq22_67(prm: np.ndarray) -> Check:
    """Eq. (22) solves the compensation condition Eq. (67): Û δy/Δz = f̂y and
    Û δz/(Δi Δy) = f̂z, with Δz and Δi of Eqs. (21), (26)."""
    P = _exact_guidance(prm)
    e = ca.SX.sym("e_hat", 3)
    U, gy, gz = ca.SX.sym("U"), ca.SX.sym("gy"), ca.SX.sym("gz")
    f = ca.vertcat(0, gy * U, gz * U)
    L = guidance.los(e, U, f, P)
    Dy = P["Delta_y"]
    Dz = ca.sqrt(Dy**2 + (e[1] + L["delta_y"]) ** 2)
    res_expr = ca.vertcat(U * L["delta_y"] / Dz - f[1],
                          U * L["delta_z"] / (L["Delta_i"] * Dy) - f[2])
    res = worst_residual(res_expr, [e, U, gy, gz], [R_POS, (0.1, 4.0), (-0.9, 0.9), (-0.9, 0.9)])
    return derivation_check(
        "eq22-solves-67", "(22), (67)", res,
        "δy, δz of Eq. (22) in Û δy/Δz = f̂y, Û δz/(Δi Δy) = f̂z (|γ| < 0.9, U_ε = 0)")


def check_eq26_Delta(prm: np.ndarray) -> Check:
    """The identity behind Δ_i of Eq. (26): cos ψ^d_e cos θ^d_e = 1/Δ_i (Eq. (21))."""
    P = _exact_guidance(prm)
    e = ca.SX.sym("e_hat", 3)
    U, gy, gz = ca.SX.sym("U"), ca.SX.sym("gy"), ca.SX.sym("gz")
    L = guidance.los(e, U, ca.vertcat(0, gy * U, gz * U), P)
    res = worst_residual(ca.cos(L["psi_e_d"]) * ca.cos(L["theta_e_d"]) - 1 / L["Delta_i"],
                         [e, U, gy, gz], [R_POS, (0.1, 4.0), (-0.9, 0.9), (-0.9, 0.9)])
    return derivation_check("eq26-Delta_i", "(21), (26)", res, "cos ψ^d_e cos θ^d_e − 1/Δ_i")


def check_eq69() -> Check:
    """Eq. (69): u = U cos α cos β, so U_d = u_d/(cos α cos β) is the resultant speed that
    the surge command of Eq. (26) asks for (α, β of guidance.attack_sideslip, u > U_ε)."""
    nu = ca.SX.sym("nu", 3)
    alpha, beta = guidance.attack_sideslip(nu, 0.0)
    res = worst_residual(nu[0] - ca.norm_2(nu) * ca.cos(alpha) * ca.cos(beta), [nu],
                         [(np.array([0.05, -4, -4]), np.array([4, 4, 4]))])
    return derivation_check(
        "eq69-surge-resultant", "(26), (69)", res,
        "u − U cos α cos β for the implemented attack and sideslip angles (u > 0)")


def check_eq24_25() -> Check:
    """Eqs. (24)-(25) invert Eq. (23): the body x axis of R^F_I(χ̂, υ̂) R^I_B(ψd, θd)
    equals that of R^F_B(ψ^d_e, θ^d_e); the printed component formulas agree."""
    pe, te, chi, ups = (ca.SX.sym(k) for k in ("psi_e", "theta_e", "chi", "ups"))
    s_hat = ca.vertcat(chi, ups, 1.0)
    th, ps = guidance.desired_attitude(pe, te, s_hat)
    lhs = ca.mtimes(ca.mtimes(R_FI(chi, ups), R_IB(ps, th)), ca.DM([1, 0, 0]))
    rhs = ca.mtimes(Rzy(pe, te), ca.DM([1, 0, 0]))
    syms, ranges = [pe, te, chi, ups], [(-1.2, 1.2), (-1.2, 1.2), R_ANG, (-1.0, 1.0)]
    res = worst_residual(lhs - rhs, syms, ranges)
    # Eqs. (24), (25) as printed.
    cp, sp, ct, st = ca.cos(pe), ca.sin(pe), ca.cos(te), ca.sin(te)
    th_p = ca.asin(ca.sin(ups) * ct * cp + ca.cos(ups) * st)
    ydy = (ca.sin(chi) * ca.cos(ups) * cp * ct + ca.cos(chi) * sp * ct
           - ca.sin(chi) * ca.sin(ups) * st)
    ydx = (ca.cos(chi) * ca.cos(ups) * cp * ct - ca.sin(chi) * sp * ct
           - ca.cos(chi) * ca.sin(ups) * st)
    ps_p = ca.atan2(ydy, ydx)
    d_ps = ps - ps_p
    res_p = worst_residual(ca.vertcat(th - th_p, ca.sin(d_ps), 1 - ca.cos(d_ps)), syms, ranges)
    st_ = derivation_status(max(res, res_p))
    return Check("eq24-25-inverse", "(23)-(25)", "derivation", st_,
                 f"first column of R^F_I(χ̂, υ̂) R^I_B(ψd, θd) vs R^F_B(ψ^d_e, θ^d_e): worst "
                 f"residual {fmt(res)}; implemented θd, ψd vs printed Eqs. (24)-(25): "
                 f"{fmt(res_p)} (the full matrices differ by a roll about the body x axis, "
                 "which two angles cannot remove).", max(res, res_p),
                 {"residual": res, "printed_residual": res_p})
