"""The plant, Eqs. (1), (35), (36): energy, saturation and the printed yaw typo."""
import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from auvswarm.model import params, vehicle
from auvswarm.sim.loop.runner import model_parameters
from auvswarm.sim.scenario import load_scenario


def _prm() -> np.ndarray:
    return model_parameters(load_scenario("paper"))


def _energy_rate(law_F) -> ca.Function:
    x = ca.SX.sym("x", vehicle.NX)
    prm = ca.SX.sym("prm", params.SIZE)
    P = params.unpack(prm)
    nu_dot = law_F(x, P)
    x_dot = ca.vertcat(vehicle.kinematics(x[0:5], x[5:10]), nu_dot)
    dE = ca.jtimes(vehicle.energy(x, P), x, x_dot)
    damping = -(P["d11"] * x[5]**2 + P["d22"] * x[6]**2 + P["d33"] * x[7]**2
                + P["d55"] * x[8]**2 + P["d66"] * x[9]**2)
    return ca.Function("dE", [x, prm], [dE, damping])


def test_unforced_energy_rate_is_exactly_the_damping():
    f = _energy_rate(vehicle.F)
    rng = np.random.default_rng(0)
    prm = _prm()
    for _ in range(200):
        x = rng.normal(size=vehicle.NX)
        x[3] = rng.uniform(-1.2, 1.2)
        dE, damping = (float(v) for v in f(x, prm))
        assert abs(dE - damping) < 1e-9 * (1 + abs(damping))
        assert dE <= 1e-12


def test_printed_yaw_term_violates_energy_balance():
    """Eq. (36) prints (m11 − m22) u w / m66 in F_r; it creates energy from nothing."""
    def printed(x, P):
        F = vehicle.F(x, P)
        u, w = x[5], x[7]
        fix = (P["m11"] - P["m22"]) * (u * w - u * x[6]) / P["m66"]
        return ca.vertcat(F[0:4], F[4] + fix)
    f = _energy_rate(printed)
    rng = np.random.default_rng(1)
    worst = max(abs(float(f(x, _prm())[0]) - float(f(x, _prm())[1]))
                for x in rng.normal(size=(50, vehicle.NX)))
    assert worst > 1.0


def test_energy_never_increases_along_unforced_trajectory():
    plant = vehicle.plant_function()
    prm = _prm()
    x_s, p_s = ca.SX.sym("x", 10), ca.SX.sym("p", params.SIZE)
    Ef = ca.Function("E", [x_s, p_s], [vehicle.energy(x_s, params.unpack(p_s))])

    def rhs(_, x):
        return np.array(plant(x, np.zeros(3), np.zeros(5), prm, np.zeros(6))[0]).ravel()

    x0 = np.array([0, 0, 0, 0.3, 0.1, 1.5, 0.4, -0.3, 0.2, -0.25])
    sol = solve_ivp(rhs, (0, 20), x0, rtol=1e-10, atol=1e-12, dense_output=True)
    E = np.array([float(Ef(sol.sol(t), prm)[0]) for t in np.linspace(0, 20, 400)])
    assert np.all(np.diff(E) <= 1e-9)
    assert E[-1] < 0.05 * E[0]


def test_actuator_saturation_at_tau_max():
    plant = vehicle.plant_function()
    prm = _prm()
    x = np.zeros(10)
    _, _, tau = plant(x, [2000.0, -900.0, 100.0], np.zeros(5), prm, np.zeros(6))
    assert np.allclose(np.array(tau).ravel(), [800.0, -800.0, 100.0])


def test_lumped_uncertainty_is_F_plus_disturbance():
    plant = vehicle.plant_function()
    prm = _prm()
    x = np.array([0, 0, 0, 0.2, 0, 1.0, 0.1, 0.2, 0.05, -0.1])
    d = np.array([0.1, -0.1, 0.05, 0.02, -0.03])
    x_dot, D, _ = plant(x, np.zeros(3), d, prm, np.zeros(6))
    _, D0, _ = plant(x, np.zeros(3), np.zeros(5), prm, np.zeros(6))
    assert np.allclose(np.array(D - D0).ravel(), d)
    assert np.allclose(np.array(x_dot[5:10]).ravel(), np.array(D).ravel())


def test_vehicle_at_rest_in_the_water_drifts_with_a_constant_current():
    """ν_r = 0 and no forces: ν̇ = 0 and ṗ = V_c (model/vehicle.py)."""
    plant = vehicle.plant_function()
    prm = _prm()
    psi, theta = 0.4, 0.2
    Vc = np.array([0.3, -0.2, 0.05])
    R = np.array(ca.DM(ca.evalf(vehicle.R_IB(psi, theta))))
    x = np.concatenate([[1, 2, 3, theta, psi], R.T @ Vc, [0, 0]])
    x_dot, _, _ = plant(x, np.zeros(3), np.zeros(5), prm, np.concatenate([Vc, np.zeros(3)]))
    x_dot = np.array(x_dot).ravel()
    assert np.allclose(x_dot[0:3], Vc)
    assert np.allclose(x_dot[5:8], 0, atol=1e-12)
    # pitch restoring torque still acts on θ ≠ 0: only the translational rows are zero
    assert x_dot[8] < 0


def test_current_turns_into_sideslip_and_attack_over_ground():
    plant = vehicle.plant_function()
    x = np.zeros(10)
    x[5] = 1.0                     # surging at 1 m/s over ground, heading north
    vc = np.array([0.0, 0.5, 0.0, 0, 0, 0])  # cross-current
    x_dot, D, _ = plant(x, np.zeros(3), np.zeros(5), _prm(), vc)
    # the water pushes the hull sideways back towards the current's velocity
    assert np.array(D).ravel()[1] > 0
