"""Improved 3D line-of-sight guidance, Eqs. (20)-(25), and the surge law of Eq. (26).

Regularizations (each constant a scenario setting, see model/params.py):

* attack and sideslip angles: α = atan2(ŵ, max(û, U_ε)), β = atan2(v̂, √(max(û, U_ε)² +
  ŵ²)). The plain atan2(ŵ, û) flips to ±π when û < 0 (at rest, braking), which flips
  the sign of u_d in Eq. (26); a torpedo AUV has |α|, |β| < π/2 and the floor keeps it.
* γ = f̂ / Û is computed as f̂ / √(Û² + U_ε²) and clipped to |γ| ≤ γ_max < 1: at rest
  both f̂ and Û are estimation noise, and Eq. (22) is singular at |γ| = 1.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.frames import R_FI, R_IB, sat


def estimated_errors(p_e_hat: ca.SX, s_hat: ca.SX, d: ca.SX, nu_hat: ca.SX, psi: ca.SX,
                     theta: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Eq. (20): ê_p, Û and f̂_p from the observer and ESO estimates."""
    R = R_FI(s_hat[0], s_hat[1])
    e_hat = ca.mtimes(R, p_e_hat - d)
    U_hat = ca.norm_2(nu_hat)
    f_hat = ca.mtimes(ca.mtimes(R, R_IB(psi, theta)), nu_hat - ca.vertcat(U_hat, 0, 0))
    return e_hat, U_hat, f_hat


def delta(e: ca.SX, gamma: ca.SX, Delta: ca.SX) -> ca.SX:
    """Eq. (22): the auxiliary term δ that solves U δ / √(Δ² + (e + δ)²) = f (Eq. (67)).

    Squaring gives (1 − γ²) δ² − 2 γ² e δ − γ² (Δ² + e²) = 0; the root with sign(δ) =
    sign(γ) is the printed one (checked in tests/test_guidance.py).
    """
    g2 = gamma**2
    return (e * g2 + gamma * ca.sqrt(Delta**2 * (1 - g2) + e**2)) / (1 - g2)


def attack_sideslip(nu_hat: ca.SX, U_eps: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Attack and sideslip angles from the estimated velocities, floored surge."""
    u_pos = ca.fmax(nu_hat[0], U_eps)
    alpha = ca.atan2(nu_hat[2], u_pos)
    beta = ca.atan2(nu_hat[1], ca.sqrt(u_pos**2 + nu_hat[2]**2))
    return alpha, beta


def los(e_hat: ca.SX, U_hat: ca.SX, f_hat: ca.SX, P: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """Eqs. (21)-(22): desired relative angles ψ^d_e, θ^d_e and Δ_i of Eq. (26).

    Δz uses the estimated ê_y (the printed e_y is not available to the follower).
    """
    Dy = P["Delta_y"]
    gmax = P["gamma_max"]
    U_reg = ca.sqrt(U_hat**2 + P["U_eps"] ** 2)
    gamma_y = sat(f_hat[1] / U_reg, -gmax, gmax)
    gamma_z = sat(f_hat[2] / U_reg, -gmax, gmax)
    dy = delta(e_hat[1], gamma_y, Dy)
    ey = e_hat[1] + dy
    Dz = ca.sqrt(Dy**2 + ey**2)
    dz = delta(e_hat[2], gamma_z, Dz)
    ez = e_hat[2] + dz
    return {
        "psi_e_d": ca.atan(-ey / Dy),
        "theta_e_d": ca.atan(ez / Dz),
        "Delta_i": ca.sqrt(Dy**2 + ey**2 + ez**2) / Dy,
        "delta_y": dy,
        "delta_z": dz,
    }


def desired_attitude(psi_e_d: ca.SX, theta_e_d: ca.SX, s_hat: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Eqs. (23)-(25): θ^d, ψ^d with R^F_B(ψ^d_e, θ^d_e) = R^F_I(χ̂, υ̂) R^I_B(ψ^d, θ^d).

    The body x axis Rz(χ̂)Ry(υ̂)[cos ψe cos θe, sin ψe cos θe, −sin θe] gives both angles;
    its components are the printed Eq. (25) and the argument of Eq. (24).
    """
    ce = ca.cos(theta_e_d)
    x_F = ca.vertcat(ca.cos(psi_e_d) * ce, ca.sin(psi_e_d) * ce, -ca.sin(theta_e_d))
    x_I = ca.mtimes(R_FI(s_hat[0], s_hat[1]).T, x_F)
    theta_d = ca.asin(sat(-x_I[2], -1, 1))
    psi_d = ca.atan2(x_I[1], x_I[0])
    return theta_d, psi_d


def surge_command(e_hat: ca.SX, f_hat: ca.SX, U0_hat: ca.SX, alpha: ca.SX, beta: ca.SX,
                  Delta_i: ca.SX, b_x: ca.SX) -> ca.SX:
    """Eq. (26), first row: u_d = (−b_x ê_x + Û0 − f̂_x) cos α cos β Δ_i."""
    return (-b_x * e_hat[0] + U0_hat - f_hat[0]) * ca.cos(alpha) * ca.cos(beta) * Delta_i
