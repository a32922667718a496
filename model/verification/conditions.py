"""Hurwitz and Lyapunov-equation checks (kind ``hurwitz``) and the conditions of
Theorems 1, 3 and 4 (kind ``condition``).

Pure functions of numbers: the gains come from the parameter vector (model/params.py),
the matrices from eso_matrices (Jacobians of the ESO error dynamics), the
simulation-based constants (N̄, γ_M) from a trajectory evaluated with lyapunov_terms.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auvswarm.model.verification import layout
from auvswarm.model.verification.common import Check, fmt, numeric
from auvswarm.model.verification.eso_matrices import lyapunov_matrix

ESO_NAMES = {"q": ("L_q", "(48)-(50)"), "r": ("L_r", "(51)"), "p": ("L_p", "(52)")}


def hurwitz_check(which: str, L: np.ndarray, N_bar: float | None = None,
                  N_bar_note: str = "", P: np.ndarray | None = None) -> Check:
    """Eigenvalues of L, Hurwitz or not, Q of Lᵀ Q + Q L = −P, Q ≻ 0, and the ultimate
    bound 2‖Q‖N̄/λmin(P) of Eq. (50) when N̄ is given. Fails unless L is Hurwitz and Q ≻ 0.
    """
    name, eq = ESO_NAMES[which]
    P = np.eye(L.shape[0]) if P is None else P
    eig = np.linalg.eigvals(L)
    hurwitz = bool(np.all(eig.real < 0))
    nums: dict = {"eig_real_max": float(eig.real.max()),
                  "eigenvalues": [complex(e) for e in np.unique(np.round(eig, 9))]}
    ev = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" if abs(e.imag) > 1e-12 else f"{e.real:.4g}"
                   for e in np.unique(np.round(eig, 9)))
    detail = f"{name} = ∂π̇/∂π (Jacobian of the ESO error dynamics): eigenvalues {ev}; "
    if not hurwitz:
        return Check(f"hurwitz-{name}", eq, "hurwitz", "fail",
                     detail + f"not Hurwitz (max Re λ = {fmt(eig.real.max())}).",
                     float(eig.real.max()), nums)
    Q = lyapunov_matrix(L, P)
    q_eig = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    lp = float(np.linalg.eigvalsh(P)[0])
    nums.update(Q_lambda_min=float(q_eig[0]), Q_norm=float(np.linalg.norm(Q, 2)),
                P_lambda_min=lp,
                lyapunov_residual=float(np.abs(L.T @ Q + Q @ L + P).max()))
    detail += (f"Hurwitz; Q of LᵀQ + QL = −P (P = I) has λmin(Q) = {fmt(q_eig[0])}, "
               f"‖Q‖ = {fmt(nums['Q_norm'])} (equation residual {fmt(nums['lyapunov_residual'])})")
    if N_bar is not None:
        bound = 2 * nums["Q_norm"] * N_bar / lp
        nums.update(N_bar=N_bar, bound=bound)
        detail += f"; ultimate bound 2‖Q‖N̄/λmin(P) = {fmt(bound)} with N̄ = {fmt(N_bar)}{N_bar_note}"
    status = "pass" if q_eig[0] > 0 else "fail"
    return Check(f"hurwitz-{name}", eq, "hurwitz", status, detail + ".", float(eig.real.max()),
                 nums)


# --- Theorem 1 ----------------------------------------------------------------------

def theorem1_H(topologies: Sequence) -> Check:
    """H_σ = L_σ + B_σ symmetric positive definite for every topology (Assumption 2)."""
    lams, sym = {}, True
    for top in topologies:
        H = np.asarray(top.H, dtype=float)
        sym &= bool(np.allclose(H, H.T))
        lams[top.name] = float(np.linalg.eigvalsh(0.5 * (H + H.T))[0])
    ok = sym and min(lams.values()) > 0
    txt = ", ".join(f"{k}: {fmt(v)}" for k, v in lams.items())
    return Check("theorem1-H-spd", "Theorem 1", "condition", "pass" if ok else "fail",
                 f"H_σ symmetric: {sym}; λmin(H_σ) per topology {txt}.",
                 min(lams.values()), {"lambda_min": lams})


def theorem1_dwell(durations: Sequence[float], dwell_min: float) -> Check:
    """The switching signal has a positive dwell time τ (Sec. II-A)."""
    dmin = float(min(durations))
    ok = dwell_min > 0 and dmin >= dwell_min
    return Check("theorem1-dwell", "Theorem 1", "condition", "pass" if ok else "fail",
                 f"dwell time τ = {dwell_min:g} s > 0; shortest interval {dmin:g} s "
                 f"(margin {fmt(dmin - dwell_min)} s).", dmin - dwell_min,
                 {"dwell_min": dwell_min, "shortest": dmin})


def theorem1_beta(beta: float, t: np.ndarray, gamma: np.ndarray,
                  steady: tuple[float, float]) -> Check:
    """β_η > γ_M of Eq. (42), γ_M(t) = max_i ‖M_ηi(t)‖_∞ from a simulation.

    The proof bounds η̃ᵀ P M̄ by γ_M ‖P η̃‖_1, so the componentwise (∞-norm) bound on
    M_η of Eq. (39) is the one that matters. Fails if the condition is not met on the
    steady window; the detail says from when on it holds, if it does.
    """
    w = (t >= steady[0]) & (t <= steady[1])
    g_all, g_st = float(gamma.max()), float(gamma[w].max()) if w.any() else float("nan")
    above = np.nonzero(gamma >= beta)[0]
    last = float(t[above[-1]]) if above.size else None
    frac = float(np.mean(gamma < beta))
    ok = bool(w.any() and g_st < beta)
    when = ("it holds at every sample" if last is None else
            f"γ_M ≥ β_η last at t = {last:g} s" + ("" if ok else " (inside the steady window)"))
    return Check("theorem1-beta-gamma", "Theorem 1, (42)", "condition", "pass" if ok else "fail",
                 f"β_η = {beta:g} vs γ_M = max_i ‖M_ηi‖_∞: max over the run {fmt(g_all)}, over "
                 f"the steady window [{steady[0]:g}, {steady[1]:g}] s {fmt(g_st)} (margin "
                 f"{fmt(beta - g_st)}); β_η > γ_M on {frac:.1%} of the samples; {when}.",
                 beta - g_st, {"gamma_M_max": g_all, "gamma_M_steady": g_st,
                               "last_violation_t": last, "fraction_met": frac})


# --- Theorems 3 and 4 ----------------------------------------------------------------

def theorem3(prm: np.ndarray) -> list[Check]:
    """c_ρ > 0, w1 > (w2 + c_ρ)/2, l1 > (l2 + c_ρ)/2 for ρ = u, q, r (Eq. (58))."""
    P = {k: float(v[0]) for k, v in numeric(prm).items() if v.size == 1}
    out = []
    for rho in layout.CHANNELS:
        c = P[f"c_{rho}"]
        m = {"c": c, "w": P["w1"] - (P["w2"] + c) / 2, "l": P["l1"] - (P["l2"] + c) / 2}
        ok = all(v > 0 for v in m.values())
        out.append(Check(f"theorem3-{rho}", "Theorem 3, (58)", "condition",
                         "pass" if ok else "fail",
                         f"channel {rho}: c_{rho} = {c:g} > 0; w1 − (w2 + c)/2 = {fmt(m['w'])}; "
                         f"l1 − (l2 + c)/2 = {fmt(m['l'])} (λmin(L_{rho}) = {fmt(min(m.values()))}).",
                         min(m.values()), m))
    return out


def theorem4(prm: np.ndarray) -> list[Check]:
    """b_x, b_θ, b_ψ > 0 and |(cos θ − 1)/θ| < 0.73 (Eq. (65))."""
    P = {k: float(v[0]) for k, v in numeric(prm).items() if v.size == 1}
    gains = {k: P[k] for k in ("b_x", "b_theta", "b_psi")}
    ok = all(v > 0 for v in gains.values())
    c1 = Check("theorem4-gains", "Theorem 4, (26)", "condition", "pass" if ok else "fail",
               "b_x = {b_x:g}, b_θ = {b_theta:g}, b_ψ = {b_psi:g}, all > 0".format(**gains)
               + f" (margin {fmt(min(gains.values()))}).", min(gains.values()), gains)
    # θ^d_e = atan((ê_z + δ_z)/Δz) of Eq. (21) lies in (−π/2, π/2): the commanded range.
    th = np.linspace(1e-9, np.pi / 2, 200001)
    h = np.abs((np.cos(th) - 1) / th)
    sup_cmd = float(h.max())
    th_all = np.linspace(1e-9, 2 * np.pi, 400001)
    h_all = np.abs((np.cos(th_all) - 1) / th_all)
    sup_all, arg = float(h_all.max()), float(th_all[np.argmax(h_all)])
    ok2 = sup_cmd < 0.73
    c2 = Check("theorem4-h-bound", "Theorem 4, (65)", "condition", "pass" if ok2 else "fail",
               f"sup |(cos θ − 1)/θ| over the commanded range θ^d_e ∈ (0, π/2] is {sup_cmd:.4f} "
               f"(= 2/π, at π/2) < 0.73 (margin {fmt(0.73 - sup_cmd)}); over all θ the sup is "
               f"{sup_all:.4f} at θ = {arg:.3f}, so 0.73 is the global bound rounded up.",
               0.73 - sup_cmd, {"sup_commanded": sup_cmd, "sup_global": sup_all})
    return [c1, c2]
