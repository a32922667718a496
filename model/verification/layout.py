"""The vehicle's (and the leader's) structure as the verification reads it: which rows of
the plant state, of the disturbance and of the controller state are which quantity, the
three torque channels, the parameter names of the Kirchhoff model and the sampling box.

Every index the verification needs into the 5-DOF vehicle of model/vehicle.py (Eqs. (1),
(35), (36)) is here, so that a vehicle with another structure changes this module instead
of every check. Rows are looked up by name in the vehicle's ``STATES``, ``DOFS`` and
``INPUTS``, inertias in its ``INERTIA``; the slices assume the contiguous blocks of
Eq. (35).
"""
from __future__ import annotations

import numpy as np

from auvswarm.model import vehicle

_X = vehicle.STATES.index
_DOF = vehicle.DOFS.index

#: Plant state x = [x, y, z, θ, ψ, u, v, w, q, r] (Eq. (35)), NX rows.
NX = vehicle.NX
POSITION = slice(_X("x"), _X("z") + 1)
POSE = slice(_X("x"), _X("psi") + 1)     # [x, y, z, θ, ψ]: the input of the kinematics (35)
ATTITUDE = slice(_X("theta"), _X("psi") + 1)   # [θ, ψ]: what the follower law measures
THETA, PSI = _X("theta"), _X("psi")
NU = slice(_X("u"), _X("r") + 1)         # ν = [u, v, w, q, r]
NU_B = slice(_X("u"), _X("w") + 1)       # ν_B = [u, v, w]
W, Q, R = _X("w"), _X("q"), _X("r")
#: u, v, w, q, r: what a velocity-free law must not read.
VELOCITY_ROWS = tuple(_X(k) for k in vehicle.DOFS)

#: Rows of ν, of D = F + d (Eq. (1)) and of d: u, v, w, q, r.
NU_UVW = slice(_DOF("u"), _DOF("w") + 1)
NU_Q, NU_R = _DOF("q"), _DOF("r")
D_V, D_W, D_Q, D_R = _DOF("v"), _DOF("w"), _DOF("q"), _DOF("r")
D_P = NU_UVW                             # D_p = [D_u, D_v, D_w] of Eq. (18)
N_DIST = len(vehicle.DOFS)
N_TAU = len(vehicle.INPUTS)              # τ = [τu, τq, τr]
TAU_U, TAU_Q, TAU_R = (vehicle.INPUTS.index(k) for k in ("tau_u", "tau_q", "tau_r"))

#: The torque channels ρ = u, q, r of Theorem 3, in the order of τ: the row of ρ in ν
#: (and of D_ρ in D), its inertia, and where its ESO keeps ρ̂ and D̂_ρ (block of the
#: controller state, row of ρ̂, row of D̂_ρ).
CHANNELS = vehicle.ACTUATED
CHANNEL_ROWS = tuple(_DOF(k) for k in CHANNELS)
CHANNEL_INERTIA = tuple(vehicle.INERTIA[k] for k in CHANNELS)
CHANNEL_ESTIMATES = (("eso_p", 3, 6), ("eso_q", 1, 2), ("eso_r", 1, 2))

#: The Kirchhoff model behind Eq. (36): diagonal inertia and linear damping by axis
#: (roll removed, so there is no m44, d44), and the restoring pitch moment G h.
LINEAR_INERTIA = tuple(vehicle.INERTIA[k] for k in ("u", "v", "w"))
PITCH_INERTIA, YAW_INERTIA = vehicle.INERTIA["q"], vehicle.INERTIA["r"]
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
