"""``auvswarm bench``: the backends side by side at N = 6 (the paper), 60 and 600.

Each point is a short logged run (``simulate``) of a swarm scenario: the paper itself
at N = 6, and for larger N the paper's vehicle, gains and disturbance with N followers
in a lattice behind the leader, a chain graph with a leader link every 10 followers.
The time of a run is split into the backend's setup (code generation, hashing, loading;
compilation is timed apart, on a fresh cache) and the stepping loop; rates use the loop.

For the C backend it also times the same block kernel driven by a small C loop for the
same number of steps: the difference to the Python-driven loop is the driver's cost.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from ..model import swarm
from ..model.registry import METHODS
from . import limits
from .cliargs import UsageError
from .runner import leader_parameters, model_parameters, simulate
from .scenario import Scenario, load_scenario
from ..codegen import build, generate
from . import kernel_targets as targets

#: Default simulated seconds per point (N -> T): a few seconds, fewer at large N.
DEFAULT_SIM_S = {6: 20.0, 60: 2.5, 600: 1.0}
#: The log step of the bench scenarios (paper-dy2's).
BENCH_LOG_DT = 0.01
#: The longest bench run (paper-dy2's horizon: 100 s).
MAX_SIM_S = 100.0


def swarm_scenario(n: int, workdir: Path) -> Scenario:
    """The paper for n = 6, else a lattice swarm of n followers on the paper's settings.

    Followers in rows of 10 behind the leader; chain graphs with a leader link every 10
    followers (G2 shifted by 5, G3 closed into a ring), switching every 5 s.
    """
    if n == 6:
        return load_scenario("paper-dy2")
    followers = []
    for i in range(n):
        row, col = divmod(i, 10)
        d = [-3.0 * (row + 1), 3.0 * (col - 4.5), 0.0]
        init = [d[0] + 1.0, 10.0 + d[1] - 1.0, 5.0, 0.1, 0.0]
        followers.append({"initial": init, "offset": d})
    chain = [[i, i + 1] for i in range(1, n)]
    # three graphs switching every 5 s as in the paper (the base's G1-G3 are replaced)
    graphs = {"G1": {"leader": list(range(1, n + 1, 10)), "edges": chain},
              "G2": {"leader": list(range(5, n + 1, 10)), "edges": chain},
              "G3": {"leader": list(range(1, n + 1, 10)), "edges": chain + [[n, 1]]}}
    raw = {"base": "paper-dy2", "name": f"bench-n{n}", "followers": followers,
           "topology": {"graphs": graphs,
                        "schedule": [{"graph": g, "duration": 5.0} for g in graphs],
                        "repeat": True, "dwell_min": 5.0}}
    path = workdir / f"bench-n{n}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return load_scenario(str(path))


def _time_run(sc: Scenario, backend: str, repeats: int = 1,
              parallel: bool | None = None) -> dict:
    """Time a logged run: the stepping loop (with logging, topology switches and the
    per-graph factorizations) apart from the setup before the first step.

    The fastest of ``repeats`` runs, after a short warm-up run.
    """
    n = sc.n_followers
    steps = int(round(sc.t_final / sc.dt))
    simulate(sc.with_overrides(t_final=10 * sc.dt), backend=backend, progress=False,
             parallel=parallel)
    runs = [simulate(sc, backend=backend, progress=False, parallel=parallel)
            for _ in range(repeats)]
    best = min(runs, key=lambda r: r.wall_time_s - r.setup_time_s)
    loop_s = max(best.wall_time_s - best.setup_time_s, 1e-9)
    T = steps * sc.dt
    return {"backend": backend, "n_followers": n, "sim_s": T, "steps": steps,
            "wall_s": best.wall_time_s, "setup_s": best.setup_time_s, "loop_s": loop_s,
            "wall_s_per_sim_s": loop_s / T, "vehicle_steps_per_s": steps * n / loop_s,
            "diverged": best.divergence is not None}


_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{name}.h"
/* Calls the block kernel CALLS times from inputs read from a file; prints seconds. */
int main(int argc, char** argv) {{
  long calls = atol(argv[2]);
  FILE* fp = fopen(argv[1], "rb");
  static const long sizes[] = {{{sizes}}};
  const int n_in = sizeof sizes / sizeof sizes[0];
  const casadi_real* arg[{f}_SZ_ARG];
  casadi_real* res[{f}_SZ_RES];
  casadi_int* iw = malloc(sizeof(casadi_int) * ({f}_SZ_IW + 1));
  casadi_real* w = malloc(sizeof(casadi_real) * ({f}_SZ_W + 1));
  for (int i = 0; i < n_in; ++i) {{
    double* a = malloc(sizeof(double) * sizes[i]);
    if (fread(a, sizeof(double), sizes[i], fp) != (size_t)sizes[i]) return 2;
    arg[i] = a;
  }}
  fclose(fp);
  static const long out_sizes[] = {{{out_sizes}}};
  for (int i = 0; i < (int)(sizeof out_sizes / sizeof out_sizes[0]); ++i)
    res[i] = malloc(sizeof(double) * out_sizes[i]);
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  /* along a trajectory, as the Python driver: X_next back into X, the clock on */
  double* X = (double*)arg[0];
  double* t = (double*)arg[1];
  for (long k = 0; k < calls; ++k) {{
    {f}(arg, res, iw, w, 0);
    for (long i = 0; i < sizes[0]; ++i) X[i] = res[0][i];
    for (long j = 0; j < sizes[1]; ++j) t[j] += sizes[1] * {dt!r};
  }}
  clock_gettime(CLOCK_MONOTONIC, &t1);
  printf("%.9f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
  return 0;
}}
"""


def c_loop_seconds(sc: Scenario, workdir: Path, repeats: int = 1,
                   parallel: bool | None = None) -> tuple[float, int]:
    """Seconds for the block kernel driven by C over the run's steps; steps per block."""
    n, m = sc.n_followers, targets.log_every(sc)
    kernel = generate.swarm_kernel(n, m, METHODS["M1"],
                                   generate.topology_patterns(sc.schedule.topologies),
                                   parallel)
    f = kernel.functions[0]
    span = f.size_in(1)[1]
    calls = max(1, int(round(sc.t_final / sc.dt)) // span)
    folder = workdir / f"driver-{kernel.name}"
    kernel.write(workdir)
    src = Path(workdir) / kernel.name
    topo = sc.schedule.active(0.0)
    X0 = np.array(swarm.initial_function(n)(sc.initial.T))
    vals = {"X": X0, "t": np.arange(span) * sc.dt, "lp": leader_parameters(sc),
            "A": topo.A, "b": topo.b, "LH": np.linalg.cholesky(topo.H),
            "dist": np.zeros((5, n * span)), "D_off": sc.offsets.T,
            "prm": model_parameters(sc), "dt": np.array(sc.dt)}

    def nonzeros(i: int) -> bytes:
        sp, v = f.sparsity_in(i), np.asarray(vals[f.name_in(i)], dtype=float)
        rows, cols = sp.get_triplet()
        return np.reshape(v, f.size_in(i), order="F")[rows, cols].tobytes()

    blob = b"".join(nonzeros(i) for i in range(f.n_in()))
    folder.mkdir(exist_ok=True)
    (folder / "inputs.bin").write_bytes(blob)
    (folder / "driver.c").write_text(_DRIVER.format(
        name=kernel.name, f=f.name(), dt=float(sc.dt),
        sizes=", ".join(str(f.nnz_in(i)) for i in range(f.n_in())),
        out_sizes=", ".join(str(f.nnz_out(i)) for i in range(f.n_out()))))
    cc = build.find_compiler()
    subprocess.run([cc, *[x for x in build.CFLAGS if x not in ("-fPIC", "-shared")],
                    *kernel.cflags,
                    f"-I{src}", "driver.c", str(src / f"{kernel.name}.c"), "-o", "driver",
                    "-lm"], cwd=folder, check=True, capture_output=True)
    best = float("inf")
    for _ in range(repeats):
        out = subprocess.run([str(folder / "driver"), "inputs.bin", str(calls)],
                             cwd=folder, check=True, capture_output=True, text=True)
        best = min(best, float(out.stdout.strip()))
    return best, calls * span


def compile_stats(sc: Scenario, workdir: Path) -> dict:
    """Code generation and compile time of the scenario's kernels on a fresh cache."""
    t0 = time.perf_counter()
    kernels = targets.scenario_kernels(sc)
    srcs = [k.sources() for k in kernels]
    gen_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    built = [build.build_sources(k.name, s, workdir / "fresh-cache", build.find_compiler())
             for k, s in zip(kernels, srcs)]
    return {"codegen_s": gen_s, "compile_s": time.perf_counter() - t1,
            "code_bytes": {k.name: len(s[f"{k.name}.c"]) for k, s in zip(kernels, srcs)},
            "library_bytes": {k.name: b.library.stat().st_size
                              for k, b in zip(kernels, built)}}


def instructions_per_vehicle_step(n: int) -> int:
    """SX instructions of the expanded one-step function, per follower (N = 6 graph)."""
    return swarm.swarm_functions(n)["step"].expand().n_instructions() // n


def _table(rows: list[dict]) -> str:
    lines = [f"{'N':>5} {'backend':>7} {'sim s':>6} {'loop s':>8} {'s/sim s':>9} "
             f"{'veh-steps/s':>12} {'C speed-up':>10} {'Gop/s':>6}"]
    for r in rows:
        ratio, ops = r.get("c_speedup"), r.get("ops_per_s")
        lines.append(f"{r['n_followers']:>5} {r['backend']:>7} {r['sim_s']:>6g} "
                     f"{r['loop_s']:>8.3f} {r['wall_s_per_sim_s']:>9.4f} "
                     f"{r['vehicle_steps_per_s']:>12.4g} "
                     f"{'-' if ratio is None else format(ratio, '.1f') + 'x':>10} "
                     f"{'-' if ops is None else format(ops / 1e9, '.2f'):>6}")
    return "\n".join(lines)


def run(sizes: list[int], names: list[str], sim_s: float | None, repeats: int = 3,
        parallel: bool | None = None) -> dict:
    """All measurements as the JSON object (``rows`` and the rest)."""
    rows, extra = [], {}
    with tempfile.TemporaryDirectory(prefix="auvswarm-bench-") as tmp:
        work = Path(tmp)
        for n in sizes:
            sc = swarm_scenario(n, work)
            T = sim_s if sim_s is not None else DEFAULT_SIM_S.get(n, 1.0)
            sc = sc.with_overrides(t_final=T)
            if "c" in names:   # compile first: the first C run must not pay for it
                build.build(targets.scenario_kernels(sc, parallel=parallel)[0])
            # repeats for C only: its run is short, so a load spike would dominate it;
            # the interpreters run for seconds to minutes
            point = {b: _time_run(sc, b, repeats if b == "c" else 1, parallel) for b in names}
            if "c" in point:
                c = point["c"]
                for b, r in point.items():
                    r["c_speedup"] = r["loop_s"] / c["loop_s"]
                c_loop, steps = c_loop_seconds(sc.with_overrides(t_final=c["sim_s"]), work,
                                               repeats, parallel)
                c_loop *= c["steps"] / steps   # same number of steps as the run
                extra[f"n{n}"] = {"c_loop_s": c_loop,
                                  "python_driver_share": 1 - c_loop / c["loop_s"]}
            rows.extend(point.values())
        paper = load_scenario("paper-dy2")
        stats = compile_stats(paper, work) if "c" in names else {}
        if "c" in names and 6 in sizes and sim_s is None:
            # the first target: the whole paper run, setup included
            stats["paper_run_wall_s"] = min(
                simulate(paper, backend="c", progress=False).wall_time_s
                for _ in range(repeats))
    per_step = instructions_per_vehicle_step(6)
    for r in rows:
        if r["backend"] == "c":
            r["ops_per_s"] = per_step * r["vehicle_steps_per_s"]
    return {"rows": rows, "driver": extra, "paper_kernels": stats,
            "instructions_per_vehicle_step": per_step,
            "load_average": os.getloadavg(),
            "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                        "python": platform.python_version()}}


def check_sizes(sizes: list[int], sim_s: float | None) -> None:
    """Refuse, before any scenario is written, a size past the limits (sim/limits.py).

    Raises
    ------
    UsageError
        Naming ``--sizes``, the size and the allowed range or the memory estimate.
    """
    if sim_s is not None and not 0 < sim_s <= MAX_SIM_S:
        raise UsageError(f"--sim-seconds: must be a number in (0, {MAX_SIM_S:g}] s, got {sim_s}")
    for n in sizes:
        if not 1 <= n <= limits.MAX_FOLLOWERS:
            raise UsageError(f"--sizes: must be follower counts in 1..{limits.MAX_FOLLOWERS}, got {n}")
        t = sim_s if sim_s is not None else DEFAULT_SIM_S.get(n, 1.0)
        need = limits.run_bytes(n, int(t / BENCH_LOG_DT) + 1, 3)
        problem = limits.memory_problem(need, hint="bench fewer followers or fewer --sim-seconds")
        if problem is not None:
            raise UsageError(f"--sizes {n}: {problem}")


def main(args: argparse.Namespace) -> int:
    """Run the bench, print the table, write the JSON if asked."""
    check_sizes(args.sizes, args.sim_seconds)
    if "c" in args.backends and build.find_compiler() is None:
        print("auvswarm bench: no C compiler; timing the other backends only")
        args.backends = [b for b in args.backends if b != "c"]
    parallel = True if args.openmp else None
    result = run(args.sizes, args.backends, args.sim_seconds, args.repeats, parallel)
    result["openmp"] = args.openmp or os.environ.get("AUVSWARM_OPENMP") == "1"
    print(_table(result["rows"]))
    for key, d in result["driver"].items():
        print(f"{key}: same kernel from a C loop {d['c_loop_s']:.3f} s; "
              f"Python driver share {100 * d['python_driver_share']:.0f} %")
    st = result["paper_kernels"]
    if st:
        print(f"paper kernels: codegen {st['codegen_s']:.2f} s, compile "
              f"{st['compile_s']:.2f} s, C source {sum(st['code_bytes'].values()) / 1e3:.0f} kB")
    print(f"instructions per vehicle-step (SX, RK4): {result['instructions_per_vehicle_step']}")
    if "paper_run_wall_s" in st:
        print(f"paper-dy2, 100 s, backend c: {st['paper_run_wall_s']:.2f} s wall (setup included)")
    print(f"load average during the bench: {result['load_average'][0]:.2f}")
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
        print(f"wrote {path}")
    return 0
