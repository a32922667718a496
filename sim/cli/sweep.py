"""The ``auvswarm sweep`` subcommand (listed in sim/cli/main.py); what it runs is
sim/studies/sweep/run.py."""
from __future__ import annotations

import argparse
import contextlib
import gc
import sys
from typing import TYPE_CHECKING

from auvswarm.sim.cli.args import PROG, max_memory, positive_float, positive_int

if TYPE_CHECKING:
    from auvswarm.sim.studies.sweep.run import CampaignResult

#: The prefix of the sweep's own report lines on stderr.
SWEEP = f"{PROG} sweep"


def _cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``auvswarm sweep``: 0 if every run is ok, 1 if some failed, 2 on bad arguments."""
    from auvswarm.sim.studies.sweep.pool import LocalPool

    with contextlib.ExitStack() as stack:
        # First, before the scenario's modules: the pool's workers import theirs meanwhile.
        pool = None if args.scheduler else stack.enter_context(LocalPool())
        from auvswarm.sim.scenario import load_scenario
        from auvswarm.sim.studies.sweep import run as campaigns

        # the scenario first, as aw.sweep checks it: its error before the others'
        scenario = load_scenario(args.scenario)
        campaign = campaigns.make_campaign(scenario, args.runs, args.vary, args.method,
                                           args.backend, args.t_final, args.seed,
                                           args.max_memory, args.grid)
        res = campaigns.run_campaign(campaign, args.out or None, workers=args.workers,
                                     scheduler=args.scheduler, progress=not args.no_progress,
                                     worker_timeout=args.worker_timeout, pool=pool)
    # every object out of the collector's way: the command ends, and the interpreter's
    # collections at exit would scan them all again (longer than the figures take)
    gc.freeze()
    return _report(res)


def _report(res: CampaignResult) -> int:
    """Print what the campaign did and its key metrics; the exit status."""
    s = res.summary
    print(f"{s['campaign']['scenario']} {s['campaign']['method']}: {s['ok']}/{s['runs']} runs ok, "
          f"{len(res.computed) + len(res.failed)} computed now, {len(res.skipped)} skipped, "
          f"{res.wall_time_s:.1f} s")
    for col, d in s["key_metrics"].items():
        if d["n"]:
            print(f"  {col:32} median {d['median']:.4g}  p95 {d['p95']:.4g}  worst {d['worst']:.4g}"
                  + (f"  ({d['missing']} missing)" if d["missing"] else ""))
    if res.failed:
        print(f"{SWEEP}: {len(res.failed)} runs failed: {res.failed[:10]} (see {res.out}/rows)",
              file=sys.stderr)
    print(f"wrote {res.out}")
    return 1 if res.failed else 0


def add_sweep(sub: argparse._SubParsersAction) -> None:
    """``auvswarm sweep SCENARIO --runs R [--vary KEY=RANGE ...] [--grid] ...``."""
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
    p.add_argument("--worker-timeout", type=positive_float, default=60.0, metavar="S",
                   help="with --scheduler: stop when the cluster has had no worker for S "
                        "seconds (default: 60; the rows written stand)")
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
