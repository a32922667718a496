"""Derivation checks of the plant (Eqs. (1), (36)): the velocity terms F from the
Kirchhoff model, the printed Eq. (36), and the heave row of Eq. (1).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import vehicle
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import (Check, derivation_check, symbolic_parameters,
    worst_residual)
from auvswarm.model.verification.flows import R_D, R_TAU, plant_flow


def kirchhoff_F(x: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """F_(·) of Eq. (1) derived from M ν̇ + C(ν) ν + D ν + g(η) = τ.

    Diagonal M = diag(m11, m22, m33, m44, m55, m66), Kirchhoff's C(ν) ν =
    [ω × M_v v; v × M_v v + ω × M_ω ω], linear damping, restoring pitch moment
    G h sin θ; roll removed (p = 0, φ = 0), so the roll row is dropped.
    """
    theta, q, r = x[layout.THETA], x[layout.Q], x[layout.R]
    v = x[layout.NU_B]
    omega = ca.vertcat(0, q, r)
    Mv = ca.vertcat(*(P[k] for k in layout.LINEAR_INERTIA))
    m55, m66 = P[layout.PITCH_INERTIA], P[layout.YAW_INERTIA]
    Mw = ca.vertcat(0, m55, m66)     # m44 multiplies p = 0
    force = -ca.cross(omega, Mv * v) - ca.vertcat(*(P[k] for k in layout.LINEAR_DAMPING)) * v
    moment = (-ca.cross(v, Mv * v) - ca.cross(omega, Mw * omega)
              - ca.vertcat(0, P[layout.PITCH_DAMPING] * q + P[layout.RESTORING] * ca.sin(theta),
                           P[layout.YAW_DAMPING] * r))
    return ca.vertcat(force / Mv, moment[1] / m55, moment[2] / m66)


def printed_F36(x: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """Eq. (36) exactly as printed (yaw coupling (m11 − m22) u w / m66)."""
    theta = x[layout.THETA]
    u, v, w, q, r = (x[k] for k in layout.VELOCITY_ROWS)
    m11, m22, m33, m55, m66 = P["m11"], P["m22"], P["m33"], P["m55"], P["m66"]
    return ca.vertcat(
        m22 / m11 * v * r - m33 / m11 * w * q - P["d11"] / m11 * u,
        -m11 / m22 * u * r - P["d22"] / m22 * v,
        m11 / m33 * u * q - P["d33"] / m33 * w,
        (m33 - m11) / m55 * u * w - P["d55"] / m55 * q - P["Gh"] * ca.sin(theta) / m55,
        (m11 - m22) / m66 * u * w - P["d66"] / m66 * r)


def check_eq36(prm: np.ndarray) -> Check:
    """Eq. (36) from the diagonal-inertia Kirchhoff model with roll removed."""
    P = symbolic_parameters(prm)
    x = ca.SX.sym("x", layout.NX)
    derived = kirchhoff_F(x, P)
    res = worst_residual(vehicle.F(x, P) - derived, [x], [layout.X_BOX])
    res_p = worst_residual(printed_F36(x, P) - derived, [x], [layout.X_BOX])
    return derivation_check(
        "eq36-kirchhoff", "(36)", res,
        "vehicle.F vs the Kirchhoff model M ν̇ + C(ν)ν + Dν + g = τ (diagonal M, p = 0); "
        "derived F_r = ((m11 − m22) u v − d66 r)/m66", res_p,
        "F_r = ((m11 − m22) u w − d66 r)/m66")


def check_eq1_Dw(prm: np.ndarray) -> Check:
    """Eq. (1): the heave row reads ẇ = F_w + d_w = D_v in print; it is D_w."""
    F = plant_flow(prm)
    syms, ranges = [F.x, F.tau, F.d], [layout.X_BOX, R_TAU, R_D]
    res = worst_residual(F.x_dot[layout.W] - F.D[layout.D_W], syms, ranges)
    res_p = worst_residual(F.x_dot[layout.W] - F.D[layout.D_V], syms, ranges)
    return derivation_check("eq1-heave-Dw", "(1)", res, "plant ẇ vs D_w = F_w + d_w", res_p,
                            "ẇ = D_v")
