"""Where a campaign's runs execute: a local process pool or a Dask cluster.

Each executor takes the tasks of ``Campaign.task`` and yields one row per task as the
runs finish, in completion order; a run that cannot finish yields a ``failed`` row. A
local pool (``LocalPool``) may be started before its tasks are known, so that its
workers' modules import while the caller still prepares the campaign.
"""
from __future__ import annotations

import contextlib
import math
import os
import pickle
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from auvswarm.sim.errors import EnvironmentRefusal, SweepError, bounded
from auvswarm.sim.studies.sweep.local import died

if TYPE_CHECKING:
    from dask.distributed import Client, Future, as_completed

#: The program of a local pool's interpreter (``python -c``): its main module has no file
#: and no name to import again, so the pool's processes import none.
LOCAL = "from auvswarm.sim.studies.sweep.local import main; main()"
#: What the runs of a campaign import, imported once by the local pool's fork server
#: before it forks the workers, instead of by each worker in its first run: the run
#: (sim/studies/sweep/worker.py), the deployed loop and the parts of SciPy that the comms
#: and the deployed loop import on first use.
PRELOAD = ("auvswarm.sim.studies.sweep.worker", "auvswarm.sim.loop.deployed",
           "scipy.sparse.csgraph", "scipy.spatial", "scipy.special")
#: The longest wait for a killed local pool's processes to be gone (s): a process that
#: is not reaped (no init to reap it) must not stop the campaign.
GROUP_END_S = 5.0
#: How often a campaign on Dask looks for finished runs, and for a worker, when none
#: has finished (s).
POLL_S = 0.25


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


def check_timeout(seconds: float) -> None:
    """Refuse a ``worker_timeout`` that is not a finite number of seconds > 0.

    Raises
    ------
    SweepError
        Naming the option and what is allowed.
    """
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not (
            0 < seconds < math.inf):
        raise SweepError(f"--worker-timeout: must be a number of seconds > 0, got "
                         f"{bounded(repr(seconds), 80)}")


def _run_one() -> Callable[[dict], dict]:
    """``worker.run_one``, the default task, imported on first use: this module is
    imported (``LocalPool``) before a run's modules are."""
    from auvswarm.sim.studies.sweep.worker import run_one

    return run_one


class LocalPool:
    """A campaign's local pool in an interpreter of its own (sim/studies/sweep/local.py),
    started before its tasks are known: its fork server imports ``preload`` while the
    caller is still preparing the campaign. One campaign's tasks (``rows``); ``close``
    (or the end of a ``with`` block, or the last row) ends every process of it.

    Parameters
    ----------
    preload : sequence of str
        The modules its workers start with (default ``PRELOAD``).
    """

    def __init__(self, preload: Sequence[str] = PRELOAD) -> None:
        # A session of its own: Ctrl-C reaches the caller only, which ends the whole group.
        self._proc = subprocess.Popen([sys.executable, "-c", LOCAL], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, start_new_session=True)
        try:
            pickle.dump(sys.path, self._proc.stdin)
            pickle.dump(tuple(preload), self._proc.stdin)
            self._proc.stdin.flush()
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def rows(self, tasks: list[dict], workers: int,
             fn: Callable[[dict], dict] | None = None) -> Iterator[dict]:
        """Hand ``tasks`` to ``workers`` processes now, each running ``fn`` (default
        ``worker.run_one``) on a task; their rows in completion order, as they come. A
        run the pool could not return is a failed row."""
        fn = pickle.dumps(fn or _run_one())
        with contextlib.suppress(BrokenPipeError):   # a pool that died: failed rows
            # fn on its own: the pool's process passes it to the workers unread (local.py)
            pickle.dump((fn, tasks, workers), self._proc.stdin)
            self._proc.stdin.close()
        return self._read(tasks)

    def _read(self, tasks: list[dict]) -> Iterator[dict]:
        """The rows of ``tasks`` from the pool, then a failed row for each run it did
        not return."""
        returned = set()
        while len(returned) < len(tasks):
            try:
                row = pickle.load(self._proc.stdout)
            except (EOFError, pickle.UnpicklingError):   # the end, or a row cut short
                break
            returned.add(row["run"])
            yield row
        if len(returned) == len(tasks):
            # every row is in: ended now, its processes would only tear down interpreters
            # that hold every module of a run, beside the caller's table and figures
            self.close()
            return
        code = self._proc.wait()
        for task in tasks:
            if task["run"] not in returned:
                yield died(task, f"the pool's process ended (exit status {code}) before the run")

    def close(self) -> None:
        """End every process of the pool (``_end_group``) and close its pipes."""
        _end_group(self._proc)
        for pipe in (self._proc.stdin, self._proc.stdout):
            with contextlib.suppress(OSError):   # a task cut short by a pool that died
                pipe.close()


def run_local(tasks: list[dict], workers: int, fn: Callable[[dict], dict] | None = None,
              preload: Sequence[str] = PRELOAD) -> Iterator[dict]:
    """``workers`` local processes running ``fn`` (default ``worker.run_one``) on each
    task (``local.pool_rows``), in an interpreter of their own (``LocalPool``): safe from
    a plain script.

    Every process of the pool ends with the iteration, also on Ctrl-C or when the caller
    stops early; a run that the pool could not return is a failed row.
    """
    if not tasks:
        return
    with LocalPool(preload) as pool:
        yield from pool.rows(tasks, workers, fn)


def _end_group(proc: subprocess.Popen) -> None:
    """End the pool's process group: its processes and their forkserver, if any is left,
    waiting (at most ``GROUP_END_S``) until no process of the group runs."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + GROUP_END_S
    while time.monotonic() < deadline and _group_runs(proc.pid):
        time.sleep(0.01)


def _group_runs(group: int) -> bool:
    """Whether a process of ``group`` is alive, zombies aside (read from /proc where
    there is one, else any member at all)."""
    try:
        os.killpg(group, 0)
    except (ProcessLookupError, PermissionError):
        return False
    if not os.path.exists("/proc/self/stat"):
        return True
    # a killed process is a zombie until its parent, here the init the pool's
    # processes were handed to, reaps it: an init may take a second or two to
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, IndexError, ValueError):
            state, _, pgrp = stat.read_text().rsplit(")", 1)[1].split()[:3]
            if int(pgrp) == group and state != "Z":
                return True
    return False


def run_dask(tasks: list[dict], address: str, fn: Callable[[dict], dict] | None = None,
             worker_timeout: float = 60.0) -> Iterator[dict]:
    """A Dask distributed cluster; Dask itself reschedules the runs of a lost worker.

    Each run's future is released as soon as its row has been taken (and written, by
    ``run_campaign``): a worker that dies later holds no result the cluster would compute
    again, so only the runs in flight on it are redone.

    Raises
    ------
    EnvironmentRefusal
        If dask.distributed is missing, the scheduler at ``address`` cannot be reached
        or is lost, or the cluster has had no worker for ``worker_timeout`` seconds (the
        rows taken until then stand).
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
    fn = fn or _run_one()
    try:
        # pure=False: two runs with equal tasks are still two runs.
        futures = {client.submit(fn, t, pure=False): t for t in tasks}
        done = 0
        try:
            for fut in _arrivals(client, as_completed(list(futures)), worker_timeout, address):
                task = futures.pop(fut)
                try:
                    row = fut.result()
                except Exception as exc:   # e.g. KilledWorker after Dask's own retries
                    if fut.cancelled():    # never by the campaign: the scheduler is lost
                        raise _Stopped("lost the connection to the scheduler") from None
                    row = died(task, f"{type(exc).__name__}: {exc}")
                yield row
                done += 1
                fut.release()
        except _Stopped as stop:
            why, hint = stop.args[0], "".join(stop.args[1:])
            raise EnvironmentRefusal(
                f"--scheduler {address}: {why}, {done} of {len(tasks)} runs done (their rows "
                f"are kept: run the sweep again to resume){hint}") from None
    finally:
        client.close()


class _Stopped(Exception):
    """A campaign on Dask cannot go on: ``args`` are why and, optionally, what to do."""


def _arrivals(client: Client, arrivals: as_completed, timeout: float,
              address: str) -> Iterator[Future]:
    """The futures of ``arrivals`` (a dask ``as_completed``) as they finish; raises
    ``_Stopped`` once the cluster at ``address`` has had no worker for ``timeout``
    seconds."""
    alone_since = None
    while not arrivals.is_empty():
        batch = arrivals.next_batch(block=False)
        if batch:
            alone_since = None
            yield from batch
            continue
        try:
            workers = client.nthreads()
        except OSError:   # distributed's CommClosedError: the scheduler went away
            raise _Stopped("lost the connection to the scheduler") from None
        if workers:
            alone_since = None
        elif alone_since is None:
            alone_since = time.monotonic()
        elif time.monotonic() - alone_since >= timeout:
            raise _Stopped(f"no worker for {timeout:g} s", f"; start one with: dask worker "
                           f"{address} (or give --worker-timeout S)")
        time.sleep(POLL_S)
