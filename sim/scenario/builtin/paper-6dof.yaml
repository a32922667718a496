# paper-dy2 on a plant the controller was not designed on: a 6-DOF REMUS 100 class
# torpedo AUV with roll (model/vehicle6dof.py), actuators as they are (propeller and
# fins with lag and rate limits, fin authority falling with speed; model/actuators.py)
# and sensors as they are (sampled, held, noisy attitude, depth and acoustic relative
# positions; model/sensors.py). The truth plant's coefficients are the defaults of
# sim/scenario/plant.py: Prestero 2001, "Verification of a six-degree of freedom
# simulation model for the REMUS autonomous underwater vehicle" (MIT/WHOI thesis), and
# Fossen's PythonVehicleSimulator vehicles/remus100.py (actuator time constants, fin
# limit, low-speed linear damping).
#
# The controller is unchanged and still believes the 5-DOF model of Eqs. (1), (35),
# (36); what it believes (the Table I keys below) is the 5-DOF projection of the same
# REMUS: the diagonal inertias with added mass, the linear damping, W BG. Its torque
# bounds are the propeller's 10 N (one bound for the three channels, as in Eq. (32));
# the fins give far less moment (6.15 u^2 x 0.26 rad: 0.4 N m at 0.5 m/s), which the
# controller does not know.
base: paper-dy2
name: paper-6dof
description: >-
  paper-dy2 on a 6-DOF REMUS 100 class plant with roll, lagged rate-limited propeller
  and fins, and sampled noisy sensors; the controller still believes the 5-DOF model.
vehicle:
  model: 6dof
  m11: 31.41
  m22: 65.98
  m33: 65.98
  m55: 8.33
  m66: 8.33
  d11: 1.571
  d22: 3.299
  d33: 3.299
  d55: 11.18
  d66: 8.33
  Gh: 5.860
limits:
  physical:
    tau: 10.0
  designed:
    tau: 9.0
