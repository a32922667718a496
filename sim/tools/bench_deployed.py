"""Benchmark of the swarm as deployed, side by side in one run (``make bench-deployed``).

Seconds of stepping (the run's wall time less its set-up: kernel build or load, initial
state, disturbance table) of 100 s scenarios, the median of interleaved repeats, each
engine of sim/loop/engines.py beside the other and the prescribed path beside the deployed one:

* ``range-comms``: generated C vs the interpreter (the check engine);
* ``paper-dy2 --method M3``: generated C vs the interpreter;
* ``paper-dy2`` prescribed (generated swarm kernel) vs ``paper-dy2-deployed``;
* ``swarm-100`` (C) and, with ``--large``, ``swarm-1000-comms`` (C) with its comms log
  size and this process's peak memory.

Run ``auvswarm bench-deployed [--json FILE] [--repeats R] [--large]``.
"""
from __future__ import annotations

import json
import os
import resource
import statistics
import time
from pathlib import Path

from auvswarm.sim.output.atomic import atomic_write_bytes
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario

#: (label, scenario, method, backend), in the order they are run in each repeat.
CASES = (("range-comms C", "range-comms", "M1", "c"),
         ("range-comms interpreter", "range-comms", "M1", "casadi"),
         ("paper-dy2 M3 C", "paper-dy2", "M3", "c"),
         ("paper-dy2 M3 interpreter", "paper-dy2", "M3", "casadi"),
         ("paper-dy2 prescribed C", "paper-dy2", "M1", "c"),
         ("paper-dy2-deployed C", "paper-dy2-deployed", "M1", "c"),
         ("swarm-100 C", "swarm-100", "M1", "c"))
LARGE = (("swarm-1000-comms C", "swarm-1000-comms", "M1", "c"),)
#: Ratios reported: (numerator, denominator).
RATIOS = (("range-comms interpreter", "range-comms C"),
          ("paper-dy2 M3 interpreter", "paper-dy2 M3 C"),
          ("paper-dy2-deployed C", "paper-dy2 prescribed C"))


def stepping_s(scenario: str, method: str, backend: str) -> tuple[float, dict]:
    """Seconds of stepping of one run, and its comms log size (bytes) and the process
    CPU seconds of the whole run (set-up included: less sensitive to a shared machine's
    load than wall time)."""
    sc = load_scenario(scenario)
    cpu = time.process_time()
    r = simulate(sc, method=method, backend=backend, progress=False)
    comms = sum(v.nbytes for k, v in r.log.items() if k.startswith("comms"))
    return r.wall_time_s - r.setup_time_s, {"comms_log_bytes": comms,
                                            "cpu_s": time.process_time() - cpu}


def run(repeats: int, large: bool) -> dict:
    """Every case once for warm-up (builds the kernels), then ``repeats`` interleaved."""
    cases = CASES + (LARGE if large else ())
    times: dict[str, list[float]] = {label: [] for label, *_ in cases}
    cpu: dict[str, list[float]] = {label: [] for label, *_ in cases}
    extra: dict[str, dict] = {}
    for label, *case in cases:
        stepping_s(*case)
    for _ in range(repeats):
        for label, *case in cases:
            s, info = stepping_s(*case)
            times[label].append(s)
            cpu[label].append(info["cpu_s"])
            extra[label] = info
    med = {label: statistics.median(v) for label, v in times.items()}
    return {"load_average": os.getloadavg(), "repeats": repeats,
            "stepping_s": med, "runs_s": times,
            "cpu_s": {label: statistics.median(v) for label, v in cpu.items()},
            "ratios": {f"{a} / {b}": med[a] / med[b] for a, b in RATIOS},
            "comms_log_bytes": {k: v["comms_log_bytes"] for k, v in extra.items()},
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def report(repeats: int = 3, large: bool = False, json_path: str | None = None) -> dict:
    """Run the bench, print the table and, with ``json_path``, also write it; returns
    ``run``'s result."""
    res = run(repeats, large)
    print(f"load average {res['load_average'][0]:.2f}; median of {res['repeats']} runs")
    for label, s in res["stepping_s"].items():
        print(f"  {label:28s} {s:8.3f} s of stepping for 100 s "
              f"({res['cpu_s'][label]:.3f} s of CPU for the whole run)")
    for label, r in res["ratios"].items():
        print(f"  {label:52s} {r:6.2f}x")
    print(f"  peak memory of this process {res['peak_rss_mb']:.0f} MB")
    if json_path:
        atomic_write_bytes(Path(json_path), json.dumps(res, indent=2).encode())
    return res
