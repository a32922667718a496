"""The cascaded extended state observers, Eqs. (13)-(19).

Each ESO has the structure ż = −k1 ε + (model term) + z2, ż2 = −k2 ε + (input) + z3,
ż3 = −k3 ε, with ε the innovation (estimate minus measurement). The model terms are
derived from the plant (model/vehicle.py) and checked against the derivative of the
observed quantity by ``auvswarm verify`` (model/verification/derivation_eso.py, tested in
tests/test_verify.py).
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.frames import R_IB, S_BI

#: The values of ``gains.eso.origin``, in the order of the parameter ``eso_origin``.
ESO_ORIGINS = ("leader", "formation")


def eso_pitch(z: ca.SX, theta: ca.SX, tau_q: ca.SX, k: ca.SX, m55: ca.SX) -> ca.SX:
    """Eq. (13): pitch ESO, z = [θ̂, q̂, D̂q]; θ̇ = q, q̇ = τq/m55 + Dq. As printed."""
    e = z[0] - theta
    return ca.vertcat(-k[0] * e + z[1], -k[1] * e + tau_q / m55 + z[2], -k[2] * e)


def xi_r(theta: ca.SX, psi: ca.SX) -> ca.SX:
    """ξ_r = ψ cos θ, the yaw ESO's measured output (Sec. IV-A)."""
    return psi * ca.cos(theta)


def eso_yaw(z: ca.SX, theta: ca.SX, psi: ca.SX, q_hat: ca.SX, tau_r: ca.SX, k: ca.SX,
            m66: ca.SX) -> ca.SX:
    """Eq. (14): yaw ESO, z = [ξ̂r, r̂, D̂r].

    Departure from the print: d/dt(ψ cos θ) = r − q ψ sin θ (with ψ̇ = r / cos θ,
    θ̇ = q), so the model term is r̂ − q̂ ψ sin θ; the printed −q̂ ξ_r = −q̂ ψ cos θ is not
    the derivative of the observed quantity.
    """
    e = z[0] - xi_r(theta, psi)
    return ca.vertcat(-k[0] * e + z[1] - q_hat * psi * ca.sin(theta),
                      -k[1] * e + tau_r / m66 + z[2],
                      -k[2] * e)


def xi_p(psi: ca.SX, theta: ca.SX, p_e: ca.SX) -> ca.SX:
    """Eqs. (15), (19): ξ_p = R^B_I(ψ, θ) p_e (with p̂_e it is ξ^e_p)."""
    return ca.mtimes(R_IB(psi, theta).T, p_e)


def observed_position(p_e_hat: ca.SX, d: ca.SX, origin: ca.SX) -> ca.SX:
    """The position the translational ESO observes: p̂_e − o d_i, o = ``eso_origin``.

    o = 0 is Eq. (15) as printed, ξp = R^B_I (p_i − p0). Departure (o = 1, the setting
    ``gains.eso.origin: formation``): ξp = R^B_I (p_i − p0 − d_i), the formation error in
    {B}. d_i is constant, so Eq. (16) holds unchanged for it: ξ̇p = S^B_I ξp + ν_B − R^B_I ṗ0
    (the derivation ``auvswarm verify`` checks, with p0 + d_i for p0). Its model term
    S^B_I(r̂, q̂, θ) ξ^e_p is evaluated with the ESO's own rate estimates, so a rate error
    enters the ESO as the lumped disturbance (r̃, q̃) × ξp: with o = 0 that lever arm is
    |d_i|, up to 100 m in a 100-vehicle wedge, and the back rows' ν̂ errs by 0.8-1 m/s
    (swarm-100: steady EV max 0.07 m/s in F1-F10, 0.96 in F91-F100); with o = 1 it is the
    tracking error, centimetres (EV 0.01 m/s in every row).
    """
    return p_e_hat - origin * d


def p0_dot_hat(s_hat: ca.SX) -> ca.SX:
    """Eq. (19): ṗ^e_0 = Û0 [cos χ̂ cos υ̂, sin χ̂ cos υ̂, −sin υ̂]."""
    chi, ups, U0 = s_hat[0], s_hat[1], s_hat[2]
    return U0 * ca.vertcat(ca.cos(chi) * ca.cos(ups), ca.sin(chi) * ca.cos(ups), -ca.sin(ups))


def eso_translational(z: ca.SX, psi: ca.SX, theta: ca.SX, p_e_hat: ca.SX, s_hat: ca.SX,
                      q_hat: ca.SX, r_hat: ca.SX, tau_u: ca.SX, K1: ca.SX, K2: ca.SX,
                      K3: ca.SX, m11: ca.SX) -> ca.SX:
    """Eq. (18): translational ESO, z = [ξ̂p (3), ν̂_B (3), D̂p (3)].

    Model of Eq. (16): ξ̇p = S^B_I(r, q, θ) ξp + ν_B − R^B_I ṗ0, ν̇_B = τp + Dp, with ξp
    replaced by ξ^e_p and ṗ0 by ṗ^e_0 from the distributed observer (Eq. (19)).
    """
    R_BI = R_IB(psi, theta).T
    xi_e = ca.mtimes(R_BI, p_e_hat)
    e = z[0:3] - xi_e
    nu_hat, D_hat = z[3:6], z[6:9]
    tau_p = ca.vertcat(tau_u / m11, 0, 0)
    return ca.vertcat(
        -K1 * e + ca.mtimes(S_BI(r_hat, q_hat, theta), xi_e) + nu_hat
        - ca.mtimes(R_BI, p0_dot_hat(s_hat)),
        -K2 * e + D_hat + tau_p,
        -K3 * e,
    )
