"""What the derivation checks differentiate along: the sampling ranges, the leader's
exact flow (Eq. (3)) and the plant's flow with its lumped uncertainties (Eqs. (1), (35)).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvswarm.model import leader, vehicle
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import symbolic_parameters, time_derivative

PI = float(np.pi)
# Sampling ranges: attitudes away from the θ = ±π/2 singularity of Eq. (35), velocities
# a little beyond the physical bounds of Sec. VI.
R_ANG = (-PI, PI)
R_PITCH = (-1.2, 1.2)
R_VEL = (-4.0, 4.0)
R_RATE = (-0.6, 0.6)
R_POS = (-20.0, 20.0)
R_T = (0.0, 100.0)
R_TAU = (-600.0, 600.0)     # inside ±τ̄: the actuators' saturation is inactive
R_D = (-0.2, 0.2)           # the disturbance bound of Sec. VI
R_ERR = (-1.0, 1.0)         # estimation errors


def leader_flow(lp: np.ndarray) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """Symbol t and the leader's p0, ṗ0, s0, ṡ0 at t (Eq. (3), exact derivatives)."""
    t = ca.SX.sym("t")
    p0, p0_dot, s0, s0_dot = leader.leader_function()(t, ca.DM(lp))
    return t, p0, p0_dot, s0, s0_dot


@dataclass(frozen=True)
class PlantFlow:
    """Plant symbols with unsaturated torques (Eqs. (1), (35)).

    ``P`` the parameters by name, ``x``, ``tau``, ``d`` the state, torques and
    disturbance, ``x_dot`` the state rate, ``D = F + d`` and its rate ``D_dot``.
    """

    P: dict[str, ca.SX]
    x: ca.SX
    tau: ca.SX
    d: ca.SX
    x_dot: ca.SX
    D: ca.SX
    D_dot: ca.SX


def plant_flow(prm: np.ndarray) -> PlantFlow:
    """The plant's flow with the parameters ``prm`` (see :class:`PlantFlow`)."""
    P = symbolic_parameters(prm)
    x = ca.SX.sym("x", layout.NX)
    tau, d = ca.SX.sym("tau", layout.N_TAU), ca.SX.sym("d", layout.N_DIST)
    x_dot, D, _ = vehicle.plant(x, tau, d, P)
    # The disturbance is held between draws (setup.md), so Ḋ = ∂F/∂x ẋ there.
    D_dot = time_derivative(D, [x], [x_dot])
    return PlantFlow(P, x, tau, d, x_dot, D, D_dot)
