"""Task functions of the sweep's pools in tests/test_sweep.py and test_sweep_dask.py, in
a module of their own: the pool's processes (and a cluster's workers) import this, not
a test module with its imports."""
from __future__ import annotations

import os
import signal
import time
import warnings
from pathlib import Path


def _mine_unwritten(folder: Path) -> bool:
    """Whether a run this process finished has no row yet (the client has not taken it)."""
    pid = str(os.getpid())
    return any(pid in p.read_text().split() and not (folder / f"row-{p.name[5:]}").exists()
               for p in folder.glob("done-*"))


def counted(task: dict) -> dict:
    """Take ``task["sleep"]`` s, append this process's id to ``done-<run>`` and return an
    ok row; on run ``task["kill"]``'s first try, once every run this worker finished has
    its row (so that the kill loses only this run), SIGKILL the worker instead."""
    folder = Path(task["dir"])
    time.sleep(task["sleep"])
    if task["run"] == task["kill"] and not (folder / "killed").exists():
        (folder / "killed").touch()
        deadline = time.monotonic() + 60
        while _mine_unwritten(folder) and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGKILL)
    with open(folder / f"done-{task['run']}", "a") as f:
        f.write(f"{os.getpid()}\n")
    return {"run": task["run"], "status": "ok", "settings": task["settings"], "metrics": {},
            "error": None}


def crash_on_run_1(task: dict) -> dict:
    """A worker that dies (as if killed) on run 1 and finishes the others."""
    if task["run"] == 1:
        os._exit(13)
    return {"run": task["run"], "status": "ok", "settings": task["settings"], "metrics": {}, "error": None}


def slow_but_run_0(task: dict) -> dict:
    """A run that names its process group; every run but run 0 takes a minute."""
    if task["run"]:
        time.sleep(60)
    return {"run": task["run"], "status": "ok", "settings": task["settings"],
            "metrics": {"group": os.getpgrp()}, "error": None}


def warn_over_two_lines(task: dict) -> dict:
    """A run that warns, over two lines, and finishes."""
    warnings.warn("first line\nsecond line", stacklevel=1)
    return {"run": task["run"], "status": "ok", "settings": task["settings"], "metrics": {}, "error": None}


def modules_of_a_run(task: dict) -> dict:
    """Run the campaign task ``task`` (``worker.run_one``) and return its row with the
    number of auvswarm and SciPy modules the run imported as its only metric."""
    import sys

    from auvswarm.sim.studies.sweep.worker import run_one

    before = set(sys.modules)
    row = run_one(task)
    new = [m for m in set(sys.modules) - before if m.split(".")[0] in ("auvswarm", "scipy")]
    return {**row, "metrics": {"imported": len(new)}}
