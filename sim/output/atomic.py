"""Atomic writing of output files.

Every file is written to a temporary file in its target's directory, flushed to disk
and moved into place with ``os.replace``, so that an interrupted or failed write never
leaves a half-written target: readers see the old file or the new one. The temporary
file is removed on any failure, a signal's exception included. An ``OSError`` raised
while writing names the target (a full disk's ``[Errno 28]`` alone names no file).

This module imports nothing of the project, so that any writer (results, plots, sweep,
compare, animate) can use it without an import cycle.
"""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def named(exc: OSError, path: str | os.PathLike) -> OSError:
    """``exc`` as an error of the same kind naming ``path``, when it names no file.

    Parameters
    ----------
    exc : OSError
        The error; returned unchanged when it has no errno (nothing to rebuild it from).
    path : str or path
        The file the error is about.

    Returns
    -------
    OSError
        ``OSError(exc.errno, exc.strerror, path)``, which is of the subclass the errno
        maps to (e.g. ``FileNotFoundError``).
    """
    if exc.errno is None:
        return exc
    return OSError(exc.errno, exc.strerror, os.fspath(path))


@contextlib.contextmanager
def _replacing(path: str | os.PathLike) -> Iterator[tuple[IO[bytes], Path]]:
    """A temporary file beside ``path``, open and by name, whose content replaces
    ``path`` only on success."""
    path = Path(path)
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            # mkstemp makes the file private; outputs are meant to be shared.
            os.fchmod(f.fileno(), 0o644)
            yield f, Path(tmp)
            f.flush()
            # the file's data, whichever descriptor wrote it (a library by name, too)
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        renamed = named(exc, path) if isinstance(exc, OSError) else exc
        if renamed is exc:
            raise
        # the temporary file's name (or none) would not tell the user which output
        raise renamed from exc


@contextlib.contextmanager
def _atomic(path: str | os.PathLike) -> Iterator[IO[bytes]]:
    """Binary file object whose content replaces ``path`` only on success."""
    with _replacing(path) as (f, _):
        yield f


def atomic_write_bytes(path: str | os.PathLike, data: bytes | memoryview) -> None:
    """Write bytes (or a view of them) to ``path`` atomically."""
    with _atomic(path) as f:
        f.write(data)


def atomic_write_path(path: str | os.PathLike, write: Callable[[Path], None]) -> None:
    """Write ``path`` atomically by ``write(tmp)``, for a writer that opens its file by
    name (netCDF-C): ``tmp`` is the temporary file, which it may truncate and rewrite."""
    with _replacing(path) as (_, tmp):
        write(tmp)


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as strict JSON (NaN is an error) to ``path`` atomically."""
    atomic_write_bytes(path, (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode())


def atomic_savefig(fig: Figure, path: str | os.PathLike, dpi: int = 120,
                   **savefig: Any) -> None:
    """Save a matplotlib figure atomically, in the format named by the suffix;
    ``savefig``: more options of ``Figure.savefig``."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    with _atomic(path) as f:
        fig.savefig(f, format=fmt, dpi=dpi, **savefig)
