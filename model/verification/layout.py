"""The vehicle's (and the leader's) structure as the verification reads it: which rows of
the plant state, of the disturbance and of the controller state are which quantity, the
three torque channels, the parameter names of the Kirchhoff model and the sampling box.

Every index the verification needs into the 5-DOF vehicle of model/vehicle.py (Eqs. (1),
(35), (36)) is here, so that a vehicle with another structure changes this module (or
has it read from its own definition) instead of every check.
"""
from __future__ import annotations

import numpy as np

from .. import vehicle

#: Plant state x = [x, y, z, θ, ψ, u, v, w, q, r] (Eq. (35)), NX rows.
NX = vehicle.NX
POSITION = slice(0, 3)
POSE = slice(0, 5)                 # [x, y, z, θ, ψ]: the input of the kinematics Eq. (35)
ATTITUDE = slice(3, 5)             # [θ, ψ]: what the follower law measures
THETA, PSI = 3, 4
NU = slice(5, 10)                  # ν = [u, v, w, q, r]
NU_B = slice(5, 8)                 # ν_B = [u, v, w]
W, Q, R = 7, 8, 9
VELOCITY_ROWS = (5, 6, 7, 8, 9)    # u, v, w, q, r: what a velocity-free law must not read

#: Rows of ν, of D = F + d (Eq. (1)) and of d: u, v, w, q, r.
NU_UVW = slice(0, 3)
NU_Q, NU_R = 3, 4
D_V, D_W, D_Q, D_R = 1, 2, 3, 4
D_P = slice(0, 3)                  # D_p = [D_u, D_v, D_w] of Eq. (18)
N_DIST = 5
N_TAU = 3                          # τ = [τu, τq, τr]
TAU_U, TAU_Q, TAU_R = 0, 1, 2

#: The torque channels ρ = u, q, r of Theorem 3, in the order of τ: the row of ρ in ν
#: (and of D_ρ in D), its inertia, and where its ESO keeps ρ̂ and D̂_ρ (block of the
#: controller state, row of ρ̂, row of D̂_ρ).
CHANNELS = ("u", "q", "r")
CHANNEL_ROWS = (0, 3, 4)
CHANNEL_INERTIA = ("m11", "m55", "m66")
CHANNEL_ESTIMATES = (("eso_p", 3, 6), ("eso_q", 1, 2), ("eso_r", 1, 2))

#: The Kirchhoff model behind Eq. (36): diagonal inertia and linear damping by axis
#: (roll removed, so there is no m44, d44), and the restoring pitch moment G h.
LINEAR_INERTIA = ("m11", "m22", "m33")
PITCH_INERTIA, YAW_INERTIA = "m55", "m66"
LINEAR_DAMPING = ("d11", "d22", "d33")
PITCH_DAMPING, YAW_DAMPING = "d55", "d66"
RESTORING = "Gh"

#: Sampling box of x [x, y, z, θ, ψ, u, v, w, q, r] (per-entry low, high): attitudes away
#: from the θ = ±π/2 singularity of Eq. (35), velocities a little beyond the physical
#: bounds of Sec. VI.
X_BOX = (np.array([-20, -20, -20, -1.2, -np.pi, -4, -4, -4, -0.6, -0.6]),
         np.array([20, 20, 20, 1.2, np.pi, 4, 4, 4, 0.6, 0.6]))

#: Rows of the leader's parameters lp (model/leader.py) that offset its path in x, y, z.
LEADER_PATH_OFFSETS = (1, 5, 9)
