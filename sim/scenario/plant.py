"""The truth plant's sections of ``vehicle``: ``sixdof``, ``actuators``, ``sensors``.

Read only by a vehicle with parameters of its own (``Vehicle.own_parameters``, e.g.
``vehicle.model: 6dof``, model/vehicle6dof.py); the controller's design model stays the
``vehicle`` section's Table I keys. Defaults: a REMUS 100 (Prestero 2001, "Verification
of a six-degree of freedom simulation model for the REMUS autonomous underwater
vehicle", MIT/WHOI thesis, Tables of coefficients; Fossen's PythonVehicleSimulator
``vehicles/remus100.py`` for the actuator time constants, the fin limit and the
low-speed linear damping). Values marked "assumed" have no published source and are
sensor- or servo-class numbers.
"""
from __future__ import annotations

from auvswarm.model.vehicle6dof import OWN_PARAMETERS
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario.types import NONNEGATIVE, POSITIVE, Section, vector

#: m − X_u̇, m − Y_v̇, m − Z_ẇ, Ixx − K_ṗ, Iyy − M_q̇, Izz − N_ṙ (Prestero: m = W / g =
#: 30.48 kg, X_u̇ = −0.93, Y_v̇ = Z_ẇ = −35.5 kg, Ixx = 0.177, Iyy = Izz = 3.45,
#: K_ṗ = −0.0704, M_q̇ = N_ṙ = −4.88 kg m²).
REMUS_M = (31.41, 65.98, 65.98, 0.2474, 8.33, 8.33)
#: W BG = 299 N × z_G = 0.0196 m (Prestero).
REMUS_GH = 5.860


class SixDof(Section):
    """The rigid body of model/vehicle6dof.py (SI units)."""
    m: vector(6, POSITIVE) = REMUS_M
    #: linear damping: Fossen's remus100.py rules (surge, sway, heave time constants
    #: 20 s; roll, pitch damping ratios 0.3, 0.8 at the restoring frequencies; yaw time
    #: constant 1 s) applied to these inertias
    dl: vector(6, NONNEGATIVE) = (1.571, 3.299, 3.299, 0.7225, 11.18, 8.33)
    #: quadratic damping −X_u|u|, −Y_v|v|, −Z_w|w|, −K_p|p|, −M_q|q|, −N_r|r| (Prestero;
    #: Z_w|w| as Y_v|v| for the axisymmetric hull)
    dq: vector(6, NONNEGATIVE) = (1.62, 1310.0, 1310.0, 0.13, 188.0, 94.0)
    Gh: POSITIVE = REMUS_GH


class Actuators(Section):
    """Propeller and fins of model/actuators.py, order [thrust, stern planes, rudder]."""
    #: propeller 1 s, fins 0.1 s (Fossen's remus100.py T_n, T_delta)
    T: vector(3, POSITIVE) = (1.0, 0.1, 0.1)
    #: assumed: 20 N/s thrust, 1 rad/s (57 deg/s) fin servos
    rate: vector(3, POSITIVE) = (20.0, 1.0, 1.0)
    #: assumed: Prestero's axial drag at the 2.5 m/s top speed, 1.62 × 2.5² ≈ 10 N
    thrust_max: POSITIVE = 10.0
    #: |M_uuδs|, |N_uuδr| (Prestero)
    fin_gain: vector(2, POSITIVE) = (6.15, 6.15)
    #: 15 deg (Fossen's remus100.py deltaMax)
    fin_max: POSITIVE = 0.2618
    #: |M_uuδs / Z_uuδs| = 6.15 / 9.64 (Prestero)
    fin_arm: POSITIVE = 0.638
    #: assumed: below 0.3 m/s the fins are allocated as at 0.3 m/s
    U_alloc: POSITIVE = 0.3


class Sensors(Section):
    """Sampled, held, noisy sensors of model/sensors.py (assumed class numbers)."""
    #: AHRS class: pitch 0.2 deg, heading 1 deg RMS (e.g. Xsens MTi-300 data sheet)
    sigma_att: vector(2, NONNEGATIVE) = (0.00349, 0.01745)
    #: pressure sensor class: 0.02 m (0.02 % of a 100 m full scale)
    sigma_z: NONNEGATIVE = 0.02
    #: acoustic ranging (USBL class): 0.02 m + 0.2 % of the range
    sigma_r0: NONNEGATIVE = 0.02
    sigma_rk: NONNEGATIVE = 0.002
    scale: NONNEGATIVE = 1.0
    rate_ahrs: POSITIVE = 100.0
    rate_depth: POSITIVE = 10.0
    rate_acoustic: POSITIVE = 1.0


#: Section of ``vehicle`` -> prefix of its parameters' names in ``OWN_PARAMETERS``.
PREFIXES = {"sixdof": "v6_", "actuators": "act_", "sensors": "sen_"}


def own_values(vehicle: Section) -> dict[str, object]:
    """The truth plant's parameters by their ``OWN_PARAMETERS`` names."""
    out = {}
    for section, prefix in PREFIXES.items():
        for key, value in getattr(vehicle, section).model_dump().items():
            out[prefix + key] = value
    assert set(out) == {name for name, _ in OWN_PARAMETERS}, "plant sections out of step"
    return out


def check_sensors(vehicle: Section, dt: float, table_hz: float) -> None:
    """Every sensor rate at most the noise draws' rate and the step rate."""
    top = min(table_hz, 1.0 / dt)
    for key in ("rate_ahrs", "rate_depth", "rate_acoustic"):
        rate = getattr(vehicle.sensors, key)
        if rate > top * (1 + 1e-9):
            raise ScenarioError(f"vehicle.sensors.{key}", f"must be at most {top:g} Hz (the "
                                f"noise is drawn at disturbance.rate_hz and a sample needs a "
                                f"step), got {rate:g}")
