"""The channel diagnosis (sim/studies/channels.py) on a short range-comms run."""
from __future__ import annotations

import numpy as np
import pytest

from auvswarm.sim.cli import main as cli
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.studies import channels
from auvswarm.sim.loop.metrics import summarize
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario


def test_closest_pair_by_hand():
    p = np.zeros((3, 3, 3))
    p[:, 1, 0], p[:, 2, 0] = 5.0, [9.0, 5.5, 7.0]          # F2-F3 0.5 m apart at t = 1
    assert channels.closest_pair(p, np.array([0.0, 1.0, 2.0])) == {"distance": 0.5, "i": 2, "j": 3, "t": 1.0}


def test_diagnosis_of_a_short_range_comms_run(capsys):
    sc = load_scenario("range-comms").with_overrides(t_final=6.0)
    res = simulate(sc, progress=False)
    summary = summarize(res, sc)
    summary["comms"] = res.meta["comms"]
    d = channels.diagnose(res.log, summary, 1.0)
    assert d["closest"]["distance"] == pytest.approx(min(summary["min_distance"]), rel=1e-9)
    assert d["hearing"]["followers"] + d["others"]["followers"] == 6
    assert len(d["round"]) == 11 and d["round"][-1][0] == pytest.approx(6.0)
    assert all(0.0 <= e < 1.0 for _, e in d["round"])      # started from the plan
    assert d["degree"] == summary["comms"]["mean_degree"]
    assert cli.main(["report", "channels", "range-comms", "--set", "comms.bogus=1"]) == 2
    assert capsys.readouterr().err.startswith("auvswarm: error: comms.bogus")


@pytest.mark.parametrize("setting, line", [
    ("gains.kinematic.b_x=[1", "gains.kinematic.b_x: cannot read the value '[1' as YAML: "
                               "expected ',' or ']', but got '<stream end>'"),
    ("gains.kinematic.b_x=-1", "gains.kinematic.b_x: must be a positive number, got -1"),
])
def test_a_bad_setting_is_a_scenario_error_before_any_run(setting, line, capsys):
    """The report refuses a bad --set itself, with the scenario family's one line; the
    command line prints it as it is."""
    with pytest.raises(ScenarioError) as err:
        channels.report("paper-dy2", 1, [setting])
    assert str(err.value) == line
    assert cli.main(["report", "channels", "paper-dy2", "--set", setting]) == 2
    assert capsys.readouterr() == ("", f"auvswarm: error: {line}\n")
