"""The claims of the Lyapunov terms checked along a trajectory: the ultimate bound each
theorem claims (Eqs. (42), (50), (59), (61), (70)), how often V̇ ≤ 0 outside it, and the
``lyapunov`` record of a term.
"""
from __future__ import annotations

import numpy as np

from auvswarm.model.verification.common import Check
from auvswarm.model.verification.eso_matrices import lyapunov_matrix
from auvswarm.model.verification.lyapunov_terms import (CHANNEL, DESCRIPTIONS, EQUATIONS,
    ESO_BLOCK, TermFunction, gain_matrix_min, term_eso_matrix)

#: ‖μ‖ below which the observer is taken as converged (the exponential claim of
#: Theorem 1 has bound 0; round-off and the tanh boundary layer keep μ from 0 exactly).
MU_FLOOR = 1e-6


def claimed_bound(term: str, series: dict[str, np.ndarray], t: np.ndarray, prm: np.ndarray,
                  steady: tuple[float, float], tf: TermFunction | None = None) -> tuple[float, str]:
    """The ultimate bound on ``radius`` that the term's theorem claims, from a trajectory.

    Returns (bound, how it was computed). Suprema are over the whole run (the theorems'
    constants N̄, M̄ bound the perturbation for all t), except for the position term,
    whose L_p vanishes at rest (U = 0): there the steady window gives both sup ‖M_p‖ and
    inf λ_min(L_p).
    """
    pert = series["pert"]
    if term == "observer":
        return MU_FLOOR, f"0 (exponential, Theorem 1; numerical floor ‖μ‖ = {MU_FLOOR:g})"
    if term in ESO_BLOCK:
        Q = tf.m2 if tf is not None else lyapunov_matrix(term_eso_matrix(term, prm))
        nbar = float(pert.max())
        b = 2 * np.linalg.norm(Q, 2) * nbar / 1.0
        return b, f"2‖Q‖N̄/λmin(P) = 2·{np.linalg.norm(Q, 2):.3g}·{nbar:.3g}/1 (P = I, N̄ = max‖N‖)"
    if term == "kinematic-position":
        w = (t >= steady[0]) & (t <= steady[1])
        if not w.any():
            w = t >= 0.7 * t[-1]
        mbar, lmin = float(pert[w].max()), float(series["lam"][w].min())
        b = mbar / lmin if lmin > 0 else float("inf")
        return b, (f"M̄p/λmin(Lp) = {mbar:.3g}/{lmin:.3g} over t ∈ [{t[w][0]:g}, {t[w][-1]:g}] s "
                   "(Lp = diag(b_x, U/Δz, U/(ΔiΔy)) of Eq. (70))")
    lmin = gain_matrix_min(term, prm)
    nbar = float(pert.max())
    b = nbar / lmin if lmin > 0 else float("inf")
    name = "‖N_ρ‖ of Eq. (59)" if term in CHANNEL else "‖M_a‖ of Eq. (61)"
    return b, f"N̄/λmin(L) = {nbar:.3g}/{lmin:.3g} (N̄ = max {name})"


def summarize(series: dict[str, np.ndarray], t: np.ndarray, bound: float) -> dict:
    """Fraction of samples outside the bound with V̇ ≤ 0, and the largest violation."""
    Vd, r = series["Vdot"], series["radius"]
    out = r > bound
    scale = np.maximum(1.0, np.abs(series["V"]))
    # Round-off in V̇ is relative to the size of V.
    ok = Vd <= 1e-9 * scale
    n_out = int(out.sum())
    viol = out & ~ok
    res = {"n_samples": int(r.size), "n_outside": n_out,
           "fraction_nonincreasing_outside": float(ok[out].mean()) if n_out else 1.0,
           "fraction_nonincreasing_all": float(ok.mean()), "bound": bound,
           "largest_violation": 0.0, "t_largest_violation": None, "last_violation_t": None}
    if viol.any():
        k, i = np.unravel_index(np.argmax(np.where(viol, Vd, -np.inf)), Vd.shape)
        res.update(largest_violation=float(Vd[k, i]), t_largest_violation=float(t[k]),
                   follower=int(i) + 1, last_violation_t=float(t[np.nonzero(viol.any(axis=1))[0][-1]]))
    return res


def pointwise_bound(series: dict[str, np.ndarray]) -> np.ndarray:
    """The proof's inequality at each instant: V̇ ≤ 0 wherever the radius exceeds this.

    Computed inside the term function (output ``pw``) for the law as implemented:
    observer ‖M_η(t)‖/λmin(K_η) (Eq. (42) without the β term); ESOs 2‖Q‖‖N(t)‖/λmin(P)
    (Eq. (50)); dynamic (‖N‖ + √(‖N‖² + 4 λ c0))/(2λ) with the implemented N and the
    compensators' bounded c0 (Eq. (59)); angle ‖M_a(t)‖/λmin(L_a) (Eq. (61)); position
    ‖M_p(t)‖/λmin(L_p(t)) (Eq. (70)).
    """
    return series["pw"]


def lyapunov_check(term: str, series: dict[str, np.ndarray], t: np.ndarray, prm: np.ndarray,
                   steady: tuple[float, float], tf: TermFunction | None = None) -> Check:
    """The ``lyapunov`` record of one term along a trajectory.

    Status: ``pass`` when the proof's inequality holds at every sample where it applies
    (V̇ ≤ 0 wherever the radius exceeds the instantaneous bound of ``pointwise_bound``),
    else ``fail``. The detail also gives the claimed ultimate bound (``claimed_bound``),
    the fraction of samples outside it with V̇ ≤ 0, and the largest violation.
    """
    B, how = claimed_bound(term, series, t, prm, steady, tf)
    cl = summarize(series, t, B)
    pw = summarize(series, t, pointwise_bound(series))
    ok = pw["n_outside"] == 0 or pw["fraction_nonincreasing_outside"] == 1.0
    r_end = float(series["radius"][-1].max())
    viol = ("none" if cl["t_largest_violation"] is None else
            f"largest V̇ = {cl['largest_violation']:.3g} at t = {cl['t_largest_violation']:g} s "
            f"(F{cl.get('follower', 1)}), last at t = {cl['last_violation_t']:g} s")
    detail = (f"{DESCRIPTIONS[term]}: claimed ultimate bound on the radius {B:.4g} "
              f"[{how}]; {cl['n_outside']} of {cl['n_samples']} samples outside it, V̇ ≤ 0 on "
              f"{cl['fraction_nonincreasing_outside']:.1%} of them ({viol}); radius at the end "
              f"{r_end:.3g}; the proof's inequality at each instant applies to "
              f"{pw['n_outside']} samples and holds on {pw['fraction_nonincreasing_outside']:.1%}"
              + ("" if ok else f" (largest V̇ = {pw['largest_violation']:.3g} at t = "
                 f"{pw['t_largest_violation']:g} s)") + ".")
    # The same claim with the constants taken over the steady window only: the suprema
    # of the whole run are dominated by the start (observer peaking, saturation).
    w = (t >= steady[0]) & (t <= steady[1])
    if w.any() and term != "observer":
        sub = {k: v[w] for k, v in series.items()}
        Bs, _ = claimed_bound(term, sub, t[w], prm, steady, tf)
        cs = summarize(sub, t[w], Bs)
        detail += (f" Steady window [{steady[0]:g}, {steady[1]:g}] s with its own constants: "
                   f"bound {Bs:.4g}, {cs['n_outside']} of {cs['n_samples']} samples outside, "
                   f"V̇ ≤ 0 on {cs['fraction_nonincreasing_outside']:.1%} of them.")
    if term in CHANNEL:
        pp = summarize(series, t, series["pert"] / gain_matrix_min(term, prm))
        detail += (f" With the printed N of Eq. (59) alone (no compensator remainder, no "
                   f"command-derivative mismatch) the instantaneous inequality holds on "
                   f"{pp['fraction_nonincreasing_outside']:.1%} of {pp['n_outside']} samples.")
    nums = {"bound": B, "claimed": cl, "pointwise": pw, "radius_end": r_end}
    return Check(f"lyapunov-{term}", EQUATIONS[term], "lyapunov", "pass" if ok else "fail",
                 detail, cl["fraction_nonincreasing_outside"], nums)

