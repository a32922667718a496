"""A folder of results written whole or not at all (a run directory, ``auvswarm compare``'s).

``staged(out, last)`` hands out a hidden staging folder inside ``out``; everything is
written there (each file atomically, sim/output/atomic.py) and, once the block ends without an
exception, moved into ``out`` with the files named in ``last`` moved last (the ones whose
presence says "complete", e.g. ``summary.json`` and ``comparison.json``). A block that
fails or is interrupted removes the staging folder, and ``out`` too if this call created
it and nothing else is there: never a ``comparison.json`` beside missing runs.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from auvswarm.sim.output.atomic import named


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back (in this thread) for the renames of a publish; a
    held signal is delivered right after."""
    sigs = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def publish(stage: Path, out: Path, last: Sequence[str] = (),
            check: Callable[[], None] | None = None) -> None:
    """Move every file under ``stage`` to the same place under ``out``; the files named in
    ``last`` go after all others, in that order. ``check``, called with the signals held
    just before the first move, may raise to withdraw the whole folder."""
    files = [p for p in stage.rglob("*") if p.is_file()]
    rank = {name: k + 1 for k, name in enumerate(last)}
    files.sort(key=lambda p: (rank.get(p.name, 0), len(p.parts), str(p)))
    with signals_held():
        if check is not None:   # held: no signal can slip in between check and moves
            check()
        for src in files:
            dst = out / src.relative_to(stage)
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
        shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def staged(out_dir: str | os.PathLike, last: Sequence[str] = (),
           check: Callable[[], None] | None = None,
           created: bool | None = None) -> Iterator[Path]:
    """A staging folder in ``out_dir`` (created if missing) that is published into it when
    the block succeeds (see ``publish``) and removed when it fails.

    Parameters
    ----------
    out_dir : str or path
        The folder the results belong in.
    last : sequence of str
        File names moved last, in this order (the markers of a complete folder).
    check : callable, optional
        Called just before publishing (``publish``); may raise to withdraw the folder.
    created : bool, optional
        Whether the caller created ``out_dir`` for these results (then it is removed
        again, if empty, on failure); default: whether it is missing now.

    Raises
    ------
    OSError
        A write error in the block, naming the file in ``out_dir`` it was for rather
        than its staging copy.
    """
    out = Path(out_dir)
    created = not out.exists() if created is None else created
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", suffix=".tmp", dir=out))
    try:
        yield stage
        publish(stage, out, last, check)
    except BaseException as exc:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()   # only when empty: never what someone else put there
        if isinstance(exc, OSError) and exc.filename and stage in Path(exc.filename).parents:
            raise named(exc, out / Path(exc.filename).relative_to(stage)) from exc
        raise
