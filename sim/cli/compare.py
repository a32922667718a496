"""The ``auvswarm compare`` subcommand (listed in sim/cli/main.py); what it runs is
sim/studies/compare.py."""
from __future__ import annotations

import argparse
import sys
import warnings

from auvswarm.sim.cli.args import PROG, max_memory, positive_float
from auvswarm.sim.studies.compare import DEFAULT_METHODS


def _cmd_compare(args: argparse.Namespace) -> int:
    from auvswarm.model.registry import ABLATION
    from auvswarm.sim.output.results import run_dir
    from auvswarm.sim.scenario import load_scenario
    from auvswarm.sim.studies import ablation, compare

    methods = compare.parse_methods(ABLATION if args.ablation else args.methods)
    scenario = load_scenario(args.scenario).with_overrides(t_final=args.t_final, seed=args.seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # each method is on its own backend
        skipped: dict[str, str] = {}
        results = compare.run_methods(scenario, methods, progress=not args.no_progress,
                                      skipped=skipped, max_memory=args.max_memory)
    out = run_dir(args.out, scenario, "compare")   # runs/<scenario>-compare-<time>
    comp = compare.write_comparison(results, scenario, out, skipped)
    tables = [compare.table_markdown(comp, scenario, skipped,
                                     [r.method for r in results.values()])]
    print("\n\n".join(tables + ([ablation.table_markdown(comp)] if args.ablation else [])))
    print(f"wrote {out}")
    for m, why in skipped.items():
        print(f"{PROG}: {m} not run: {why}", file=sys.stderr)
    diverged = [(m, r.divergence) for m, r in results.items() if r.divergence is not None]
    for m, div in diverged:
        print(f"{PROG}: {m} diverged: {div.message}", file=sys.stderr)
    return 1 if diverged else 0


def add_compare(sub: argparse._SubParsersAction) -> None:
    """``auvswarm compare SCENARIO [--methods M1,M2,M3 | --ablation] [--out DIR] ...``."""
    p = sub.add_parser("compare", help="run several methods on one scenario: table and Figs. 4-6")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default: runs/<scenario>-compare-<time>)")
    p.add_argument("--t-final", type=positive_float, metavar="T", help="horizon override (s)")
    p.add_argument("--seed", type=int, help="disturbance seed override")
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS), metavar="M1,M2,M3",
                   help="comma-separated methods, in panel order (default: M1,M2,M3)")
    p.add_argument("--ablation", action="store_true", help="M1, M1 less one layer at a time "
                   "(model/ablation.py), M2, M3, and the ablation table; replaces --methods")
    p.add_argument("--max-memory", type=max_memory, metavar="GB",
                   help="memory a run may take, in GiB (default: what the machine has available)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    p.set_defaults(func=_cmd_compare)
