"""Scenario loading, base merging and validation; every error names its field."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from auvswarm.model import method3
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario import list_scenarios, load_scenario

DELETE = object()


def paper_raw() -> dict:
    return copy.deepcopy(load_scenario("paper").raw)


def edit(raw: dict, path: str, value) -> None:
    """Set (or delete, with DELETE) a field; dotted path, list indices as numbers."""
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node = raw
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value


def write(path: Path, raw: dict) -> Path:
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def load_edited(tmp_path: Path, changes: dict):
    raw = paper_raw()
    for path, value in changes.items():
        edit(raw, path, value)
    return load_scenario(str(write(tmp_path / "edited.yaml", raw)))


def expect_error(tmp_path: Path, changes: dict, field: str, *fragments: str) -> str:
    with pytest.raises(ScenarioError) as err:
        load_edited(tmp_path, changes)
    message = str(err.value)
    assert message.startswith(f"{field}: "), message
    assert err.value.field == field
    for fragment in fragments:
        assert fragment in message, message
    return message


# --- Built-in scenarios. ---

def test_builtin_scenarios_are_listed_and_load():
    assert {"paper", "paper-dy2"} <= set(list_scenarios())
    for name in list_scenarios():
        scenario = load_scenario(name)
        assert scenario.name == name
        assert Path(scenario.source).is_file()


def test_paper_scenario_values():
    s = load_scenario("paper")
    assert s.n_followers == 6
    assert s.initial.shape == (6, 5) and s.offsets.shape == (6, 3)
    # Table II: d_i = [-c sqrt(3), 0, +-c] with c = 1.5, 1.5, 2.5, 2.5, 3.5, 3.5.
    assert np.allclose(s.offsets[0], [-1.5 * math.sqrt(3), 0.0, 1.5], rtol=0, atol=1e-14)
    c = np.array([1.5, 1.5, 2.5, 2.5, 3.5, 3.5])
    assert np.allclose(s.offsets, np.c_[-c * math.sqrt(3), 0 * c, c * [1, -1, 1, -1, 1, -1]])
    assert np.array_equal(s.initial[2], [-10.0, 5.0, -2.0, 0.2, 0.0])
    assert (s.t_final, s.dt, s.log_dt, s.steady_window, s.seed) == (100.0, 0.005, 0.01, (70.0, 100.0), 1)
    assert s.positioning == "global"
    assert s.gains.eso.kq == (60.0, 1200.0, 8000.0)
    assert s.gains.guidance.Delta_y == 20.0
    assert s.gains.observer.sign_eps == 0.001
    assert s.limits.designed.tau == 700.0 and s.limits.physical.w == 4.0
    assert s.disturbance.model_dump() == {"sigma": 0.2 / 3, "bound": 0.2, "rate_hz": 100.0}
    assert s.leader.z.model_dump() == {"offset": 5.0, "rate": 0.0, "cos": 0.6, "sin": 0.0}
    assert isinstance(s.vehicle.m11, float)
    assert s.schedule.names == ("G1", "G2", "G3") and s.schedule.repeat


def test_paper_dy2_differs_from_paper_only_in_delta_y():
    paper, dy2 = load_scenario("paper"), load_scenario("paper-dy2")
    assert dy2.gains.guidance.Delta_y == 2.0
    expected = copy.deepcopy(paper.raw)
    expected["gains"]["guidance"]["Delta_y"] = 2.0
    merged = dy2.raw                      # a fresh copy at each access: edit one copy
    for raw in (expected, merged):
        del raw["name"], raw["description"]
    assert merged == expected


def test_scenario_arrays_are_read_only():
    with pytest.raises(ValueError):
        load_scenario("paper").initial[0, 0] = 1.0


def test_optional_keys_take_their_defaults(tmp_path):
    # paper.yaml already leaves time.log_dt out.
    s = load_edited(tmp_path, {
        "description": DELETE, "seed": DELETE, "positioning": DELETE, "gains.observer.sign_eps": DELETE,
    })
    assert "log_dt" not in s.raw["time"]
    assert (s.description, s.seed, s.positioning, s.log_dt) == ("", 0, "global", 0.01)
    assert s.gains.observer.sign_eps == 0.0


def test_a_method_section_left_out_takes_its_description_defaults(tmp_path):
    assert "method3" not in paper_raw()["gains"]
    s = load_edited(tmp_path, {"gains.method3": {"Gamma": 5.0}})
    expected = {g.name: g.default for g in method3.GAINS} | {"Gamma": 5.0}
    assert s.gains.method3.model_dump() == expected
    assert load_scenario("paper").gains.method3.Gamma == 20.0


def test_relative_positioning_and_explicit_log_dt(tmp_path):
    s = load_edited(tmp_path, {"positioning": "relative", "time.log_dt": 0.05})
    assert s.positioning == "relative" and s.log_dt == 0.05


# --- Field errors. ---

@pytest.mark.parametrize(
    ("changes", "field", "fragments"),
    [
        pytest.param({"colour": "red"}, "colour", ["unknown key", "allowed here: name, description"], id="unknown-top"),
        pytest.param({"gains.eso.kx": [1.0, 2.0, 3.0]}, "gains.eso.kx", ["unknown key", "kq, kr"], id="unknown-nested"),
        pytest.param({"followers.1.mass": 3}, "followers[1].mass", ["unknown key"], id="unknown-in-list"),
        pytest.param({"vehicle.d11": DELETE}, "vehicle.d11", ["required key is missing"], id="missing-key"),
        pytest.param({"gains.guidance.Delta_y": "twenty"}, "gains.guidance.Delta_y",
                     ["must be a positive number, got 'twenty'"], id="string-for-number"),
        pytest.param({"time.dt": "5e-3"}, "time.dt", ["read as text", "e.g. 1.0e-3"], id="yaml-exponent-string"),
        pytest.param({"vehicle.m11": True}, "vehicle.m11", ["must be a positive number, got True"], id="bool-for-number"),
        pytest.param({"leader.x.rate": float("nan")}, "leader.x.rate", ["real number"], id="nan"),
        pytest.param({"gains.guidance.Delta_y": -1}, "gains.guidance.Delta_y",
                     ["must be a positive number, got -1"], id="negative-gain"),
        pytest.param({"gains.eso.kq": [60.0, 1200.0]}, "gains.eso.kq", ["exactly 3 numbers, got 2"], id="short-vector"),
        pytest.param({"gains.observer.K_eta": 100.0}, "gains.observer.K_eta", ["a list of 6 numbers"], id="scalar-vector"),
        pytest.param({"gains.eso.kq.1": -5.0}, "gains.eso.kq[1]", ["positive"], id="vector-item"),
        pytest.param({"followers.2.initial": [1.0, 2.0, 3.0, 0.0]}, "followers[2].initial",
                     ["exactly 5 numbers"], id="initial-length"),
        pytest.param({"followers.4.offset": [1.0, 2.0]}, "followers[4].offset", ["exactly 3"], id="offset-length"),
        pytest.param({"followers": []}, "followers", ["at least 1"], id="no-followers"),
        pytest.param({"followers.0.initial.3": 1.6}, "followers[0].initial[3]", ["(-pi/2, pi/2)"], id="pitch"),
        pytest.param({"time.steady_window": [70.0]}, "time.steady_window", ["exactly 2"], id="window-length"),
        pytest.param({"time.steady_window": [80.0, 70.0]}, "time.steady_window", ["start < end"], id="window-order"),
        pytest.param({"time.steady_window": [70.0, 120.0]}, "time.steady_window", ["t_final = 100"], id="window-late"),
        pytest.param({"time.dt": 0.0}, "time.dt", ["positive"], id="zero-dt"),
        pytest.param({"time.dt": -0.005}, "time.dt", ["positive"], id="negative-dt"),
        pytest.param({"time.t_final": -1.0}, "time.t_final", ["must be a positive number, got -1.0"], id="negative-t"),
        pytest.param({"time.log_dt": 0.0125}, "time.log_dt", ["multiple of time.dt = 0.005"], id="log-dt"),
        pytest.param({"time.dt": 0.004, "time.log_dt": 0.012}, "time.dt",
                     ["divide the disturbance period", "fixed-step"], id="dt-vs-disturbance"),
        pytest.param({"topology.schedule.0.duration": 5.0025}, "time.dt",
                     ["topology.schedule[0].duration", "fixed-step"], id="dt-vs-schedule"),
        pytest.param({"seed": -1}, "seed", ["integer in 0..9223372036854775807"], id="negative-seed"),
        pytest.param({"seed": 1.5}, "seed", ["integer"], id="float-seed"),
        pytest.param({"positioning": "local"}, "positioning", ["one of global, relative"], id="positioning"),
        pytest.param({"topology.repeat": "yes please"}, "topology.repeat", ["true or false"], id="repeat"),
        pytest.param({"gains.observer.sign_eps": -0.1}, "gains.observer.sign_eps", [">= 0"], id="sign-eps"),
        pytest.param({"disturbance.bound": 0.0}, "disturbance.bound", ["positive"], id="bound"),
        pytest.param({"disturbance.sigma": -0.1}, "disturbance.sigma", [">= 0"], id="sigma"),
        pytest.param({"disturbance.rate_hz": 0}, "disturbance.rate_hz", ["positive"], id="rate"),
        pytest.param({"gains.eso.kq": [1.0, 1.0, 5.0]}, "gains.eso.kq",
                     ["(1, 1, 5) is not Hurwitz: s^3 + k1 s^2 + k2 s + k3 needs k1*k2 > k3"], id="hurwitz-kq"),
        pytest.param({"gains.eso.kr": [60.0, 100.0, 8000.0]}, "gains.eso.kr", ["not Hurwitz"], id="hurwitz-kr"),
        pytest.param({"gains.eso.Kp3": [1200.0, 30000.0, 1200.0]}, "gains.eso.Kp1[1], Kp2[1], Kp3[1]",
                     ["(60, 400, 30000) is not Hurwitz"], id="hurwitz-Kp"),
        pytest.param({"gains.guidance.gamma_max": 1.0}, "gains.guidance.gamma_max", ["in (0, 1)"], id="gamma-max"),
        pytest.param({"gains.method3": {"T_f": 0.0}}, "gains.method3.T_f",
                     ["must be a positive number, got 0.0"], id="method-gain"),
        pytest.param({"gains.method3": {"k": [1.0, -2.0, 2.0]}}, "gains.method3.k[1]", ["positive"],
                     id="method-gain-item"),
        pytest.param({"gains.method3": {"k": [1.0, 2.0]}}, "gains.method3.k", ["exactly 3 numbers, got 2"],
                     id="method-gain-short"),
        pytest.param({"gains.method3": {"Tf": 0.3}}, "gains.method3.Tf",
                     ["unknown key; allowed here: T_f, k, Gamma, sigma, width, scale"], id="method-gain-unknown"),
        pytest.param({"limits.designed.tau": 800.0}, "limits.designed.tau",
                     ["must be below limits.physical.tau = 800, got 800"], id="designed-equal"),
        pytest.param({"limits.designed.u": 5.0}, "limits.designed.u", ["below limits.physical.u = 4"], id="designed-above"),
        pytest.param({"topology.graphs.G2.edges": [[1, 2], [2, 3], [4, 5], [5, 6]]}, "topology.graphs.G2",
                     ["Assumption 2", "components: {F1, F2, F3}; {F4, F5, F6}"], id="disconnected"),
        pytest.param({"topology.graphs.G3.leader": []}, "topology.graphs.G3",
                     ["Assumption 2", "no follower has a leader link"], id="no-leader-link"),
        pytest.param({"topology.graphs.G2.edges.3": [4, 9]}, "topology.graphs.G2.edges[3]",
                     ["integers in 1..6, got 9"], id="edge-range"),
        pytest.param({"topology.graphs.G2.edges.3": [4, 4]}, "topology.graphs.G2.edges[3]", ["self-loop"], id="self-loop"),
        pytest.param({"topology.graphs.G2.edges.3": [2, 1]}, "topology.graphs.G2.edges[3]", ["duplicate"], id="dup-edge"),
        pytest.param({"topology.graphs.G2.edges.3": [4, 5, 6]}, "topology.graphs.G2.edges[3]", ["exactly 2"],
                     id="edge-triple"),
        pytest.param({"topology.graphs.G1.leader.0": 0}, "topology.graphs.G1.leader[0]", ["1..6"], id="leader-range"),
        pytest.param({"topology.graphs": {}}, "topology.graphs", ["non-empty mapping"], id="no-graphs"),
        pytest.param({"topology.schedule.1.graph": "G9"}, "topology.schedule[1].graph",
                     ["unknown graph 'G9'; defined: G1, G2, G3"], id="unknown-graph"),
        pytest.param({"topology.schedule.2.duration": 2.5}, "topology.schedule[2].duration",
                     ["dwell time dwell_min = 5.0", "got 2.5"], id="dwell"),
        pytest.param({"topology.schedule": []}, "topology.schedule", ["at least 1"], id="empty-schedule"),
    ],
)
def test_invalid_field_is_named(tmp_path, changes, field, fragments):
    expect_error(tmp_path, changes, field, *fragments)


# --- Files and bases. ---

def test_missing_file_names_path_and_builtins(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(missing))
    assert str(err.value).startswith(str(missing))
    listed = str(err.value).split("built-in scenarios are: ")[1].split(", ")
    assert {"acoustic-6", "optical-100", "paper", "paper-dy2"} <= set(listed) and listed == sorted(listed)


def test_yaml_syntax_error_gives_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\ntime:\n  t_final: 10.0\n  dt: [0.1, 0.2\nseed: 1\n")
    with pytest.raises(ScenarioError, match=r"YAML syntax error at line \d+"):
        load_scenario(str(path))


def test_non_mapping_file_is_rejected(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="must contain a YAML mapping, got list"):
        load_scenario(str(path))


def test_words_that_yaml_1_1_reads_as_booleans_stay_words(tmp_path):
    """YAML 1.2's booleans: ``off`` is the word a choice allows, not False; a flag
    written ``yes`` is refused, naming the field."""
    path = tmp_path / "off.yaml"
    path.write_text("base: range-comms\nname: off\nrecovery: {dead_reckoning: off}\n")
    assert load_scenario(str(path)).document.recovery.dead_reckoning == "off"
    path.write_text("base: range-comms\nname: yes\nrecovery: {checks: {enabled: yes}}\n")
    with pytest.raises(ScenarioError, match=r"^recovery\.checks\.enabled: .*true or false"):
        load_scenario(str(path))
    path.write_text("base: range-comms\nname: 'false'\nrecovery: {checks: {enabled: False}}\n")
    assert load_scenario(str(path)).document.recovery.checks.enabled is False


def test_base_builtin_and_deep_merge(tmp_path):
    path = tmp_path / "child.yaml"
    path.write_text(
        "base: paper\nname: child\n"
        "gains: {observer: {K_eta: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]}}\n"
        "topology: {schedule: [{graph: G3, duration: 10.0}]}\n"
    )
    s = load_scenario(str(path))
    assert s.name == "child" and "base" not in s.raw
    assert s.gains.observer.K_eta == (50.0,) * 6  # lists replace
    assert s.gains.observer.beta_eta == 0.1  # sibling keys survive the merge
    assert s.schedule.names == ("G1", "G2", "G3") and len(s.schedule.entries) == 1


def test_base_relative_path_chain(tmp_path):
    parent = paper_raw()
    parent["name"] = "parent"
    write(tmp_path / "parent.yaml", parent)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "middle.yaml").write_text("base: ../parent.yaml\nname: middle\nseed: 9\n")
    (tmp_path / "sub" / "leaf.yaml").write_text(
        "base: middle.yaml\nname: leaf\ntime: {t_final: 50.0, steady_window: [30.0, 50.0]}\n")
    s = load_scenario(str(tmp_path / "sub" / "leaf.yaml"))
    assert (s.name, s.seed, s.t_final, s.dt, s.steady_window) == ("leaf", 9, 50.0, 0.005, (30.0, 50.0))


def test_base_cycle_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\nname: a\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nname: b\n")
    with pytest.raises(ScenarioError, match="^base: cycle of base scenarios: .*a.yaml -> .*b.yaml -> .*a.yaml"):
        load_scenario(str(tmp_path / "a.yaml"))


def test_base_self_reference_is_a_cycle(tmp_path):
    (tmp_path / "a.yaml").write_text("base: a.yaml\nname: a\n")
    with pytest.raises(ScenarioError, match="^base: cycle"):
        load_scenario(str(tmp_path / "a.yaml"))


def test_unknown_base_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text("base: nowhere\nname: a\n")
    with pytest.raises(ScenarioError, match="^base: 'nowhere' .* neither a built-in scenario"):
        load_scenario(str(tmp_path / "a.yaml"))


# --- Overrides. ---

def test_with_overrides_revalidates_and_fits_the_steady_window():
    paper = load_scenario("paper")
    s = paper.with_overrides(t_final=80.0, dt=0.0025, seed=3)
    assert (s.t_final, s.dt, s.seed, s.steady_window) == (80.0, 0.0025, 3, (70.0, 80.0))
    assert s.raw["time"]["t_final"] == 80.0 and s.raw["seed"] == 3
    assert paper.t_final == 100.0 and paper.raw["time"]["t_final"] == 100.0  # original untouched
    assert paper.with_overrides(t_final=50.0).steady_window == (35.0, 50.0)
    assert paper.with_overrides(t_final=70.0).steady_window == (49.0, 70.0)
    assert paper.with_overrides(t_final=200.0).steady_window == (70.0, 100.0)
    assert paper.with_overrides().raw == paper.raw


@pytest.mark.parametrize(
    ("overrides", "field"),
    [({"t_final": -1.0}, "time.t_final"), ({"dt": 0.0}, "time.dt"), ({"dt": 0.003}, "time.log_dt"),
     ({"seed": -2}, "seed")],
)
def test_with_overrides_rejects_invalid_values(overrides, field):
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper").with_overrides(**overrides)
    assert err.value.field == field
