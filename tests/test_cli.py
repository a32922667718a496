"""The ``auvswarm`` command line: exit codes, messages and the written run.

The simulation is replaced by the fake run of test_metrics, so these tests stay fast;
scenario loading is real where it costs nothing (no simulation is started).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_metrics import FakeScenario, fake_result, truncate

from auvswarm.sim import cli


@pytest.fixture
def fake_sim(monkeypatch):
    """cli.simulate replaced by the fake run; records its calls."""
    calls = []

    def simulate(scenario, method="M1", backend="casadi", progress=True):
        calls.append({"scenario": scenario, "method": method, "backend": backend,
                      "progress": progress})
        if method not in ("M1", "M2", "M3"):
            raise cli.RunError(f"method: unknown '{method}', allowed: M1, M2, M3")
        return fake_result(method=method)

    monkeypatch.setattr(cli, "simulate", simulate)
    monkeypatch.setattr(cli, "load_scenario", lambda name: FakeScenario(name=name))
    return calls


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_run_writes_directory_and_table(tmp_path, capsys, fake_sim):
    code, out, err = _run(capsys, "run", "fake", "--out", str(tmp_path / "r"), "--t-final", "50",
                          "--dt", "0.02", "--seed", "3", "--no-progress")
    assert code == 0, err
    (call,) = fake_sim
    sc = call["scenario"]
    assert (sc.t_final, sc.dt, sc.seed) == (50.0, 0.02, 3)
    assert (call["method"], call["backend"], call["progress"]) == ("M1", "c", False)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["seed"] == 3 and summary["t_final"] == 50.0
    assert str(tmp_path / "r") in out
    f2 = next(line for line in out.splitlines() if line.startswith("F2"))
    assert f2.split()[1:4] == ["0.2", "0.157", "5"]  # EP max, EP rms, t_conv


@pytest.mark.parametrize("argv, field", [
    (["--dt", "-1"], "--dt"),
    (["--dt", "abc"], "--dt"),
    (["--t-final", "inf"], "--t-final"),
    (["--seed", "1.5"], "--seed"),
])
def test_bad_numbers_exit_2(tmp_path, capsys, fake_sim, argv, field):
    code, _, err = _run(capsys, "run", "fake", "--out", str(tmp_path / "r"), *argv)
    assert code == 2 and err.startswith("auvswarm: error:") and field in err
    assert fake_sim == [] and not (tmp_path / "r").exists()


def test_invalid_override_names_field(tmp_path, capsys, fake_sim, monkeypatch):
    # The real scenario validates overrides: 0.003 s divides neither the 0.01 s log
    # step nor the 100 Hz disturbance period of the paper scenario.
    monkeypatch.setattr(cli, "load_scenario", _real_load())
    code, _, err = _run(capsys, "run", "paper", "--dt", "0.003", "--out", str(tmp_path / "r"))
    assert code == 2 and err.startswith("auvswarm: error: time.")
    assert "dt" in err and "0.003" in err
    assert fake_sim == []


def _real_load():
    from auvswarm.sim.scenario import load_scenario

    return load_scenario


def test_unknown_scenario_exit_2(capsys, monkeypatch):
    monkeypatch.setattr(cli, "load_scenario", _real_load())
    code, _, err = _run(capsys, "run", "no-such-scenario")
    assert code == 2 and err.startswith("auvswarm: error:") and "no-such-scenario" in err


def test_missing_file_exit_2(capsys, monkeypatch, tmp_path):
    def load(name):
        raise FileNotFoundError(2, "No such file or directory", name)

    monkeypatch.setattr(cli, "load_scenario", load)
    code, _, err = _run(capsys, "run", str(tmp_path / "missing.yaml"))
    assert code == 2 and "missing.yaml" in err


def test_unknown_method_exit_2(tmp_path, capsys, fake_sim):
    code, _, err = _run(capsys, "run", "fake", "--method", "M9", "--out", str(tmp_path / "r"))
    assert code == 2 and err.startswith("auvswarm: error: method") and "M9" in err
    assert not (tmp_path / "r").exists()


def test_diverged_run_writes_partial_and_exits_1(tmp_path, capsys, monkeypatch, fake_sim):
    monkeypatch.setattr(cli, "simulate", lambda sc, **kw: truncate(fake_result(), 30.0))
    code, _, err = _run(capsys, "run", "fake", "--out", str(tmp_path / "r"))
    assert code == 1
    assert "30.5" in err and "F2" in err and "nu" in err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["diverged"] == {"t": 30.5, "follower": 2, "quantity": "nu"}
    assert np.load(tmp_path / "r" / "timeseries.npz")["t"][-1] == 30.0


def test_scenarios_lists_builtins(capsys):
    code, out, _ = _run(capsys, "scenarios")
    assert code == 0 and {"paper", "paper-dy2"} <= set(out.split())


def test_no_command_exit_2(capsys):
    code, _, err = _run(capsys)
    assert code == 2 and err.startswith("auvswarm: error:")


def test_help_exits_0(capsys):
    code, out, _ = _run(capsys, "run", "--help")
    assert code == 0 and "--t-final" in out
