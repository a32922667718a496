"""Where a campaign's runs execute: a local process pool or a Dask cluster.

Each executor takes the tasks of ``Campaign.task`` and yields one row per task as the
runs finish, in completion order; a run that cannot finish yields a ``failed`` row.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import re
from collections.abc import Callable, Iterator

from auvswarm.sim.errors import EnvironmentRefusal, SweepError
from auvswarm.sim.studies.sweep.worker import run_one


#: A Dask scheduler address: ``[protocol://]host:port``, or the ``inproc://host/pid/n`` of
#: a cluster in this process (``LocalCluster(processes=False)``), which a Python caller
#: of ``run_campaign`` may hand on.
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:[A-Za-z0-9._-]+|\[[0-9A-Fa-f:.]+\]):\d{1,5}$"
                      r"|^inproc://[A-Za-z0-9._-]+/\d+/\d+$")


def check_scheduler(address: str) -> None:
    """Refuse an address that is not ``[tcp|tls|...://]host:port``, before any run.

    Raises
    ------
    SweepError
        Naming the option and what is allowed.
    """
    if not (len(address) <= 256 and _ADDRESS.match(address)):
        shown = address if len(address) <= 80 else address[:77] + "..."
        raise SweepError(f"--scheduler: must be an address [tcp://]host:port, e.g. "
                         f"tcp://10.0.0.5:8786, got {shown!r}")


def _died(task: dict, error: str) -> dict:
    """The row of a run whose worker could not return one."""
    return {"run": task["run"], "status": "failed", "settings": task["settings"],
            "metrics": {}, "error": error}


def run_local(tasks: list[dict], workers: int,
              fn: Callable[[dict], dict] = run_one) -> Iterator[dict]:
    """A process pool of ``workers`` processes running ``fn`` on each task.

    When a worker dies the pool breaks and every run in flight is lost: those runs are
    redone one at a time in fresh pools, so only the run that kills its worker is
    recorded as failed.
    """
    queue, suspects = list(tasks), []
    while queue or suspects:
        isolated = bool(suspects)
        batch = [suspects.pop(0)] if isolated else queue
        if not isolated:
            queue = []
        # forkserver: a fork of the (threaded) parent could inherit a held lock.
        pool = cf.ProcessPoolExecutor(max_workers=1 if isolated else workers,
                                      mp_context=mp.get_context("forkserver"))
        try:
            futures = {pool.submit(fn, t): t for t in batch}
            for fut in cf.as_completed(futures):
                task = futures[fut]
                try:
                    row = fut.result()
                except cf.process.BrokenProcessPool:
                    if not isolated:
                        suspects.append(task)
                        continue
                    row = _died(task, "worker process died during the run")
                yield row
        finally:
            # Also on Ctrl-C or an abandoned iteration: drop the runs not yet started.
            pool.shutdown(wait=True, cancel_futures=True)


def run_dask(tasks: list[dict], address: str) -> Iterator[dict]:
    """A Dask distributed cluster; Dask itself reschedules the runs of a lost worker.

    Raises
    ------
    EnvironmentRefusal
        If dask.distributed is missing or the scheduler at ``address`` cannot be reached.
    """
    try:
        # Imported here: a local campaign needs no Dask, and importing it takes seconds.
        from dask.distributed import Client, as_completed
    except ImportError:
        raise EnvironmentRefusal("--scheduler needs dask.distributed: "
                                 "pip install 'dask[distributed]'") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise EnvironmentRefusal(f"--scheduler {address}: cannot connect: {err}") from None
    try:
        # pure=False: two runs with equal tasks are still two runs.
        futures = {client.submit(run_one, t, pure=False): t for t in tasks}
        for fut in as_completed(list(futures)):
            task = futures[fut]
            try:
                yield fut.result()
            except Exception as exc:   # e.g. KilledWorker after Dask's own retries
                yield _died(task, f"{type(exc).__name__}: {exc}")
    finally:
        client.close()
