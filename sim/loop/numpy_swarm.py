"""The swarm closed loop written again in plain NumPy, vectorized over followers.

What a user who does not know CasADi would write from the same equations (model/*.py
documents each one): no symbolic layer, one array operation per equation, every
per-follower quantity an array of shape (N,). It is the peer of the benchmark and an
independent oracle for the CasADi model in the tests, so it imports only the parameter
*layout* and the state layout from ``auvswarm.model``, never an equation.

Arrays follow the CasADi layout: the swarm state X is (NXF, N), one column a follower.
"""
from __future__ import annotations

import numpy as np

from auvswarm.model import params, protocol, vehicle
from auvswarm.model.spec import Layers

NX = vehicle.NX
NC = protocol.NC
_OFF = {name: NX + protocol.offset(name) for name, _ in protocol.CTRL_LAYOUT}
LAYERS_M1 = Layers()


def unpack(prm: np.ndarray) -> dict[str, float | np.ndarray]:
    """Named parameters: floats, or arrays for the vector entries (K_eta, kq, ...)."""
    out, k = {}, 0
    for name, n in params.LAYOUT:
        out[name] = float(prm[k]) if n == 1 else np.asarray(prm[k:k + n], dtype=float)
        k += n
    return out


# --- rotations (Appendix A): R(a, b) = Rz(a) Ry(b), applied to (3, N) vectors ---------

def _rzy(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rz(a) Ry(b) as an array (3, 3, N)."""
    ca_, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    z = np.zeros_like(ca_)
    return np.array([[ca_ * cb, -sa, ca_ * sb],
                     [sa * cb, ca_, sa * sb],
                     [-sb, z, cb]])


def _mv(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v per follower: (3, 3, N) times (3, N)."""
    return np.einsum("ijn,jn->in", R, v)


def _mtv(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rᵀ v per follower."""
    return np.einsum("jin,jn->in", R, v)


def _ssa(a: np.ndarray) -> np.ndarray:
    """Angle wrapped to [−π, π) by floor (model/frames.py)."""
    return a - 2 * np.pi * np.floor((a + np.pi) / (2 * np.pi))


def _sat(a, lo, hi):
    return np.minimum(np.maximum(a, lo), hi)


# --- leader, Sec. VI and Eq. (3) ---------------------------------------------------

def leader(t: float, lp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p0, s0) at t: the path and [χ0, υ0, U0] from its analytic derivative."""
    w = lp[0]
    c = lp[1:].reshape(3, 4)   # per axis: offset, rate, cos, sin
    p0 = c[:, 0] + c[:, 1] * t + c[:, 2] * np.cos(w * t) + c[:, 3] * np.sin(w * t)
    v = c[:, 1] - c[:, 2] * w * np.sin(w * t) + c[:, 3] * w * np.cos(w * t)
    s0 = np.array([np.arctan2(v[1], v[0]), np.arctan(-v[2] / np.hypot(v[0], v[1])),
                   np.linalg.norm(v)])
    return p0, s0


# --- the plant, Eqs. (1), (35) -----------------------------------------------------

def current(t: float, P: dict) -> tuple[np.ndarray, np.ndarray]:
    """Ocean current V_c = V_c0 + a_c sin(ω_c t) (inertial) and its rate."""
    w = P["vc_omega"]
    return P["vc0"] + P["vc_amp"] * np.sin(w * t), P["vc_amp"] * w * np.cos(w * t)


def plant(x: np.ndarray, tau_cmd: np.ndarray, d: np.ndarray, P: dict,
          t: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ẋ, D, τ applied) for plant states x (10, N), commands (3, N), d (5, N).

    Hydrodynamics act on the velocity through the water ν − R^B_I V_c; the velocity
    over ground changes also by the transport term d/dt(R^B_I V_c).
    """
    tau = _sat(tau_cmd, -P["tau_max"], P["tau_max"])
    theta, psi = x[3], x[4]
    q, r = x[8], x[9]
    Vc, Vc_dot = current(t, P)
    R_ib = _rzy(psi, theta)
    vc_B = _mtv(R_ib, np.repeat(Vc[:, None], x.shape[1], axis=1))
    u, v, w = x[5:8] - vc_B
    omega = np.array([-r * np.tan(theta), q, r])
    transport = -np.cross(omega, vc_B, axis=0) \
        + _mtv(R_ib, np.repeat(Vc_dot[:, None], x.shape[1], axis=1))
    m11, m22, m33, m55, m66 = (P[k] for k in ("m11", "m22", "m33", "m55", "m66"))
    F = np.array([
        (m22 * v * r - m33 * w * q - P["d11"] * u) / m11,
        (-m11 * u * r - P["d22"] * v) / m22,
        (m11 * u * q - P["d33"] * w) / m33,
        ((m33 - m11) * u * w - P["d55"] * q - P["Gh"] * np.sin(theta)) / m55,
        ((m11 - m22) * u * v - P["d66"] * r) / m66,
    ])
    D = F + d + np.vstack([transport, np.zeros((2, x.shape[1]))])
    nu_dot = D.copy()
    nu_dot[0] += tau[0] / m11
    nu_dot[3] += tau[1] / m55
    nu_dot[4] += tau[2] / m66
    p_dot = _mv(_rzy(psi, theta), x[5:8])
    x_dot = np.vstack([p_dot, q, r / np.cos(theta), nu_dot])
    return x_dot, D, tau


# --- one layer at a time, all followers at once --------------------------------------

def _cf(z: np.ndarray, err: np.ndarray, rate: float, om: float, ze: float) -> np.ndarray:
    """Command filter [ẋ_c, ẍ_c] (model/command_filter.py)."""
    v = _sat(om / (2 * ze) * err, -rate, rate)
    return np.array([z[1], 2 * ze * om * (v - z[1])])


def _delta(e, g, Dl):
    """Eq. (22)."""
    g2 = g**2
    return (e * g2 + g * np.sqrt(Dl**2 * (1 - g2) + e**2)) / (1 - g2)


def _states(c: np.ndarray) -> dict[str, np.ndarray]:
    """The controller state's blocks, (k, N) each."""
    return {name: c[off - NX:off - NX + n] for (name, n), off in
            zip(protocol.CTRL_LAYOUT, _OFF.values())}


def _drive(eta_hat, nbr_eta, nbr_rel, deg, b, rel0, s0, P):
    """Eqs. (11), (12): neighbourhood error μ and drive g."""
    y0 = np.vstack([rel0, np.repeat(s0[:, None], rel0.shape[1], axis=1)])
    mu = (deg + b) * eta_hat - nbr_eta - np.vstack([nbr_rel, np.zeros_like(nbr_rel)]) \
        - b * y0
    eps = P["sign_eps"]
    sg = np.tanh(mu / max(eps, 1e-300)) if eps > 0 else np.sign(mu)
    return -P["K_eta"][:, None] * mu - P["beta_eta"] * sg


def _guidance(theta, psi, p_e, s_hat, d, nu_g, P, improved_los):
    """Eqs. (20)-(26): (e_hat, f_hat, θ_d, ψ_d, u_d)."""
    R_fi = _rzy(s_hat[0], s_hat[1])             # R^F_I = R_fiᵀ
    e_hat = _mtv(R_fi, p_e - d)
    U_hat = np.sqrt(np.sum(nu_g**2, axis=0))
    rel_v = nu_g - np.vstack([U_hat, np.zeros_like(U_hat), np.zeros_like(U_hat)])
    f_hat = _mtv(R_fi, _mv(_rzy(psi, theta), rel_v))
    if not improved_los:
        f_hat = np.zeros_like(f_hat)
    # Eqs. (21), (22)
    Dy, gmax = P["Delta_y"], P["gamma_max"]
    U_reg = np.sqrt(U_hat**2 + P["U_eps"]**2)
    gy = _sat(f_hat[1] / U_reg, -gmax, gmax)
    gz = _sat(f_hat[2] / U_reg, -gmax, gmax)
    ey = e_hat[1] + _delta(e_hat[1], gy, Dy)
    Dz = np.sqrt(Dy**2 + ey**2)
    ez = e_hat[2] + _delta(e_hat[2], gz, Dz)
    psi_e_d, theta_e_d = np.arctan(-ey / Dy), np.arctan(ez / Dz)
    Delta_i = np.sqrt(Dy**2 + ey**2 + ez**2) / Dy
    # Eqs. (23)-(25)
    ce = np.cos(theta_e_d)
    x_F = np.array([np.cos(psi_e_d) * ce, np.sin(psi_e_d) * ce, -np.sin(theta_e_d)])
    x_I = _mv(R_fi, x_F)
    theta_d = np.arcsin(_sat(-x_I[2], -1, 1))
    psi_d = np.arctan2(x_I[1], x_I[0])
    # Eq. (26), surge
    u_pos = np.maximum(nu_g[0], P["U_eps"])
    alpha = np.arctan2(nu_g[2], u_pos)
    beta = np.arctan2(nu_g[1], np.sqrt(u_pos**2 + nu_g[2]**2))
    u_d = (-P["b_x"] * e_hat[0] + s_hat[2] - f_hat[0]) * np.cos(alpha) * np.cos(beta) \
        * Delta_i
    return theta_d, psi_d, u_d


def _commands(B, theta, psi, q_hat, r_hat, theta_d, psi_d, u_d, P):
    """Command filters and Eq. (26) rows 2-3: (filter rates, ref, ref_dot)."""
    cfu, cft, cfp = B["cf_u"], B["cf_theta"], B["cf_psi"]
    om, ze = P["omega_n"], P["zeta"]
    cfu_dot = _cf(cfu, _sat(u_d, -P["mag_u"], P["mag_u"]) - cfu[0], P["rate_u"], om, ze)
    cft_dot = _cf(cft, _sat(theta_d, -P["mag_theta"], P["mag_theta"]) - cft[0],
                  P["rate_theta"], om, ze)
    cfp_dot = _cf(cfp, _ssa(psi_d - cfp[0]), P["rate_psi"], om, ze)
    q_d = -P["b_theta"] * (theta - cft[0]) + cft[1]
    yaw = -P["b_psi"] * _ssa(psi - cfp[0]) + cfp[1]
    r_d = yaw * np.cos(theta)
    q_d_dot = -P["b_theta"] * (q_hat - cft[1]) + cft_dot[1]
    yaw_dot = -P["b_psi"] * (r_hat / np.cos(theta) - cfp[1]) + cfp_dot[1]
    r_d_dot = yaw_dot * np.cos(theta) - yaw * np.sin(theta) * q_hat
    return ((cfu_dot, cft_dot, cfp_dot), np.array([cfu[0], q_d, r_d]),
            np.array([cfu[1], q_d_dot, r_d_dot]))


def _dynamic(B, rho_hat, D_rho, ref, ref_dot, P, compensators):
    """Eqs. (27)-(32): (φ̇, φ̇τ, τ_cmd, τ)."""
    phi, phi_tau = B["phi"], B["phi_tau"]
    rho_bar = np.array([P["u_bar"], P["q_bar"], P["r_bar"]])[:, None]
    c_rho = np.array([P["c_u"], P["c_q"], P["c_r"]])[:, None]
    m_rho = np.array([P[vehicle.INERTIA[k]] for k in vehicle.ACTUATED])[:, None]
    Delta = _sat(ref, -rho_bar, rho_bar) - ref
    phi_dot = -P["w1"] * phi - P["w2"] * Delta if compensators else np.zeros_like(phi)
    s_rho = rho_hat - ref + phi
    tau_cmd = m_rho * (-c_rho * (2 * s_rho - phi - phi_tau) + ref_dot - D_rho - phi_dot)
    Delta_tau = _sat(tau_cmd, -P["tau_bar"], P["tau_bar"]) - tau_cmd
    if compensators:
        phi_tau_dot = -P["l1"] * phi_tau + P["l2"] * Delta_tau / m_rho
        tau = tau_cmd + Delta_tau
    else:
        phi_tau_dot, tau = np.zeros_like(phi_tau), tau_cmd
    return phi_dot, phi_tau_dot, tau_cmd, tau


def _esos(B, theta, psi, q_hat, r_hat, p_e, s_hat, tau, P):
    """Eqs. (13), (14), (18), driven by the applied torques: the three ESO rates."""
    eq, er, ep = B["eso_q"], B["eso_r"], B["eso_p"]
    tau_a = _sat(tau, -P["tau_max"], P["tau_max"])
    kq, kr = P["kq"], P["kr"]
    e = eq[0] - theta
    eq_dot = np.array([-kq[0] * e + eq[1], -kq[1] * e + tau_a[1] / P["m55"] + eq[2],
                       -kq[2] * e])
    e = er[0] - psi * np.cos(theta)
    er_dot = np.array([-kr[0] * e + er[1] - q_hat * psi * np.sin(theta),
                       -kr[1] * e + tau_a[2] / P["m66"] + er[2], -kr[2] * e])
    R_ib = _rzy(psi, theta)
    xi_e = _mtv(R_ib, p_e)
    e3 = ep[0:3] - xi_e
    omega = np.array([-r_hat * np.tan(theta), q_hat, r_hat])
    S_xi = -np.cross(omega, xi_e, axis=0)          # S^B_I ξ = −ω × ξ
    chi, ups, U0 = s_hat
    p0_dot = U0 * np.array([np.cos(chi) * np.cos(ups), np.sin(chi) * np.cos(ups),
                            -np.sin(ups)])
    K1, K2, K3 = (P[k][:, None] for k in ("Kp1", "Kp2", "Kp3"))
    tau_p = np.vstack([tau_a[0] / P["m11"], np.zeros((2, tau_a.shape[1]))])
    ep_dot = np.vstack([-K1 * e3 + S_xi + ep[3:6] - _mtv(R_ib, p0_dot),
                        -K2 * e3 + ep[6:9] + tau_p,
                        -K3 * e3])
    return eq_dot, er_dot, ep_dot


def follower(att, c, nbr_eta, nbr_rel, deg, b, rel0, s0, d, P, layers=LAYERS_M1):
    """The protocol of every follower: (g, c_dot_rest, tau_cmd, tau, ref), each (k, N).

    ``c`` is the controller state (NC, N); the neighbour sums are (6, N) and (3, N);
    deg, b are (N,); rel0, d are (3, N); s0 is (3,) (the leader's, shared). ``layers``
    (model/spec.py) says which layers of the protocol are kept.
    """
    theta, psi = att[0], att[1]
    B = _states(c)
    ep, eq, er = B["eso_p"], B["eso_q"], B["eso_r"]
    p_e, s_hat = B["eta_hat"][0:3], B["eta_hat"][3:6]
    nu_hat = np.array([ep[3], ep[4], ep[5], eq[1], er[1]])
    D_hat = np.array([ep[6], ep[7], ep[8], eq[2], er[2]])
    g = _drive(B["eta_hat"], nbr_eta, nbr_rel, deg, b, rel0, s0, P)
    # estimates that shape the commands, saturated at the physical ranges
    nu_g = _sat(nu_hat[0:3], -P["nu_max"][:, None], P["nu_max"][:, None])
    D_c = _sat(D_hat, -P["D_max"], P["D_max"])
    theta_d, psi_d, u_d = _guidance(theta, psi, p_e, s_hat, d, nu_g, P, layers.improved_los)
    q_hat, r_hat = nu_hat[3], nu_hat[4]
    cf_dots, ref, ref_dot = _commands(B, theta, psi, q_hat, r_hat, theta_d, psi_d, u_d, P)
    phi_dot, phi_tau_dot, tau_cmd, tau = _dynamic(
        B, np.array([nu_g[0], q_hat, r_hat]), np.array([D_c[0], D_c[3], D_c[4]]), ref,
        ref_dot, P, layers.compensators)
    # eso.observed_position: the ESO's ξp origin, the leader or the formation point
    esos = _esos(B, theta, psi, q_hat, r_hat, p_e - P["eso_origin"] * d, s_hat, tau, P)
    rest = np.vstack([*esos, *cf_dots, phi_dot, phi_tau_dot])
    return g, rest, tau_cmd, tau, ref


# --- the swarm ---------------------------------------------------------------------

def _closed_loop(X, t, lp, A, b, Hinv, dist, D_off, P, layers):
    Xp, C = X[:NX], X[NX:]
    pos = Xp[0:3]
    p0, s0 = leader(t, lp)
    b = np.ravel(b)
    deg = A.sum(axis=0)
    Eta = X[_OFF["eta_hat"]:_OFF["eta_hat"] + 6]
    nbr_eta = Eta @ A                     # column i: Σ_j a_ij η̂_j
    nbr_rel = pos * deg - pos @ A         # Σ_j a_ij (p_i − p_j)
    rel0 = pos - p0[:, None]
    g, rest, tau_cmd, tau, ref = follower(Xp[3:5], C, nbr_eta, nbr_rel, deg, b, rel0, s0,
                                          D_off, P, layers)
    x_dot, D, tau_applied = plant(Xp, tau, dist, P, t)
    eta_dot = g @ Hinv                    # H dη̂/dt = g, solved with the given H⁻¹
    X_dot = np.vstack([x_dot, eta_dot, rest])
    return X_dot, dict(tau_cmd=tau_cmd, tau=tau_applied, ref=ref, D=D, p0=p0, s0=s0,
                       rel0=rel0)


def rhs(X, t, lp, A, b, Hinv, dist, D_off, P, layers=LAYERS_M1) -> np.ndarray:
    """Ẋ (NXF, N): the arguments of model/swarm.py with P from ``unpack``."""
    return _closed_loop(X, t, lp, A, b, Hinv, dist, D_off, P, layers)[0]


def step(X, t, lp, A, b, Hinv, dist, D_off, P, dt, layers=LAYERS_M1) -> np.ndarray:
    """One RK4 step with disturbance and topology held over it."""
    a = (lp, A, b, Hinv, dist, D_off, P, layers)
    k1 = rhs(X, t, *a)
    k2 = rhs(X + dt / 2 * k1, t + dt / 2, *a)
    k3 = rhs(X + dt / 2 * k2, t + dt / 2, *a)
    k4 = rhs(X + dt * k3, t + dt, *a)
    return X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def outputs(X, t, lp, A, b, Hinv, dist, D_off, P, layers=LAYERS_M1) -> dict[str, np.ndarray]:
    """The logged outputs of model/swarm.py: tau_cmd, tau, ref, D, p0, s0, e_p, eta."""
    _, o = _closed_loop(X, t, lp, A, b, Hinv, dist, D_off, P, layers)
    p0, s0 = o["p0"], o["s0"]
    R_fi = _rzy(np.array([s0[0]]), np.array([s0[1]]))[:, :, 0]
    e_p = R_fi.T @ (X[0:3] - p0[:, None] - D_off)          # Eq. (2)
    eta = np.vstack([o["rel0"], np.repeat(s0[:, None], X.shape[1], axis=1)])
    return {"tau_cmd": o["tau_cmd"], "tau": o["tau"], "ref": o["ref"], "D": o["D"],
            "p0": p0[:, None], "s0": s0[:, None], "e_p": e_p, "eta": eta}
