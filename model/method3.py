"""Method 3: a centralized RBF neural-network dynamic surface controller (Sec. VI).

The paper's reference [20] is not available; this is the project's stand-in for that
class of controller (adaptive RBF-NN approximation of the lumped uncertainties with
backstepping / dynamic surface control and σ-modification, as in Wang, Wang & Peng,
and Li, Ge et al.). Centralized: every follower hears the leader at all times
(B = I, no distributed observer) and measures its own body velocities (no ESO).

Layers, reusing the model's own functions where they are the same:

1. the formation error of Eq. (2) from the leader's data (``leader.formation_error``);
2. conventional 3D LOS (``guidance.los`` with f = 0, ``guidance.desired_attitude``,
   ``guidance.surge_command``) with α, β from the measured velocities;
3. first-order dynamic-surface filters (time constant T_f) on θ_d, ψ_d and u_d, and
   on the virtual rates q_d, r_d: their rates are the derivatives backstepping needs;
4. per channel ρ ∈ {u, q, r}: z = ρ − ρ_f, τ = m (−k z + ρ̇_f − Ŵᵀ S(Z)),
   Ŵ̇ = Γ (S(Z) z − σ Ŵ), with Gaussian RBFs S of the scaled velocities Z;
   V = z²/2 + W̃ᵀW̃/(2Γ) gives V̇ = −k z² − σ W̃ᵀŴ + z ε (uniform ultimate bound).

Torques are limited only by the actuators (setup.md). Its gains are its own (``GAINS``,
scenario section ``gains.method3``), after ``params.LAYOUT`` in its ``prm``.
"""
from __future__ import annotations

import itertools

import casadi as ca
import numpy as np

from auvswarm.model import guidance, leader, params, vehicle
from auvswarm.model.frames import ssa
from auvswarm.model.spec import Gain, Method

#: RBF centres in the scaled velocity space: the corners of [−1, 1]⁵ and the origin.
CENTRES = np.vstack([np.zeros(5), np.array(list(itertools.product((-1.0, 1.0), repeat=5)))])
NODES = CENTRES.shape[0]

CTRL_LAYOUT: tuple[tuple[str, int], ...] = (
    ("dsc", 5),        # filtered [θ_f, ψ_f, u_f, q_f, r_f]
    ("W_u", NODES), ("W_q", NODES), ("W_r", NODES),
)
NC: int = sum(n for _, n in CTRL_LAYOUT)

#: Tuned by hand, once (``_notes``); every one positive.
GAINS: tuple[Gain, ...] = (
    Gain("T_f", 0.3, doc="dynamic-surface filter time constant (s)"),
    Gain("k", (1.0, 2.0, 2.0), doc="velocity-error gains, as c_u, c_q, c_r of Table I"),
    Gain("Gamma", 20.0, doc="RBF weight adaptation rate"),
    Gain("sigma", 0.05, doc="sigma-modification"),
    Gain("width", 1.0, doc="RBF width in the scaled velocity space"),
    Gain("scale", (2.0, 0.5, 0.5, 0.5, 0.5), doc="u, v, w, q, r scaling of the RBF inputs"),
)


def rbf(Z: ca.SX, width: ca.SX) -> ca.SX:
    """Gaussian RBF vector S(Z) = exp(−‖Z − c_k‖² / (2 b²)) over ``CENTRES``."""
    C = ca.DM(CENTRES)
    d2 = ca.sum2((ca.repmat(Z.T, NODES, 1) - C) ** 2)
    return ca.exp(-d2 / (2 * width**2))


def method3(att: ca.SX, nu: ca.SX, c: ca.SX, rel0: ca.SX, s0: ca.SX, d: ca.SX,
            P: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """Method 3 for one follower: the controller state rate and torques; ``P`` holds
    ``params.LAYOUT``'s names and those of ``GAINS``."""
    theta, psi = att[0], att[1]
    f, Wu, Wq, Wr = (c[0:5], c[5:5 + NODES], c[5 + NODES:5 + 2 * NODES],
                     c[5 + 2 * NODES:5 + 3 * NODES])
    Tf = P["T_f"]

    e_p = leader.formation_error(rel0, ca.SX.zeros(3), d, s0)
    zero = ca.SX.zeros(3)
    L = guidance.los(e_p, ca.norm_2(nu[0:3]), zero, P)
    theta_d, psi_d = guidance.desired_attitude(L["psi_e_d"], L["theta_e_d"], s0)
    alpha, beta = guidance.attack_sideslip(nu[0:3], P["U_eps"])
    u_d = guidance.surge_command(e_p, zero, s0[2], alpha, beta, L["Delta_i"], P["b_x"])

    theta_f_dot = (theta_d - f[0]) / Tf
    psi_f_dot = ssa(psi_d - f[1]) / Tf
    u_f_dot = (u_d - f[2]) / Tf
    q_d = -P["b_theta"] * (theta - f[0]) + theta_f_dot
    r_d = (-P["b_psi"] * ssa(psi - f[1]) + psi_f_dot) * ca.cos(theta)
    q_f_dot = (q_d - f[3]) / Tf
    r_f_dot = (r_d - f[4]) / Tf

    S = rbf(nu / P["scale"], P["width"])
    k, m = P["k"], vehicle.inertia(P)
    z = ca.vertcat(nu[0] - f[2], nu[3] - f[3], nu[4] - f[4])
    ref_dot = ca.vertcat(u_f_dot, q_f_dot, r_f_dot)
    W = [Wu, Wq, Wr]
    tau = ca.vertcat(*[m[j] * (-k[j] * z[j] + ref_dot[j] - ca.dot(W[j], S)) for j in range(3)])
    W_dot = [P["Gamma"] * (S * z[j] - P["sigma"] * W[j]) for j in range(3)]
    c_dot = ca.vertcat(theta_f_dot, psi_f_dot, u_f_dot, q_f_dot, r_f_dot, *W_dot)
    return {"c_dot": c_dot, "tau_cmd": tau, "tau": tau, "ref": ca.vertcat(f[2], q_d, r_d)}


def follower_function() -> ca.Function:
    """``follower3(att, nu, c, rel0, s0, d, prm) -> (c_dot, tau_cmd, tau, ref)``."""
    names = ("att", "nu", "c", "rel0", "s0", "d", "prm")
    sizes = (2, 5, NC, 3, 3, 3, params.size(M3.gain_layout))
    S = [ca.SX.sym(n, k) for n, k in zip(names, sizes)]
    out = method3(*S[:-1], params.unpack(S[-1], M3.gain_layout))
    outs = ("c_dot", "tau_cmd", "tau", "ref")
    return ca.Function("follower3", S, [out[k] for k in outs], list(names), list(outs))


def initial_state(att: ca.SX) -> ca.SX:
    """Filters at the current attitude, at rest; weights zero."""
    c = ca.SX.zeros(NC)
    c[0], c[1] = att[0], att[1]
    return c


def _notes(scenario) -> str:
    """How the gains of ``scenario.gains.method3`` were chosen, for reports."""
    values = ", ".join(f"{k} = {v}" for k, v in scenario.gains.method3.model_dump().items())
    return (f"Method 3's gains (scenario `gains.method3`): {values}. They were tuned by "
            "hand, and only lightly: T_f, k (as c_u, c_q, c_r of Table I), Gamma and "
            "sigma were chosen once for a stable, converging run, not optimised; the RBF "
            "layout (centres at the origin and the corners of the scaled velocity cube "
            "[-1, 1]^5, width, input scaling) was fixed a priori. Its ranking against "
            "Methods 1 and 2 is the ranking of this stand-in, not of [20].")


M3 = Method(
    name="M3", title="Method 3",
    description="centralized RBF-NN dynamic surface control with sigma-modification "
                "(B = I, measured body velocities, no observer/ESO): the project's "
                "stand-in for the paper's reference [20], which is not available",
    law=method3, follower=follower_function, layout=CTRL_LAYOUT,
    initial_state=initial_state, centralized=True,
    measurements=("attitude", "body velocity", "leader state"),
    backends=("c", "casadi"), notes=_notes, gains=GAINS)
