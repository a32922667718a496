"""The run path's second process (sim/output/figures/worker.py): the figures it draws are the
bytes the first process draws, its errors reach the caller, it never outlives its block,
and drawing a prescribed run's figures imports no scipy."""
from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from auvswarm.sim import api
from auvswarm.sim.output.figures import plots
from auvswarm.sim.output.figures.worker import FigureWorker, wanted, worker_for
from auvswarm.sim.scenario import load_scenario
from worker_signal import finish_raises_sigterm


@pytest.fixture(scope="module")
def short_run():
    scenario = load_scenario("paper").with_overrides(t_final=3.0)
    return scenario, api.simulate(scenario, progress=False)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _workers() -> list[multiprocessing.process.BaseProcess]:
    return [p for p in multiprocessing.active_children() if p.name == "auvswarm-figures"]


def test_worker_writes_the_same_bytes(short_run, tmp_path):
    scenario, run = short_run
    with FigureWorker(scenario) as worker:
        run.save(tmp_path / "worker", worker=worker)
    run.save(tmp_path / "here")
    drawn, here = _files(tmp_path / "worker"), _files(tmp_path / "here")
    assert sorted(drawn) == sorted(here) == sorted(
        ["comms.png", "fig4a_trajectories.png", "fig4d_tracking_error.png", "fig5_pitch.png",
         "fig6_estimation.png", "summary.json", "timeseries.nc"])
    assert drawn == here
    assert _workers() == []


def test_worker_error_reaches_the_caller(short_run, tmp_path):
    scenario, run = short_run
    missing = tmp_path / "gone"
    with FigureWorker(scenario) as worker:
        assert worker.start(run.result, scenario, missing)
        with pytest.raises(FileNotFoundError) as err:
            worker.finish()
    assert str(missing) in str(err.value)
    assert not missing.exists() and _workers() == []


def test_worker_takes_one_run_of_its_scenario(short_run, tmp_path):
    scenario, run = short_run
    other = load_scenario("paper").with_overrides(t_final=3.0)
    with FigureWorker(scenario) as worker:
        assert not worker.start(run.result, other, tmp_path)    # another scenario object
        assert worker.start(run.result, scenario, tmp_path)
        assert not worker.start(run.result, scenario, tmp_path)  # single-use
        worker.finish()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{name}.png" for name in plots.RUN_FIGURES)


def test_worker_ends_with_its_block_while_drawing(short_run, tmp_path):
    scenario, run = short_run
    with pytest.raises(KeyboardInterrupt):
        with FigureWorker(scenario) as worker:
            worker.start(run.result, scenario, tmp_path)
            raise KeyboardInterrupt    # the caller withdraws the run mid-drawing
    # ended, not waited for: the staging folder it drew into is removed next (results.py)
    assert _workers() == []


def test_no_worker_without_figures(short_run):
    scenario, _ = short_run
    with worker_for(scenario, figures=False) as worker:
        assert worker is None
    assert _workers() == []


def test_prescribed_figures_import_no_scipy():
    code = ("import sys; import auvswarm.sim.output.figures.plots, auvswarm.sim.output.figures.communication; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "[]"


def test_signal_that_ends_the_worker_reaches_the_caller(short_run, tmp_path, monkeypatch):
    scenario, run = short_run

    def killed(result, sc, out, names=None):   # a drawer, drawing, gets the run's SIGTERM
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(plots, "make_figures", killed)
    finish_raises_sigterm(scenario, run.result, tmp_path)
    assert _workers() == [] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("figures, cpus, load, forks", [
    (True, 2, 0.3, True), (True, 2, 0.5, True), (True, 2, 0.9, False), (True, 2, 4.0, False),
    (True, 1, 0.0, False), (True, 16, 14.5, True), (True, 16, 15.0, False),
    (False, 16, 0.0, False)])
def test_worker_only_with_an_idle_core(figures, cpus, load, forks):
    assert wanted(figures, cpus, load) is forks
