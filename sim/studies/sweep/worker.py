"""One campaign run, executed on a worker: the scenario rebuilt from the task, simulated,
summarized (sim/loop/metrics.py) and flattened into the columns of ``runs.csv``.
"""
from __future__ import annotations

import traceback
from typing import Any

import numpy as np

from auvswarm.sim.loop.metrics import summarize
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import build_scenario
from auvswarm.sim.studies.sweep.campaign import TEXT_METRICS

#: Summary keys that describe the run rather than measure it (already in the row's head).
_NOT_METRICS = ("seed", "scenario", "method")


def run_one(task: dict) -> dict:
    """Run one campaign task and return its row; never raises on a failed run.

    Parameters
    ----------
    task : dict
        ``raw``, ``source`` (the scenario), ``run``, ``settings`` (see ``Campaign.task``).

    Returns
    -------
    dict
        ``{"run", "status": "ok" | "failed", "settings", "metrics", "error"}``.
    """
    s = task["settings"]
    try:
        # the seed set before the one validation a run without varied settings or a
        # horizon of its own needs (as with_overrides would set it, after another)
        sc = build_scenario({**task["raw"], "seed": s["seed"]}, task["source"])
        if s["vary"] or s["t_final"] is not None:
            sc = sc.replace(s["vary"] or None, t_final=s["t_final"])
        result = simulate(sc, method=s["method"], backend=s["backend"], progress=False,
                          max_memory=task.get("max_memory"))
        summary = summarize(result, sc)
        for key, value in (result.meta.get("comms") or {}).items():
            # Link statistics of the comms model (Assumption 2 broken, ...) live in meta.
            summary.setdefault(f"comms.{key}", value)
        metrics = flatten(summary)
    except Exception as exc:  # one bad run must not end the campaign
        return {"run": task["run"], "status": "failed", "settings": s, "metrics": {},
                "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
    return {"run": task["run"], "status": "ok", "settings": s, "metrics": metrics, "error": None}


def flatten(summary: dict) -> dict[str, Any]:
    """A summary.json as flat columns.

    Per-follower lists (N scalars) become ``key.F1`` ... ``key.FN`` plus ``key.max``,
    ``key.min`` and ``key.mean`` (null if any follower's value is null, e.g. a follower
    that never converged); other lists become ``key[0]`` ...; mappings nest with dots;
    ``diverged`` is a flag with ``diverged.t`` etc. when set. An event log (a mapping of
    equal-length columns with an ``event`` column, e.g. the receivers' ``comms.faults``)
    becomes its count of each event, ``key.<event>``, and ``key.events`` in all: a
    campaign compares how often, not thousands of columns of times. Text (a fault's
    ``kind``, a loss's ``why``) labels what the row's settings already name and is left
    out, but for ``TEXT_METRICS``.
    """
    n = summary.get("n_followers")
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        """Add the columns of ``value`` under the name ``prefix`` to ``out``."""
        if isinstance(value, dict) and isinstance(value.get("event"), list):
            out[f"{prefix}.events"] = len(value["event"])
            for event in sorted(set(value["event"])):
                out[f"{prefix}.{event}"] = value["event"].count(event)
        elif isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, list):
            if (len(value) == n and prefix != "steady_window"
                    and not any(isinstance(v, (dict, list)) for v in value)):
                for i, v in enumerate(value):
                    out[f"{prefix}.F{i + 1}"] = v
                nums = [v for v in value if v is not None]
                full = len(nums) == len(value) and all(isinstance(v, (int, float)) for v in nums)
                out[f"{prefix}.max"] = max(nums) if full and nums else None
                out[f"{prefix}.min"] = min(nums) if full and nums else None
                out[f"{prefix}.mean"] = float(np.mean(nums)) if full and nums else None
            else:
                for i, v in enumerate(value):
                    walk(f"{prefix}[{i}]", v)
        elif not isinstance(value, str) or prefix in TEXT_METRICS:
            out[prefix] = value

    for key, value in summary.items():
        if key == "diverged":
            out["diverged"] = value is not None
            if value is not None:
                walk("diverged", value)
        elif key not in _NOT_METRICS:
            walk(key, value)
    return out
