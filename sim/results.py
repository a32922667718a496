"""Run directories and atomic writing of run outputs.

Every file is written to a temporary file in its target's directory, flushed to disk
and moved into place with ``os.replace``, so that an interrupted or failed write never
leaves a half-written target: readers see the old file or the new one.
"""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator, Mapping
from datetime import datetime
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from auvswarm.sim import metrics

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from auvswarm.sim.runner import SimResult
    from auvswarm.sim.scenario import Scenario


def run_dir(base: str | os.PathLike | None, scenario: Scenario | str, method: str) -> Path:
    """Create and return the directory for one run.

    Parameters
    ----------
    base : str or path or None
        Directory to use as given; None for ``runs/<scenario>-<method>-<timestamp>``.
    scenario : Scenario or str
        The scenario, or its name.
    method : str
        Method name, e.g. ``"M1"``.

    Returns
    -------
    Path
        The directory, created with its parents.
    """
    if base is not None:
        path = Path(base)
        path.mkdir(parents=True, exist_ok=True)
        return path
    name = getattr(scenario, "name", scenario)
    stem = Path("runs") / f"{name}-{method}-{datetime.now():%Y%m%d-%H%M%S}"
    path, n = stem, 1
    # Two runs started in the same second must not share a directory.
    while True:
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            n += 1
            path = stem.with_name(f"{stem.name}-{n}")


@contextlib.contextmanager
def _atomic(path: str | os.PathLike) -> Iterator[IO[bytes]]:
    """Binary file object whose content replaces ``path`` only on success."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            # mkstemp makes the file private; outputs are meant to be shared.
            os.fchmod(f.fileno(), 0o644)
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write bytes to ``path`` atomically."""
    with _atomic(path) as f:
        f.write(data)


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as strict JSON (NaN is an error) to ``path`` atomically."""
    atomic_write_bytes(path, (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode())


def atomic_write_npz(path: str | os.PathLike, arrays: Mapping[str, np.ndarray]) -> None:
    """Write arrays to a compressed ``.npz`` file atomically."""
    with _atomic(path) as f:
        np.savez_compressed(f, **{k: np.asarray(v) for k, v in arrays.items()})


def atomic_savefig(fig: Figure, path: str | os.PathLike, dpi: int = 120) -> None:
    """Save a matplotlib figure atomically, in the format named by the suffix."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    with _atomic(path) as f:
        fig.savefig(f, format=fmt, dpi=dpi)


def write_run(result: SimResult, scenario: Scenario, out_dir: str | os.PathLike) -> dict:
    """Write ``timeseries.npz``, ``summary.json`` and the figures of one run.

    Parameters
    ----------
    result : SimResult
        Simulation output; a diverged run is written up to its last finite sample.
    scenario : Scenario
        The scenario that was run.
    out_dir : str or path
        Run directory (created if missing).

    Returns
    -------
    dict
        The summary, as written to ``summary.json``.
    """
    # plots imports this module for atomic_savefig.
    from auvswarm.sim import plots

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_npz(out / "timeseries.npz", result.log)
    summary = metrics.summarize(result, scenario)
    atomic_write_json(out / "summary.json", summary)
    plots.make_figures(result, scenario, out)
    return summary
