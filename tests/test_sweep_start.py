"""How a campaign starts and ends: the local pool started before the campaign's modules
are imported, its workers forked with a run's modules already imported, the table's and
the figures' modules imported only once the runs are handed out, and no process left."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from auvswarm.sim.studies.sweep import pool
from auvswarm.sim.studies.sweep.run import make_campaign

import sweep_tasks  # tests/: light, for the pool's processes to import
from test_sweep import _live_members

# The command line's sweep with a pool that records what was imported when it was started
# and when it was handed the runs, and returns a row per run without running it.
_ORDER = """
import json, sys
from auvswarm.sim.studies.sweep import pool
WATCHED = ("auvswarm.sim.scenario", "casadi", "matplotlib", "pandas", "pyarrow")
seen = {}

class Recording(pool.LocalPool):
    def __init__(self, *args, **kwargs):
        seen["started"] = [m for m in WATCHED if m in sys.modules]

    def rows(self, tasks, workers, fn=None):
        seen["handed"] = [m for m in WATCHED if m in sys.modules]
        return iter([{"run": t["run"], "status": "ok", "settings": t["settings"],
                      "metrics": {}, "error": None} for t in tasks])

    def close(self):
        seen["closed"] = [m for m in WATCHED if m in sys.modules]

pool.LocalPool = Recording
from auvswarm.sim.cli.main import main
code = main(["sweep", "range-comms", "--runs", "2", "--out", sys.argv[1], "--no-progress"])
print(json.dumps({"code": code, **seen}))
"""


def test_the_command_starts_its_pool_first_and_its_writers_once_the_runs_are_out(tmp_path):
    proc = subprocess.run([sys.executable, "-c", _ORDER, str(tmp_path / "c")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout.splitlines()[-1])
    assert seen["code"] == 0
    assert seen["started"] == []                      # before the scenario's modules
    assert seen["handed"] == ["auvswarm.sim.scenario", "casadi"]   # not the writers'
    assert seen["closed"] == ["auvswarm.sim.scenario", "casadi", "matplotlib", "pandas",
                              "pyarrow"]              # after the table and the figures
    assert (tmp_path / "c" / "runs.parquet").is_file()


def test_a_run_in_the_pool_imports_nothing_of_its_own():
    """The fork server preloads what a run imports (``pool.PRELOAD``): a worker's first
    deployed run imports no module of auvswarm or SciPy."""
    task = make_campaign("range-comms", 1, t_final=1.0).task(0)
    rows = list(pool.run_local([task], 1, fn=sweep_tasks.modules_of_a_run))
    assert [(row["status"], row["metrics"]) for row in rows] == [("ok", {"imported": 0})]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_pool_never_handed_its_runs_leaves_no_process():
    """The command line starts the pool before it checks its arguments: a refused
    campaign ends it, whatever it was doing."""
    with pool.LocalPool() as started:
        group = started._proc.pid
        assert _live_members(group)
    assert _live_members(group) == []


def test_a_pool_whose_caller_ends_before_handing_out_its_runs_exits_quietly(capfd):
    with pool.LocalPool() as started:
        started._proc.stdin.close()
        assert started._proc.wait(timeout=60) == 0
    assert capfd.readouterr().err == ""
