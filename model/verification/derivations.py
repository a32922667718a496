"""Derivation checks (kind ``derivation``): every equation the paper derives from others,
recomputed with CasADi from the model's own functions and compared with them.

Each function returns a :class:`~auvswarm.model.checks_common.Check`. Identities are
evaluated on seeded random samples (CasADi cannot simplify trigonometric identities) and
the worst absolute residual is reported. Where the printed equation differs from the
derivation, the printed form is typed in here (and only here) and its residual reported
beside the implemented one: status ``differs_from_print``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .. import eso, guidance, leader, observer, params, vehicle
from .common import TOL, Check, fmt, time_derivative, worst_residual
from ..frames import R_FI, R_IB, S_BI, S_FI, Rzy

PI = float(np.pi)
# Sampling ranges: attitudes away from the θ = ±π/2 singularity of Eq. (35), velocities
# a little beyond the physical bounds of Sec. VI.
R_ANG = (-PI, PI)
R_PITCH = (-1.2, 1.2)
R_VEL = (-4.0, 4.0)
R_RATE = (-0.6, 0.6)
R_POS = (-20.0, 20.0)
R_T = (0.0, 100.0)
#: Plant state box [x, y, z, θ, ψ, u, v, w, q, r] (per-entry low, high).
X_BOX = (np.array([-20, -20, -20, -1.2, -PI, -4, -4, -4, -0.6, -0.6]),
         np.array([20, 20, 20, 1.2, PI, 4, 4, 4, 0.6, 0.6]))


def _status(res: float, printed: float | None = None) -> str:
    if res >= TOL:
        return "fail"
    if printed is not None and printed > 1e-6:
        return "differs_from_print"
    return "pass"


def _rec(id_: str, eq: str, res: float, what: str, printed: float | None = None,
         printed_form: str = "") -> Check:
    status = _status(res, printed)
    detail = f"{what}: worst residual {fmt(res)} over the samples"
    nums = {"residual": res}
    if printed is not None:
        nums["printed_residual"] = printed
        detail += f"; printed form {printed_form}: worst residual {fmt(printed)}"
    return Check(id_, eq, "derivation", status, detail + ".", res, nums)


def _P(prm: np.ndarray) -> dict[str, ca.SX]:
    return params.unpack(ca.SX(ca.DM(prm)))


def _leader_flow(lp: np.ndarray):
    """Symbol t and the leader's p0, ṗ0, s0, ṡ0 at t (Eq. (3), exact derivatives)."""
    t = ca.SX.sym("t")
    p0, p0_dot, s0, s0_dot = leader.leader_function()(t, ca.DM(lp))
    return t, p0, p0_dot, s0, s0_dot


# --- Eqs. (3)-(8): the leader frame and the formation error ---------------------------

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
    st = _status(max(res, res_p))
    return Check("eq4-S_FI", "(4)", "derivation", st,
                 f"S^F_I = Ṙ^F_I (R^F_I)ᵀ for R^F_I(χ0, υ0): implemented residual {fmt(res)}, "
                 f"printed matrix residual {fmt(res_p)}.", max(res, res_p),
                 {"residual": res, "printed_residual": res_p})


def _formation_setup(lp: np.ndarray):
    """Symbols and the exact ė_p of Eq. (2) along the plant's kinematics Eq. (35)."""
    t, p0, p0_dot, s0, s0_dot = _leader_flow(lp)
    p, d, nu = ca.SX.sym("p", 3), ca.SX.sym("d", 3), ca.SX.sym("nu", 3)
    theta, psi = ca.SX.sym("theta"), ca.SX.sym("psi")
    e = leader.formation_error(p, p0, d, s0)
    p_dot = vehicle.kinematics(ca.vertcat(p, theta, psi), ca.vertcat(nu, 0, 0))[0:3]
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
    return _rec("eq5-formation-error-rate", "(5)", res,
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
    c7 = _rec("eq7-wind-frame", "(7)", res7,
              "ė_p vs S e_p + R^F_B(ψe, θe) ν_W − ν0 + f_p, ψe, θe from the body x axis in {F} "
              f"(the full matrices R^F_B(ψe, θe) and R^F_I R^I_B differ by up to {fmt(mismatch)}: "
              "only their first columns agree, which is all Eq. (7) uses)")
    c8 = _rec("eq8-componentwise", "(8)", res8,
              "ė_p vs the printed componentwise Eq. (8) with f_p, U, ψe, θe")
    return c7, c8


def check_eq16_17(lp: np.ndarray, prm: np.ndarray) -> Check:
    """Eqs. (15)-(17): ξ̇p = S^B_I(r, q, θ) ξp + ν_B − R^B_I ṗ0 along Eq. (35)."""
    t, p0, p0_dot, _, _ = _leader_flow(lp)
    x = ca.SX.sym("x", vehicle.NX)
    theta, psi, q, r = x[3], x[4], x[8], x[9]
    R_BI = R_IB(psi, theta).T
    xi = ca.mtimes(R_BI, x[0:3] - p0)
    x_dot = ca.vertcat(vehicle.kinematics(x[0:5], x[5:10]), ca.SX.zeros(5))
    xi_dot = time_derivative(xi, [x, t], [x_dot, ca.SX(1)])
    form16 = ca.mtimes(S_BI(r, q, theta), xi) + x[5:8] - ca.mtimes(R_BI, p0_dot)
    # Eq. (17) as printed, typed in.
    tt = r * ca.tan(theta)
    printed17 = ca.vertcat(ca.horzcat(0, r, -q), ca.horzcat(-r, 0, -tt), ca.horzcat(q, tt, 0))
    syms, ranges = [t, x], [R_T, X_BOX]
    res16 = worst_residual(xi_dot - form16, syms, ranges)
    res17 = worst_residual(S_BI(r, q, theta) - printed17, syms, ranges)
    res = max(res16, res17)
    return _rec("eq16-17-xi_p", "(16), (17)", res,
                f"ξ̇p of Eq. (15) along Eq. (35) vs Eq. (16) with S^B_I (residual {fmt(res16)}); "
                f"implemented S^B_I vs printed Eq. (17) (residual {fmt(res17)})")



# --- Eqs. (13), (14), (18) and their error dynamics (48), (51), (52) -------------------

def _plant_flow(prm: np.ndarray):
    """Plant symbols with unsaturated torques: x, τ, d, ẋ, D = F + d and Ḋ (d held)."""
    P = _P(prm)
    x, tau, d = ca.SX.sym("x", vehicle.NX), ca.SX.sym("tau", 3), ca.SX.sym("d", 5)
    x_dot, D, _ = vehicle.plant(x, tau, d, P)
    # The disturbance is held between draws (setup.md), so Ḋ = ∂F/∂x ẋ there.
    D_dot = time_derivative(D, [x], [x_dot])
    return P, x, tau, d, x_dot, D, D_dot


TAU_R = (-600.0, 600.0)     # inside ±τ̄: the actuators' saturation is inactive
D_R = (-0.2, 0.2)           # the disturbance bound of Sec. VI
ERR_R = (-1.0, 1.0)         # estimation errors


def eso_error_dynamics(which: str, prm: np.ndarray, lp: np.ndarray) -> dict:
    """Exact error dynamics π̇ of one ESO along the plant, as CasADi expressions.

    ``which`` is ``"q"`` (Eq. (13) → (48)), ``"r"`` (Eq. (14) → (51)) or ``"p"``
    (Eq. (18) → (52)). The ESO runs on the estimate = truth + π, fed with the other
    layers' estimates (q̂ = q + q̃, r̂ = r + r̃, η̂ = η + η̃). Returns the symbols, π̇, its
    Jacobian L = ∂π̇/∂π (the matrix of Eqs. (48), (51), (52)), the derived remainder
    N = π̇ − L π and the printed N, plus the model terms (the ESO at π = 0 against
    the derivative of what it observes).
    """
    P, x, tau, d, x_dot, D, D_dot = _plant_flow(prm)
    theta, psi = x[3], x[4]
    q, r = x[8], x[9]
    syms = [x, tau, d]
    ranges = [X_BOX, TAU_R, D_R]
    errs: list[ca.SX] = []          # the other layers' estimation errors
    if which == "q":
        pi = ca.SX.sym("pi_q", 3)
        truth = ca.vertcat(theta, q, D[3])
        truth_dot = ca.vertcat(x_dot[3], x_dot[8], D_dot[3])
        rhs = eso.eso_pitch(truth + pi, theta, tau[1], P["kq"], P["m55"])
        N_derived = ca.vertcat(0, 0, -D_dot[3])
        N_printed = N_derived
    elif which == "r":
        pi, qt = ca.SX.sym("pi_r", 3), ca.SX.sym("q_tilde")
        xi = eso.xi_r(theta, psi)
        truth = ca.vertcat(xi, r, D[4])
        truth_dot = ca.vertcat(time_derivative(xi, [x], [x_dot]), x_dot[9], D_dot[4])
        rhs = eso.eso_yaw(truth + pi, theta, psi, q + qt, tau[2], P["kr"], P["m66"])
        N_derived = ca.vertcat(-qt * psi * ca.sin(theta), 0, -D_dot[4])
        N_printed = ca.vertcat(-qt * xi, 0, -D_dot[4])       # Eq. (51): −q̃ ξ_r
        syms, ranges, errs = syms + [qt], ranges + [ERR_R], [qt]
    elif which == "p":
        t, p0, p0_dot, s0, _ = _leader_flow(lp)
        pi = ca.SX.sym("pi_p", 9)
        eta_t, qt, rt = ca.SX.sym("eta_tilde", 6), ca.SX.sym("q_tilde"), ca.SX.sym("r_tilde")
        R_BI = R_IB(psi, theta).T
        xi = ca.mtimes(R_BI, x[0:3] - p0)
        p_e_hat = x[0:3] - p0 + eta_t[0:3]
        s_hat = s0 + eta_t[3:6]
        xi_e = ca.mtimes(R_BI, p_e_hat)
        truth = ca.vertcat(xi, x[5:8], D[0:3])
        truth_dot = ca.vertcat(time_derivative(xi, [x, t], [x_dot, ca.SX(1)]), x_dot[5:8],
                               D_dot[0:3])
        rhs = eso.eso_translational(truth + pi, psi, theta, p_e_hat, s_hat, q + qt, r + rt,
                                    tau[0], P["Kp1"], P["Kp2"], P["Kp3"], P["m11"])
        g_p = (ca.mtimes(S_BI(r + rt, q + qt, theta), xi_e) - ca.mtimes(S_BI(r, q, theta), xi)
               - ca.mtimes(R_BI, eso.p0_dot_hat(s_hat) - p0_dot))
        N_printed = ca.vertcat(g_p, ca.SX.zeros(3), -D_dot[0:3])   # Eq. (52)
        # The innovation is ξ̂ − ξ^e, not ξ̂ − ξ: every row also carries K_k (ξ^e − ξ).
        dxi = xi_e - xi
        N_derived = N_printed + ca.vertcat(P["Kp1"] * dxi, P["Kp2"] * dxi, P["Kp3"] * dxi)
        syms = [t] + syms + [eta_t, qt, rt]
        ranges = [R_T] + ranges + [(-0.5, 0.5), ERR_R, ERR_R]
        errs = [eta_t, qt, rt]
    else:
        raise ValueError(f"which: unknown ESO {which!r}, allowed: q, r, p")
    pi_dot = rhs - truth_dot
    L = ca.jacobian(pi_dot, pi)
    # Model term: the first two thirds of the ESO (output and velocity rows) at zero error.
    n2 = truth.numel() * 2 // 3
    zero = ca.vertcat(pi, *errs)
    model_res = ca.substitute(rhs[0:n2] - truth_dot[0:n2], zero, ca.SX.zeros(zero.numel()))
    return {"pi": pi, "pi_dot": pi_dot, "L": L, "N_derived": N_derived,
            "N_printed": N_printed, "syms": syms + [pi], "ranges": ranges + [ERR_R],
            "model_residual": model_res, "P": P}


def eso_matrix(which: str, prm: np.ndarray, lp: np.ndarray) -> np.ndarray:
    """L_q, L_r or L_p as the (constant) Jacobian of the ESO error dynamics."""
    E = eso_error_dynamics(which, prm, lp)
    L = E["L"]
    if ca.depends_on(L, ca.vertcat(*[ca.vec(s) for s in E["syms"]])):
        raise ValueError(f"L_{which} is not constant: the error dynamics are not linear in π")
    return np.array(ca.DM(ca.evalf(L)))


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
        return _rec(f"eq{eq[1:3]}-eso-model", eq, res, what)
    P, x, tau, d, x_dot, D, D_dot = _plant_flow(prm)
    theta, psi, q, r = x[3], x[4], x[8], x[9]
    xi = eso.xi_r(theta, psi)
    printed = r - q * xi                                   # Eq. (14) as printed
    res_p = worst_residual(printed - time_derivative(xi, [x], [x_dot]), [x], [X_BOX])
    return _rec("eq14-eso-model", eq, res, what, res_p,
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
        return _rec("eq48-eso-pitch-error", eq, max(res, res_L, res_p),
                    what + " = printed N_q = [0, 0, −Ḋq])")
    if which == "r":
        return _rec("eq51-eso-yaw-error", eq, max(res, res_L), what +
                    " = [−q̃ ψ sin θ, 0, −Ḋr]; the print also writes L_r π_qi for L_r π_ri)",
                    res_p, "N_r = [−q̃ ξr, 0, −Ḋr]")
    return _rec("eq52-eso-translational-error", eq, max(res, res_L), what +
                " = [g_p + Kp1 (ξ^e_p − ξp), Kp2 (ξ^e_p − ξp), Kp3 (ξ^e_p − ξp) − Ḋp]: the "
                "innovation of Eq. (18) is ξ̂p − ξ^e_p, not ξ̂p − ξp; the print also writes "
                "L_p π_qi for L_p π_pi)", res_p,
                "N_p = [g_p, 0, −Ḋp] (exact only when η̃_p = 0)")


# --- Eqs. (20)-(26), (67): guidance -----------------------------------------------------

def _exact_guidance(prm: np.ndarray) -> dict[str, ca.SX]:
    """Guidance parameters with the project's regularizations switched off (U_ε = 0,
    |γ| ≤ 0.99) so that the algebra of Eqs. (21)-(22) is tested exactly."""
    P = dict(_P(prm))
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
    return _rec("eq22-solves-67", "(22), (67)", res,
                "δy, δz of Eq. (22) in Û δy/Δz = f̂y, Û δz/(Δi Δy) = f̂z (|γ| < 0.9, U_ε = 0)")


def check_eq26_Delta(prm: np.ndarray) -> Check:
    """The identity behind Δ_i of Eq. (26): cos ψ^d_e cos θ^d_e = 1/Δ_i (Eq. (21))."""
    P = _exact_guidance(prm)
    e = ca.SX.sym("e_hat", 3)
    U, gy, gz = ca.SX.sym("U"), ca.SX.sym("gy"), ca.SX.sym("gz")
    L = guidance.los(e, U, ca.vertcat(0, gy * U, gz * U), P)
    res = worst_residual(ca.cos(L["psi_e_d"]) * ca.cos(L["theta_e_d"]) - 1 / L["Delta_i"],
                         [e, U, gy, gz], [R_POS, (0.1, 4.0), (-0.9, 0.9), (-0.9, 0.9)])
    return _rec("eq26-Delta_i", "(21), (26)", res, "cos ψ^d_e cos θ^d_e − 1/Δ_i")


def check_eq69() -> Check:
    """Eq. (69): u = U cos α cos β, so U_d = u_d/(cos α cos β) is the resultant speed that
    the surge command of Eq. (26) asks for (α, β of guidance.attack_sideslip, u > U_ε)."""
    nu = ca.SX.sym("nu", 3)
    alpha, beta = guidance.attack_sideslip(nu, 0.0)
    res = worst_residual(nu[0] - ca.norm_2(nu) * ca.cos(alpha) * ca.cos(beta), [nu],
                         [(np.array([0.05, -4, -4]), np.array([4, 4, 4]))])
    return _rec("eq69-surge-resultant", "(26), (69)", res,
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
    st_ = _status(max(res, res_p))
    return Check("eq24-25-inverse", "(23)-(25)", "derivation", st_,
                 f"first column of R^F_I(χ̂, υ̂) R^I_B(ψd, θd) vs R^F_B(ψ^d_e, θ^d_e): worst "
                 f"residual {fmt(res)}; implemented θd, ψd vs printed Eqs. (24)-(25): "
                 f"{fmt(res_p)} (the full matrices differ by a roll about the body x axis, "
                 "which two angles cannot remove).", max(res, res_p),
                 {"residual": res, "printed_residual": res_p})


# --- Eqs. (11), (12), (37)-(39): the distributed observer ------------------------------

#: A fixed test topology for the observer identities (4 followers, a path F1-F2-F3-F4
#: plus the cycle edge F4-F1, leader at F2 and F3): nothing in the identities depends on it.
_A_TEST = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 1], [1, 0, 1, 0]], dtype=float)
_B_TEST = np.array([0.0, 1.0, 1.0, 0.0])


def _observer_setup(prm: np.ndarray, A: np.ndarray = _A_TEST, b: np.ndarray = _B_TEST) -> dict:
    P = _P(prm)
    n = A.shape[0]
    Eh = ca.SX.sym("eta_hat", 6, n)
    Pp, Pd = ca.SX.sym("p", 3, n), ca.SX.sym("p_dot", 3, n)
    p0, p0d, s0, s0d = (ca.SX.sym(k, 3) for k in ("p0", "p0_dot", "s0", "s0_dot"))
    Ad = ca.DM(A)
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
    del Ad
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
    return _rec("eq38-observer-error", "(38), (39)", res,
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
    return Check("eq37-kron-I6", "(37)", "derivation", _status(res, float("inf")),
                 f"μ_η of Eq. (11) vs (H_σ ⊗ I_6) η̃0: worst residual {fmt(res)}; printed "
                 f"P_σ = H_σ ⊗ I_5 is {5 * n}×{5 * n} and cannot multiply η̃0 ∈ R^{6 * n} "
                 "(η = [p_e, χ0, υ0, U0] has 6 components): read I_6.", res,
                 {"residual": res, "printed_residual": "not conformable"})


# --- Eqs. (1), (36): the plant ---------------------------------------------------------

def kirchhoff_F(x: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """F_(·) of Eq. (1) derived from M ν̇ + C(ν) ν + D ν + g(η) = τ.

    Diagonal M = diag(m11, m22, m33, m44, m55, m66), Kirchhoff's C(ν) ν =
    [ω × M_v v; v × M_v v + ω × M_ω ω], linear damping, restoring pitch moment
    G h sin θ; roll removed (p = 0, φ = 0), so the roll row is dropped.
    """
    theta = x[3]
    v = x[5:8]
    omega = ca.vertcat(0, x[8], x[9])
    Mv = ca.vertcat(P["m11"], P["m22"], P["m33"])
    Mw = ca.vertcat(0, P["m55"], P["m66"])     # m44 multiplies p = 0
    force = -ca.cross(omega, Mv * v) - ca.vertcat(P["d11"], P["d22"], P["d33"]) * v
    moment = (-ca.cross(v, Mv * v) - ca.cross(omega, Mw * omega)
              - ca.vertcat(0, P["d55"] * x[8] + P["Gh"] * ca.sin(theta), P["d66"] * x[9]))
    acc = ca.vertcat(force / Mv, moment[1] / P["m55"], moment[2] / P["m66"])
    return acc


def printed_F36(x: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """Eq. (36) exactly as printed (yaw coupling (m11 − m22) u w / m66)."""
    theta, u, v, w, q, r = x[3], x[5], x[6], x[7], x[8], x[9]
    m11, m22, m33, m55, m66 = P["m11"], P["m22"], P["m33"], P["m55"], P["m66"]
    return ca.vertcat(
        m22 / m11 * v * r - m33 / m11 * w * q - P["d11"] / m11 * u,
        -m11 / m22 * u * r - P["d22"] / m22 * v,
        m11 / m33 * u * q - P["d33"] / m33 * w,
        (m33 - m11) / m55 * u * w - P["d55"] / m55 * q - P["Gh"] * ca.sin(theta) / m55,
        (m11 - m22) / m66 * u * w - P["d66"] / m66 * r)


def check_eq36(prm: np.ndarray) -> Check:
    """Eq. (36) from the diagonal-inertia Kirchhoff model with roll removed."""
    P = _P(prm)
    x = ca.SX.sym("x", vehicle.NX)
    derived = kirchhoff_F(x, P)
    res = worst_residual(vehicle.F(x, P) - derived, [x], [X_BOX])
    res_p = worst_residual(printed_F36(x, P) - derived, [x], [X_BOX])
    c = _rec("eq36-kirchhoff", "(36)", res,
             "vehicle.F vs the Kirchhoff model M ν̇ + C(ν)ν + Dν + g = τ (diagonal M, p = 0); "
             "derived F_r = ((m11 − m22) u v − d66 r)/m66", res_p,
             "F_r = ((m11 − m22) u w − d66 r)/m66")
    return c


def check_eq1_Dw(prm: np.ndarray) -> Check:
    """Eq. (1): the heave row reads ẇ = F_w + d_w = D_v in print; it is D_w."""
    P, x, tau, d, x_dot, D, _ = _plant_flow(prm)
    syms, ranges = [x, tau, d], [X_BOX, TAU_R, D_R]
    res = worst_residual(x_dot[7] - D[2], syms, ranges)
    res_p = worst_residual(x_dot[7] - D[1], syms, ranges)
    return _rec("eq1-heave-Dw", "(1)", res, "plant ẇ vs D_w = F_w + d_w", res_p, "ẇ = D_v")


def check_table1_Kp3(prm: np.ndarray, lp: np.ndarray) -> Check:
    """Table I lists "Kp1" twice; the second (diag 1200) can only be Kp3 of Eq. (18)."""
    P = _P(prm)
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


def derivation_checks(prm: np.ndarray, lp: np.ndarray) -> list[Check]:
    """Every derivation check, in the order of the paper."""
    out = [check_eq1_Dw(prm), check_eq4(), check_eq5(lp), *check_eq7_8(lp),
           check_eq16_17(lp, prm)]
    out += [check_eso_model(w, prm, lp) for w in "qrp"]
    out += [check_eq22_67(prm), check_eq24_25(), check_eq26_Delta(prm), check_eq69(),
            check_eq36(prm),
            check_eq37_I6(prm), check_eq38(prm)]
    out += [check_eso_error(w, prm, lp) for w in "qrp"]
    out.append(check_table1_Kp3(prm, lp))
    return out
