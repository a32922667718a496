"""The leader (Sec. VI, Eq. (3)) and the formation tracking error (Eq. (2)).

Path per axis: c0 + c1 t + a cos(ω t) + b sin(ω t). Leader parameters:
``lp = [ω, x0, x1, xa, xb, y0, y1, ya, yb, z0, z1, za, zb]``.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.frames import R_FI

NLP = 13


def path(t: ca.SX, lp: ca.SX) -> ca.SX:
    """Sec. VI: the leader's position p0(t)."""
    w = lp[0]
    axis = [lp[1 + 4 * k:5 + 4 * k] for k in range(3)]
    return ca.vertcat(*[c[0] + c[1] * t + c[2] * ca.cos(w * t) + c[3] * ca.sin(w * t)
                        for c in axis])


def s0_of(p0_dot: ca.SX) -> ca.SX:
    """Eq. (3): s0 = [χ0, υ0, U0] from the leader's velocity."""
    xd, yd, zd = p0_dot[0], p0_dot[1], p0_dot[2]
    chi = ca.atan2(yd, xd)
    upsilon = ca.atan(-zd / ca.sqrt(xd**2 + yd**2))
    return ca.vertcat(chi, upsilon, ca.norm_2(p0_dot))


def leader_function() -> ca.Function:
    """``leader(t, lp) -> (p0, p0_dot, s0, s0_dot)``.

    The derivatives are CasADi's exact derivatives of the path in t, not differences.
    """
    t = ca.SX.sym("t")
    lp = ca.SX.sym("lp", NLP)
    p0 = path(t, lp)
    p0_dot = ca.jacobian(p0, t)
    s0 = s0_of(p0_dot)
    s0_dot = ca.jacobian(s0, t)
    return ca.Function("leader", [t, lp], [p0, p0_dot, s0, s0_dot],
                       ["t", "lp"], ["p0", "p0_dot", "s0", "s0_dot"])


def formation_error(p: ca.SX, p0: ca.SX, d: ca.SX, s0: ca.SX) -> ca.SX:
    """Eq. (2): e_p = R^F_I(χ0, υ0) (p − p0 − d), d expressed in {I}."""
    return ca.mtimes(R_FI(s0[0], s0[1]), p - p0 - d)
