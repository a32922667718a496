"""The figure worker's second drawer (sim/output/figures/worker.py): the two processes take each
figure once from one queue, largest first, write the bytes an in-process run writes, and
an error or a signal in either reaches the first process with both processes ended."""
from __future__ import annotations

import multiprocessing
import os
import signal
import time
from pathlib import Path

import pytest

from auvswarm.sim import api
from auvswarm.sim.output.figures import plots
from auvswarm.sim.output.figures.worker import DRAW_ORDER, FigureWorker, draw_order, queue, taken
from auvswarm.sim.scenario import load_scenario
from worker_signal import finish_raises_sigterm

FORK = multiprocessing.get_context("fork")


@pytest.fixture(scope="module")
def short_run():
    scenario = load_scenario("paper").with_overrides(t_final=3.0)
    return scenario, api.simulate(scenario, progress=False)


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _wait_for(ready) -> None:
    deadline = time.monotonic() + 60
    while not ready():
        assert time.monotonic() < deadline
        time.sleep(0.01)


class _Roles:
    """Builders of ``plots.RUN_FIGURES`` that run the real one after ``worker`` or
    ``drawer`` (called with the figure's name) in the process it is drawn in: the worker
    is the test's child, the drawer its grandchild. Each records ``name pid`` in ``log``."""

    def __init__(self, monkeypatch, log: Path, worker=None, drawer=None) -> None:
        self.test_pid, self.log = os.getpid(), log
        for name, build in list(plots.RUN_FIGURES.items()):
            monkeypatch.setitem(plots.RUN_FIGURES, name,
                                self._wrap(name, build, worker, drawer))

    def _wrap(self, name, build, worker, drawer):
        def wrapped(result, scenario, E):
            with open(self.log, "a") as f:   # one short append: atomic
                f.write(f"{name} {os.getpid()}\n")
            hook = worker if os.getppid() == self.test_pid else drawer
            if hook is not None:
                hook(name)
            return build(result, scenario, E)
        return wrapped

    def drawn(self) -> list[tuple[str, int]]:
        return [(n, int(p)) for n, p in (line.split() for line in
                                         self.log.read_text().splitlines())]


def test_queue_hands_out_each_number_once():
    fd = queue(5)
    try:
        names = "abcde"
        one, two = taken(fd, names), taken(fd, names)
        got = [next(one), next(two), next(two), next(one)] + list(two) + list(one)
    finally:
        os.close(fd)
    assert got == ["a", "b", "c", "d", "e"]


def test_queue_is_shared_by_forked_processes():
    fd = queue(200)
    rx, tx = FORK.Pipe(duplex=False)
    child = FORK.Process(target=lambda: tx.send(list(taken(fd, range(200)))))
    child.start()
    mine = list(taken(fd, range(200)))
    theirs = rx.recv()
    child.join()
    os.close(fd)
    assert sorted(mine + theirs) == list(range(200))


def test_largest_figure_first():
    assert draw_order(plots.RUN_FIGURES) == list(DRAW_ORDER)
    assert draw_order(["comms", "new_b", "fig6_estimation", "new_a"]) == [
        "fig6_estimation", "comms", "new_b", "new_a"]


def test_subset_of_figures(short_run, tmp_path):
    scenario, run = short_run
    paths = plots.make_figures(run.result, scenario, tmp_path, names=iter(["fig5_pitch",
                                                                           "comms"]))
    assert paths == [tmp_path / "fig5_pitch.png", tmp_path / "comms.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["comms.png", "fig5_pitch.png"]


def test_two_drawers_share_the_figures(short_run, tmp_path, monkeypatch):
    scenario, run = short_run
    (tmp_path / "here").mkdir()
    plots.make_figures(run.result, scenario, tmp_path / "here")  # before the patch
    started = FORK.Event()
    roles = _Roles(monkeypatch, tmp_path / "log", worker=lambda n: started.wait(60),
                   drawer=lambda n: started.set())
    out = tmp_path / "worker"
    out.mkdir()
    with FigureWorker(scenario) as worker:
        assert worker.start(run.result, scenario, out)
        worker.finish()
    drawn = roles.drawn()
    assert sorted(n for n, _ in drawn) == sorted(plots.RUN_FIGURES)   # each once
    assert len({p for _, p in drawn}) == 2 and os.getpid() not in {p for _, p in drawn}
    here = {p.name: p.read_bytes() for p in (tmp_path / "here").iterdir()}
    assert {p.name: p.read_bytes() for p in out.iterdir()} == here
    assert all(_gone(p) for _, p in drawn)


def test_drawer_error_reaches_the_caller(short_run, tmp_path, monkeypatch):
    scenario, run = short_run
    failed = FORK.Event()

    def drawer(name):
        failed.set()
        raise ValueError(f"drawer: {name}")

    roles = _Roles(monkeypatch, tmp_path / "log", worker=lambda n: failed.wait(60),
                   drawer=drawer)
    with FigureWorker(scenario) as worker:
        assert worker.start(run.result, scenario, tmp_path)
        with pytest.raises(ValueError, match="drawer: "):
            worker.finish()
    assert all(_gone(p) for _, p in roles.drawn())


def test_worker_error_ends_the_drawer(short_run, tmp_path, monkeypatch):
    scenario, run = short_run
    drawing = FORK.Event()

    def worker(name):
        drawing.wait(60)
        raise ValueError(f"worker: {name}")

    def drawer(name):   # drawing for as long as it is let
        drawing.set()
        time.sleep(60)

    roles = _Roles(monkeypatch, tmp_path / "log", worker=worker, drawer=drawer)
    with FigureWorker(scenario) as fw:
        assert fw.start(run.result, scenario, tmp_path)
        with pytest.raises(ValueError, match="worker: "):
            fw.finish()
        # the worker replied: the drawer is ended already, nothing more is written
        assert all(_gone(p) for _, p in roles.drawn() if p != fw._proc.pid)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log"]


def test_close_ends_both_drawers(short_run, tmp_path, monkeypatch):
    scenario, run = short_run
    both = FORK.Barrier(2)

    def busy(name):   # both drawing, neither done
        both.wait(60)
        time.sleep(60)

    roles = _Roles(monkeypatch, tmp_path / "log", worker=busy, drawer=busy)
    with FigureWorker(scenario) as fw:
        assert fw.start(run.result, scenario, tmp_path)
        _wait_for(lambda: (tmp_path / "log").exists() and len(roles.drawn()) == 2)
    # close (SIGTERM): the worker ended the drawer before it ended
    assert len(roles.drawn()) == 2 and all(_gone(p) for _, p in roles.drawn())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log"]


def test_signal_that_ends_the_drawer_reaches_the_caller(short_run, tmp_path, monkeypatch):
    scenario, run = short_run
    ended = FORK.Event()

    def drawer(name):
        ended.set()
        os.kill(os.getpid(), signal.SIGTERM)

    roles = _Roles(monkeypatch, tmp_path / "log", worker=lambda n: ended.wait(60),
                   drawer=drawer)
    finish_raises_sigterm(scenario, run.result, tmp_path)
    assert all(_gone(p) for _, p in roles.drawn())
