"""A run's figures drawn in a second process while the first writes the rest of the run.

``auvswarm run`` spends most of its time on matplotlib, importing it and drawing the
figures, while simulating and writing ``timeseries.nc``
and ``summary.json`` keep one core busy. ``FigureWorker`` forks a process as soon as the
scenario is loaded; it imports matplotlib while the first process simulates, then draws
the figures (``plots.make_figures``, the very code an in-process run uses, so the PNGs
are the same bytes) into the run's staging folder while the first process writes the
data. The run is published only once both are done (sim/output/results.py, sim/output/staged.py).

Once the run arrives the worker forks a second drawer (matplotlib imported, the log
shared copy-on-write), and the two take the figures from one queue, largest first
(``DRAW_ORDER``), so the drawing takes about half its time on two cores. The drawer
is the worker's to end: a signal that ends the worker kills and reaps it first, and its
error or the signal that ended it reaches the first process as the worker's own.

The worker is single-use and owned by a ``with`` block: leaving it, for whatever reason
(an error, a signal), ends the process before the staging folder is removed, so nothing
writes into a run that is being withdrawn. The forked process inherits the loaded
scenario (nothing is pickled but the log sent to it), and restores the default actions
of SIGINT and SIGTERM: a Ctrl-C, which reaches the whole process group, or the first
process's ``terminate`` ends it at once.
"""
from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from auvswarm.sim.loop.recorder import SimResult
    from auvswarm.sim.scenario import Scenario

#: Largest log (bytes of its arrays) sent to the worker: a larger one is drawn in the
#: first process, whose copy-on-write memory then holds the log once, not twice.
MAX_LOG_BYTES = 256 * 2**20
#: Seconds ``close`` waits for the worker to end after it was told to, before ending it.
JOIN_TIMEOUT_S = 5.0
#: Idle CPUs (CPUs less the load average) a run needs to fork a worker: on a machine
#: whose cores are busy the worker costs CPU (its own heap, copied pages, the log sent)
#: and gains no time (docs, "The run path").
MIN_IDLE = 1.5
#: The signals whose default action the worker restores.
SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: The figures, largest first: ms to build and save each for the paper run (idle
#: machine, 2026-12-16): fig6 270-345, fig4d 100-165, fig5 120, fig4a 100, comms 97. Taken
#: from the queue in this order, the last ones taken are short; others go after them.
DRAW_ORDER = ("fig6_estimation", "fig4d_tracking_error", "fig5_pitch", "fig4a_trajectories",
              "comms")


def cores() -> int:
    """The CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def log_bytes(result: SimResult) -> int:
    """Bytes of the arrays of a run's log."""
    return sum(int(getattr(v, "nbytes", 0)) for v in result.log.values())


def _send(conn: Connection, job: Any) -> None:
    """Send ``job`` to the worker; a worker that ended meanwhile is ``finish``'s to report."""
    with contextlib.suppress(OSError):   # BrokenPipeError, ConnectionResetError
        conn.send(job)


def _reply(conn: Connection, exc: BaseException | None) -> None:
    """Send the outcome: None, the exception, or (unpicklable) its text."""
    try:
        conn.send(exc)
    except Exception:  # noqa: BLE001 - an exception that does not pickle
        conn.send(RuntimeError(f"figures: {type(exc).__name__}: {exc}"))


def _default_signals() -> None:
    """This forked process's SIGINT and SIGTERM back to their default actions (ending
    it), then delivered: the fork inherited them blocked."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


def _end_by(signum: int) -> None:
    """End this process by ``signum``'s default action."""
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _serve(conn: Connection, scenario: Scenario) -> None:
    """The worker: import matplotlib, wait for ``(result, folder)``, draw with a second
    drawer (``_draw_shared``), reply."""
    # held back by FigureWorker until now: a signal in between would have run the first
    # process's handler here
    _default_signals()
    # matplotlib: the import this process exists to hide; one that fails fails again
    # below, where its error is sent back
    with contextlib.suppress(Exception):
        from auvswarm.sim.output.figures import plots  # noqa: F401
    try:
        job = conn.recv()
    except EOFError:   # the first process closed the pipe: no figures wanted
        return
    result, folder = job
    try:
        exc = _draw_shared(result, scenario, folder, conn)
    except Exception as err:  # noqa: BLE001 - the first process reports it
        exc = err
    _reply(conn, exc)


def draw_order(names: Iterable[str]) -> list[str]:
    """``names`` (figures of ``plots.RUN_FIGURES``) in ``DRAW_ORDER``, the others after."""
    names = list(names)
    return sorted(names, key=lambda n: DRAW_ORDER.index(n) if n in DRAW_ORDER
                  else len(DRAW_ORDER) + names.index(n))


def queue(n: int) -> int:
    """A queue of the numbers 0..n-1 (n <= 256): the read end of a pipe that holds them,
    a byte each, its write end closed. Processes forked with it take each number once:
    a pipe hands each byte to one read."""
    read, write = os.pipe()
    try:
        os.write(write, bytes(range(n)))   # far under the pipe's buffer: never blocks
    finally:
        os.close(write)
    return read


def taken(fd: int, names: Sequence[str]) -> Iterator[str]:
    """The names whose numbers this process takes from the queue ``fd``, one per step."""
    while byte := os.read(fd, 1):
        yield names[byte[0]]


def _draw_shared(result: SimResult, scenario: Scenario, folder: Path,
                 conn: Connection) -> BaseException | None:
    """Draw the run's figures here and in a forked drawer, from one queue; the first
    error (this process's, else the drawer's), or None. ``conn``: this worker's pipe to
    the first process, which the drawer closes (its end is the worker's alone)."""
    from auvswarm.sim.output.figures import plots

    names = draw_order(plots.RUN_FIGURES)
    fd = queue(len(names))
    try:
        with _Drawer(conn, (fd, names, result, scenario, folder)) as drawer:
            try:
                plots.make_figures(result, scenario, folder, names=taken(fd, names))
            except Exception:
                drawer.kill()   # its figures belong to a run that is being withdrawn
                raise
            return drawer.outcome()
    finally:
        os.close(fd)


def _drawer_main(conn: Connection, fd: int, names: Sequence[str], result: SimResult,
                 scenario: Scenario, folder: Path) -> NoReturn:
    """The second drawer's whole life: the signals' default actions, the figures it takes
    from the queue ``fd`` while the worker that forked it lives, its reply; then it exits
    without the worker's clean-up (``os._exit``)."""
    status = 1
    try:
        _default_signals()
        parent = os.getppid()
        # a worker ended by SIGKILL (close's last resort) leaves nobody to reap this one
        mine = (n for n in taken(fd, names) if os.getppid() == parent)
        try:
            from auvswarm.sim.output.figures import plots

            plots.make_figures(result, scenario, folder, names=mine)
        except Exception as exc:  # noqa: BLE001 - the worker reports it
            _reply(conn, exc)
        else:
            _reply(conn, None)
        status = 0
    finally:
        os._exit(status)


class _Drawer:
    """The second drawer, forked by the worker (``_drawer_main``) on entry; on exit it is
    ended and reaped whatever happened. While it lives, SIGINT and SIGTERM in the worker
    end it first, then the worker by the signal's default action, so that the first
    process's ``close`` (SIGTERM, then join) returns with both ended."""

    def __init__(self, parent: Connection, job: tuple[Any, ...]) -> None:
        import multiprocessing

        self._rx, tx = multiprocessing.Pipe(duplex=False)
        self.pid: int | None = None
        self.status = 0
        self._handlers: dict[int, Any] = {}
        old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
        try:
            try:
                pid = os.fork()
            except OSError:   # no second process: the worker draws every figure
                pid = -1
            if pid == 0:
                self._rx.close()
                parent.close()
                _drawer_main(tx, *job)
            if pid > 0:
                self.pid = pid
                self._handlers = {s: signal.signal(s, self._end) for s in SIGNALS}
        finally:   # a signal held meanwhile reaches the handler now
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        tx.close()

    def _end(self, signum: int, frame: object) -> None:
        """The worker's SIGINT and SIGTERM handler: the drawer first, then the worker."""
        self.kill()
        _end_by(signum)

    def kill(self) -> None:
        """End the drawer now (SIGKILL) and reap it."""
        if self.pid is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            self._reap()

    def _reap(self) -> None:
        """Wait for the ended drawer; keep its wait status."""
        with contextlib.suppress(ChildProcessError):   # reaped by the handler meanwhile
            self.status = os.waitpid(self.pid, 0)[1]
        self.pid = None

    def outcome(self) -> BaseException | None:
        """Wait for the drawer's reply and end: its error, or None. A drawer ended by
        SIGINT or SIGTERM ends the worker by the same signal (``FigureWorker.finish``
        then acts on it), one that ended without replying is a ``RuntimeError``."""
        if self.pid is None:
            return None
        try:
            exc, replied = self._rx.recv(), True
        except EOFError:
            exc, replied = None, False
        self._reap()
        if os.WIFSIGNALED(self.status) and os.WTERMSIG(self.status) in SIGNALS:
            _end_by(os.WTERMSIG(self.status))
        if not replied:
            code = os.waitstatus_to_exitcode(self.status)
            return RuntimeError(f"figures: the second drawing process ended (exit status "
                                f"{code})")
        return exc

    def __enter__(self) -> _Drawer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.kill()
        for s, old in self._handlers.items():
            signal.signal(s, old)
        self._rx.close()


class FigureWorker:
    """A forked process that draws one run's figures (``plots.make_figures``).

    Parameters
    ----------
    scenario : Scenario
        The scenario the run is made of; the worker draws for this one only.

    Examples
    --------
    >>> with FigureWorker(scenario) as worker:          # doctest: +SKIP
    ...     run = simulate(scenario)
    ...     run.save(out, worker=worker)
    """

    def __init__(self, scenario: Scenario) -> None:
        import multiprocessing

        # fork: the worker inherits the imported modules and the scenario as they are
        ctx = multiprocessing.get_context("fork")
        self.scenario = scenario
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, scenario), daemon=True,
                                 name="auvswarm-figures")
        # the worker starts with the signals blocked (the mask is inherited), until it
        # has restored their default actions; here they are delivered right after
        old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
        try:
            self._proc.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        child.close()
        self._sent = False
        self._sender: threading.Thread | None = None

    def start(self, result: SimResult, scenario: Scenario, folder: str | os.PathLike) -> bool:
        """Send the run to the worker, to draw into ``folder``; False (nothing sent) if it
        is not this worker's scenario, the log is over ``MAX_LOG_BYTES``, or a run was
        sent already: the caller then draws the figures itself."""
        if (self._sent or scenario is not self.scenario or not self._proc.is_alive()
                or log_bytes(result) > MAX_LOG_BYTES):
            return False
        # the method (CasADi functions) does not pickle, and no figure uses it
        sent = result if getattr(result, "method", None) is None else replace(result, method=None)
        # from a thread: the pipe takes 64 kB until the worker reads, and it reads only
        # once its imports are done, while this process has the data to write meanwhile
        self._sender = threading.Thread(target=_send, args=(self._conn, (sent, Path(folder))),
                                        name="auvswarm-figures-send", daemon=True)
        self._sender.start()
        self._sent = True
        return True

    def finish(self) -> None:
        """Wait until the figures sent by ``start`` are written; raise the worker's error.

        Raises
        ------
        Exception
            What ``plots.make_figures`` raised in the worker or its drawer (an ``OSError``
            of a full disk, ...), or ``RuntimeError`` if either ended without replying; a
            worker or drawer ended by SIGINT or SIGTERM sends that signal to this process
            first.
        """
        try:
            exc = self._conn.recv()   # the worker replies once it has had all of the run
        except EOFError:
            self._proc.join(JOIN_TIMEOUT_S)
            code = self._proc.exitcode
            if code is not None and -code in SIGNALS:
                # a signal meant for the run (it ended the drawing): this process acts
                # on it as it would have, drawing itself (the CLI's handler raises)
                os.kill(os.getpid(), -code)
            raise RuntimeError(f"figures: the drawing process ended (exit status {code})"
                               ) from None
        if exc is not None:
            raise exc

    def close(self) -> None:
        """End the worker (SIGTERM) and wait for it: it may still be importing, or drawing
        a run that is being withdrawn; after ``finish`` it has nothing left to do."""
        self._proc.terminate()
        self._proc.join(JOIN_TIMEOUT_S)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        if self._sender is not None:   # the worker's end is closed: the send ends too
            self._sender.join()
        self._conn.close()

    def __enter__(self) -> FigureWorker:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def wanted(figures: bool, cpus: int, load: float) -> bool:
    """Whether a run forks a worker: it writes figures, and ``cpus`` less the ``load``
    leave ``MIN_IDLE`` CPUs (one for the run, most of one more for the worker).

    Parameters
    ----------
    figures : bool
        The run writes its figures.
    cpus : int
        The CPUs the run may use (``cores``).
    load : float
        The 1-minute load average (``os.getloadavg``).
    """
    return figures and cpus - load >= MIN_IDLE


def worker_for(scenario: Scenario, figures: bool) -> Any:
    """A ``FigureWorker`` where ``wanted`` (and the platform forks); else a context that
    yields None: the figures are then drawn in-process."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    if wanted(figures, cores(), load) and hasattr(signal, "pthread_sigmask"):
        import multiprocessing   # not imported by a run without a worker

        if "fork" in multiprocessing.get_all_start_methods():
            return FigureWorker(scenario)
    return contextlib.nullcontext(None)
