"""A truth plant the controllers were not designed on: a 6-DOF torpedo AUV with roll.

Not in the paper. The controllers still believe the 5-DOF model of model/vehicle.py
(Eqs. (1), (35), (36)); this plant is what they steer instead. Its equations (Fossen
2011, Chs. 2-3 and 7, Kirchhoff's equations for a diagonal inertia):

* kinematics: ṗ = R_zyx(φ, θ, ψ) [u, v, w], [φ̇, θ̇, ψ̇] = T(φ, θ) [p, q, r];
* dynamics: M ν̇_r = τ6 − C(ν_r) ν_r − D(ν_r) ν_r − g(η), with M = diag(m1..m6) the
  rigid body plus added mass, C(ν) ν = [ω × M1 v; ω × M2 ω + v × M1 v] (the full
  rigid-body and added-mass Coriolis of a diagonal inertia: its roll row (m2 − m3) v w +
  (m5 − m6) q r vanishes only when m2 = m3 and m5 = m6), D(ν) = diag(d_l) + diag(d_q) |ν|
  linear and quadratic damping, and g(η) the restoring moments of a metacentric height
  BG (CG below CB, W = B): K = −W BG cos θ sin φ, M = −W BG sin θ;
* current as in model/vehicle.py: the hydrodynamics act on ν_r = ν − [R^T V_c; 0] and
  ν̇ = ν̇_r + [d/dt(R^T V_c); 0];
* actuators (model/actuators.py: lag, rate limits, fin authority ∝ u_r |u_r|) and
  sensors (model/sensors.py: sampled, held, noisy) as plant states.

Departures from a full REMUS model (Prestero 2001), documented here: the inertia is
diagonal (the off-diagonal m z_G and added-mass cross terms Y_ṙ, Z_q̇, M_ẇ, N_v̇ are
dropped: the design model's inertia is diagonal, and so is the plant's); the speed-proportional body-lift
terms (Y_uv, Z_uw, M_uq, N_ur) are left out (the Munk moment itself is in C(ν) ν, from
the added masses); the vehicle is neutrally buoyant (Prestero's W − B ≈ −7 N left
out); the propeller's roll torque is left out. The lumped disturbance d of Eq. (1)
acts on u, v, w, q, r as on the 5-DOF plant.

The parameters are the plant's own (``OWN_PARAMETERS``, after ``params.LAYOUT`` in
``prm``); their values are scenario settings (sim/scenario/plant.py, defaults from
Prestero 2001 and Fossen's PythonVehicleSimulator ``remus100.py``).
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model import actuators, sensors
from auvswarm.model.frames import Rz, Ry, sat, skew
from auvswarm.model.spec import Vehicle
from auvswarm.model.vehicle import ACTUATED, DOFS, INERTIA

RIGID: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
STATES: tuple[str, ...] = RIGID + actuators.STATES + sensors.STATES
NX = len(STATES)
#: The rows of ν = [u, v, w, p, q, r] that Eq. (1)'s DOFs u, v, w, q, r are.
DOF_ROWS: tuple[int, ...] = (0, 1, 2, 4, 5)
#: The rigid body's parameters: inertia (with added mass), damping, restoring.
BODY_PARAMETERS: tuple[tuple[str, int], ...] = (
    ("v6_m", 6), ("v6_dl", 6), ("v6_dq", 6), ("v6_Gh", 1))
OWN_PARAMETERS = BODY_PARAMETERS + actuators.PARAMETERS + sensors.PARAMETERS


def Rx(a: ca.SX) -> ca.SX:
    """Rotation about x by ``a``."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def R_zyx(phi: ca.SX, theta: ca.SX, psi: ca.SX) -> ca.SX:
    """Body-to-inertial rotation Rz(ψ) Ry(θ) Rx(φ); R_IB(ψ, θ) of Eq. (35) at φ = 0."""
    return ca.mtimes(ca.mtimes(Rz(psi), Ry(theta)), Rx(phi))


def T_zyx(phi: ca.SX, theta: ca.SX) -> ca.SX:
    """[φ̇, θ̇, ψ̇] = T(φ, θ) [p, q, r] (Fossen 2011, Eq. (2.41))."""
    c, s, t, ct = ca.cos(phi), ca.sin(phi), ca.tan(theta), ca.cos(theta)
    return ca.vertcat(ca.horzcat(1, s * t, c * t), ca.horzcat(0, c, -s),
                      ca.horzcat(0, s / ct, c / ct))


def kinematics(eta: ca.SX, nu: ca.SX) -> ca.SX:
    """η̇ = [R_zyx v; T ω] for η = [x, y, z, φ, θ, ψ], ν = [u, v, w, p, q, r]."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    return ca.vertcat(ca.mtimes(R_zyx(phi, theta, psi), nu[0:3]),
                      ca.mtimes(T_zyx(phi, theta), nu[3:6]))


def coriolis(nu: ca.SX, m: ca.SX) -> ca.SX:
    """C(ν) ν of a diagonal inertia m: [ω × M1 v; ω × M2 ω + v × M1 v] (Kirchhoff)."""
    v, w = nu[0:3], nu[3:6]
    Mv, Mw = m[0:3] * v, m[3:6] * w
    return ca.vertcat(ca.cross(w, Mv), ca.cross(w, Mw) + ca.cross(v, Mv))


def restoring(phi: ca.SX, theta: ca.SX, Gh: ca.SX) -> ca.SX:
    """g(η) for W = B and CG a metacentric height BG below CB (Gh = W BG)."""
    return ca.vertcat(0, 0, 0, Gh * ca.cos(theta) * ca.sin(phi), Gh * ca.sin(theta), 0)


def acceleration(eta: ca.SX, nu_r: ca.SX, tau6: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """ν̇_r = M⁻¹ (τ6 − C(ν_r) ν_r − D(ν_r) ν_r − g(η))."""
    m = P["v6_m"]
    damping = P["v6_dl"] * nu_r + P["v6_dq"] * ca.fabs(nu_r) * nu_r
    return (tau6 - coriolis(nu_r, m) - damping
            - restoring(eta[3], eta[4], P["v6_Gh"])) / m


def plant(x: ca.SX, tau_cmd: ca.SX, d: ca.SX, P: dict[str, ca.SX],
          vc: ca.SX | None = None) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The 6-DOF plant with its actuators; ``Vehicle.plant``'s signature.

    Returns the state rate, the lumped uncertainties of Eq. (1) as the controllers'
    ESOs see them (the acceleration of u, v, w, q, r less sat(τ_cmd)/m_ρ with the
    inertias the controller believes, ``params.LAYOUT``'s m11, m55, m66) and the
    applied [τu, τq, τr].
    """
    eta, nu, a = x[0:6], x[6:12], x[12:15]
    R_BI = R_zyx(eta[3], eta[4], eta[5]).T
    vc = ca.SX.zeros(6) if vc is None else vc
    vc_B = ca.mtimes(R_BI, vc[0:3])
    nu_r = ca.vertcat(nu[0:3] - vc_B, nu[3:6])
    tau6, tau = actuators.forces(a, nu_r[0], P)
    transport = -ca.mtimes(skew(nu[3:6]), vc_B) + ca.mtimes(R_BI, vc[3:6])
    d6 = ca.vertcat(d[0:3], 0, d[3:5])
    nu_dot = acceleration(eta, nu_r, tau6, P) + ca.vertcat(transport, 0, 0, 0) + d6
    a_dot = actuators.rate(a, actuators.allocation(tau_cmd, nu_r[0], P), P)
    believed = sat(tau_cmd, -P["tau_max"], P["tau_max"])
    inv_m = ca.vertcat(*[1 / P[INERTIA[k]] if k in ACTUATED else 0 for k in DOFS])
    b_tau = ca.vertcat(*[believed[ACTUATED.index(k)] if k in ACTUATED else 0 for k in DOFS])
    D = nu_dot[list(DOF_ROWS)] - inv_m * b_tau
    x_dot = ca.vertcat(kinematics(eta, nu), nu_dot, a_dot, ca.SX.zeros(len(sensors.STATES)))
    return x_dot, D, tau


def sample(x: ca.SX, noise: ca.SX, flags: ca.SX, p0: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """The sensors' sample-and-hold (model/sensors.py) at the sensors ``flags`` marks."""
    k = len(RIGID) + len(actuators.STATES)
    reading = sensors.measurements(x[4:6], x[0:3], p0, noise, P)
    return ca.vertcat(x[0:k], sensors.hold(x[k:], reading, flags))


def energy(x: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """½ νᵀ M ν + W BG (1 − cos φ cos θ): conserved unforced, undamped."""
    nu = x[6:12]
    return (0.5 * ca.dot(P["v6_m"] * nu, nu)
            + P["v6_Gh"] * (1 - ca.cos(x[3]) * ca.cos(x[4])))


def at_rest(pose: ca.SX) -> ca.SX:
    """At ``pose`` [x, y, z, θ, ψ], level in roll, at rest, actuators idle; the held
    attitude at the pose (the driver samples every sensor at t = 0)."""
    return ca.vertcat(pose[0:3], 0, pose[3:5], ca.SX.zeros(6 + len(actuators.STATES)),
                      pose[3:5], ca.SX.zeros(3))


def _rows(*names: str) -> tuple[int, ...]:
    return tuple(STATES.index(k) for k in names)


SIXDOF = Vehicle(
    name="6dof",
    description="a REMUS 100 class torpedo AUV with roll (Prestero 2001): diagonal "
                "inertia, quadratic damping, fins and propeller with lag and rate "
                "limits, sampled noisy sensors",
    states=STATES, inputs=("tau_u", "tau_q", "tau_r"), disturbances=DOFS,
    parameters=("m11", "m55", "m66", "tau_max"), plant=plant, at_rest=at_rest,
    attitude=_rows("theta", "psi"), velocity=_rows("u", "v", "w", "q", "r"),
    energy=energy, backends=("c", "casadi"), own_parameters=OWN_PARAMETERS,
    noise=sensors.NOISE, sample=sample, sensor_rates=sensors.RATES,
    sensed_attitude=_rows("theta_m", "psi_m"), sensed_offset=_rows("rx_m", "ry_m", "rz_m"))
