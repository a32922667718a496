"""The Lyapunov functions of Theorems 1-4 on the real closed loop (Eqs. (42), (50),
(55)-(59), (60)-(61), (62)-(70)).

Every term is built from the swarm state X of model/swarm.py: V and V̇ = ∂V/∂X Ẋ + ∂V/∂t,
with Ẋ the closed loop's own right-hand side (model/swarm.py), so V̇ is exact along the
simulated trajectory between disturbance draws and topology switches (both held
piecewise constant). Beside V and V̇ each term returns the norm that its theorem bounds
("radius") and the perturbation the bound is made of ("pert"): the claimed ultimate
bound is then a number computed from a trajectory (``claimed_bound``).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import leader, params, protocol, swarm, vehicle
from ..controller import velocity_compensator
from ..frames import R_IB, ssa
from .eso_matrices import eso_matrix, lyapunov_matrix

TERMS: tuple[str, ...] = ("observer", "eso-pitch", "eso-yaw", "eso-translational",
                          "dynamic-u", "dynamic-q", "dynamic-r", "kinematic-angle",
                          "kinematic-position")

EQUATIONS = {"observer": "(42)", "eso-pitch": "(50)", "eso-yaw": "(50), (51)",
             "eso-translational": "(50), (52)", "dynamic-u": "(55)-(59)",
             "dynamic-q": "(55)-(59)", "dynamic-r": "(55)-(59)",
             "kinematic-angle": "(60)-(61)", "kinematic-position": "(62)-(70)"}

DESCRIPTIONS = {
    "observer": "V_η = ½ η̃ᵀ P_σ P_σ η̃ = ½ ‖μ_η‖² of Theorem 1 (Appendix C)",
    "eso-pitch": "V_q = π_qᵀ Q_q π_q, π_q = [θ̃, q̃, D̃q] (Theorem 2, step 1)",
    "eso-yaw": "V_r = π_rᵀ Q_r π_r, π_r = [ξ̃r, r̃, D̃r] (Theorem 2, step 2)",
    "eso-translational": "V_p = π_pᵀ Q_p π_p, π_p = [ξ̃p, ν̃_B, D̃p] (Theorem 2, step 3)",
    "dynamic-u": "V_u = (s_u² + φ_u² + φτu²)/2 (Theorem 3)",
    "dynamic-q": "V_q = (s_q² + φ_q² + φτq²)/2 (Theorem 3)",
    "dynamic-r": "V_r = (s_r² + φ_r² + φτr²)/2 (Theorem 3)",
    "kinematic-angle": "V_a = e_aᵀ e_a / 2, e_a = [θ − θ_c, ψ − ψ_c] (Theorem 4, step 1)",
    "kinematic-position": "V_p = e_pᵀ e_p / 2 (Theorem 4, step 2)",
}

ESO_BLOCK = {"eso-pitch": ("eso_q", 3, "kq"), "eso-yaw": ("eso_r", 3, "kr"),
             "eso-translational": ("eso_p", 9, None)}
CHANNEL = {"dynamic-u": 0, "dynamic-q": 1, "dynamic-r": 2}


class TermError(ValueError):
    """An unknown Lyapunov term."""


def check_term(term: str) -> str:
    """``term`` if it is one of ``TERMS``, else a :class:`TermError` naming them."""
    if term not in TERMS:
        raise TermError(f"unknown Lyapunov term {term!r}; terms: {', '.join(TERMS)}")
    return term


def _rows(block: str, k: int | slice) -> int | slice:
    base = vehicle.NX + protocol.offset(block)
    if isinstance(k, slice):
        return slice(base + k.start, base + k.stop)
    return base + k


def _eso_matrix(term: str, prm: np.ndarray) -> np.ndarray:
    """L of the ESO error dynamics (the Jacobian, model/verify.py)."""
    which = {"eso-pitch": "q", "eso-yaw": "r", "eso-translational": "p"}[term]
    return eso_matrix(which, prm, np.zeros(leader.NLP))


def _follower_extras(S: dict[str, ca.MX], n: int) -> dict[str, ca.MX]:
    """Guidance internals of every follower (Δ_i, δ_y, ê_y), from protocol.method1 with
    the inputs assembled exactly as model/swarm.py assembles them."""
    F = protocol.follower_symbols()
    out = protocol.method1(*[F[k] for k in protocol.FOLLOWER_INPUTS[:-1]],
                           params.unpack(F["prm"]))
    names = ["Delta_i", "delta_y", "psi_e_d", "theta_e_d"]
    f = ca.Function("extras", [F[k] for k in protocol.FOLLOWER_INPUTS], [out[k] for k in names])
    X, A, b = S["X"], S["A"], S["b"]
    p0, _, s0, _ = leader.leader_function()(S["t"], S["lp"])
    Xp, C = X[0:vehicle.NX, :], X[vehicle.NX:, :]
    P = Xp[0:3, :]
    Eta = X[swarm.ETA0:swarm.ETA0 + protocol.NETA, :]
    deg = ca.mtimes(ca.DM.ones(1, n), A)
    res = f.map(n)(Xp[3:5, :], C, ca.mtimes(Eta, A), P * ca.repmat(deg, 3, 1) - ca.mtimes(P, A),
                   deg, b, P - ca.repmat(p0, 1, n), ca.repmat(s0, 1, n), S["D_off"], S["prm"])
    return dict(zip(names, res))


def _per_column(fun, *cols: ca.MX, n: int) -> ca.MX:
    """Apply an SX-level per-follower function to the columns of MX matrices."""
    syms = [ca.SX.sym(f"a{k}", c.shape[0]) for k, c in enumerate(cols)]
    f = ca.Function("col", syms, [fun(*syms)])
    return f.map(n)(*cols)


@dataclass(frozen=True)
class TermFunction:
    """A term on the closed loop: ``function(*swarm inputs, M1, M2) -> V, Vdot, radius,
    pert, lam`` (each 1 × m; m = N, or 1 for the swarm-wide observer term). M1, M2 are the
    term's matrices (ESOs: L and Q), 1 × 1 zeros otherwise."""

    term: str
    function: ca.Function
    m1: np.ndarray
    m2: np.ndarray


def term_function(term: str, n: int, prm: np.ndarray) -> TermFunction:
    """Build V, V̇ of ``term`` for N = n followers (see the module docstring).

    ``radius`` is the norm the theorem bounds; ``pert`` the norm of the perturbation in
    its bound (ESOs: ‖N‖ = ‖π̇ − L π‖; dynamic: ‖N_ρ‖ of Eq. (59); angle: ‖M_a‖ of
    Eq. (61); position: ‖M_p‖ = ‖ė_p + L_p e_p‖ of Eq. (70); observer: max_i ‖M_ηi‖_∞ of
    Eq. (39), i.e. γ_M); ``lam`` λ_min of the term's gain matrix where it is
    state-dependent (position: L_p of Eq. (70)), else 1.
    """
    check_term(term)
    F = swarm.swarm_functions(n)
    S = swarm.symbols(n)   # the swarm's own input symbols, so shapes always agree
    args = [S[k] for k in swarm.SWARM_INPUTS]
    X_dot = F["rhs"](*args)
    outs = dict(zip(F["outputs"].name_out(), F["outputs"](*args)))
    X, t = S["X"], S["t"]
    Pv = params.unpack(S["prm"])
    theta, psi, nu = X[3, :], X[4, :], X[5:10, :]
    D = outs["D"]
    m1, m2 = np.zeros((1, 1)), np.zeros((1, 1))
    M1, M2 = ca.MX.sym("M1", 1, 1), ca.MX.sym("M2", 1, 1)
    lam = ca.MX.ones(1, n)

    def ddt(expr: ca.MX) -> ca.MX:
        """Exact rate along the closed loop (disturbance, topology held)."""
        rate = ca.jtimes(ca.vec(expr), ca.vec(X), ca.vec(X_dot)) + ca.jacobian(ca.vec(expr), t)
        return ca.reshape(rate, expr.shape[0], expr.shape[1])

    if term == "observer":
        A, b = S["A"], S["b"]
        H = ca.diag(ca.mtimes(ca.DM.ones(1, n), A) + b) - A
        eta = outs["eta"]
        Eta = X[swarm.ETA0:swarm.ETA0 + protocol.NETA, :]
        mu = ca.mtimes(Eta - eta, H)                        # Eq. (37), H symmetric
        V = 0.5 * ca.sumsqr(mu)
        Vdot = ddt(V)
        radius = ca.norm_fro(mu)
        # M_η = μ̇ + K_η μ + β_η sign(μ) (Eq. (38)), sign as the model smooths it.
        from ..observer import sgn
        Kmu = ca.repmat(Pv["K_eta"], 1, n) * mu
        M = ddt(mu) + Kmu + Pv["beta_eta"] * sgn(mu, Pv["sign_eps"])
        pert = ca.mmax(ca.fabs(M))                           # γ_M(t), ∞-norm
        # μᵀ tanh(μ/ε) ≥ 0, so V̇ ≤ −λmin(K)‖μ‖² + ‖μ‖‖M‖ whatever β: the instantaneous
        # bound of the implemented (boundary-layer) law.
        pw = ca.norm_fro(M) / ca.mmin(Pv["K_eta"])
        lam = ca.MX(1.0)
    elif term in ESO_BLOCK:
        block, k, _ = ESO_BLOCK[term]
        L = _eso_matrix(term, prm)
        Q = lyapunov_matrix(L)
        m1, m2 = L, Q
        M1, M2 = ca.MX.sym("L", k, k), ca.MX.sym("Q", k, k)
        Z = X[_rows(block, slice(0, k)), :]
        if term == "eso-pitch":
            truth = ca.vertcat(theta, nu[3, :], D[3, :])
        elif term == "eso-yaw":
            truth = ca.vertcat(psi * ca.cos(theta), nu[4, :], D[4, :])
        else:
            p_e = X[0:3, :] - ca.repmat(outs["p0"], 1, n)
            xi = _per_column(lambda ps, th, pe: ca.mtimes(R_IB(ps, th).T, pe), psi, theta, p_e,
                             n=n)
            truth = ca.vertcat(xi, nu[0:3, :], D[0:3, :])
        pi = Z - truth
        V = ca.sum1(pi * ca.mtimes(M2, pi))
        Vdot = ddt(V)
        radius = ca.sqrt(ca.sum1(pi**2))
        pert = ca.sqrt(ca.sum1((ddt(pi) - ca.mtimes(M1, pi)) ** 2))
        pw = 2 * float(np.linalg.norm(Q, 2)) * pert                       # Eq. (50), P = I
    elif term in CHANNEL:
        j = CHANNEL[term]
        rho = nu[[0, 3, 4][j], :]
        rho_hat = X[[_rows("eso_p", 3), _rows("eso_q", 1), _rows("eso_r", 1)][j], :]
        D_hat = X[[_rows("eso_p", 6), _rows("eso_q", 2), _rows("eso_r", 2)][j], :]
        phi, phi_tau = X[_rows("phi", j), :], X[_rows("phi_tau", j), :]
        s = rho - outs["ref"][j, :] + phi                   # Eq. (27)
        E = ca.vertcat(s, phi, phi_tau)
        V = 0.5 * ca.sum1(E**2)                             # Eq. (55)
        Vdot = ddt(V)
        radius = ca.sqrt(ca.sum1(E**2))
        c = [Pv["c_u"], Pv["c_q"], Pv["c_r"]][j]
        m = [Pv["m11"], Pv["m55"], Pv["m66"]][j]
        d_tau = outs["tau"][j, :] - outs["tau_cmd"][j, :]
        D_t = D_hat - D[[0, 3, 4][j], :]
        pert = ca.fabs(2 * c * (rho_hat - rho) + D_t + d_tau / m)          # N of Eq. (59)
        # The implemented law (model/controller.py): ṡ = −c(2ŝ − φ − φτ) − D̃ + Δτ/m +
        # (ρ̇_d used − ρ̇_d true), and the compensators add the bounded c0 = w2 Δ²/2 +
        # l2 (Δτ/m)²/2, so V̇ ≤ −λ‖E‖² + ‖E‖‖N‖ + c0 (λ = λmin(L_ρ)).
        phi_dot = X_dot[_rows("phi", j), :]
        s_hat = rho_hat - outs["ref"][j, :] + phi
        rd_used = outs["tau_cmd"][j, :] / m + c * (2 * s_hat - phi - phi_tau) + D_hat + phi_dot
        rd_true = ddt(outs["ref"][j, :])
        N_impl = ca.fabs(2 * c * (rho_hat - rho) + D_t - d_tau / m - (rd_used - rd_true))
        rho_bar = [Pv["u_bar"], Pv["q_bar"], Pv["r_bar"]][j]
        _, Delta = velocity_compensator(phi, outs["ref"][j, :], rho_bar, Pv["w1"], Pv["w2"])
        c0 = Pv["w2"] * Delta**2 / 2 + Pv["l2"] * (d_tau / m) ** 2 / 2
        lm = gain_matrix_min(term, prm)
        pw = (N_impl + ca.sqrt(N_impl**2 + 4 * lm * c0)) / (2 * lm) if lm > 0 else \
            ca.inf * ca.MX.ones(1, n)
    elif term == "kinematic-angle":
        e_a = ca.vertcat(theta - X[_rows("cf_theta", 0), :],
                         ssa(psi - X[_rows("cf_psi", 0), :]))
        V = 0.5 * ca.sum1(e_a**2)                           # Eq. (60)
        Vdot = ddt(V)
        radius = ca.sqrt(ca.sum1(e_a**2))
        M_a = ca.vertcat(nu[3, :] - outs["ref"][1, :], (nu[4, :] - outs["ref"][2, :]) / ca.cos(theta))
        pert = ca.sqrt(ca.sum1(M_a**2))                     # Eq. (61)
        pw = pert / gain_matrix_min(term, prm)
    else:   # kinematic-position
        e_p = outs["e_p"]
        V = 0.5 * ca.sum1(e_p**2)                           # Eq. (62)
        Vdot = ddt(V)
        radius = ca.sqrt(ca.sum1(e_p**2))
        ex = _follower_extras(S, n)
        U = ca.sqrt(ca.sum1(nu[0:3, :] ** 2))
        Dy = Pv["Delta_y"]
        # ê_y + δ_y = −Δy tan ψ^d_e (Eq. (21)), so Δz follows from the guidance outputs.
        Dz = ca.sqrt(Dy**2 + (Dy * ca.tan(ex["psi_e_d"])) ** 2)
        Lp = ca.vertcat(ca.repmat(Pv["b_x"], 1, n), U / Dz, U / (ex["Delta_i"] * Dy))
        M_p = ddt(e_p) + Lp * e_p                           # Eq. (70): ė = −L_p e + M_p
        pert = ca.sqrt(ca.sum1(M_p**2))
        lam = ca.fmin(ca.fmin(Lp[0, :], Lp[1, :]), Lp[2, :])
        pw = ca.if_else(lam > 0, pert / ca.fmax(lam, 1e-300), ca.inf)
    fun = ca.Function("lyap_" + term.replace("-", "_"), args + [M1, M2], [V, Vdot, radius, pert, pw, lam],
                      list(swarm.SWARM_INPUTS) + ["M1", "M2"],
                      ["V", "Vdot", "radius", "pert", "pw", "lam"])
    return TermFunction(term, fun.expand(), m1, m2)


def evaluate(tf: TermFunction, samples) -> dict[str, np.ndarray]:
    """Evaluate a term at each tuple of swarm inputs in ``samples``: arrays (T, m)."""
    rows: dict[str, list] = {k: [] for k in tf.function.name_out()}
    for args in samples:
        for k, v in zip(tf.function.name_out(), tf.function(*args, tf.m1, tf.m2)):
            rows[k].append(np.array(v).ravel())
    return {k: np.array(v) for k, v in rows.items()}


#: ‖μ‖ below which the observer is taken as converged (the exponential claim of
#: Theorem 1 has bound 0; round-off and the tanh boundary layer keep μ from 0 exactly).
MU_FLOOR = 1e-6


def gain_matrix_min(term: str, prm: np.ndarray) -> float:
    """λ_min of the constant gain matrix of a term's bound (Eqs. (50), (59), (61))."""
    Pv = {k: np.atleast_1d(v).astype(float) for k, v in _numeric(prm).items()}
    if term in CHANNEL:
        c = Pv[["c_u", "c_q", "c_r"][CHANNEL[term]]][0]
        w1, w2, l1, l2 = (Pv[k][0] for k in ("w1", "w2", "l1", "l2"))
        return float(min(c, w1 - (w2 + c) / 2, l1 - (l2 + c) / 2))   # L_ρ of Eq. (59)
    if term == "kinematic-angle":
        return float(min(Pv["b_theta"][0], Pv["b_psi"][0]))          # L_a of Eq. (61)
    return 1.0


def _numeric(prm: np.ndarray) -> dict[str, np.ndarray]:
    out, k = {}, 0
    for name, n in params.LAYOUT:
        out[name] = np.asarray(prm[k:k + n], dtype=float)
        k += n
    return out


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
        Q = tf.m2 if tf is not None else lyapunov_matrix(_eso_matrix(term, prm))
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


def summarize(term: str, series: dict[str, np.ndarray], t: np.ndarray, bound: float) -> dict:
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


def pointwise_bound(term: str, series: dict[str, np.ndarray], prm: np.ndarray,
                    tf: TermFunction | None = None) -> np.ndarray:
    """The proof's inequality at each instant: V̇ ≤ 0 wherever the radius exceeds this.

    Computed inside the term function (output ``pw``) for the law as implemented:
    observer ‖M_η(t)‖/λmin(K_η) (Eq. (42) without the β term); ESOs 2‖Q‖‖N(t)‖/λmin(P)
    (Eq. (50)); dynamic (‖N‖ + √(‖N‖² + 4 λ c0))/(2λ) with the implemented N and the
    compensators' bounded c0 (Eq. (59)); angle ‖M_a(t)‖/λmin(L_a) (Eq. (61)); position
    ‖M_p(t)‖/λmin(L_p(t)) (Eq. (70)).
    """
    del term, prm, tf
    return series["pw"]


def lyapunov_check(term: str, series: dict[str, np.ndarray], t: np.ndarray, prm: np.ndarray,
                   steady: tuple[float, float], tf: TermFunction | None = None):
    """The ``lyapunov`` record of one term along a trajectory.

    Status: ``pass`` when the proof's inequality holds at every sample where it applies
    (V̇ ≤ 0 wherever the radius exceeds the instantaneous bound of ``pointwise_bound``),
    else ``fail``. The detail also gives the claimed ultimate bound (``claimed_bound``),
    the fraction of samples outside it with V̇ ≤ 0, and the largest violation.
    """
    from .common import Check
    B, how = claimed_bound(term, series, t, prm, steady, tf)
    cl = summarize(term, series, t, B)
    pw = summarize(term, series, t, pointwise_bound(term, series, prm, tf))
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
        cs = summarize(term, sub, t[w], Bs)
        detail += (f" Steady window [{steady[0]:g}, {steady[1]:g}] s with its own constants: "
                   f"bound {Bs:.4g}, {cs['n_outside']} of {cs['n_samples']} samples outside, "
                   f"V̇ ≤ 0 on {cs['fraction_nonincreasing_outside']:.1%} of them.")
    if term in CHANNEL:
        pp = summarize(term, series, t, series["pert"] / gain_matrix_min(term, prm))
        detail += (f" With the printed N of Eq. (59) alone (no compensator remainder, no "
                   f"command-derivative mismatch) the instantaneous inequality holds on "
                   f"{pp['fraction_nonincreasing_outside']:.1%} of {pp['n_outside']} samples.")
    nums = {"bound": B, "claimed": cl, "pointwise": pw, "radius_end": r_end}
    return Check(f"lyapunov-{term}", EQUATIONS[term], "lyapunov", "pass" if ok else "fail",
                 detail, cl["fraction_nonincreasing_outside"], nums)


# --- printing: ``auvswarm lyapunov TERM`` ----------------------------------------------

_LATEX_NAMES = {
    "mu": r"\mu", "M": r"M", "pi": r"\pi", "N": r"N", "s": r"s", "phi": r"\phi",
    "phit": r"\phi_{\tau}", "rt": r"\tilde\rho", "Dt": r"\tilde D", "dtau": r"\Delta\tau",
    "Delta": r"\Delta", "e_theta": r"e_{\theta}", "e_psi": r"e_{\psi}", "e_q": r"e_{q}",
    "e_r": r"e_{r}", "theta": r"\theta", "e": r"e", "Mp": r"M_{p}",
    "rho_d": r"\rho_{d}", "rho_d_dot": r"\dot\rho_{d}", "rho_bar": r"\bar\rho",
    "tau_bar": r"\bar\tau", "theta_c": r"\theta_{c}", "psi_c": r"\psi_{c}",
    "theta_c_dot": r"\dot\theta_{c}", "psi_c_dot": r"\dot\psi_{c}", "U": "U",
    "Delta_z": r"\Delta_{z}", "Delta_i": r"\Delta_{i}",
}

_BIN = {ca.OP_ADD: "+", ca.OP_SUB: "-"}
_FUN = {ca.OP_SIN: r"\sin", ca.OP_COS: r"\cos", ca.OP_TAN: r"\tan", ca.OP_TANH: r"\tanh",
        ca.OP_EXP: r"\exp", ca.OP_LOG: r"\log", ca.OP_ATAN: r"\arctan", ca.OP_ASIN: r"\arcsin"}


def _latex_name(name: str) -> str:
    base, _, idx = name.partition("_")
    if name in _LATEX_NAMES:
        return _LATEX_NAMES[name]
    if base in _LATEX_NAMES and idx.isdigit():
        return f"{_LATEX_NAMES[base]}_{{{int(idx) + 1}}}"
    return name.replace("_", r"\_")


def to_latex(e: ca.SX) -> str:
    """LaTeX of a scalar SX expression (the operations the terms use)."""
    if e.numel() != 1:
        return r"\begin{bmatrix}" + r" \\ ".join(to_latex(e[k]) for k in range(e.numel())) \
            + r"\end{bmatrix}"
    if e.is_symbolic():
        return _latex_name(e.name())
    if e.is_constant():
        v = float(ca.DM(e))
        return f"{v:.6g}"
    op = e.op()
    a = e.dep(0)
    if op in _BIN:
        b = to_latex(e.dep(1))
        if op == ca.OP_SUB and e.dep(1).op() in (ca.OP_ADD, ca.OP_SUB):
            b = rf"\left({b}\right)"
        return f"{to_latex(a)} {_BIN[op]} {b}"
    if op == ca.OP_MUL:
        return " ".join(_factor(x) for x in (a, e.dep(1)))
    if op == ca.OP_DIV:
        return rf"\frac{{{to_latex(a)}}}{{{to_latex(e.dep(1))}}}"
    if op == ca.OP_NEG:
        return f"-{_factor(a)}"
    if op == ca.OP_SQ:
        return f"{_factor(a, power=True)}^{{2}}"
    if op == ca.OP_FLOOR:
        return rf"\left\lfloor {to_latex(a)} \right\rfloor"
    if op == ca.OP_TWICE:
        return f"2 {_factor(a)}"
    if op == ca.OP_SQRT:
        return rf"\sqrt{{{to_latex(a)}}}"
    if op == ca.OP_FABS:
        return rf"\left|{to_latex(a)}\right|"
    if op in (ca.OP_FMIN, ca.OP_FMAX):
        f = r"\min" if op == ca.OP_FMIN else r"\max"
        return rf"{f}\left({to_latex(a)}, {to_latex(e.dep(1))}\right)"
    if op == ca.OP_SIGN:
        return rf"\operatorname{{sign}}\left({to_latex(a)}\right)"
    if op in _FUN:
        return rf"{_FUN[op]}\left({to_latex(a)}\right)"
    return rf"\operatorname{{op{op}}}\left({to_latex(a)}\right)"


def _factor(x: ca.SX, power: bool = False) -> str:
    s = to_latex(x)
    if (not x.is_symbolic() and not x.is_constant()
            and x.op() in (ca.OP_ADD, ca.OP_SUB, ca.OP_NEG) or (power and x.op() == ca.OP_MUL)):
        return rf"\left({s}\right)"
    if x.is_constant() and float(ca.DM(x)) < 0:
        return rf"\left({s}\right)"
    return s


def _form(term: str, prm: np.ndarray) -> dict:
    """V, V̇ of a term in its error coordinates, built with the model's functions.

    Returns the SX V and V̇, their symbols, the matrices and the conditions (text, met).
    """
    from .. import controller, observer
    from . import conditions
    Pn = _numeric(prm)
    P = params.unpack(ca.SX(ca.DM(prm)))
    mats: dict[str, np.ndarray] = {}
    conds: list[tuple[str, bool]] = []
    if term == "observer":
        mu, M = ca.SX.sym("mu", 6), ca.SX.sym("M", 6)
        # μ̇ = g + M (Eqs. (12), (38)): the drive is the model's observer.drive.
        mu_dot = observer.drive(mu, P["K_eta"], P["beta_eta"], P["sign_eps"]) + M
        V = 0.5 * ca.dot(mu, mu)
        Vdot = ca.dot(mu, mu_dot)
        mats["K_eta"] = np.diag(Pn["K_eta"])
        conds.append((f"K_η ≻ 0 (λmin = {Pn['K_eta'].min():g})", bool(Pn["K_eta"].min() > 0)))
        conds.append((f"β_η = {Pn['beta_eta'][0]:g} > γ_M = sup‖M_ηi‖_∞: needs a simulation "
                      "(auvswarm verify, check theorem1-beta-gamma)", True))
        syms = "μ_i (neighbourhood error, Eq. (11)), M_i (Eq. (39))"
    elif term in ESO_BLOCK:
        k = ESO_BLOCK[term][1]
        L = _eso_matrix(term, prm)
        Q = lyapunov_matrix(L)
        pi, N = ca.SX.sym("pi", k), ca.SX.sym("N", k)
        V = ca.dot(pi, ca.mtimes(ca.DM(Q), pi))
        # V̇ = πᵀ(LᵀQ + QL)π + 2πᵀQN (Eq. (50)); LᵀQ + QL = −P up to round-off, shown
        # rounded to 1e-9.
        LQ = np.round(L.T @ Q + Q @ L, 9) + 0.0
        Vdot = ca.dot(pi, ca.mtimes(ca.DM(LQ), pi)) + 2 * ca.dot(pi, ca.mtimes(ca.DM(Q), N))
        mats.update(L=L, Q=Q, P=np.eye(k))
        h = conditions.hurwitz_check({"eso-pitch": "q", "eso-yaw": "r",
                                      "eso-translational": "p"}[term], L)
        conds.append((h.detail, h.status == "pass"))
        syms = "π (estimation error), N (the remainder of Eqs. (48), (51), (52))"
    elif term in CHANNEL:
        j = CHANNEL[term]
        c = [P["c_u"], P["c_q"], P["c_r"]][j]
        m = [P["m11"], P["m55"], P["m66"]][j]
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
        V = 0.5 * (s**2 + phi**2 + phit**2)
        Vdot = ca.simplify(s * s_dot + phi * phi_dot + phit * phit_dot)
        for cc in conditions.theorem3(prm)[j:j + 1]:
            conds.append((cc.detail, cc.status == "pass"))
        mats["L_rho"] = np.diag([float(ca.DM(c)), Pn["w1"][0] - (Pn["w2"][0] + float(ca.DM(c))) / 2,
                                 Pn["l1"][0] - (Pn["l2"][0] + float(ca.DM(c))) / 2])
        syms = ("s = ρ − ρ_d + φ (Eq. (27)), φ, φτ, ρ̃ = ρ̂ − ρ, D̃ = D̂ − D, ρ_d, ρ̇_d, D, "
                "the designed bounds ρ̄, τ̄ (Eq. (32))")
    elif term == "kinematic-angle":
        e_th, e_ps, e_q, e_r, th = (ca.SX.sym(n) for n in ("e_theta", "e_psi", "e_q", "e_r",
                                                             "theta"))
        thc, psc, thcd, pscd = (ca.SX.sym(n) for n in ("theta_c", "psi_c", "theta_c_dot",
                                                      "psi_c_dot"))
        qd, rd, _, _ = controller.kinematic(th, psc + e_ps, 0, 0, ca.vertcat(th - e_th, thcd),
                                            0, ca.vertcat(psc, pscd), 0, P["b_theta"],
                                            P["b_psi"])
        V = 0.5 * (e_th**2 + e_ps**2)
        Vdot = e_th * (qd + e_q - thcd) + e_ps * ((rd + e_r) / ca.cos(th) - pscd)   # Eq. (60)
        Vdot = ca.simplify(Vdot)
        mats["L_a"] = np.diag([Pn["b_theta"][0], Pn["b_psi"][0]])
        for cc in conditions.theorem4(prm):
            conds.append((cc.detail, cc.status == "pass"))
        syms = "e_θ = θ − θ_c, e_ψ = ψ − ψ_c, e_q = q − q_d, e_r = r − r_d"
    else:
        e, Mp = ca.SX.sym("e", 3), ca.SX.sym("Mp", 3)
        U, Dz, Di = ca.SX.sym("U"), ca.SX.sym("Delta_z"), ca.SX.sym("Delta_i")
        Lp = ca.vertcat(P["b_x"], U / Dz, U / (Di * P["Delta_y"]))
        V = 0.5 * ca.dot(e, e)
        Vdot = ca.dot(e, -Lp * e + Mp)                        # Eq. (70)
        mats["L_p"] = np.array([[Pn["b_x"][0]]])
        for cc in conditions.theorem4(prm):
            conds.append((cc.detail, cc.status == "pass"))
        syms = "e_p (Eq. (2)), M_p (Eq. (70)), U, Δz, Δi (Eqs. (21), (26))"
    return {"V": V, "Vdot": Vdot, "symbols": syms, "matrices": mats, "conditions": conds}


def describe(term: str, prm: np.ndarray, sc=None, latex: bool = False) -> str:
    """The text of ``auvswarm lyapunov TERM``."""
    check_term(term)
    F = _form(term, prm)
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
