"""The ``auvswarm verify`` and ``auvswarm lyapunov`` subcommands (listed in sim/cli/main.py);
what they run is sim/studies/verify.py."""
from __future__ import annotations

import argparse

from auvswarm.sim.cli.args import positive_float
from auvswarm.sim.errors import UsageError


def _cmd_verify(args: argparse.Namespace) -> int:
    """``auvswarm verify``: 0 if no check fails, 1 otherwise (2: bad input)."""
    # imported in the handlers, not at the top: the checks load CasADi, which building
    # the parser (--help, a bad command line) never needs (sim/cli/main.py's ``commands``)
    from auvswarm.sim import api
    from auvswarm.sim.studies.verify import print_report, write_json

    checks = api.verify(args.scenario, args.t_final).checks
    print_report(checks)
    if args.json:
        write_json(checks, args.json)
    return 1 if any(c.status == "fail" for c in checks) else 0


def add_verify(sub: argparse._SubParsersAction) -> None:
    """``auvswarm verify [SCENARIO] [--json FILE] [--t-final T]``."""
    p = sub.add_parser("verify", help="check the model's derivations, gains, structure and "
                       "Lyapunov terms against the paper")
    p.add_argument("scenario", nargs="?", default="paper",
                   help="built-in scenario name or YAML path (default: paper)")
    p.add_argument("--json", metavar="FILE", help="also write the report as JSON")
    p.add_argument("--t-final", type=positive_float, metavar="T",
                   help="horizon override for the simulated checks (s)")
    p.set_defaults(func=_cmd_verify)


def _cmd_lyapunov(args: argparse.Namespace) -> int:
    """``auvswarm lyapunov``: print one term (or ``--list`` them)."""
    from auvswarm.model.verification import lyapunov_terms as ly

    if args.list:
        for term in ly.TERMS:
            print(f"{term:<20} {ly.EQUATIONS[term]:<12} {ly.DESCRIPTIONS[term]}")
        return 0
    if args.term is None:
        raise UsageError(f"lyapunov: name a term or use --list; terms: {', '.join(ly.TERMS)}")
    from auvswarm.sim.studies import verify

    print(verify.lyapunov(args.term, args.scenario, latex=args.latex))
    return 0


def add_lyapunov(sub: argparse._SubParsersAction) -> None:
    """``auvswarm lyapunov [TERM] [SCENARIO] [--latex] [--list]``."""
    p = sub.add_parser("lyapunov", help="print a Lyapunov function of the paper as the "
                       "model builds it")
    p.add_argument("term", nargs="?", help="the term (see --list)")
    p.add_argument("scenario", nargs="?", default="paper",
                   help="built-in scenario name or YAML path (default: paper)")
    p.add_argument("--latex", action="store_true", help="print the expressions as LaTeX")
    p.add_argument("--list", action="store_true", help="list the terms")
    p.set_defaults(func=_cmd_lyapunov)
