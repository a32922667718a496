"""Frames and rotations (Appendix A, Eqs. (4), (6), (17)).

Conventions: the inertial frame {I} has z pointing down (Eq. (35)); every rotation of
the paper is the two-angle product R(α, β) = Rz(α) Ry(β) of Appendix A, with no roll.
"""
from __future__ import annotations

import casadi as ca


def Rz(a: ca.SX) -> ca.SX:
    """Rotation about z by ``a`` (Appendix A)."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def Ry(b: ca.SX) -> ca.SX:
    """Rotation about y by ``b`` (Appendix A)."""
    c, s = ca.cos(b), ca.sin(b)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def Rzy(a: ca.SX, b: ca.SX) -> ca.SX:
    """R_B^A(α, β) = Rz(α) Ry(β) of Appendix A."""
    return ca.mtimes(Rz(a), Ry(b))


def R_IB(psi: ca.SX, theta: ca.SX) -> ca.SX:
    """Body-to-inertial rotation R^I_B(ψ, θ) of Eqs. (6), (35): ṗ = R^I_B ν_B."""
    return Rzy(psi, theta)


def R_FI(chi: ca.SX, upsilon: ca.SX) -> ca.SX:
    """Inertial-to-Serret–Frenet rotation R^F_I(χ0, υ0) of Eq. (2).

    The x axis of {F} is the leader's velocity direction
    [cos χ cos υ, sin χ cos υ, −sin υ] (Eq. (19)), so {F}→{I} is Rz(χ) Ry(υ) and the
    map used in Eq. (2) is its transpose.
    """
    return Rzy(chi, upsilon).T


def skew(w: ca.SX) -> ca.SX:
    """Skew-symmetric matrix with skew(w) x = w × x."""
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )


def S_FI(chi_dot: ca.SX, upsilon: ca.SX, upsilon_dot: ca.SX) -> ca.SX:
    """Eq. (4): Ṙ^F_I = S^F_I R^F_I.

    Derived as −skew(ω_F) with ω_F = [−χ̇ sin υ, υ̇, χ̇ cos υ] the angular velocity of
    {F} in {F}; it agrees with the printed matrix.
    """
    omega = ca.vertcat(-chi_dot * ca.sin(upsilon), upsilon_dot, chi_dot * ca.cos(upsilon))
    return -skew(omega)


def S_BI(r: ca.SX, q: ca.SX, theta: ca.SX) -> ca.SX:
    """Eq. (17): d/dt R^B_I = S^B_I R^B_I for the roll-free body frame.

    −skew(ω_B) with ω_B = [−r tan θ, q, r]: the two-angle frame of Eq. (35)
    (θ̇ = q, ψ̇ = r / cos θ) turns about its own x axis at −r tan θ.
    """
    return -skew(ca.vertcat(-r * ca.tan(theta), q, r))


def ssa(a: ca.SX) -> ca.SX:
    """Smallest signed angle, wrapped to [−π, π).

    ``floor`` rather than ``atan2(sin, cos)``: one transcendental fewer per wrap.
    """
    return a - 2 * ca.pi * ca.floor((a + ca.pi) / (2 * ca.pi))


def sat(a: ca.SX, lower: ca.SX, upper: ca.SX) -> ca.SX:
    """sat(a, upper, lower) of Eq. (32), elementwise."""
    return ca.fmin(ca.fmax(a, lower), upper)
