"""A folder of results written whole or not at all (``auvswarm compare``'s).

``staged(out, last)`` hands out a hidden staging folder inside ``out``; everything is
written there (each file atomically, sim/atomic.py) and, once the block ends without an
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
from collections.abc import Iterator, Sequence
from pathlib import Path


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


def publish(stage: Path, out: Path, last: Sequence[str] = ()) -> None:
    """Move every file under ``stage`` to the same place under ``out``; the files named in
    ``last`` go after all others, in that order."""
    files = [p for p in stage.rglob("*") if p.is_file()]
    rank = {name: k + 1 for k, name in enumerate(last)}
    files.sort(key=lambda p: (rank.get(p.name, 0), len(p.parts), str(p)))
    with signals_held():
        for src in files:
            dst = out / src.relative_to(stage)
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
        shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def staged(out_dir: str | os.PathLike, last: Sequence[str] = ()) -> Iterator[Path]:
    """A staging folder in ``out_dir`` (created if missing) that is published into it when
    the block succeeds (see ``publish``) and removed when it fails.

    Parameters
    ----------
    out_dir : str or path
        The folder the results belong in.
    last : sequence of str
        File names moved last, in this order (the markers of a complete folder).
    """
    out = Path(out_dir)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", suffix=".tmp", dir=out))
    try:
        yield stage
        publish(stage, out, last)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()   # only when empty: never what someone else put there
        raise
