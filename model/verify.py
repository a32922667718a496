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

from . import eso, guidance, leader, observer, params, vehicle
from .checks_common import TOL, Check, fmt, time_derivative, worst_residual
from .frames import R_FI, R_IB, S_BI, S_FI, Rzy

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
