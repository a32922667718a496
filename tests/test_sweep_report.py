"""A campaign's table as a DataFrame / Parquet, and the success-rate heat-map over two
varied settings (sim/studies/sweep/report.py), on synthetic rows with known answers."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvswarm.sim.studies.sweep import report as rep


def _rows() -> list[dict]:
    """4 x 3 runs on a grid of (drop, range): success iff range >= 10 and drop < 0.2,
    one run failed outright, one diverged."""
    rows = []
    for k, (drop, rng) in enumerate((d, r) for d in (0.0, 0.1, 0.2, 0.3) for r in (5, 10, 15)):
        good = rng >= 10 and drop < 0.2
        rows.append({"run": k, "status": "ok", "seed": k + 1, "error": None,
                     "comms.drop": drop, "comms.range": rng, "diverged": False,
                     "convergence_time.max": 30.0 if good else None})
    rows[4] |= {"status": "failed", "error": "RuntimeError: boom"}     # drop 0.1, range 10
    rows[5]["diverged"] = True                                         # drop 0.1, range 15
    return rows


def test_frame_and_parquet_round_trip(tmp_path):
    rows = _rows()
    rep.write_table(rows, tmp_path)
    frame = pd.read_parquet(tmp_path / "runs.parquet")
    assert list(frame.columns[:4]) == list(rep.HEAD)
    assert frame.shape == (12, 8)
    assert frame["comms.drop"].tolist() == [r["comms.drop"] for r in rows]
    assert frame["error"].isna().sum() == 11
    csv = pd.read_csv(tmp_path / "runs.csv")
    np.testing.assert_array_equal(csv["convergence_time.max"].to_numpy(),
                                  frame["convergence_time.max"].to_numpy(dtype=float))


def test_success_heatmap_rates():
    frame = rep.table_frame(_rows())
    assert rep.succeeded(frame).tolist() == [False, True, True, False, False, False,
                                             False, False, False, False, False, False]
    fig = rep.success_heatmap(frame, "comms.range", "comms.drop")
    rate = np.asarray(fig.axes[0].images[0].get_array())
    # rows: drop 0, 0.1, 0.2, 0.3; columns: range 5, 10, 15
    np.testing.assert_array_equal(rate, [[0, 1, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert labels == ["5", "10", "15"]


def test_heatmap_bins_a_continuous_setting():
    rng = np.random.default_rng(3)
    x = rng.uniform(0.1, 0.3, 200)
    rows = [{"run": k, "status": "ok", "seed": k, "error": None, "b_x": float(v),
             "mode": "global" if k % 2 else "relative", "convergence_time.max": 1.0 if v > 0.2 else None}
            for k, v in enumerate(x)]
    fig = rep.success_heatmap(rep.table_frame(rows), "b_x", "mode", bins=4)
    rate = np.asarray(fig.axes[0].images[0].get_array())
    assert rate.shape == (2, 4)
    np.testing.assert_array_equal(rate[:, 0], [0, 0])     # b_x 0.1-0.15: none converged
    np.testing.assert_array_equal(rate[:, 3], [1, 1])     # b_x 0.25-0.3: all did


def test_campaign_figures_include_the_heatmap_with_two_varied_settings():
    rows = _rows()
    summary = {"campaign": {"scenario": "x", "vary": {"comms.drop": {}, "comms.range": {}}},
               "key_metrics": {"convergence_time.max": rep.distribution([30.0, 30.0])}}
    assert sorted(rep.campaign_figures(rows, summary)) == [
        "hist-convergence_time.max.png", "success-comms.drop-comms.range.png"]
    summary["campaign"]["vary"] = {"comms.drop": {}}
    assert sorted(rep.campaign_figures(rows, summary)) == ["hist-convergence_time.max.png"]


@pytest.mark.parametrize("broken", [[], [2, 3, 7]])
def test_comms_figure_shades_the_rounds_that_break_assumption2(broken):
    from auvswarm.sim.output.figures import communication
    from auvswarm.sim.comms import edges

    n, rounds = 3, 10
    A = np.tile(np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.uint8), (rounds, 1, 1))
    b = np.tile(np.array([1, 0, 0], np.uint8), (rounds, 1))
    for r in broken:
        A[r] = 0     # nobody hears anybody: the graph is disconnected
    t = np.linspace(0.0, 10.0, 101)
    # written as the dense rounds of a run directory before the sparse comms log
    log = edges.from_dense({"t": t, "deg": np.full((101, n), 1.0), "b_link": np.zeros((101, n)),
                            "comms_t": np.arange(rounds, dtype=float), "comms_A": A,
                            "comms_b": b})
    assert "comms_A" not in log and len(log["comms_src"]) == 4 * (rounds - len(broken))
    times, flags = communication.broken_rounds(log)
    assert np.flatnonzero(flags).tolist() == broken
    fig = communication.comms_figure(log, schedule=None)
    title = fig.axes[0].get_title(loc="left")
    assert title == f"(a)  Assumption 2 broken (shaded): {len(broken):.3g} s over {len(broken)} rounds"
