"""The robustness table of Method 1 on a truth plant (``make robustness``): sweeps, not tests.

Cells, each a seeded campaign of ``runs`` runs (sim/studies/sweep/run.py; run r has seed + r):
the actuator lag of every channel at 0.1 / 0.3 / 1 s; the sensor noise ×1 / ×3; an error
in every hydrodynamic coefficient the controller uses (the inertias m11, m55, m66 of its
design model, which its ESOs and Eq. (29) read) of +20 %, −20 % and uniform in ±20 %
per coefficient and run. The table gives, per cell, the median and 95th percentile over
the runs of the worst follower's steady E_P max.

``auvswarm report robustness [SCENARIO] [--runs N] [--out DIR] [--workers W]``.
"""
from __future__ import annotations

from pathlib import Path

from auvswarm.sim.scenario import load_scenario
from auvswarm.sim.studies.sweep.run import make_campaign, run_campaign

#: The metric of the table: the worst follower's steady E_P max of a run.
METRIC = "EP_steady_max.max"
#: The controller's hydrodynamic coefficients (model/protocol.py reads these).
COEFFICIENTS = ("m11", "m55", "m66")


def cells(scenario: str) -> dict[str, list[str]]:
    """Cell name -> its ``--vary`` options (choice lists of one value fix a setting)."""
    v = load_scenario(scenario).vehicle
    out = {f"lag {T:g} s": [f"vehicle.actuators.T[{k}]={T}" for k in range(3)]
           for T in (0.1, 0.3, 1.0)}
    out.update({f"noise x{s:g}": [f"vehicle.sensors.scale={s}"] for s in (1.0, 3.0)})
    for name, f in (("+20 %", 1.2), ("-20 %", 0.8)):
        out[f"coefficients {name}"] = [f"vehicle.{c}={getattr(v, c) * f:.6g}"
                                       for c in COEFFICIENTS]
    out["coefficients U(±20 %)"] = [f"vehicle.{c}={getattr(v, c) * 0.8:.6g}:"
                                    f"{getattr(v, c) * 1.2:.6g}" for c in COEFFICIENTS]
    return out


def run(scenario: str = "paper-6dof", runs: int = 50, out: Path = Path("runs/robustness"),
        workers: int = 2) -> str:
    """Run every cell (resumable: finished runs are kept) and return the table."""
    lines = [f"Robustness of M1 on {scenario}: {runs} seeded runs per cell; worst follower's "
             "steady E_P max (m)", "", "| cell | ok | median | p95 | worst |",
             "|---|---:|---:|---:|---:|"]
    for k, (name, vary) in enumerate(cells(scenario).items()):
        campaign = make_campaign(scenario, runs, vary)
        res = run_campaign(campaign, out / f"cell{k}", workers=workers, progress=False)
        d = res.summary["key_metrics"][METRIC]
        lines.append(f"| {name} | {res.summary['ok']}/{runs} | {d['median']:.3g} | "
                     f"{d['p95']:.3g} | {d['worst']:.3g} |")
    return "\n".join(lines)
