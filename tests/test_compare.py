"""``auvswarm compare``: the paper's comparison on the full paper-dy2 run, the table, the
constraint figures, the multi-method figures and the command line's errors.

The full 100 s run of the three methods (about 15 s) is done once per module.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from test_metrics import SUMMARY_KEYS, FakeScenario, fake_result

from auvswarm.sim import api
from auvswarm.sim.cli import main as cli
from auvswarm.sim.studies import compare
from auvswarm.sim.output.figures import plots

PNG = b"\x89PNG\r\n\x1a\n"
METHODS = ("M1", "M2", "M3")


@pytest.fixture(scope="module")
def paper_dy2(tmp_path_factory):
    """The comparison on paper-dy2 through the command line: (exit code, stdout, dir, json)."""
    out = tmp_path_factory.mktemp("cmp") / "paper-dy2"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["compare", "paper-dy2", "--out", str(out), "--no-progress"])
    comp = json.loads((out / "comparison.json").read_text())
    return code, buf.getvalue(), out, comp


def _worst(v):
    return max(v)


def test_files_and_keys(paper_dy2):
    code, stdout, out, comp = paper_dy2
    assert code == 0
    assert list(comp) == list(METHODS)
    for m, s in comp.items():
        assert SUMMARY_KEYS <= set(s) and s["method"] == m
        assert s["scenario"] == "paper-dy2" and s["t_final"] == 100.0
        assert len(s["EP_steady_max"]) == len(s["convergence_time"]) == 6
        c = s["constraints"]
        assert c["limits"] == {"designed": {"q": 0.4, "tau": 700.0},
                               "physical": {"q": 0.5, "tau": 800.0}}
        assert c["max_q"] == s["max_abs"]["q"] and c["max_tau_q"] == s["max_abs"]["tau_q"]
        # The run's own files, as auvswarm run writes them (summary.json without extras).
        run = json.loads((out / m / "summary.json").read_text())
        assert run == {k: v for k, v in s.items() if k not in ("constraints", "backend")}
        assert (out / m / "timeseries.nc").stat().st_size > 0
    assert comp["M3"]["backend"] == "c" and comp["M1"]["backend"] == "c"   # M3 deployed
    # Estimation metrics only where there are estimators.
    assert comp["M3"]["Eeta_steady_max"] is None and comp["M1"]["Eeta_steady_max"] is not None
    for name in ("fig4_tracking.png", "fig5_pitch.png", "fig6_estimation.png"):
        assert (out / name).read_bytes()[:8] == PNG
    assert not list(out.glob(".*.tmp"))       # atomic writes leave no temporaries
    assert str(out) in stdout and "| M1 | F1 |" in stdout


def _fake_run(method):
    """A fake result of the method's run, as ``simulate`` returns it."""
    r = fake_result(method=method.name)
    r.method = method
    return r


def test_same_scenario_seed_and_disturbance(paper_dy2, monkeypatch):
    comp = paper_dy2[3]
    assert {(s["seed"], s["dt"], s["t_final"]) for s in comp.values()} == {(1, 0.005, 100.0)}
    # Every method gets the very same scenario object (hence the same disturbance
    # table, drawn from its seed), each on its backend.
    calls = []
    monkeypatch.setattr(compare, "simulate", lambda sc, method, backend, progress, max_memory=None:
                        calls.append((sc, method, backend)) or _fake_run(method))
    sc = FakeScenario()
    compare.run_methods(sc, METHODS)
    assert [(c[1].name, c[2]) for c in calls] == [("M1", "c"), ("M2", "c"), ("M3", "c")]
    assert all(c[0] is sc for c in calls)


def test_method1_lowest_steady_error(paper_dy2):
    comp = paper_dy2[3]
    worst = {m: _worst(comp[m]["EP_steady_max"]) for m in METHODS}
    assert worst["M1"] < worst["M2"] and worst["M1"] < worst["M3"]
    # Measured: M1 0.051-0.063 m, M2 0.088-0.136, M3 0.079-0.119.
    assert worst["M1"] < 0.1
    assert compare.findings(comp)["lowest_steady_EP"] == "M1"


def test_method3_converges_fastest(paper_dy2):
    comp = paper_dy2[3]
    median = {m: float(np.median(comp[m]["convergence_time"])) for m in METHODS}
    assert median["M3"] < median["M1"] and median["M3"] < median["M2"]
    assert compare.findings(comp)["fastest_convergence"] == "M3"


def test_ranges_and_saturation(paper_dy2):
    comp = paper_dy2[3]
    within = compare.findings(comp)["within_ranges"]
    assert within["M1"] == {"q": True, "tau_q": True}
    assert within["M3"]["q"] is False
    c3 = comp["M3"]["constraints"]
    # The actuator caps tau at 800: summary's time_outside["tau"] cannot see it, the
    # saturation time does.
    assert max(comp["M3"]["time_outside"]["tau"]) == 0.0
    assert max(c3["t_tau_q_saturated"]) > 0.0 and max(c3["max_tau_q_cmd"]) > 800.0
    assert max(comp["M1"]["constraints"]["t_q_above_physical"]) == 0.0


def test_markdown_table_rows(paper_dy2):
    out, comp = paper_dy2[2], paper_dy2[3]
    md = (out / "comparison.md").read_text()
    rows = [ln for ln in md.splitlines() if re.match(r"\| M\d \| F\d \|", ln)]
    assert len(rows) == 18
    cells = rows[2].strip("|").split("|")          # M1, F3
    assert [c.strip() for c in cells[:2]] == ["M1", "F3"]
    s = comp["M1"]
    assert float(cells[2]) == pytest.approx(s["EP_steady_max"][2], rel=1e-2)
    assert float(cells[3]) == pytest.approx(s["EP_steady_rms"][2], rel=1e-2)
    assert float(cells[4]) == pytest.approx(s["convergence_time"][2], rel=1e-2)
    per_method = [ln for ln in md.splitlines() if re.match(r"\| M\d \| (c|casadi) \|", ln)]
    assert len(per_method) == 3
    assert "- Lowest steady tracking error: M1." in md
    assert "- Fastest convergence (median over followers): M3 (M1 18.5 s;" in md


def test_constraints_on_fake_run():
    c = compare.constraints(fake_result(), FakeScenario())
    # F1: q = 0.6 for t < 10 (20 samples of 0.5 s); F2: tau_q commanded 900 for t < 5.
    assert c["t_q_above_designed"] == [10.0, 0.0, 0.0]
    assert c["t_q_above_physical"] == [10.0, 0.0, 0.0]
    assert c["t_tau_q_saturated"] == [0.0, 5.0, 0.0]
    assert c["t_tau_q_above_designed"] == [0.0, 5.0, 0.0]
    assert c["max_tau_q"] == [0.0, 800.0, 0.0] and c["max_tau_q_cmd"] == [0.0, 900.0, 0.0]


def test_parse_methods():
    assert [m.name for m in compare.parse_methods("M3, M1")] == ["M3", "M1"]
    for bad in ("M1,M4", "", "M1,M1"):
        with pytest.raises(compare.RunError, match="methods"):
            compare.parse_methods(bad)


def test_pitch_comparison_figure_layout():
    logs = {"M1": fake_result().log, "M3": fake_result(method="M3").log}
    logs["M3"] = {**logs["M3"], "nu": logs["M3"]["nu"] * 4.0}   # q up to 2.4 rad/s
    fig = plots.comparison_pitch_figure(logs, FakeScenario().limits, (70.0, 100.0))
    main = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in main] == [
        "(a) Method 1", "(b) Method 3", "(c) Method 1", "(d) Method 3"]
    # One y-range per row, at least the physical bound.
    assert main[0].get_ylim() == main[1].get_ylim() == pytest.approx((-2.592, 2.592))
    assert main[2].get_ylim() == main[3].get_ylim() == pytest.approx((-864.0, 864.0))
    # Method 1's q (peak 0.6, a quarter of the row's) gets an inset at its own scale.
    (ins,) = main[0].child_axes
    assert ins.get_ylim() == pytest.approx((-0.66, 0.66))
    assert not main[1].child_axes
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["physical limit", "designed limit", "F1", "F2", "F3"]


def test_tracking_comparison_figure_layout():
    logs = {m: fake_result(method=m).log for m in METHODS}
    fig = plots.comparison_tracking_figure(logs, FakeScenario().offsets, [0, 50, 100],
                                           (70.0, 100.0))
    titles = [ax.get_title(loc="left") for ax in fig.axes if ax.get_title(loc="left")]
    assert titles == [f"({c}) Method {k}" for c, k in zip("abcdef", (1, 2, 3, 1, 2, 3))]
    bottom = [ax for ax in fig.axes if ax.get_title(loc="left")[1] in "def"]
    assert all(ax.child_axes[0].get_xlim() == (70.0, 100.0) for ax in bottom)
    assert len({ax.get_ylim() for ax in bottom}) == 1
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["Leader", "F1", "F2", "F3", "Formation"]


@pytest.mark.parametrize("argv, message", [
    (["compare", "paper-dy2", "--methods", "M1,M7"], "methods: unknown 'M7'"),
    (["compare", "no-such-scenario"], "no-such-scenario"),
    (["compare", "paper-dy2", "--t-final", "-3"], "--t-final"),
])
def test_bad_input_exits_2(tmp_path, capsys, argv, message):
    out = tmp_path / "never"
    code = cli.main([*argv, "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 2
    assert err.startswith("auvswarm: error:") and message in err and "Traceback" not in err
    assert not out.exists()


def test_markdown_names_method3_tuning(paper_dy2):
    md = (paper_dy2[2] / "comparison.md").read_text()
    assert "## Methods" in md and "T_f = 0.3" in md and "tuned by hand" in md
    assert "stand-in" in md


def test_findings_rank_unconverged_last():
    comp = {m: {"EP_steady_max": [0.1, 0.2], "convergence_time": tc,
                "constraints": {"limits": {"physical": {"q": 0.5}}, "max_q": [0.1, 0.6],
                                "t_tau_q_saturated": [0.0, sat]}}
            for m, tc, sat in (("M1", [10.0, None], 0.0), ("M2", [30.0, 40.0], 1.0))}
    comp["M2"]["EP_steady_max"] = [0.3, 0.05]
    f = compare.findings(comp)
    assert f["fastest_convergence"] == "M2" and f["lowest_steady_EP"] == "M1"
    assert f["within_ranges"] == {"M1": {"q": False, "tau_q": True},
                                  "M2": {"q": False, "tau_q": False}}


def test_method_the_scenario_refuses_is_skipped(tmp_path, monkeypatch, capsys):
    def simulate(sc, method, backend, progress, max_memory=None):
        if method.name == "M3":
            raise compare.RunError("method: M3 hears the leader directly")
        return _fake_run(method)

    monkeypatch.setattr(compare, "simulate", simulate)
    # the command runs aw.compare, which loads the scenario it is handed again
    monkeypatch.setattr(api, "load", lambda sc: sc if isinstance(sc, FakeScenario) else FakeScenario())
    code = cli.main(["compare", "fake", "--out", str(tmp_path / "c"), "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 0 and "M3 not run: method: M3 hears the leader directly" in err
    comp = json.loads((tmp_path / "c" / "comparison.json").read_text())
    assert list(comp) == ["M1", "M2"]
    md = (tmp_path / "c" / "comparison.md").read_text()
    assert "- M3 not run: method: M3 hears the leader directly." in md
    # Nothing can run: a clean error.
    with pytest.raises(compare.RunError, match="M3 hears"):
        compare.run_methods(FakeScenario(), ["M3"], skipped={})
