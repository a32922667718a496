"""The local process pool of a campaign, run in an interpreter of its own.

``pool.LocalPool`` starts ``main`` as ``python -c "from auvswarm.sim.studies.sweep.local
import main; main()"`` in a process group of its own: a main module without a file, so
the pool's processes import no main module at all, never the caller's script. A plain
script without an ``if __name__ == "__main__":`` guard may call ``aw.sweep``, and is run
once. The caller's interpreter only reads rows, so no process of the caller is forked
while it has threads.

The protocol, over pipes, each item pickled: the pool reads ``sys.path`` and the modules
its workers preload, and starts its fork server, which imports them once for all the
workers; then it reads ``(fn, tasks, workers)``, ``fn`` pickled once more on its own, and
writes one pickled row per finished run to the stdout it was given; its own file
descriptor 1 is pointed at stderr, so that a run's print cannot land between two rows.
This process passes ``fn`` on to the workers unread (``call``), so it never imports what
a run needs; the workers are forked with it imported. A run's warnings print as one line
each (``one_line_warnings``).
"""
from __future__ import annotations

import concurrent.futures as cf
import functools
import multiprocessing as mp
import multiprocessing.forkserver
import os
import pickle
import sys
import warnings
from collections.abc import Callable, Iterator

from auvswarm.sim.errors import bounded
from auvswarm.sim.limits import MAX_MESSAGE


def died(task: dict, error: str) -> dict:
    """The row of a run whose worker could not return one."""
    return {"run": task["run"], "status": "failed", "settings": task["settings"],
            "metrics": {}, "error": error}


def one_line_warnings() -> None:
    """Print this process's warnings as the command line prints its own: one line each,
    ``auvswarm: warning: <message>``, without the source line."""
    def show(message: Warning | str, *_where: object, **_how: object) -> None:
        print(bounded(f"auvswarm: warning: {message}", MAX_MESSAGE), file=sys.stderr)

    warnings.showwarning = show


def call(fn: bytes, task: dict) -> dict:
    """``fn`` (pickled) on ``task``, in a worker."""
    return pickle.loads(fn)(task)


def pool_rows(tasks: list[dict], workers: int, fn: Callable[[dict], dict]) -> Iterator[dict]:
    """A process pool of ``workers`` processes running ``fn`` on each task; one row per
    task, in completion order.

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
        # forkserver: a fork of the (threaded) pool process could inherit a held lock.
        pool = cf.ProcessPoolExecutor(max_workers=1 if isolated else workers,
                                      mp_context=mp.get_context("forkserver"),
                                      initializer=one_line_warnings)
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
                    row = died(task, "worker process died during the run")
                yield row
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def main() -> None:
    """Serve one campaign's runs over stdin and stdout (the module's protocol)."""
    rows = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    source = sys.stdin.buffer
    # The caller's path first: the fork server and ``fn`` import modules by name.
    sys.path[:] = pickle.load(source)
    mp.get_context("forkserver").set_forkserver_preload(list(pickle.load(source)))
    # Now, before the tasks are read: the fork server imports the preloaded modules while
    # the caller is still preparing its campaign.
    multiprocessing.forkserver.ensure_running()
    try:
        fn, tasks, workers = pickle.load(source)
    except EOFError:   # the caller ended before it handed out any run: nothing to do
        return
    for row in pool_rows(tasks, workers, functools.partial(call, fn)):
        pickle.dump(row, rows)
        rows.flush()
