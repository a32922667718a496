"""The paper's figures: files, layout, colours and limits."""
from __future__ import annotations

import matplotlib.colors as mcolors
import numpy as np
import pytest
from test_metrics import FakeScenario, fake_result, truncate

from auvswarm.sim import drawing, plots
from auvswarm.sim.metrics import tracking_errors

PNG = b"\x89PNG\r\n\x1a\n"
# Table II offsets of the paper's six-follower wedge.
WEDGE = np.array([[-2.598, 0, 1.5], [-2.598, 0, -1.5], [-4.330, 0, 2.5],
                  [-4.330, 0, -2.5], [-6.062, 0, 3.5], [-6.062, 0, -3.5]])


def _lines_with_color(ax, color):
    return [ln for ln in ax.get_lines() if mcolors.same_color(ln.get_color(), color)]


def _hlines(ax):
    """y values of the horizontal dashed lines of an axes."""
    return sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--")


def test_follower_colors_distinct_and_not_black():
    for n in (3, 6, 14):
        colors = drawing.follower_colors(n)
        assert len(colors) == n == len({mcolors.to_hex(c) for c in colors})
        assert "#000000" not in {mcolors.to_hex(c) for c in colors}


def test_make_figures_writes_pngs(tmp_path):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    paths = plots.make_figures(fake_result(), FakeScenario(), tmp_path)
    assert [p.name for p in paths] == ["fig4a_trajectories.png", "fig4d_tracking_error.png",
                                       "fig5_pitch.png", "fig6_estimation.png"]
    for p in paths:
        assert p.read_bytes()[:8] == PNG
    assert plt.get_fignums() == before  # no pyplot figures left open


def test_no_estimation_figure_without_estimates(tmp_path):
    paths = plots.make_figures(fake_result(estimates=False, method="M3"), FakeScenario(), tmp_path)
    assert len(paths) == 3 and not (tmp_path / "fig6_estimation.png").exists()


def test_diverged_run_still_plots(tmp_path):
    paths = plots.make_figures(truncate(fake_result(), 3.0), FakeScenario(), tmp_path)
    assert len(paths) == 4 and all(p.stat().st_size > 0 for p in paths)


def test_outline_order_draws_the_wedge():
    order = list(drawing.outline_order(WEDGE))
    # Leader (0) at the tip, then down one side of the V and back up the other.
    i = order.index(0)
    cycle = order[i:] + order[:i]
    assert cycle in ([0, 1, 3, 5, 6, 4, 2], [0, 2, 4, 6, 5, 3, 1])


def test_trajectories_layout():
    log = fake_result().log
    fig = plots.trajectories_figure(log, FakeScenario().offsets, np.linspace(0, 100, 5))
    ax = fig.axes[0]
    assert ax.get_zlabel() == "z (m)" and ax.zaxis_inverted()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["Leader", "F1", "F2", "F3", "Formation"]
    polygons = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(polygons) == 5
    # Each polygon joins the leader and all followers at one instant, closed.
    xs = polygons[2].get_data_3d()[0]
    k = np.argmin(np.abs(log["t"] - 50.0))
    assert len(xs) == 5 and xs[0] == xs[-1]
    assert sorted(xs[:-1]) == pytest.approx(sorted([log["p0"][k, 0], *log["p"][k, :, 0]]))


def test_tracking_error_inset_and_colours():
    log = fake_result().log
    fig = plots.tracking_error_figure(log["t"], tracking_errors(log)["E_P"], (70.0, 100.0))
    ax = fig.axes[0]
    (inset,) = ax.child_axes
    assert inset.get_xlim() == (70.0, 100.0)
    assert "(m)" in ax.get_ylabel() and ax.get_xlabel() == "Time (s)"
    f2 = drawing.follower_colors(3)[1]
    assert len(_lines_with_color(ax, f2)) == 1 and len(_lines_with_color(inset, f2)) == 1
    np.testing.assert_allclose(_lines_with_color(inset, f2)[0].get_ydata().max(), 0.2)


def test_pitch_limits_drawn():
    fig = plots.pitch_figure(fake_result().log, FakeScenario().limits)
    ax_q, ax_tau = fig.axes
    assert _hlines(ax_q) == [-0.5, -0.4, 0.4, 0.5]
    assert _hlines(ax_tau) == [-800.0, -700.0, 700.0, 800.0]
    assert ax_q.get_ylabel() == "$q_i$ (rad/s)"
    # The applied torque is plotted: F2's commanded 900 shows as 800.
    (f2,) = _lines_with_color(ax_tau, drawing.follower_colors(3)[1])
    assert f2.get_ydata().max() == 800.0


def test_estimation_panels_have_insets():
    log = fake_result().log
    fig = plots.estimation_figure(log["t"], tracking_errors(log), (40.0, 100.0))
    main = [ax for ax in fig.axes if ax.get_xlabel() or ax.get_ylabel().startswith("$E")]
    assert len(main) == 3
    assert all(ax.child_axes[0].get_xlim() == (40.0, 100.0) for ax in main)
