"""The extension points: a method and a vehicle of the test's own plug in through their
descriptions (model/spec.py) alone, without touching any other file."""
import json

import casadi as ca
import numpy as np
import pytest

from auvswarm.model import params, registry, swarm, vehicle, vehicle6dof
from auvswarm.model.spec import Gain, Method, Vehicle
from auvswarm.sim.studies import compare
from auvswarm.sim.errors import RunError, ScenarioError
from auvswarm.sim.loop.runner import model_parameters, simulate
from auvswarm.sim.scenario import load_scenario

# --- a toy Method 4: centralized, its own state layout (two integrators) and gain ---

LAYOUT4 = (("integral", 2), ("spare", 1))
#: set in the scenario's gains.method4 (the law's name)
GAINS4 = (Gain("k_u", 1.0, doc="surge-error gain (1/s)"),)


def method4(att, nu, c, rel0, s0, d, P):
    """Hold the leader's speed and the leader's heading, with integral action."""
    e_u = nu[0] - s0[2]
    e_psi = att[1] - s0[0]
    tau = ca.vertcat(-P["m11"] * (P["k_u"] * e_u + 0.1 * c[0]),
                     -P["m55"] * (2 * att[0] + nu[3]),
                     -P["m66"] * (2 * e_psi + nu[4] + 0.1 * c[1]))
    c_dot = ca.vertcat(e_u, e_psi, 0)
    return {"c_dot": c_dot, "tau_cmd": tau, "tau": tau, "ref": ca.vertcat(s0[2], 0, 0)}


def follower4() -> ca.Function:
    S = [ca.SX.sym(n, k) for n, k in (("att", 2), ("nu", 5), ("c", 3), ("rel0", 3),
                                        ("s0", 3), ("d", 3),
                                        ("prm", params.size(M4.gain_layout)))]
    out = method4(*S[:-1], params.unpack(S[-1], M4.gain_layout))
    names = ("c_dot", "tau_cmd", "tau", "ref")
    return ca.Function("follower4", S, [out[k] for k in names],
                       ["att", "nu", "c", "rel0", "s0", "d", "prm"], list(names))


M4 = Method(name="M4", title="Method 4", description="a toy speed-and-heading hold",
            law=method4, follower=follower4, layout=LAYOUT4,
            initial_state=lambda att: ca.SX.zeros(3), centralized=True,
            measurements=("attitude", "body velocity", "leader state"), gains=GAINS4)


@pytest.fixture(scope="module")
def short():
    return load_scenario("paper-dy2").with_overrides(t_final=3.0)


def test_toy_method_runs_through_simulate(short):
    with pytest.warns(UserWarning, match="casadi"):
        r = simulate(short, method=M4, progress=False, keep_state=True)
    assert r.divergence is None
    assert r.meta["method"] == "M4" and r.meta["backend"] == "casadi"
    T = len(r.log["t"])
    assert r.log["X"].shape == (T, 6, vehicle.NX + 3)   # its own layout
    assert r.log["p"].shape == (T, 6, 3)
    assert "eta_hat" not in r.log                      # it logs no estimator
    # the integrators integrate what the law says: ∫ (u − U0) dt
    assert np.all(np.isfinite(r.log["X"]))
    assert np.abs(r.log["X"][-1, :, vehicle.NX]).max() > 0


def _with_gains(tmp_path, section: str) -> str:
    f = tmp_path / "s.yaml"
    f.write_text(f"base: paper-dy2\ntime: {{t_final: 3.0, steady_window: [2.0, 3.0]}}\n"
                 f"gains: {{method4: {section}}}\n")
    return str(f)


def _surge_error(r) -> float:
    """Mean |u − U0| over the run's second half."""
    u = r.log["X"][:, :, 5]
    U0 = np.asarray(r.log["s0"])[:, 2:3]
    return float(np.abs(u - U0)[len(u) // 2:].mean())


def test_toy_gain_is_set_from_its_own_section(short, tmp_path):
    sc = load_scenario(_with_gains(tmp_path, "{k_u: 4.0}"), methods=[M4])
    assert sc.gains.method4.k_u == 4.0
    assert model_parameters(sc, method=M4)[params.SIZE] == 4.0    # after params.LAYOUT
    with pytest.warns(UserWarning, match="casadi"):
        stiff = simulate(sc, method=M4, progress=False, keep_state=True)
        soft = simulate(sc.replace({"gains.method4.k_u": 0.25}), method=M4, progress=False,
                        keep_state=True)
        default = simulate(short, method=M4, progress=False, keep_state=True)
        one = simulate(sc.replace({"gains.method4.k_u": 1.0}), method=M4, progress=False,
                       keep_state=True)
    assert stiff.divergence is None and soft.divergence is None
    assert not np.allclose(stiff.log["p"], soft.log["p"])
    assert _surge_error(stiff) < 0.5 * _surge_error(soft)    # the gain acts on e_u
    # a scenario without the section (or not built with M4) runs the description's default
    np.testing.assert_array_equal(default.log["X"], one.log["X"])


@pytest.mark.parametrize("section, message", [
    ("{k_u: -1.0}", "gains.method4.k_u: must be a positive number, got -1.0"),
    ("{k_u: [1.0]}", "gains.method4.k_u: must be a positive number, got [1.0]"),
    ("{k_v: 1.0}", "gains.method4.k_v: unknown key; allowed here: k_u"),
    ("2.0", "gains.method4: must be a mapping, got 2.0"),
])
def test_bad_toy_gain_is_a_one_line_error(tmp_path, section, message):
    with pytest.raises(ScenarioError) as err:
        load_scenario(_with_gains(tmp_path, section), methods=[M4])
    assert str(err.value) == message


def test_toy_section_needs_its_method(tmp_path):
    with pytest.raises(ScenarioError, match=r"^gains.method4: unknown key; allowed here: "
                                            r"observer, .*, dynamic, method3$"):
        load_scenario(_with_gains(tmp_path, "{k_u: 4.0}"))


def test_method_gains_follow_the_shared_layout_then_the_plant_own(short):
    m3 = registry.METHODS["M3"]
    np.testing.assert_array_equal(model_parameters(short, method="M3")[params.SIZE:],
                                  [0.3, 1.0, 2.0, 2.0, 20.0, 0.05, 1.0, 2.0, 0.5, 0.5, 0.5, 0.5])
    assert m3.section == "method3" and params.size(m3.gain_layout) == params.SIZE + 12
    six = model_parameters(short, vehicle6dof.SIXDOF, M4)
    plain = model_parameters(short, vehicle6dof.SIXDOF)
    assert six.size == swarm.prm_size(M4, vehicle6dof.SIXDOF) == plain.size + 1
    np.testing.assert_array_equal(np.delete(six, params.SIZE), plain)
    assert six[params.SIZE] == 1.0


def test_bad_gain_descriptions_are_refused():
    with pytest.raises(ValueError, match="gain k_u: default -1.0 outside"):
        Gain("k_u", -1.0)
    with pytest.raises(ValueError, match="outside"):
        Gain("k", (1.0, 2.0), upper=1.5)
    for gains in ((Gain("k_u", 1.0), Gain("k_u", 2.0)), (Gain("b_x", 1.0),)):
        with pytest.raises(ValueError, match="repeated or already in params.LAYOUT"):
            Method(name="M5", title="", description="", law=method4, follower=follower4,
                   layout=LAYOUT4, initial_state=lambda att: ca.SX.zeros(3), gains=gains)


def test_toy_method_runs_through_compare(short, tmp_path):
    results = compare.run_methods(short, ["M1", M4])
    assert list(results) == ["M1", "M4"]
    comp = compare.write_comparison(results, short, tmp_path)
    saved = json.loads((tmp_path / "comparison.json").read_text())
    assert set(saved) == {"M1", "M4"} and set(comp) == {"M1", "M4"}
    md = (tmp_path / "comparison.md").read_text()
    assert "- M4: a toy speed-and-heading hold" in md
    assert (tmp_path / "M4" / "timeseries.nc").is_file()


def test_centralized_method_refused_under_comms():
    sc = load_scenario("range-comms").with_overrides(t_final=0.1)
    with pytest.raises(RunError, match="M4 hears the leader directly"):
        simulate(sc, method=M4, backend="casadi", progress=False)


def test_registry_is_read_only_and_names_unknown():
    with pytest.raises(TypeError):
        registry.METHODS["M4"] = M4          # type: ignore[index]
    with pytest.raises(RunError, match="method: unknown 'M9', allowed: M1, M2, M3"):
        simulate(load_scenario("paper"), method="M9")
    with pytest.raises(ValueError, match="unknown measurements"):
        Method(name="M5", title="", description="", law=method4, follower=follower4,
               layout=LAYOUT4, initial_state=lambda att: ca.SX.zeros(3),
               measurements=("telepathy",))


# --- a toy vehicle: the paper's plant behind first-order actuators ------------------

T_ACT = 0.2   # s, the toy's actuator time constant


def lagged_plant(x, tau_cmd, d, P, vc):
    """The paper's plant driven by τ_a, with τ̇_a = (τ_cmd − τ_a) / T."""
    x_dot, D, tau = vehicle.plant(x[0:vehicle.NX], x[vehicle.NX:], d, P, vc)
    return ca.vertcat(x_dot, (tau_cmd - x[vehicle.NX:]) / T_ACT), D, tau


LAGGED = Vehicle(
    name="lagged", description="paper plant with first-order actuators (test only)",
    states=vehicle.STATES + ("tau_u_a", "tau_q_a", "tau_r_a"), inputs=vehicle.INPUTS,
    disturbances=vehicle.DOFS, parameters=vehicle.PARAMETERS, plant=lagged_plant,
    at_rest=lambda pose: ca.vertcat(vehicle.at_rest(pose), ca.SX.zeros(3)))


def test_toy_vehicle_plugs_in(short):
    with pytest.warns(UserWarning, match="vehicle lagged runs on the casadi backend"):
        r = simulate(short, method="M1", vehicle=LAGGED, progress=False, keep_state=True)
    assert r.divergence is None
    T = len(r.log["t"])
    assert r.log["X"].shape == (T, 6, 13 + swarm.nxf() - vehicle.NX)
    # the actuator states follow the commanded torque with the lag: they differ from
    # the command while it moves and the applied torque is the lagged state's
    lagged = r.log["X"][:, :, vehicle.NX:vehicle.NX + 3]
    np.testing.assert_allclose(r.log["tau"], np.clip(lagged, -800, 800), atol=1e-9)
    assert np.abs(lagged - r.log["tau_cmd"]).max() > 1.0
    ideal = simulate(short, method="M1", backend="casadi", progress=False)
    assert not np.allclose(ideal.log["p"], r.log["p"])   # the lag changes the motion


def test_unknown_vehicle_is_refused(short):
    with pytest.raises(RunError, match="vehicle.model: unknown 'sub', allowed: paper-5dof"):
        simulate(short, vehicle="sub")


# --- a toy link model: everyone hears everyone, the leader only follower 1 ----------

def all_links(params, rnd):
    from auvswarm.sim.comms.links import Links
    src, dst = np.nonzero(np.ones((3, 3)) - np.eye(3))
    return Links(src, dst, np.zeros(len(src)), np.array([0]), np.zeros(1))


def test_toy_link_model_plugs_in():
    from auvswarm.model import onboard
    from auvswarm.sim.comms.links import LINK_MODELS, LinkModel
    from auvswarm.sim.comms.network import CommsModel, Mode, Network
    toy = LinkModel("all", "complete graph (test only)", all_links)
    model = CommsModel(range=1.0, leader_range=1.0, drop=0.0, period=0.1, delay=0.0, seed=0)
    P = np.array([[0.0, 100.0, 200.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    msg, lead = np.zeros((onboard.NMSG, 3)), np.zeros(onboard.NLEADER_MSG)   # what is sent does not matter
    deg, b = onboard.rx_offset("deg"), onboard.rx_offset("b")
    for links, degree in ((toy, [2, 2, 2]), (None, [0, 0, 0])):   # range ignored / 1 m
        net = Network(model, (Mode(0.0, "global", "distributed"),), 3, 0.1, links=links)
        rx = np.zeros((onboard.NRX, 3))
        net.send(0, msg, P, lead, np.zeros(3))
        net.deliver(0, rx, P, np.zeros(3))
        assert rx[deg].tolist() == degree and rx[b].tolist() == [1.0, 0.0, 0.0]
    assert list(LINK_MODELS) == ["range", "schedule", "acoustic", "optical"]   # toy not kept


def test_unknown_link_model_is_refused(tmp_path):
    from auvswarm.sim.errors import ScenarioError
    f = tmp_path / "s.yaml"
    f.write_text("base: range-comms\ncomms: {model: carrier-pigeon}\n")
    with pytest.raises(ScenarioError, match="comms.model: must be one of range"):
        load_scenario(str(f))
