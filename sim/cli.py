"""The ``auvswarm`` command line.

Each subcommand is one ``_add_<name>(subparsers)`` function that builds its parser and
sets ``func`` to the handler ``(args) -> int``; adding a command means writing one such
function and listing it in ``COMMANDS``. Bad input exits with status 2 and one
``auvswarm: error: ...`` line on stderr, a diverged run with status 1.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from auvswarm.sim.codegen_cmd import add_bench, add_codegen
from auvswarm.sim.animate import add_animate
from auvswarm.sim.cliargs import PROG, UsageError, positive_float
from auvswarm.sim.compare import add_compare
from auvswarm.sim.results import run_dir, write_run
from auvswarm.sim.runner import RunError, simulate
from auvswarm.sim.scenario import ScenarioError, list_scenarios, load_scenario
from auvswarm.sim.sweep import add_sweep
from auvswarm.sim.verify_cmd import add_lyapunov, add_verify

class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


def _fmt(x: float | None, spec: str = ".3g") -> str:
    return "-" if x is None else format(x, spec)


def _print_table(summary: dict) -> None:
    """Per-follower table of the main metrics of a summary."""
    lo, hi = summary["steady_window"]
    cols = [
        ("EP max", summary["EP_steady_max"]),
        ("EP rms", summary["EP_steady_rms"]),
        ("t_conv", summary["convergence_time"]),
        ("Eeta max", summary["Eeta_steady_max"]),
        ("EV max", summary["EV_steady_max"]),
        ("ED max", summary["ED_steady_max"]),
        ("|q| max", summary["max_abs"]["q"]),
        ("|tau_q| max", summary["max_abs"]["tau_q"]),
        ("t |q|>qmax", summary["time_outside"]["q"]),
    ]
    print(f"{summary['scenario']} {summary['method']}: steady window {lo:g}-{hi:g} s")
    print(f"{'':4}" + "".join(f"{name:>13}" for name, _ in cols))
    for i in range(summary["n_followers"]):
        row = "".join(f"{_fmt(None if v is None else v[i]):>13}" for _, v in cols)
        print(f"F{i + 1:<3}{row}")


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario).with_overrides(
        t_final=args.t_final, dt=args.dt, seed=args.seed)
    result = simulate(scenario, method=args.method, backend=args.backend,
                      progress=not args.no_progress)
    out = run_dir(args.out, scenario.name, args.method)
    summary = write_run(result, scenario, out)
    _print_table(summary)
    print(f"wrote {out}")
    if result.divergence is not None:
        print(f"{PROG}: diverged: {result.divergence.message}", file=sys.stderr)
        return 1
    return 0


def _add_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="simulate a scenario and write a run directory")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--method", default="M1", help="control method (default: M1)")
    p.add_argument("--out", metavar="DIR",
                   help="run directory (default: runs/<scenario>-<method>-<time>)")
    p.add_argument("--t-final", type=positive_float, metavar="T", help="horizon override (s)")
    p.add_argument("--dt", type=positive_float, help="integration step override (s)")
    p.add_argument("--seed", type=int, help="disturbance seed override")
    p.add_argument("--backend", default="c", help="dynamics backend: c, casadi or numpy (default: c)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_run)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    for name in list_scenarios():
        print(name)
    return 0


def _add_scenarios(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenarios", help="list the built-in scenarios")
    p.set_defaults(func=_cmd_scenarios)


COMMANDS = (_add_run, _add_scenarios, add_codegen, add_bench, add_verify, add_lyapunov,
            add_compare, add_animate, add_sweep)


def build_parser() -> argparse.ArgumentParser:
    """The ``auvswarm`` parser with one subparser per entry of ``COMMANDS``."""
    parser = _Parser(prog=PROG, description="3D formation control of underactuated AUV swarms")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=_Parser)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when None.

    Returns
    -------
    int
        0 on success, 1 for a diverged run, 2 for bad input.
    """
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except SystemExit as exc:  # --help: argparse has printed it and exits
        return int(exc.code or 0)
    except (UsageError, ScenarioError, RunError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
