"""``sweep --grid`` (sim/studies/sweep/vary.py, sim/studies/sweep/campaign.py): every combination of the
listed values, R runs per cell on the same R seeds, the cells' table and heat-maps
(sim/studies/sweep/report.py), and the one-line refusals of bad grids (hypothesis-fuzzed)."""
from __future__ import annotations

import string
from datetime import timedelta

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvswarm.sim.cli import main as cli
from auvswarm.sim.studies.sweep import report as rep
from auvswarm.sim.limits import MAX_MESSAGE
from auvswarm.sim.errors import ScenarioError, SweepError
from auvswarm.sim.scenario import load_scenario
from auvswarm.sim.studies.sweep.run import make_campaign
from auvswarm.sim.studies.sweep.vary import MAX_GRID_CELLS, grid_cell, grid_cells, parse_vary

GRID = ("positioning=global,relative", "gains.kinematic.b_x=0.1,0.2,0.3")


def test_grid_runs_every_cell_r_times_on_the_same_seeds():
    c = make_campaign("paper-dy2", 3, GRID, t_final=4.0, grid=True)
    assert c.grid and c.per_cell == 3 and c.runs == 2 * 3 * 3
    cells = [c.settings(r)["vary"] for r in range(c.runs)]
    assert cells[:3] == [{"positioning": "global", "gains.kinematic.b_x": 0.1}] * 3
    assert cells[3] == {"positioning": "global", "gains.kinematic.b_x": 0.2}
    assert cells[9] == {"positioning": "relative", "gains.kinematic.b_x": 0.1}
    assert cells[-1] == {"positioning": "relative", "gains.kinematic.b_x": 0.3}
    distinct = {tuple(sorted(v.items())) for v in cells}
    assert len(distinct) == 6                                  # every combination, once
    seeds = [c.settings(r)["seed"] for r in range(c.runs)]
    assert seeds == [1, 2, 3] * 6                              # paper seed 1 + repetition
    again = make_campaign("paper-dy2", 3, GRID, t_final=4.0, grid=True)
    assert [again.settings(r) for r in range(c.runs)] == [c.settings(r) for r in range(c.runs)]
    asked = c.describe()
    assert asked["grid"] is True and asked["per_cell"] == 3 and asked["runs"] == 18


def test_grid_cell_is_the_listed_cell_and_integer_ranges_expand():
    varies = [parse_vary("a=1,2"), parse_vary("b=x,y,z"), parse_vary("c=3:5")]
    listed = grid_cells(varies)
    assert len(listed) == 2 * 3 * 3
    assert [grid_cell(varies, k) for k in range(len(listed))] == listed
    assert listed[0] == {"a": 1, "b": "x", "c": 3} and listed[-1] == {"a": 2, "b": "z", "c": 5}


@pytest.mark.parametrize("vary, match", [
    (["gains.kinematic.b_x=0.1:0.3"], "--grid takes listed values"),
    (["gains.kinematic.b_x=0.1,0.2,0.1"], "listed twice"),
    (["gains.kinematic.b_x=0.2,0.2"], "listed twice"),
    ([], "needs at least one --vary"),
    (["followers.initial.seed=0:2000"], "at most 1000 values"),
    (["gains.kinematic.b_x=0.1,-0.2"], "the cell gains.kinematic.b_x=-0.2 is an invalid scenario"),
])
def test_bad_grids_are_refused(vary, match):
    with pytest.raises(SweepError, match=match):
        make_campaign("swarm-100" if "seed" in "".join(vary) else "paper-dy2", 2, vary,
                      t_final=4.0, grid=True)


def test_grid_values_valid_only_together_pass_and_each_cell_is_checked():
    slow = ["comms.period=13.0,61.0", "comms.acoustic.preamble=0.0"]
    c = make_campaign("acoustic-100", 1, slow + ["comms.acoustic.bit_rate=100000.0"], grid=True)
    assert [c.settings(r)["vary"]["comms.period"] for r in range(c.runs)] == [13.0, 61.0]
    with pytest.raises(SweepError, match=r"the cell comms.period=13.0, .*comms.period: must be >= "):
        make_campaign("acoustic-100", 1, slow, grid=True)     # 5,000 bit/s: 13 s is too short


def test_too_many_cells_are_refused_before_any_is_checked():
    values = ",".join(str(0.1 + k * 1e-4) for k in range(101))
    vary = [f"gains.kinematic.b_x={values}", f"gains.kinematic.b_theta={values}"]
    with pytest.raises(SweepError, match=f"at most {MAX_GRID_CELLS} cells, got 10201"):
        make_campaign("paper-dy2", 1, vary, grid=True)


def test_cli_grid_errors_exit_2_on_one_line(capsys, tmp_path):
    argv = ["sweep", "paper-dy2", "--runs", "2", "--grid", "--vary", "comms.drop=0.1:0.5",
            "--out", str(tmp_path / "c")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("auvswarm: error: --vary comms.drop") and err.count("\n") == 1
    assert not (tmp_path / "c").exists()


_TEXT = st.text(alphabet=string.ascii_letters + string.digits + "._=:,-+[] \t'\"{}!", max_size=40)
_KEYS = st.sampled_from(["comms.drop", "comms.period", "comms.range", "positioning",
                         "startup.estimates", "gains.kinematic.b_x", "followers.initial.seed"])
_VALUES = st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                             st.integers(-10**6, 10**6), st.sampled_from(["plan", "zero", "x", ""])),
                   max_size=6)
RANGE_COMMS = load_scenario("range-comms")
SWARM = load_scenario("swarm-100")


def _refused_on_one_line(vary: list[str], scenario) -> None:
    try:
        c = make_campaign(scenario, 2, vary, grid=True)
    except (SweepError, ScenarioError) as err:
        text = str(err)
        assert "\n" not in text and len(f"auvswarm: error: {text}") <= MAX_MESSAGE, text
        return
    assert c.runs % 2 == 0 and len({tuple(sorted(c.settings(r)["vary"].items(), key=str))
                                    for r in range(c.runs)}) == c.runs // 2


@settings(max_examples=150, deadline=timedelta(seconds=10), derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_TEXT, max_size=3))
def test_hostile_grid_text_is_refused_on_one_line(vary):
    _refused_on_one_line(vary, RANGE_COMMS)


@settings(max_examples=150, deadline=timedelta(seconds=10), derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(_KEYS, _VALUES), max_size=3))
def test_hostile_grid_values_are_refused_on_one_line(pairs):
    vary = [f"{key}={','.join(str(v) for v in values)}" for key, values in pairs]
    _refused_on_one_line(vary, SWARM)


# --- The cells' table and heat-maps, on synthetic rows. ---

def _grid_rows(per_cell: int = 3) -> tuple[object, list[dict]]:
    """range-comms, comms.period x comms.drop, 2 x 3 cells: success iff drop < 0.5, one
    run of cell (1, 0.9) failed."""
    c = make_campaign("range-comms", per_cell, ["comms.period=1.0,2.0", "comms.drop=0.1,0.5,0.9"],
                      grid=True)
    rows = []
    for r in range(c.runs):
        s = c.settings(r)
        good = s["vary"]["comms.drop"] < 0.5
        rows.append({"run": r, "status": "ok", "seed": s["seed"], "error": None, **s["vary"],
                     "diverged": False, "convergence_time.max": 30.0 if good else None,
                     "EP_steady_max.max": 0.1 * (r + 1), "min_distance.min": 1.0})
    rows[8] |= {"status": "failed", "error": "RuntimeError: boom"}
    return c, rows


def test_cell_table_counts_runs_and_successes_per_cell():
    c, rows = _grid_rows()
    cells = rep.cell_table(c, rows)
    assert [cell["settings"] for cell in cells][:2] == [{"comms.period": 1.0, "comms.drop": 0.1},
                                                       {"comms.period": 1.0, "comms.drop": 0.5}]
    assert [cell["runs"] for cell in cells] == [3] * 6
    assert [cell["succeeded"] for cell in cells] == [3, 0, 0, 3, 0, 0]
    assert cells[2]["EP_steady_max.max"]["n"] == 2                 # run 8 failed
    assert cells[0]["EP_steady_max.max"]["median"] == pytest.approx(0.2)
    summary = rep.summarize_campaign(c, rows)
    assert len(summary["cells"]) == 6


def test_grid_heatmap_shows_each_value_and_the_runs_per_cell():
    c, rows = _grid_rows(per_cell=2)
    figures = rep.campaign_figures(rows, {"campaign": c.describe(), "key_metrics": {}})
    assert list(figures) == ["success-comms.period-comms.drop.png"]
    ax = figures["success-comms.period-comms.drop.png"].axes[0]
    rate = np.asarray(ax.images[0].get_array())
    np.testing.assert_array_equal(rate, [[1, 1], [0, 0], [0, 0]])  # rows: drop; columns: period
    texts = [t.get_text() for t in ax.texts]
    assert all("(2)" in t for t in texts) and len(texts) == 6
    assert "2 runs per cell" in ax.get_title()


def test_a_third_grid_setting_gives_one_heatmap_per_value():
    c = make_campaign("range-comms", 1, ["comms.period=1.0,2.0", "comms.drop=0.1,0.5",
                                         "comms.range=8.0,12.0"], grid=True)
    rows = [{"run": r, "status": "ok", "seed": 1, "error": None, **c.settings(r)["vary"],
             "convergence_time.max": 1.0} for r in range(c.runs)]
    names = sorted(rep.campaign_figures(rows, {"campaign": c.describe(), "key_metrics": {}}))
    assert names == ["success-comms.period-comms.drop-comms.range=12.0.png",
                     "success-comms.period-comms.drop-comms.range=8.0.png"]


# --- One table of several campaigns (sim/studies/sweep/table.py). ---

def _write_campaign(out, campaign, rows) -> None:
    from auvswarm.sim.output.atomic import atomic_write_json
    from auvswarm.sim.studies.sweep.campaign import write_row

    (out / "rows").mkdir(parents=True)
    atomic_write_json(out / "campaign.json", campaign.describe())
    for row in rows:
        metrics = {k: v for k, v in row.items() if k not in ("run", "status", "seed", "error")
                   and k not in campaign.settings(row["run"])["vary"]}
        write_row(out, {"run": row["run"], "status": row["status"], "error": row["error"],
                        "settings": campaign.settings(row["run"]), "metrics": metrics})


def test_table_lines_per_campaign_and_per_cell(tmp_path, capsys):
    from auvswarm.sim.studies.sweep import table

    c, rows = _grid_rows()
    _write_campaign(tmp_path / "map", c, rows)
    plain = make_campaign("range-comms", 4)
    flat = [{"run": r, "status": "ok", "seed": r + 1, "error": None, "diverged": False,
             "convergence_time.max": 20.0 + r, "EP_steady_max.max": [0.1, 0.2, 0.25, 0.4][r],
             "min_distance.min": [1.5, 0.9, 1.2, 1.1][r]} for r in range(4)]
    _write_campaign(tmp_path / "plain", plain, flat)
    assert cli.main(["report", "campaigns", str(tmp_path / "plain"), str(tmp_path / "map"),
                     "--out", str(tmp_path / "t")]) == 0
    lines = table.campaign_lines(tmp_path / "plain")
    assert lines == [{"campaign": "range-comms (plain)", "cell": "all", "runs": 4,
                      "converged": "4/4", "EP median": "0.225", "EP p95": "0.377",
                      "EP worst": "0.4", "t_conv p95": "22.9", "min dist median": "1.15",
                      "min dist worst": "0.9", "worst run": "1", "meets bar": "no"}]
    cells = table.campaign_lines(tmp_path / "map")
    assert [(x["cell"], x["converged"]) for x in cells[:3]] == [
        ("period=1.0, drop=0.1", "3/3"), ("period=1.0, drop=0.5", "0/3"),
        ("period=1.0, drop=0.9", "0/3")]
    text = (tmp_path / "t" / "campaigns.md").read_text()
    assert text.count("\n") == 2 + 1 + 6 and "| range-comms (plain) | all | 4 | 4/4 |" in text
    assert cli.main(["report", "campaigns", str(tmp_path), "--out", str(tmp_path / "t")]) == 2
    assert capsys.readouterr().err.startswith("auvswarm: error: dirs: not a campaign directory")
