"""``auvswarm bench``: the swarm kernel and the backends side by side, in one run.

Two kinds of point:

* **kernel** (C only, N = 6 … 10,000): the swarm kernel (codegen/swarm_kernel.py) on a
  lattice of N followers with the paper's vehicle, gains and log step, a chain graph
  with a leader link every 10 followers, called in blocks as the runner calls it (the
  log every m steps included). Vehicle-steps per second of the median of ``repeats``
  timed blocks; the cost per vehicle-step relative to N = 6.
* **run** (c, casadi, numpy; N ≤ ``RUN_MAX``): a short logged ``simulate`` of the same
  swarm (the paper itself at N = 6); loop time without the set-up; C / NumPy and
  C / CasADi ratios per N.
* **scenario** (with ``--threads``): ``swarm-10000`` run whole for 5 s (its draws, its
  log, the adaptive threads), idle and with the other core busy: its real-time factor.

The roofline (sim/tools/roofline.py), a lower bound on the time of a vehicle-step: the
larger of the compute bound (the operations of the kernel's emitted loops at their best
measured throughput; SIMD with the kernel's flags and libmvec, or scalar, where a
fraction above 1 is what the vectors win) and the memory bound (the bytes those loops
read or write at the best read rate of a buffer the size of the kernel's work buffer).
The fraction reached is at most 1 but for timing noise.
"""
from __future__ import annotations

import contextlib
import ctypes
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import yaml

from auvswarm.codegen import build, calibrate, swarm_binding, swarm_kernel
from auvswarm.model import swarm
from auvswarm.model.registry import METHODS
from auvswarm.sim import limits
from auvswarm.sim.loop.disturbance import Disturbance
from auvswarm.sim.loop.runner import leader_parameters, model_parameters, simulate
from auvswarm.sim.scenario import Scenario, load_scenario
from auvswarm.sim.tools import roofline

#: Simulated seconds of a kernel point (N -> T); larger N, fewer seconds.
KERNEL_SIM_S = {6: 20.0, 60: 5.0, 600: 1.0, 6000: 0.2, 10000: 0.2}
#: Simulated seconds of a run point at N for the interpreters (slow) and for C.
RUN_SIM_S = {6: 2.0, 60: 0.5, 600: 0.1}
C_RUN_SIM_S = {6: 20.0, 60: 5.0, 600: 1.0}
#: Largest N of the run points (the interpreters' dense coupling is O(N²)).
RUN_MAX = 600
#: The log step of the bench scenarios (paper-dy2's).
BENCH_LOG_DT = 0.01
#: The longest bench run (paper-dy2's horizon: 100 s).
MAX_SIM_S = 100.0
#: The fewest followers timed on threads (below, a step is too short to share).
THREADS_MIN = 600
#: The most followers of a kernel point (no scenario is built for it).
MAX_KERNEL_FOLLOWERS = 10_000


def lattice(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(initial poses 5 × N, offsets 3 × N): rows of 10 followers behind the leader."""
    row, col = np.divmod(np.arange(n), 10)
    d = np.stack([-3.0 * (row + 1), 3.0 * (col - 4.5), np.zeros(n)])
    pose = np.stack([d[0] + 1.0, 10.0 + d[1] - 1.0, np.full(n, 5.0), np.full(n, 0.1),
                     np.zeros(n)])
    return pose, d


def chain(n: int, shift: int = 0) -> tuple[sp.csr_matrix, np.ndarray]:
    """A chain graph, with a leader link every 10 followers from ``shift``."""
    A = sp.diags([np.ones(n - 1), np.ones(n - 1)], [1, -1], format="csr")
    b = np.zeros(n)
    b[shift % max(n, 1)::10] = 1.0
    return A, b


def swarm_scenario(n: int, workdir: Path) -> Scenario:
    """The paper for n = 6, else the lattice swarm of ``lattice`` and ``chain`` graphs
    (G2 with its leader links shifted by 5, G3 closed into a ring), switching every 5 s."""
    if n == 6:
        return load_scenario("paper-dy2")
    pose, d = lattice(n)
    followers = [{"initial": pose[:, i].tolist(), "offset": d[:, i].tolist()}
                 for i in range(n)]
    edges = [[i, i + 1] for i in range(1, n)]
    graphs = {"G1": {"leader": list(range(1, n + 1, 10)), "edges": edges},
              "G2": {"leader": list(range(5, n + 1, 10)), "edges": edges},
              "G3": {"leader": list(range(1, n + 1, 10)), "edges": edges + [[n, 1]]}}
    raw = {"base": "paper-dy2", "name": f"bench-n{n}", "followers": followers,
           "topology": {"graphs": graphs,
                        "schedule": [{"graph": g, "duration": 5.0} for g in graphs],
                        "repeat": True, "dwell_min": 5.0}}
    path = workdir / f"bench-n{n}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return load_scenario(str(path))


def kernel_point(n: int, library: Path, sim_s: float, repeats: int, threads: int = 1,
                 adaptive: bool = False) -> dict:
    """Vehicle-steps per second of the kernel at N = n (median of ``repeats`` blocks);
    ``threads``, ``adaptive``: as ``swarm_binding.SwarmKernel``'s."""
    paper = load_scenario("paper-dy2")
    pose, d = lattice(n)
    m = max(1, int(round(BENCH_LOG_DT / paper.dt)))
    k = swarm_binding.SwarmKernel(library, n, leader_parameters(paper), d,
                                  model_parameters(paper), threads, adaptive)
    t0 = time.perf_counter()
    k.use(swarm_binding.Graph.of(*chain(n)))
    graph_s = time.perf_counter() - t0
    X = np.array(swarm.initial_function(n)(pose))
    L = max(1, int(round(sim_s / paper.dt)) // m)
    ts = paper.dt * np.arange(L * m)
    rows = Disturbance.of(paper).index(ts)     # the paper's draws, each held two steps
    ds = np.zeros((rows[-1] + 1, k.meta["ndist"], n))
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        X = k.run(X, ts, ds, rows, L, m, paper.dt)[0]
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    loop_s = statistics.median(wall)
    work = ctypes.CDLL(str(library)).auvswarm_work
    work.restype, work.argtypes = ctypes.c_longlong, [ctypes.c_longlong]
    return {"n_followers": n, "steps": L * m, "loop_s": loop_s, "graph_setup_s": graph_s,
            "work_bytes": 8 * work(n),
            "vehicle_steps_per_s": L * m * n / loop_s,
            "ns_per_vehicle_step": 1e9 * loop_s / (L * m * n),
            # the process's CPU time: what a loaded machine's time slicing does not add
            "cpu_ns_per_vehicle_step": 1e9 * statistics.median(cpu) / (L * m * n),
            "real_time_factor": L * m * paper.dt / loop_s,
            "steps_serial_threaded": k.thread_steps()}


#: The thread modes of ``thread_points``: (threads, adaptive).
THREAD_MODES = {"serial": (1, False), "threads2": (2, False), "adaptive2": (2, True)}


@contextlib.contextmanager
def busy_core(busy: bool) -> Iterator[None]:
    """With ``busy``, a busy loop in another process for the block's length (it takes a
    core of the two); else nothing."""
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    try:
        yield
    finally:
        if hog is not None:
            hog.kill()
            hog.wait()


def thread_points(sizes: list[int], sim_s: float | None, repeats: int) -> list[dict]:
    """Serial, two threads and the adaptive choice of two (swarm_binding.SwarmKernel) at
    each N, idle and with a busy loop on another core: side by side, ``repeats`` rounds
    of one block each mode, medians (speed-up = serial time / the mode's time)."""
    library = build.build(swarm_kernel.swarm_kernel(METHODS["M1"])).library
    rows = []
    for busy in (False, True):
        with busy_core(busy):
            for n in (n for n in sizes if n >= THREADS_MIN):
                T = sim_s or KERNEL_SIM_S.get(n, 0.2)
                got: dict[str, list[dict]] = {k: [] for k in THREAD_MODES}
                for _ in range(repeats):
                    for mode, (th, adaptive) in THREAD_MODES.items():
                        got[mode].append(kernel_point(n, library, T, 1, th, adaptive))
                ns = {k: statistics.median(r["ns_per_vehicle_step"] for r in v)
                      for k, v in got.items()}
                rows.append({"n_followers": n, "busy_core": busy,
                             **{f"{k}_ns": v for k, v in ns.items()},
                             "speedup": ns["serial"] / ns["threads2"],
                             "adaptive_speedup": ns["serial"] / ns["adaptive2"],
                             "adaptive_steps_serial_threaded":
                                 got["adaptive2"][-1]["steps_serial_threaded"],
                             "adaptive_real_time_factor": statistics.median(
                                 r["real_time_factor"] for r in got["adaptive2"])})
    return rows


#: The scenario timed whole with ``--threads`` (its draws, log and adaptive threads), and
#: its simulated seconds.
REAL_TIME_SCENARIO, REAL_TIME_SIM_S = "swarm-10000", 5.0


def scenario_points(name: str = REAL_TIME_SCENARIO, sim_s: float = REAL_TIME_SIM_S
                    ) -> list[dict]:
    """The prescribed run of ``name`` on the C backend as a run steps it (two threads,
    the adaptive choice), idle and with a busy loop on another core: its loop's
    real-time factor (simulated seconds per second of stepping, set-up apart)."""
    sc = load_scenario(name).with_overrides(t_final=sim_s)
    rows = []
    for busy in (False, True):
        with busy_core(busy):
            r = simulate(sc, backend="c", progress=False)
        loop_s = r.wall_time_s - r.setup_time_s
        rows.append({"scenario": name, "n_followers": sc.n_followers, "busy_core": busy,
                     "sim_s": sim_s, "setup_s": r.setup_time_s, "loop_s": loop_s,
                     "real_time_factor": sim_s / loop_s})
    return rows


def run_point(sc: Scenario, backend: str) -> dict:
    """A logged run's loop time (set-up apart), after a short warm-up run."""
    simulate(sc.with_overrides(t_final=10 * sc.dt), backend=backend, progress=False)
    r = simulate(sc, backend=backend, progress=False)
    steps = int(round(sc.t_final / sc.dt))
    loop_s = max(r.wall_time_s - r.setup_time_s, 1e-9)
    return {"backend": backend, "n_followers": sc.n_followers, "sim_s": sc.t_final,
            "steps": steps, "setup_s": r.setup_time_s, "loop_s": loop_s,
            "vehicle_steps_per_s": steps * sc.n_followers / loop_s,
            "diverged": r.divergence is not None}


def _table(kernel_rows: list[dict], run_rows: list[dict]) -> str:
    base = next((r["ns_per_vehicle_step"] for r in kernel_rows if r["n_followers"] == 6), None)
    lines = [f"{'N':>6} {'veh-steps/s':>12} {'ns/veh-step':>11} {'CPU ns':>7} {'vs N=6':>7} "
             f"{'x real time':>11}"]
    for r in kernel_rows:
        rel = "-" if base is None else f"{r['ns_per_vehicle_step'] / base:.2f}"
        lines.append(f"{r['n_followers']:>6} {r['vehicle_steps_per_s']:>12.4g} "
                     f"{r['ns_per_vehicle_step']:>11.0f} {r['cpu_ns_per_vehicle_step']:>7.0f} "
                     f"{rel:>7} {r['real_time_factor']:>11.2f}")
    lines.append(f"\n{'N':>6} {'backend':>7} {'loop s':>8} {'veh-steps/s':>12} {'C speed-up':>10}")
    for r in run_rows:
        ratio = r.get("c_speedup")
        lines.append(f"{r['n_followers']:>6} {r['backend']:>7} {r['loop_s']:>8.3f} "
                     f"{r['vehicle_steps_per_s']:>12.4g} "
                     f"{'-' if ratio is None else format(ratio, '.1f') + 'x':>10}")
    return "\n".join(lines)


def _run_points(sizes: list[int], names: list[str], sim_s: float | None, work: Path
                ) -> list[dict]:
    rows = []
    for n in (n for n in sizes if n <= RUN_MAX):
        sc = swarm_scenario(n, work)
        point = {b: run_point(sc.with_overrides(t_final=sim_s or (
            C_RUN_SIM_S if b == "c" else RUN_SIM_S)[n if n in RUN_SIM_S else 600]), b)
            for b in names}
        if "c" in point:
            for r in point.values():
                r["c_speedup"] = point["c"]["vehicle_steps_per_s"] / r["vehicle_steps_per_s"]
        rows.extend(point.values())
    return rows


def run(sizes: list[int], names: list[str], sim_s: float | None, repeats: int = 3,
        threads: bool = False) -> dict:
    """All measurements as the JSON object (``threads``: also two threads vs serial)."""
    out: dict = {"kernel": [], "runs": [], "load_average": os.getloadavg(),
                 "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                             "python": platform.python_version()}}
    with tempfile.TemporaryDirectory(prefix="auvswarm-bench-") as tmp:
        work = Path(tmp)
        if "c" in names:
            t0 = time.perf_counter()
            library = build.build(swarm_kernel.swarm_kernel(METHODS["M1"])).library
            out["kernel_build_s"] = time.perf_counter() - t0
            before = calibrate.costs(work)   # and after: the machine's best of the two
            out["kernel"] = [kernel_point(n, library, sim_s or KERNEL_SIM_S.get(n, 0.2),
                                          repeats) for n in sizes]
            counts = roofline.operations_per_vehicle_step(2)
            costs = calibrate.lowest(before, calibrate.costs(work))
            roof = roofline.bound(counts, costs)
            moved = roofline.bytes_per_vehicle_step(2)
            rates = calibrate.bandwidth(work, sorted({r["work_bytes"] for r in out["kernel"]}))
            out["roofline"] = {"operations_per_vehicle_step": dict(counts),
                               "cost_per_element_s": costs, "seconds_per_vehicle_step": roof,
                               "bytes_per_vehicle_step": moved,
                               "read_bytes_per_s": {str(k): v for k, v in rates.items()}}
            for r in out["kernel"]:
                roofline.fractions(r, roof, roofline.memory_bound(moved, r["work_bytes"], rates))
            if threads:
                out["threads"] = thread_points(sizes, sim_s, repeats)
                out["scenario"] = scenario_points()
        out["runs"] = _run_points(sizes, names, sim_s, work)
    return out


def size_problem(sizes: list[int], sim_s: float | None) -> str | None:
    """Why a size or a duration is past the limits (None if none is), checked before
    anything runs: the message names ``--sizes`` or ``--sim-seconds`` and what is allowed."""
    if sim_s is not None and not 0 < sim_s <= MAX_SIM_S:
        return f"--sim-seconds: must be a number in (0, {MAX_SIM_S:g}] s, got {sim_s}"
    for n in sizes:
        if not 1 <= n <= MAX_KERNEL_FOLLOWERS:
            return f"--sizes: must be follower counts in 1..{MAX_KERNEL_FOLLOWERS}, got {n}"
        t = sim_s if sim_s is not None else KERNEL_SIM_S.get(n, 0.2)
        need = limits.run_bytes(n, int(t / BENCH_LOG_DT) + 1, 0)
        problem = limits.memory_problem(need, hint="bench fewer followers or fewer --sim-seconds")
        if problem is not None:
            return f"--sizes {n}: {problem}"
    return None


def print_result(result: dict) -> None:
    """The tables of ``run``'s result, and the roofline's and the threads' lines."""
    print(_table(result["kernel"], result["runs"]))
    roof = result.get("roofline")
    if roof:
        sec = roof["seconds_per_vehicle_step"]
        print(f"\nroofline (a lower bound, the larger of: the loop bodies' operations at their "
              f"best measured throughput, SIMD {1e9 * sec['simd']:.0f} ns/veh-step, scalar "
              f"{1e9 * sec['scalar']:.0f} ns/veh-step; their {roof['bytes_per_vehicle_step']:.0f}"
              f" bytes at the best read rate of the work buffer's size)")
        for r in result["kernel"]:
            fr, fc, b = r["roofline_fraction"], r["roofline_fraction_cpu"], r["roofline_s"]
            print(f"N = {r['n_followers']}: roofline {1e9 * b['simd']:.0f} ns (memory "
                  f"{1e9 * b['memory']:.0f} ns, {r['work_bytes'] / 2**20:.1f} MiB); "
                  f"{100 * fr['simd']:.0f} % of the SIMD roofline reached, "
                  f"{100 * fr['scalar']:.0f} % of the scalar one (of the CPU time: "
                  f"{100 * fc['simd']:.0f} %, {100 * fc['scalar']:.0f} %)")
    for r in result.get("threads", []):
        print(f"N = {r['n_followers']}{', other core busy' if r['busy_core'] else ', idle'}: "
              f"2 threads {r['speedup']:.2f}x serial, adaptive {r['adaptive_speedup']:.2f}x "
              f"({r['adaptive2_ns']:.0f} / {r['threads2_ns']:.0f} / {r['serial_ns']:.0f} "
              f"ns/veh-step adaptive / 2 threads / serial; adaptive steps serial, threaded "
              f"{tuple(r['adaptive_steps_serial_threaded'])}; real time x"
              f"{r['adaptive_real_time_factor']:.2f} adaptive)")
    for r in result.get("scenario", []):
        print(f"{r['scenario']} ({r['n_followers']} followers, {r['sim_s']:g} s simulated, "
              f"{'other core busy' if r['busy_core'] else 'idle'}): stepping "
              f"{r['loop_s']:.2f} s, {r['real_time_factor']:.2f}x real time on two threads "
              f"(set-up {r['setup_s']:.2f} s)")
    print(f"load average during the bench: {result['load_average'][0]:.2f}")


def report(sizes: list[int], backends: list[str], sim_s: float | None = None,
           repeats: int = 5, threads: bool = False, json_path: str | None = None) -> dict:
    """Run the bench (without C where no compiler is found), print the tables and write
    the JSON to ``json_path`` if given; returns ``run``'s result."""
    if "c" in backends and build.find_compiler() is None:
        warnings.warn("bench: no C compiler; timing the other backends only", stacklevel=2)
        backends = [b for b in backends if b != "c"]
    result = run(sizes, backends, sim_s, repeats, threads)
    print_result(result)
    if json_path:
        path = Path(json_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
        print(f"wrote {path}")
    return result
