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
    rows/run-00042.json one per finished run: settings, status, flattened metrics
    runs.parquet        the table (one row per run), assembled from rows/ (pandas)
    runs.csv            the same table as CSV
    summary.json        distribution of every aggregate metric over the successful runs
    hist-<metric>.png   histograms of the key metrics
    success-<x>-<y>.png the success rate over the first two varied settings

Every file is written atomically (sim/output/results.py). This module holds the command and
``run_campaign``; the parts are

- sim/studies/sweep/vary.py: ``--vary`` parsed, typed and checked (``Vary``, ``SweepError``);
- sim/studies/sweep/campaign.py: ``Campaign`` and the row files (resume);
- sim/studies/sweep/worker.py: one run on a worker (``run_one``, ``flatten``);
- sim/studies/sweep/pool.py: the local process pool and the Dask cluster;
- sim/studies/sweep/report.py: the table, the summary's distributions and the figures.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from auvswarm.sim.cli.args import positive_float, positive_int
from auvswarm.sim.output.atomic import atomic_write_json
from auvswarm.model.registry import METHODS
from auvswarm.sim.limits import max_memory
from auvswarm.sim.errors import RunError, ScenarioError, SweepError
from auvswarm.sim.loop.runner import BACKENDS, check_memory
from auvswarm.sim.scenario import Scenario, load_scenario
from auvswarm.sim.studies.sweep.campaign import Campaign, pending_runs, write_row
from auvswarm.sim.studies.sweep.pool import check_scheduler, run_dask, run_local
from auvswarm.sim.studies.sweep.report import (summarize_campaign, table_rows, write_figures,
    write_table)
from auvswarm.sim.studies.sweep.vary import (Vary, check_cells, check_draws, grid_cells,
    parse_vary, read_varies)

__all__ = ["Campaign", "CampaignResult", "Vary", "add_sweep", "make_campaign", "parse_vary",
           "run_campaign"]

PROG = "auvswarm sweep"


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


def run_campaign(campaign: Campaign, out: str | Path, workers: int = 2, scheduler: str | None = None,
                 progress: bool = True) -> CampaignResult:
    """Run the pending runs of ``campaign`` into ``out`` and assemble its table and summary.

    Parameters
    ----------
    campaign : Campaign
        What to run.
    out : str or path
        Campaign directory; rows already there with the same settings are kept.
    workers : int
        Local process pool size (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.5:8786``.
    progress : bool
        Show a progress bar over finished runs.

    Returns
    -------
    CampaignResult
    """
    t0 = time.perf_counter()
    out = Path(out)
    (out / "rows").mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "campaign.json", campaign.describe())
    todo = pending_runs(campaign, out)
    skipped = sorted(set(range(campaign.runs)) - set(todo))
    tasks = [campaign.task(r) for r in todo]
    computed, failed = [], []
    if tasks:
        rows = run_dask(tasks, scheduler) if scheduler else run_local(tasks, workers)
        with tqdm(total=campaign.runs, initial=len(skipped), disable=not progress, unit="run",
                  desc=f"sweep {campaign.scenario.name}") as bar:
            for row in rows:
                write_row(out, row)
                (computed if row["status"] == "ok" else failed).append(row["run"])
                bar.update(1)
    table = table_rows(campaign, out)
    write_table(table, out)
    summary = summarize_campaign(campaign, table)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["computed_now"] = len(computed) + len(failed)
    atomic_write_json(out / "summary.json", summary)
    write_figures(table, summary, out)
    return CampaignResult(out, sorted(computed), skipped, sorted(failed), table, summary,
                          summary["wall_time_s"])


# --- Command line. ---

def make_campaign(scenario: str | Scenario, runs: int, vary: Iterable[str] = (), method: str = "M1",
                  backend: str = "c", t_final: float | None = None,
                  seed: int | None = None, max_memory: float | None = None,
                  grid: bool = False) -> Campaign:
    """A validated campaign from command-line values (with ``grid``, ``runs`` per cell).

    Raises
    ------
    SweepError, ScenarioError
        On a bad ``--vary`` (any value a run would draw, any cell of a grid), a negative
        seed, an unknown method or backend, a bad scenario or a run needing more than
        ``max_memory`` GiB.
    """
    if method not in METHODS:
        raise SweepError(f"--method: unknown {method!r}, allowed: {', '.join(METHODS)}")
    if backend not in BACKENDS:
        raise SweepError(f"--backend: unknown {backend!r}, allowed: {', '.join(BACKENDS)}")
    if seed is not None and seed < 0:
        raise SweepError(f"--seed: must be an integer >= 0, got {seed}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    horizon = sc.with_overrides(t_final=t_final)   # validates the horizon before any run
    try:
        check_memory(horizon, max_memory=max_memory)
    except RunError as err:
        raise SweepError(str(err)) from None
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


def _cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``auvswarm sweep``: 0 if every run is ok, 1 if some failed, 2 on bad arguments."""
    try:
        campaign = make_campaign(args.scenario, args.runs, args.vary, args.method, args.backend,
                                 args.t_final, args.seed, args.max_memory, args.grid)
        if args.scheduler is not None:
            check_scheduler(args.scheduler)
        out = Path(args.out or f"runs/sweep-{campaign.scenario.name}-{campaign.method}")
        res = run_campaign(campaign, out, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.no_progress)
    except (SweepError, ScenarioError) as err:
        print(f"auvswarm: error: {err}", file=sys.stderr)
        return 2
    s = res.summary
    print(f"{campaign.scenario.name} {campaign.method}: {s['ok']}/{s['runs']} runs ok, "
          f"{len(res.computed) + len(res.failed)} computed now, {len(res.skipped)} skipped, "
          f"{res.wall_time_s:.1f} s")
    for col, d in s["key_metrics"].items():
        if d["n"]:
            print(f"  {col:32} median {d['median']:.4g}  p95 {d['p95']:.4g}  worst {d['worst']:.4g}"
                  + (f"  ({d['missing']} missing)" if d["missing"] else ""))
    if res.failed:
        print(f"{PROG}: {len(res.failed)} runs failed: {res.failed[:10]} (see {out}/rows)", file=sys.stderr)
    print(f"wrote {out}")
    return 1 if res.failed else 0


def add_sweep(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand (listed in ``auvswarm.sim.cli.main.COMMANDS``)."""
    p = sub.add_parser("sweep", help="Monte Carlo campaign: R seeded variations of a scenario")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--runs", type=positive_int, required=True, metavar="R",
                   help="number of runs (with --grid: runs per cell)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=RANGE",
                   help="vary a setting per run: KEY=lo:hi (uniform) or KEY=a,b,c (choice); "
                        "KEY is a dotted scenario path, e.g. gains.kinematic.b_x (repeatable)")
    p.add_argument("--grid", action="store_true",
                   help="run every combination of the --vary values (lists a,b,c or integer "
                        "ranges), R runs per cell on the same R seeds")
    p.add_argument("--out", metavar="DIR", help="campaign directory (default: runs/sweep-<scenario>-<method>)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask distributed scheduler address")
    p.add_argument("--workers", type=positive_int, default=2, metavar="W",
                   help="local process pool size (default: 2)")
    p.add_argument("--t-final", type=positive_float, metavar="T", help="horizon override (s)")
    p.add_argument("--method", default="M1", help="control method (default: M1)")
    p.add_argument("--backend", default="c", help="dynamics backend (default: c)")
    p.add_argument("--seed", type=int, metavar="S",
                   help="seed of the varied settings (default: the scenario's seed)")
    p.add_argument("--max-memory", type=max_memory, metavar="GB",
                   help="memory a run may take, in GiB (default: what the machine has available)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_sweep)
