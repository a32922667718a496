"""The ablation table (``auvswarm compare SCENARIO --ablation``): one row per method.

Method 1, each of its variants without one layer (model/ablation.py), Methods 2 and 3,
each summarised over its followers (the worst follower): the steady E_P max, the
largest |q| and commanded |τ_q|, and the time outside the ranges (|q| above the
physical and the designed bound, |r| above the physical one, the applied |τ_q| at the
actuator's saturation). Read from ``comparison.json``'s content (sim/studies/compare.py).
"""
from __future__ import annotations

import math

from auvswarm.model.registry import METHODS

COLUMNS = ("E_P steady max (m)", "max abs q (rad/s)", "max abs tau_q cmd (N m)",
           "t q>phys (s)", "t q>des (s)", "t r>phys (s)", "t tau_q sat (s)")


def _worst(values) -> float:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return max(vals) if vals else math.nan


def row(summary: dict) -> tuple[float, ...]:
    """The table's numbers for one method's summary (worst follower)."""
    c = summary["constraints"]
    return (_worst(summary["EP_steady_max"]), _worst(c["max_q"]), _worst(c["max_tau_q_cmd"]),
            _worst(c["t_q_above_physical"]), _worst(c["t_q_above_designed"]),
            _worst(summary["time_outside"]["r"]), _worst(c["t_tau_q_saturated"]))


def table_markdown(comp: dict[str, dict]) -> str:
    """The ablation table, markdown, methods in ``comp``'s order."""
    lines = ["| method | what | " + " | ".join(COLUMNS) + " |",
             "|---|---|" + "---:|" * len(COLUMNS)]
    for name, summary in comp.items():
        what = METHODS[name].title if name in METHODS else name
        cells = " | ".join(format(x, ".3g") for x in row(summary))
        lines.append(f"| {name} | {what} | {cells} |")
    return "\n".join(lines)
