"""Magnitude- and rate-limited second-order command filter (Farrell et al., IEEE TAC
2009, "Command filtered backstepping").

Not in the paper. Eq. (26) needs θ̇^d, ψ̇^d and Eq. (29) needs u̇_d, q̇_d, ṙ_d; numerical
differentiation amplifies estimation noise (setup.md). The filter turns a raw command
x_d into a smooth x_c with exact derivatives ẋ_c (its state) and ẍ_c (its right-hand
side), and bounds the commanded rate, which is what keeps q and r inside their ranges
when the guidance asks for a large turn.

State [x_c, ẋ_c]:
    ẍ_c = 2 ζ ω [ sat_R( ω / (2ζ) · (sat_M(x_d) − x_c) ) − ẋ_c ]
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.frames import sat, ssa


def rhs(z: ca.SX, error: ca.SX, rate: ca.SX, omega: ca.SX, zeta: ca.SX) -> ca.SX:
    """[ẋ_c, ẍ_c] for the filter state z = [x_c, ẋ_c] and the error sat_M(x_d) − x_c."""
    v = sat(omega / (2 * zeta) * error, -rate, rate)
    return ca.vertcat(z[1], 2 * zeta * omega * (v - z[1]))


def magnitude_error(z: ca.SX, x_d: ca.SX, magnitude: ca.SX) -> ca.SX:
    """sat_M(x_d) − x_c for a bounded command (surge, pitch)."""
    return sat(x_d, -magnitude, magnitude) - z[0]


def angle_error(z: ca.SX, x_d: ca.SX) -> ca.SX:
    """ssa(x_d − x_c) for a heading, so x_c stays continuous across ±π."""
    return ssa(x_d - z[0])
