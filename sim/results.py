"""Run directories and the written run.

A run is written whole or not at all: its files are written (each atomically, see
sim/atomic.py) into a hidden staging folder inside the run directory (sim/staged.py)
and moved into place once all of them exist, ``summary.json`` last. A run that fails or is interrupted
while writing removes its staging folder and leaves the run directory as it was before
(removing it when this run created it): never a ``summary.json`` beside missing figures,
never a stale one beside new data.
"""
from __future__ import annotations

import os
import re
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING

from auvswarm.sim import metrics
from auvswarm.sim.atomic import atomic_write_json, atomic_write_npz
from auvswarm.sim.staged import staged

if TYPE_CHECKING:
    from auvswarm.sim.recorder import SimResult
    from auvswarm.sim.scenario import Scenario

#: Longest slug of a scenario or method name in a default run directory's name (the
#: whole name must stay under the file system's 255 bytes).
MAX_SLUG = 80

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def slug(text: str) -> str:
    """``text`` as a safe path component: ASCII letters, digits and ``-_.`` only.

    Runs of other characters (``/``, ``\\``, NUL, control characters, spaces, non-ASCII)
    become one ``_``; leading dots are dropped (no ``..``, no hidden folder); the result
    is at most ``MAX_SLUG`` characters and never empty.
    """
    safe = _UNSAFE.sub("_", str(text)).lstrip(".")[:MAX_SLUG]
    return safe or "run"


def run_dir(base: str | os.PathLike | None, scenario: Scenario | str, method: str) -> Path:
    """Create and return the directory for one run.

    Parameters
    ----------
    base : str or path or None
        Directory to use as given; None for ``runs/<scenario>-<method>-<timestamp>``,
        with the names reduced to safe slugs (see ``slug``) so that a hostile scenario
        name never leaves ``runs/``.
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
    name = slug(scenario if isinstance(scenario, str) else scenario.name)
    stem = Path("runs") / f"{name}-{slug(method)}-{datetime.now():%Y%m%d-%H%M%S}"
    path, n = stem, 1
    # Two runs started in the same second must not share a directory.
    while True:
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            n += 1
            path = stem.with_name(f"{stem.name}-{n}")


def _write_files(result: SimResult, scenario: Scenario, folder: Path, figures: bool) -> dict:
    # uncompressed: zlib took 0.75 s of the paper's run for a 2.4x smaller file
    atomic_write_npz(folder / "timeseries.npz", result.log, compressed=False)
    summary = metrics.summarize(result, scenario)
    atomic_write_json(folder / "summary.json", summary)
    if figures:
        # imported here: matplotlib takes 0.35 s to import, wasted on a run without figures
        from auvswarm.sim import plots

        plots.make_figures(result, scenario, folder)
    return summary


def _staged(result: SimResult, scenario: Scenario, out: Path, created: bool,
            check: Callable[[], None] | None = None, figures: bool = True) -> dict:
    """Write the run into a staging folder in ``out``, then publish it, ``summary.json``
    last (sim/staged.py)."""
    with staged(out, ("summary.json",), check, created) as stage:
        return _write_files(result, scenario, stage, figures)


def write_run(result: SimResult, scenario: Scenario, out_dir: str | os.PathLike,
              figures: bool = True) -> dict:
    """Write ``timeseries.npz`` (uncompressed), ``summary.json`` and the figures of one
    run, whole or not at all.

    Parameters
    ----------
    result : SimResult
        Simulation output; a diverged run is written up to its last finite sample.
    scenario : Scenario
        The scenario that was run.
    out_dir : str or path
        Run directory (created if missing, and removed again if the writing fails).
    figures : bool
        Whether to write the figures (``plots.make_figures``) too.

    Returns
    -------
    dict
        The summary, as written to ``summary.json``.
    """
    out = Path(out_dir)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    return _staged(result, scenario, out, created, figures=figures)


def save_run(result: SimResult, scenario: Scenario, base: str | os.PathLike | None,
             method: str, check: Callable[[], None] | None = None,
             figures: bool = True) -> tuple[Path, dict]:
    """``run_dir`` then ``write_run``: the directory and the summary of one run.

    The directory is removed again if writing fails and this call created it (always
    the case for the default ``runs/...`` directory). ``check``, called just before the
    files are published, may raise to withdraw the run (the CLI's: a signal was
    received, and a library swallowed the exception its handler raised). ``figures``:
    as in ``write_run``.
    """
    created = base is None or not Path(base).exists()
    out = run_dir(base, scenario, method)
    return out, _staged(result, scenario, out, created, check, figures)
