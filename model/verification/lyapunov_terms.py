"""The Lyapunov functions of Theorems 1-4 on the real closed loop (Eqs. (42), (50),
(55)-(59), (60)-(61), (62)-(70)): the catalogue of terms and their CasADi functions.

Every term is built from the swarm state X of model/swarm.py: V and V̇ = ∂V/∂X Ẋ + ∂V/∂t,
with Ẋ the closed loop's own right-hand side (model/swarm.py), so V̇ is exact along the
simulated trajectory between disturbance draws and topology switches (both held
piecewise constant). Beside V and V̇ each term returns the norm that its theorem bounds
("radius") and the perturbation the bound is made of ("pert"): the claimed ultimate
bound is then a number computed from a trajectory (lyapunov_bounds.py).
"""
from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvswarm.model import leader, params, protocol, swarm
from auvswarm.model.controller import velocity_compensator
from auvswarm.model.frames import R_IB, ssa
from auvswarm.model.observer import sgn
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import numeric
from auvswarm.model.verification.eso_matrices import eso_matrix, lyapunov_matrix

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

#: The ESO terms: the controller-state block of the ESO, its size, and its error
#: dynamics in eso_matrices (``which``).
ESO_BLOCK = {"eso-pitch": ("eso_q", 3, "q"), "eso-yaw": ("eso_r", 3, "r"),
             "eso-translational": ("eso_p", 9, "p")}
#: The dynamic terms: the index of their channel in layout.CHANNELS.
CHANNEL = {"dynamic-u": 0, "dynamic-q": 1, "dynamic-r": 2}


class TermError(ValueError):
    """An unknown Lyapunov term."""


def check_term(term: str) -> str:
    """``term`` if it is one of ``TERMS``, else a :class:`TermError` naming them."""
    if term not in TERMS:
        raise TermError(f"unknown Lyapunov term {term!r}; terms: {', '.join(TERMS)}")
    return term


def term_eso_matrix(term: str, prm: np.ndarray) -> np.ndarray:
    """L of an ESO term's error dynamics (the Jacobian of eso_matrices)."""
    return eso_matrix(ESO_BLOCK[term][2], prm, np.zeros(leader.NLP))


def gain_matrix_min(term: str, prm: np.ndarray) -> float:
    """λ_min of the constant gain matrix of a term's bound (Eqs. (50), (59), (61))."""
    Pv = {k: np.atleast_1d(v).astype(float) for k, v in numeric(prm).items()}
    if term in CHANNEL:
        c = Pv["c_" + layout.CHANNELS[CHANNEL[term]]][0]
        w1, w2, l1, l2 = (Pv[k][0] for k in ("w1", "w2", "l1", "l2"))
        return float(min(c, w1 - (w2 + c) / 2, l1 - (l2 + c) / 2))   # L_ρ of Eq. (59)
    if term == "kinematic-angle":
        return float(min(Pv["b_theta"][0], Pv["b_psi"][0]))          # L_a of Eq. (61)
    return 1.0


def _rows(block: str, k: int | slice) -> int | slice:
    """Rows of the swarm state X holding entry (or slice) ``k`` of a controller block."""
    base = layout.NX + protocol.offset(block)
    if isinstance(k, slice):
        return slice(base + k.start, base + k.stop)
    return base + k


@dataclass(frozen=True)
class _Loop:
    """The closed loop of n followers as MX: the swarm's input symbols ``S``, its rate
    ``X_dot``, its named outputs ``outs`` and the parameters ``Pv`` by name."""

    n: int
    S: dict[str, ca.MX]
    X_dot: ca.MX
    outs: dict[str, ca.MX]
    Pv: dict[str, ca.MX]

    @property
    def X(self) -> ca.MX:
        """The swarm state (NXF × n)."""
        return self.S["X"]

    @property
    def nu(self) -> ca.MX:
        """Every follower's true velocities ν = [u, v, w, q, r] (5 × n)."""
        return self.X[layout.NU, :]

    def ddt(self, expr: ca.MX) -> ca.MX:
        """Exact rate along the closed loop (disturbance, topology held)."""
        rate = (ca.jtimes(ca.vec(expr), ca.vec(self.X), ca.vec(self.X_dot))
                + ca.jacobian(ca.vec(expr), self.S["t"]))
        return ca.reshape(rate, expr.shape[0], expr.shape[1])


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
    Xp, C = X[0:layout.NX, :], X[layout.NX:, :]
    P = Xp[layout.POSITION, :]
    deg, nbr_eta, nbr_rel = swarm.neighbour_sums(
        X[swarm.ETA0:swarm.ETA0 + protocol.NETA, :], P, A, n)
    res = f.map(n)(Xp[layout.ATTITUDE, :], C, nbr_eta, nbr_rel, deg, b,
                   P - ca.repmat(p0, 1, n), ca.repmat(s0, 1, n), S["D_off"], S["prm"])
    return dict(zip(names, res))


def _per_column(fun: Callable[..., ca.SX], *cols: ca.MX, n: int) -> ca.MX:
    """Apply an SX-level per-follower function to the columns of MX matrices."""
    syms = [ca.SX.sym(f"a{k}", c.shape[0]) for k, c in enumerate(cols)]
    f = ca.Function("col", syms, [fun(*syms)])
    return f.map(n)(*cols)


def _observer(lp: _Loop, term: str, prm: np.ndarray) -> dict:
    """Theorem 1: V = ½ ‖μ_η‖², μ of Eq. (37); pert γ_M(t) of Eq. (42)."""
    S, Pv, n = lp.S, lp.Pv, lp.n
    A, b = S["A"], S["b"]
    H = ca.diag(ca.mtimes(ca.DM.ones(1, n), A) + b) - A
    Eta = lp.X[swarm.ETA0:swarm.ETA0 + protocol.NETA, :]
    mu = ca.mtimes(Eta - lp.outs["eta"], H)                 # Eq. (37), H symmetric
    V = 0.5 * ca.sumsqr(mu)
    # M_η = μ̇ + K_η μ + β_η sign(μ) (Eq. (38)), sign as the model smooths it.
    Kmu = ca.repmat(Pv["K_eta"], 1, n) * mu
    M = lp.ddt(mu) + Kmu + Pv["beta_eta"] * sgn(mu, Pv["sign_eps"])
    # μᵀ tanh(μ/ε) ≥ 0, so V̇ ≤ −λmin(K)‖μ‖² + ‖μ‖‖M‖ whatever β: the instantaneous
    # bound of the implemented (boundary-layer) law.
    return {"V": V, "Vdot": lp.ddt(V), "radius": ca.norm_fro(mu),
            "pert": ca.mmax(ca.fabs(M)),                   # γ_M(t), ∞-norm
            "pw": ca.norm_fro(M) / ca.mmin(Pv["K_eta"]), "lam": ca.MX(1.0)}


def _eso(lp: _Loop, term: str, prm: np.ndarray) -> dict:
    """Theorem 2: V = πᵀ Q π with Q of Eq. (49), pert ‖N‖ = ‖π̇ − L π‖ (Eq. (50))."""
    X, nu, D, n = lp.X, lp.nu, lp.outs["D"], lp.n
    theta, psi = X[layout.THETA, :], X[layout.PSI, :]
    block, k, _ = ESO_BLOCK[term]
    L = term_eso_matrix(term, prm)
    Q = lyapunov_matrix(L)
    M1, M2 = ca.MX.sym("L", k, k), ca.MX.sym("Q", k, k)
    Z = X[_rows(block, slice(0, k)), :]
    if term == "eso-pitch":
        truth = ca.vertcat(theta, nu[layout.NU_Q, :], D[layout.D_Q, :])
    elif term == "eso-yaw":
        truth = ca.vertcat(psi * ca.cos(theta), nu[layout.NU_R, :], D[layout.D_R, :])
    else:
        p_e = X[layout.POSITION, :] - ca.repmat(lp.outs["p0"], 1, n)
        xi = _per_column(lambda ps, th, pe: ca.mtimes(R_IB(ps, th).T, pe), psi, theta, p_e,
                         n=n)
        truth = ca.vertcat(xi, nu[layout.NU_UVW, :], D[layout.D_P, :])
    pi = Z - truth
    V = ca.sum1(pi * ca.mtimes(M2, pi))
    pert = ca.sqrt(ca.sum1((lp.ddt(pi) - ca.mtimes(M1, pi)) ** 2))
    return {"V": V, "Vdot": lp.ddt(V), "radius": ca.sqrt(ca.sum1(pi**2)), "pert": pert,
            "pw": 2 * float(np.linalg.norm(Q, 2)) * pert,                 # Eq. (50), P = I
            "m1": L, "m2": Q, "M1": M1, "M2": M2}


def _dynamic(lp: _Loop, term: str, prm: np.ndarray) -> dict:
    """Theorem 3: V = (s² + φ² + φτ²)/2 (Eq. (55)), pert |N| of Eq. (59)."""
    X, nu, outs, Pv, n = lp.X, lp.nu, lp.outs, lp.Pv, lp.n
    j = CHANNEL[term]
    row, ch = layout.CHANNEL_ROWS[j], layout.CHANNELS[j]
    block, hat_row, D_hat_row = layout.CHANNEL_ESTIMATES[j]
    rho, rho_hat, D_hat = nu[row, :], X[_rows(block, hat_row), :], X[_rows(block, D_hat_row), :]
    phi, phi_tau = X[_rows("phi", j), :], X[_rows("phi_tau", j), :]
    s = rho - outs["ref"][j, :] + phi                   # Eq. (27)
    E = ca.vertcat(s, phi, phi_tau)
    V = 0.5 * ca.sum1(E**2)                             # Eq. (55)
    c, m = Pv["c_" + ch], Pv[layout.CHANNEL_INERTIA[j]]
    d_tau = outs["tau"][j, :] - outs["tau_cmd"][j, :]
    D_t = D_hat - outs["D"][row, :]
    pert = ca.fabs(2 * c * (rho_hat - rho) + D_t + d_tau / m)          # N of Eq. (59)
    # The implemented law (model/controller.py): ṡ = −c(2ŝ − φ − φτ) − D̃ + Δτ/m +
    # (ρ̇_d used − ρ̇_d true), and the compensators add the bounded c0 = w2 Δ²/2 +
    # l2 (Δτ/m)²/2, so V̇ ≤ −λ‖E‖² + ‖E‖‖N‖ + c0 (λ = λmin(L_ρ)).
    phi_dot = lp.X_dot[_rows("phi", j), :]
    s_hat = rho_hat - outs["ref"][j, :] + phi
    rd_used = outs["tau_cmd"][j, :] / m + c * (2 * s_hat - phi - phi_tau) + D_hat + phi_dot
    rd_true = lp.ddt(outs["ref"][j, :])
    N_impl = ca.fabs(2 * c * (rho_hat - rho) + D_t - d_tau / m - (rd_used - rd_true))
    _, Delta = velocity_compensator(phi, outs["ref"][j, :], Pv[ch + "_bar"], Pv["w1"], Pv["w2"])
    c0 = Pv["w2"] * Delta**2 / 2 + Pv["l2"] * (d_tau / m) ** 2 / 2
    lm = gain_matrix_min(term, prm)
    pw = (N_impl + ca.sqrt(N_impl**2 + 4 * lm * c0)) / (2 * lm) if lm > 0 else \
        ca.inf * ca.MX.ones(1, n)
    return {"V": V, "Vdot": lp.ddt(V), "radius": ca.sqrt(ca.sum1(E**2)), "pert": pert,
            "pw": pw}


def _angle(lp: _Loop, term: str, prm: np.ndarray) -> dict:
    """Theorem 4, step 1: V_a = e_aᵀ e_a / 2 (Eq. (60)), pert ‖M_a‖ of Eq. (61)."""
    X, nu, ref = lp.X, lp.nu, lp.outs["ref"]
    theta, psi = X[layout.THETA, :], X[layout.PSI, :]
    e_a = ca.vertcat(theta - X[_rows("cf_theta", 0), :], ssa(psi - X[_rows("cf_psi", 0), :]))
    V = 0.5 * ca.sum1(e_a**2)                           # Eq. (60)
    M_a = ca.vertcat(nu[layout.NU_Q, :] - ref[1, :],
                     (nu[layout.NU_R, :] - ref[2, :]) / ca.cos(theta))
    pert = ca.sqrt(ca.sum1(M_a**2))                     # Eq. (61)
    return {"V": V, "Vdot": lp.ddt(V), "radius": ca.sqrt(ca.sum1(e_a**2)), "pert": pert,
            "pw": pert / gain_matrix_min(term, prm)}


def _position(lp: _Loop, term: str, prm: np.ndarray) -> dict:
    """Theorem 4, step 2: V_p = e_pᵀ e_p / 2 (Eq. (62)), pert ‖M_p‖ of Eq. (70)."""
    e_p, Pv, n = lp.outs["e_p"], lp.Pv, lp.n
    V = 0.5 * ca.sum1(e_p**2)                           # Eq. (62)
    ex = _follower_extras(lp.S, n)
    U = ca.sqrt(ca.sum1(lp.nu[layout.NU_UVW, :] ** 2))
    Dy = Pv["Delta_y"]
    # ê_y + δ_y = −Δy tan ψ^d_e (Eq. (21)), so Δz follows from the guidance outputs.
    Dz = ca.sqrt(Dy**2 + (Dy * ca.tan(ex["psi_e_d"])) ** 2)
    Lp = ca.vertcat(ca.repmat(Pv["b_x"], 1, n), U / Dz, U / (ex["Delta_i"] * Dy))
    M_p = lp.ddt(e_p) + Lp * e_p                        # Eq. (70): ė = −L_p e + M_p
    pert = ca.sqrt(ca.sum1(M_p**2))
    lam = ca.fmin(ca.fmin(Lp[0, :], Lp[1, :]), Lp[2, :])
    return {"V": V, "Vdot": lp.ddt(V), "radius": ca.sqrt(ca.sum1(e_p**2)), "pert": pert,
            "pw": ca.if_else(lam > 0, pert / ca.fmax(lam, 1e-300), ca.inf), "lam": lam}


def family(term: str) -> str:
    """The family of a term, which decides how it is built: ``observer``, ``eso``,
    ``dynamic``, ``angle`` or ``position``."""
    if term == "observer":
        return "observer"
    if term in ESO_BLOCK:
        return "eso"
    if term in CHANNEL:
        return "dynamic"
    return "angle" if term == "kinematic-angle" else "position"


def _builder(term: str) -> Callable[[_Loop, str, np.ndarray], dict]:
    """The function that builds ``term`` on the closed loop."""
    return {"observer": _observer, "eso": _eso, "dynamic": _dynamic, "angle": _angle,
            "position": _position}[family(term)]


@dataclass(frozen=True)
class TermFunction:
    """A term on the closed loop: ``function(*swarm inputs, M1, M2) -> V, Vdot, radius,
    pert, pw, lam`` (each 1 × m; m = N, or 1 for the swarm-wide observer term). M1, M2 are
    the term's matrices (ESOs: L and Q), 1 × 1 zeros otherwise."""

    term: str
    function: ca.Function
    m1: np.ndarray
    m2: np.ndarray


def term_function(term: str, n: int, prm: np.ndarray) -> TermFunction:
    """Build V, V̇ of ``term`` for N = n followers (see the module docstring).

    ``radius`` is the norm the theorem bounds; ``pert`` the norm of the perturbation in
    its bound (ESOs: ‖N‖ = ‖π̇ − L π‖; dynamic: ‖N_ρ‖ of Eq. (59); angle: ‖M_a‖ of
    Eq. (61); position: ‖M_p‖ = ‖ė_p + L_p e_p‖ of Eq. (70); observer: max_i ‖M_ηi‖_∞ of
    Eq. (39), i.e. γ_M); ``pw`` the radius beyond which the proof's inequality gives
    V̇ ≤ 0 at that instant; ``lam`` λ_min of the term's gain matrix where it is
    state-dependent (position: L_p of Eq. (70)), else 1.
    """
    check_term(term)
    F = swarm.swarm_functions(n)
    S = swarm.symbols(n)   # the swarm's own input symbols, so shapes always agree
    args = [S[k] for k in swarm.SWARM_INPUTS]
    loop = _Loop(n, S, F["rhs"](*args), dict(zip(F["outputs"].name_out(), F["outputs"](*args))),
                 params.unpack(S["prm"]))
    T = {"m1": np.zeros((1, 1)), "m2": np.zeros((1, 1)), "M1": ca.MX.sym("M1", 1, 1),
         "M2": ca.MX.sym("M2", 1, 1), "lam": ca.MX.ones(1, n)}
    T.update(_builder(term)(loop, term, prm))
    names = ["V", "Vdot", "radius", "pert", "pw", "lam"]
    fun = ca.Function("lyap_" + term.replace("-", "_"), args + [T["M1"], T["M2"]],
                      [T[k] for k in names], list(swarm.SWARM_INPUTS) + ["M1", "M2"], names)
    return TermFunction(term, fun.expand(), T["m1"], T["m2"])


def evaluate(tf: TermFunction, samples: Iterable[tuple]) -> dict[str, np.ndarray]:
    """Evaluate a term at each tuple of swarm inputs in ``samples``: arrays (T, m)."""
    rows: dict[str, list] = {k: [] for k in tf.function.name_out()}
    for args in samples:
        for k, v in zip(tf.function.name_out(), tf.function(*args, tf.m1, tf.m2)):
            rows[k].append(np.array(v).ravel())
    return {k: np.array(v) for k, v in rows.items()}
