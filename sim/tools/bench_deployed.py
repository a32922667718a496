"""Benchmark of the swarm as deployed, side by side in one run (``make bench-deployed``).

Seconds of stepping (the run's wall time less its set-up: kernel build or load, initial
state, disturbance table) of each scenario's horizon (100 s but where said), the median
of interleaved repeats, each engine of sim/loop/engines.py beside the other and the
prescribed path beside the deployed one:

* ``range-comms``: generated C vs the interpreter (the check engine);
* ``paper-dy2 --method M3``: generated C vs the interpreter;
* ``paper-dy2`` prescribed (generated swarm kernel) vs ``paper-dy2-deployed``;
* ``swarm-100`` (C) and, with ``--large``, ``swarm-1000-comms`` (C) with its comms log
  size and this process's peak memory;
* the truth plant deployed beside the design model: ``acoustic-6`` with ``vehicle:
  {model: 6dof}`` (and ``remus-acoustic-6`` where that scenario exists) against
  ``acoustic-6`` and the prescribed 5-DOF kernel (``paper-dy2``), as vehicle-steps
  per second (followers × plant steps over seconds of stepping) and the ratio to real
  time, on one core (the prescribed kernel's threads held to one); and the seconds
  inside the generated kernel per vehicle-step beside the 5-DOF kernel's
  (sim/tools/bench_truth.py);
* the set-up share of a run, its wall time less its stepping over its wall time, for
  ``range-comms``, ``paper-dy2 --method M3`` and ``remus-acoustic-6`` (the deployed
  kernels and the receivers' checks found in the cache by their recipe, their symbolic
  graphs never rebuilt for a key);
* ``remus-6`` (150 s: its messages every 10 ms control tick, the network's Python on
  every tick) and every case's stepping seconds per simulated second;
* with ``--sweep R``: the wall time of ``auvswarm sweep range-comms --runs R --workers
  2`` (a temporary campaign directory; the median of ``--repeats`` campaigns) over the
  sum of its runs' stepping seconds shared by the 2 workers: the runs' wall times from
  their rows, less the set-up share of ``range-comms`` measured here (``sweep_ratio``;
  ``sweep_ratio_wall``: over the runs' whole wall times); and the seconds from the
  command's start to its first row file and from its last row file to its end.

* with ``--threads K``: ``swarm-1000-comms`` on 1 and K threads side by side, and where
  its stepping goes (sim/tools/bench_threads.py).

Run ``auvswarm bench-deployed [--json FILE] [--repeats R] [--large] [--sweep R]
[--threads K]``.
"""
from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from auvswarm.sim.output.atomic import atomic_write_bytes
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import list_scenarios, load_scenario
from auvswarm.sim.tools import bench_threads, bench_truth
from auvswarm.sim.tools.bench_threads import cores

#: (label, scenario, method, backend, vehicle or None: the scenario's), in the order
#: they are run in each repeat.
CASES = (("range-comms C", "range-comms", "M1", "c", None),
         ("range-comms interpreter", "range-comms", "M1", "casadi", None),
         ("paper-dy2 M3 C", "paper-dy2", "M3", "c", None),
         ("paper-dy2 M3 interpreter", "paper-dy2", "M3", "casadi", None),
         ("paper-dy2 prescribed C", "paper-dy2", "M1", "c", None),
         ("paper-dy2-deployed C", "paper-dy2-deployed", "M1", "c", None),
         ("swarm-100 C", "swarm-100", "M1", "c", None),
         ("acoustic-6 C", "acoustic-6", "M1", "c", None),
         ("acoustic-6 6dof C", "acoustic-6", "M1", "c", "6dof"),
         ("remus-acoustic-6 C", "remus-acoustic-6", "M1", "c", None),
         ("remus-6 C", "remus-6", "M1", "c", None))
LARGE = (("swarm-1000-comms C", "swarm-1000-comms", "M1", "c", None),)
#: Ratios reported: (numerator, denominator).
RATIOS = (("range-comms interpreter", "range-comms C"),
          ("paper-dy2 M3 interpreter", "paper-dy2 M3 C"),
          ("paper-dy2-deployed C", "paper-dy2 prescribed C"),
          ("acoustic-6 6dof C", "acoustic-6 C"),
          ("acoustic-6 6dof C", "paper-dy2 prescribed C"))
#: The side by side of the truth plant, in vehicle-steps per second and real time.
THROUGHPUT = ("paper-dy2 prescribed C", "acoustic-6 C", "acoustic-6 6dof C",
              "remus-acoustic-6 C")
#: The runs whose set-up share is reported.
SETUP = ("range-comms C", "paper-dy2 M3 C", "remus-acoustic-6 C")
#: The campaign of ``--sweep``: its scenario, its workers, and the case whose set-up
#: share turns its runs' wall times into stepping.
SWEEP = ("range-comms", 2, "range-comms C")
#: The command line, run as ``python -c``: the campaign's own interpreter, as a user's.
_CLI = "import sys; from auvswarm.sim.cli.main import main; sys.exit(main(sys.argv[1:]))"


def stepping_s(scenario: str, method: str, backend: str, vehicle: str | None = None
               ) -> tuple[float, dict]:
    """Seconds of stepping of one run, and its comms log size (bytes), the process CPU
    seconds of the whole run (set-up included: less sensitive to a shared machine's
    load than wall time), its wall and set-up seconds and its vehicle-steps."""
    sc = load_scenario(scenario)
    if vehicle is not None:
        sc = sc.with_settings({"vehicle.model": vehicle})
    cpu = time.process_time()
    with cores(1):
        r = simulate(sc, method=method, backend=backend, progress=False)
    comms = sum(v.nbytes for k, v in r.log.items() if k.startswith("comms"))
    steps = sc.n_followers * round(sc.t_final / sc.dt)
    return r.wall_time_s - r.setup_time_s, {
        "comms_log_bytes": comms, "cpu_s": time.process_time() - cpu,
        "wall_s": r.wall_time_s, "setup_s": r.setup_time_s, "vehicle_steps": steps,
        "t_final": sc.t_final}


def _cases(large: bool, only: tuple[str, ...] | None) -> tuple[tuple, ...]:
    """The cases to run: ``CASES`` (and ``LARGE``), those of built-in scenarios only
    (``remus-acoustic-6`` may not be one), filtered to the labels ``only``."""
    known = set(list_scenarios())
    return tuple(c for c in CASES + (LARGE if large else ())
                 if c[1] in known and (only is None or c[0] in only))


def run(repeats: int, large: bool, only: tuple[str, ...] | None = None) -> dict:
    """Every case once for warm-up (builds the kernels), then ``repeats`` interleaved;
    ``only``: the labels of the cases to run (default: all)."""
    cases = _cases(large, only)
    times: dict[str, list[float]] = {label: [] for label, *_ in cases}
    info: dict[str, list[dict]] = {label: [] for label, *_ in cases}
    for label, *case in cases:
        stepping_s(*case)
    for _ in range(repeats):
        for label, *case in cases:
            s, i = stepping_s(*case)
            times[label].append(s)
            info[label].append(i)
    med = {label: statistics.median(v) for label, v in times.items()}

    def median(label: str, key: str) -> float:
        return statistics.median(i[key] for i in info[label])
    last = {label: v[-1] for label, v in info.items()}
    return {"load_average": os.getloadavg(), "repeats": repeats,
            "stepping_s": med, "runs_s": times,
            "cpu_s": {label: median(label, "cpu_s") for label in info},
            "ratios": {f"{a} / {b}": med[a] / med[b] for a, b in RATIOS
                       if a in med and b in med},
            "vehicle_steps_per_s": {k: last[k]["vehicle_steps"] / med[k]
                                    for k in THROUGHPUT if k in med},
            "real_time_ratio": {k: last[k]["t_final"] / med[k] for k in THROUGHPUT
                                if k in med},
            # on a loaded machine: simulated seconds over the CPU seconds of the whole
            # run, set-up included (a bound below the stepping's)
            "real_time_ratio_cpu": {k: last[k]["t_final"] / median(k, "cpu_s")
                                    for k in THROUGHPUT if k in med},
            "setup_share": {k: statistics.median(1 - t / i["wall_s"] for t, i in
                                                 zip(times[k], info[k]))
                            for k in SETUP if k in med},
            "stepping_per_simulated_s": {k: med[k] / last[k]["t_final"] for k in med},
            "comms_log_bytes": {k: v["comms_log_bytes"] for k, v in last.items()},
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def sweep(runs: int, setup_share: float | None, repeats: int = 1) -> dict:
    """``auvswarm sweep`` of ``SWEEP``'s scenario, ``runs`` runs on its workers, into a
    temporary directory, ``repeats`` times: its wall time against its runs' (their rows'
    ``wall_time_s``) shared by the workers, and against their stepping (less
    ``setup_share``, if given); medians over the repeats, and where the rest goes: the
    seconds to the first row file and after the last."""
    scenario, workers, _ = SWEEP
    one = [_campaign(scenario, runs, workers) for _ in range(repeats)]
    med = {k: statistics.median(c[k] for c in one) for k in one[0]}
    res = {"runs": runs, "workers": workers, "repeats": repeats, **med,
           "walls_s": [c["wall_s"] for c in one],
           "sweep_ratio_wall": med["wall_s"] / (med["runs_wall_s"] / workers)}
    if setup_share is not None:
        res["stepping_s"] = med["runs_wall_s"] * (1 - setup_share)
        res["sweep_ratio"] = med["wall_s"] / (res["stepping_s"] / workers)
    return res


def _campaign(scenario: str, runs: int, workers: int) -> dict:
    """One campaign through the command line: its wall seconds, its runs' wall seconds
    summed, and the seconds from its start to its first row file and from its last to
    its end (the files' times, on the same clock)."""
    with tempfile.TemporaryDirectory() as out:
        t0, c0 = time.time(), time.perf_counter()
        subprocess.run([sys.executable, "-c", _CLI, "sweep", scenario,
                        "--runs", str(runs), "--workers", str(workers), "--out", out,
                        "--no-progress"], check=True, stdout=subprocess.DEVNULL)
        wall, t1 = time.perf_counter() - c0, time.time()
        files = sorted(Path(out, "rows").glob("*.json"))
        rows = [json.loads(f.read_text()) for f in files]
        written = sorted(f.stat().st_mtime for f in files)
    return {"wall_s": wall, "runs_wall_s": sum(r["metrics"]["wall_time_s"] for r in rows),
            "first_row_s": written[0] - t0, "after_last_row_s": t1 - written[-1]}


def report(repeats: int = 3, large: bool = False, json_path: str | None = None,
           only: tuple[str, ...] | None = None, sweep_runs: int = 0, threads: int = 1
           ) -> dict:
    """Run the bench, print the table and, with ``json_path``, also write it; returns
    ``run``'s result (with ``sweep``'s under ``sweep`` for ``sweep_runs`` > 0, and
    ``bench_threads.run``'s under ``threads`` for ``threads`` > 1)."""
    res = run(repeats, large, only)
    res["kernel"] = bench_truth.run(stepping_s, {c[0]: c[1:] for c in _cases(large, only)},
                                    res["stepping_s"])
    if sweep_runs:
        res["sweep"] = sweep(sweep_runs, res["setup_share"].get(SWEEP[2]), repeats)
    if threads > 1:
        res["threads"] = bench_threads.run(threads, repeats)
    print(f"load average {res['load_average'][0]:.2f}; median of {res['repeats']} runs; "
          "one core")
    for label, s in res["stepping_s"].items():
        horizon = s / res["stepping_per_simulated_s"][label]
        print(f"  {label:28s} {s:8.3f} s of stepping for {horizon:.0f} s "
              f"({res['cpu_s'][label]:.3f} s of CPU for the whole run)")
    for label, r in res["ratios"].items():
        print(f"  {label:52s} {r:6.2f}x")
    for label, v in res["vehicle_steps_per_s"].items():
        print(f"  {label:28s} {v:12.0f} vehicle-steps/s, "
              f"{res['real_time_ratio'][label]:8.1f}x real time "
              f"({res['real_time_ratio_cpu'][label]:.1f}x on CPU seconds, set-up included)")
    print("\n".join(bench_truth.lines(res["kernel"])))
    for label, v in res["setup_share"].items():
        print(f"  {label:28s} set-up {100 * v:5.1f} % of the run's wall time")
    for label, v in res["stepping_per_simulated_s"].items():
        print(f"  {label:28s} {v:8.4f} s of stepping per simulated s")
    if "sweep" in res:
        w = res["sweep"]
        print(f"  sweep {SWEEP[0]} x{w['runs']}, {w['workers']} workers: {w['wall_s']:.1f} s, "
              f"{w['sweep_ratio_wall']:.2f}x its runs' wall / {w['workers']}"
              + (f", {w['sweep_ratio']:.2f}x their stepping / {w['workers']}"
                 if "sweep_ratio" in w else "")
              + f"; first row after {w['first_row_s']:.2f} s, end {w['after_last_row_s']:.2f} s "
                f"after the last (median of {w['repeats']})")
    if "threads" in res:
        print("\n".join(bench_threads.lines(res["threads"])))
    print(f"  peak memory of this process {res['peak_rss_mb']:.0f} MB")
    if json_path:
        atomic_write_bytes(Path(json_path), json.dumps(res, indent=2).encode())
    return res
