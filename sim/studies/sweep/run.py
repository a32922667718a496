"""Monte Carlo campaigns: ``auvswarm sweep``.

A campaign runs R seeded variations of one scenario. Run r uses the disturbance seed
``base + r`` (the scenario's seed plus the run index) and draws each ``--vary`` setting
from its own generator seeded by (campaign seed, r, the key), so a run's settings do not
depend on R, on the order of the ``--vary`` options or on which worker runs it. With
``--grid`` every combination of the listed values is a cell and ``--runs R`` is the
runs per cell: run r is repetition r % R of cell r // R, seed ``base + r % R`` (the same
R seeds in every cell).

Layout of the campaign directory::

    campaign.json       what was asked (scenario, runs, varied keys, ...)
    rows/run-00042.json one per finished run: settings, status, flattened metrics, checksum
    runs.parquet        the table (one row per run), assembled from rows/ (pandas)
    runs.csv            the same table as CSV
    summary.json        distribution of every aggregate metric over the successful runs
    hist-<metric>.png   histograms of the key metrics
    success-<x>-<y>.png the success rate over the first two varied settings

Every file is written atomically (sim/output/results.py). This module holds ``make_campaign`` and
``run_campaign`` (the command: sim/cli/sweep.py); the parts are

- sim/studies/sweep/vary.py: ``--vary`` parsed, typed and checked (``Vary``, ``SweepError``);
- sim/studies/sweep/campaign.py: ``Campaign`` and the row files (resume, verified);
- sim/studies/sweep/worker.py: one run on a worker (``run_one``, ``flatten``);
- sim/studies/sweep/pool.py: the local process pool and the Dask cluster;
- sim/studies/sweep/local.py: the local pool's own interpreter (safe from a plain script);
- sim/studies/sweep/report.py: the table, the summary's distributions and the figures.
"""
from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Generator, Iterable
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from auvswarm.sim.output.atomic import atomic_write_json
from auvswarm.sim.errors import RunError, SweepError
from auvswarm.sim.loop.runner import check_backend, check_memory, resolve_method
from auvswarm.sim.scenario import Scenario, load_scenario
from auvswarm.sim.studies.sweep.campaign import (Campaign, check_columns, check_metrics,
    pending_runs, stale_warning, write_row)
from auvswarm.sim.studies.sweep.pool import LocalPool, check_scheduler, check_timeout, run_dask
from auvswarm.sim.studies.sweep.report import (import_writers, summarize_campaign, table_rows,
    write_figures, write_table)
from auvswarm.sim.studies.sweep.vary import (Vary, check_cells, check_draws, grid_cells,
    parse_vary, read_varies)

__all__ = ["Campaign", "CampaignResult", "Vary", "default_out", "make_campaign", "parse_vary",
           "run_campaign"]


@dataclass
class CampaignResult:
    """What ``run_campaign`` did: runs computed now, skipped, failed; the table rows."""

    out: Path
    computed: list[int]
    skipped: list[int]
    failed: list[int]
    rows: list[dict]
    summary: dict
    wall_time_s: float


def default_out(campaign: Campaign) -> Path:
    """The campaign directory when none is given: ``runs/sweep-<scenario>-<method>``."""
    return Path(f"runs/sweep-{campaign.scenario.name}-{campaign.method}")


def run_campaign(campaign: Campaign, out: str | Path | None = None, workers: int = 2,
                 scheduler: str | None = None, progress: bool = True,
                 worker_timeout: float = 60.0, pool: LocalPool | None = None) -> CampaignResult:
    """Run the pending runs of ``campaign`` into ``out`` and assemble its table and summary.

    Parameters
    ----------
    campaign : Campaign
        What to run.
    out : str or path, optional
        Campaign directory (default ``default_out``); its intact rows of the same settings
        are kept.
    workers : int
        Local process pool size (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.5:8786``.
    progress : bool
        Show a progress bar over finished runs.
    worker_timeout : float
        With ``scheduler``: the seconds the cluster may have no worker before the
        campaign stops (``EnvironmentRefusal``; the rows written stand).
    pool : LocalPool, optional
        A local pool already started, which the caller closes (default: one started here).

    Returns
    -------
    CampaignResult

    Raises
    ------
    SweepError
        A ``scheduler`` that is no address (``pool.check_scheduler``) or a
        ``worker_timeout`` that is no positive number, before the directory is made; a
        metric the table cannot hold (``campaign.check_metrics``, ``check_columns``;
        the rows written stand).
    EnvironmentRefusal
        With ``scheduler``: no dask.distributed, no scheduler there, no worker
        (``pool.run_dask``).

    Warns
    -----
    UserWarning
        One line naming the stored rows that do not match, which are computed again.
    """
    if scheduler is not None:
        check_scheduler(scheduler)
    check_timeout(worker_timeout)
    t0 = time.perf_counter()
    out = default_out(campaign) if out is None else Path(out)
    todo, skipped = _pending(campaign, out)
    tasks = [campaign.task(r) for r in todo]
    with contextlib.ExitStack() as stack:
        rows = _executor(tasks, workers, scheduler, worker_timeout, pool, stack)
        import_writers()   # while the pool starts its workers, not after the last row
        computed, failed = _write_rows(campaign, out, rows, len(skipped), progress)
        table, summary = _assemble(campaign, out, t0, len(computed) + len(failed))
    return CampaignResult(out, sorted(computed), skipped, sorted(failed), table, summary,
                          summary["wall_time_s"])


def _pending(campaign: Campaign, out: Path) -> tuple[list[int], list[int]]:
    """Make the campaign directory ``out`` and its ``campaign.json``; the runs to compute
    and the runs skipped (``pending_runs``), with a warning naming the stale rows."""
    (out / "rows").mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "campaign.json", campaign.describe())
    todo, stale = pending_runs(campaign, out)
    if stale:
        warnings.warn(stale_warning(stale), stacklevel=3)
    return todo, sorted(set(range(campaign.runs)) - set(todo))


def _executor(tasks: list[dict], workers: int, scheduler: str | None, worker_timeout: float,
              pool: LocalPool | None, stack: contextlib.ExitStack) -> Iterable[dict]:
    """The rows of ``tasks``, as they come: from ``pool``, from a local pool started here
    (closed with ``stack``), or from the Dask cluster at ``scheduler``."""
    if not tasks:
        return ()
    if scheduler is not None:
        return run_dask(tasks, scheduler, worker_timeout=worker_timeout)
    return (pool or stack.enter_context(LocalPool())).rows(tasks, workers)


def _assemble(campaign: Campaign, out: Path, t0: float,
              computed_now: int) -> tuple[list[dict], dict]:
    """Write the campaign's table, summary and figures from its rows; the table's rows
    and the summary."""
    table = table_rows(campaign, out)
    check_columns(table)
    write_table(table, out)
    summary = summarize_campaign(campaign, table)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["computed_now"] = computed_now
    atomic_write_json(out / "summary.json", summary)
    write_figures(table, summary, out)
    return table, summary


def _write_rows(campaign: Campaign, out: Path, rows: Iterable[dict], skipped: int,
                progress: bool) -> tuple[list[int], list[int]]:
    """Check and write each row as it arrives, with a progress bar over the campaign's
    runs; the runs computed ok, and those that failed."""
    computed, failed = [], []
    try:
        with tqdm(total=campaign.runs, initial=skipped, disable=not progress, unit="run",
                  desc=f"sweep {campaign.scenario.name}") as bar:
            for row in rows:
                check_metrics(row)
                write_row(out, row)
                (computed if row["status"] == "ok" else failed).append(row["run"])
                bar.update(1)
    finally:
        # Now, not when a traceback lets go of it: the pool's processes end with it.
        if isinstance(rows, Generator):
            rows.close()
    return computed, failed


def make_campaign(scenario: str | Scenario, runs: int, vary: Iterable[str] = (), method: str = "M1",
                  backend: str = "c", t_final: float | None = None,
                  seed: int | None = None, max_memory: float | None = None,
                  grid: bool = False) -> Campaign:
    """A validated campaign from command-line values (with ``grid``, ``runs`` per cell).

    Raises
    ------
    RunError
        An unknown method or backend (the runner's own refusal, as ``simulate`` gives
        it), a run needing more than ``max_memory`` GiB.
    SweepError
        A bad ``--vary`` (any value a run would draw, any cell of a grid), a negative
        seed.
    ScenarioError
        A bad scenario.
    """
    if not isinstance(method, str):
        # the campaign's rows and its workers name the method: a description has no name
        # a worker on another machine could resolve
        raise RunError(f"method: a registered name, got {type(method).__name__}")
    resolve_method(method)
    check_backend(backend)
    if seed is not None and seed < 0:
        raise SweepError(f"--seed: must be an integer >= 0, got {seed}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    horizon = sc.with_overrides(t_final=t_final)   # validates the horizon before any run
    check_memory(horizon, max_memory=max_memory)
    varies = read_varies(sc, vary, grid)
    if not grid:
        campaign = Campaign(sc, runs, varies, method, backend, t_final, seed, max_memory)
        check_draws(sc, campaign.varies, campaign.seed, runs)
        return campaign
    if not varies:
        raise SweepError("--grid: needs at least one --vary KEY=a,b,c")
    cells = grid_cells(varies)
    check_cells(sc, cells)
    return Campaign(sc, runs * len(cells), varies, method, backend, t_final, seed, max_memory,
                    grid=True, per_cell=runs)
