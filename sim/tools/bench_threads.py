"""The deployed kernel on one thread and on k, side by side (``bench-deployed --threads K``).

``swarm-1000-comms`` (its 100 s, or ``t_final``) run whole at 1 and at k threads
(``simulate(threads=...)``), each held to as many of the process's cores as it has
threads (``cores``): a warm-up of each (builds the kernels), then
``repeats`` rounds alternating the two, so that a change of the machine's load falls on
both. For each: the median seconds of stepping, the real-time factor (simulated over
stepping seconds) and the ratio of the medians; then one profiled run of each
(``cProfile``: the Python of the loop, the C calls timed as the binding's calls) that
splits the stepping into the generated kernel (the blocks and the messages) and the
Python around it: the engine's copies in and out, the network (sim/comms/network.py's
``send`` and ``deliver``), the recorder and the rest of the loop. With the one-thread
split, Amdahl's law bounds what k threads can give (the kernel's share divided by k, the
Python's not), and what it takes to reach ``TARGET`` times real time.
"""
from __future__ import annotations

import contextlib
import cProfile
import os
import pstats
import statistics
import time

from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario

#: The scenario timed.
SCENARIO = "swarm-1000-comms"
#: The real-time factor asked for.
TARGET = 10.0
#: The parts of the stepping: (label, file suffix, function name) of the functions whose
#: cumulative time is the part (the kernel's: its own time in the binding's call).
PARTS = (("engine", "sim/loop/engines.py", "block"),
         ("engine", "sim/loop/engines.py", "message"),
         ("network", "sim/comms/network.py", "send"),
         ("network", "sim/comms/network.py", "deliver"),
         ("recorder", "sim/loop/deployed.py", "_record"))
KERNEL = ("codegen/binding.py", "__call__")


@contextlib.contextmanager
def cores(k: int):
    """The process (and the threads it starts meanwhile: the prescribed kernel's
    helpers, codegen/swarm_pool.c, a threaded deployed kernel's, codegen/sil_driver.c) held
    to k of its cores (all where it has fewer), where the system allows."""
    if not hasattr(os, "sched_setaffinity"):
        yield
        return
    mine = os.sched_getaffinity(0)
    os.sched_setaffinity(0, set(sorted(mine)[:k]))
    try:
        yield
    finally:
        os.sched_setaffinity(0, mine)


def one_run(threads: int, t_final: float | None = None, profile: bool = False
            ) -> tuple[float, dict]:
    """Seconds of stepping of one run of ``SCENARIO`` on ``threads`` threads, and its
    CPU seconds, horizon and, with ``profile``, the split of its stepping (``split``)."""
    sc = load_scenario(SCENARIO)
    if t_final is not None:
        sc = sc.replace(t_final=t_final)
    prof = cProfile.Profile() if profile else None
    cpu = time.process_time()
    with cores(threads):
        if prof is not None:
            prof.enable()
        r = simulate(sc, progress=False, threads=threads)
        if prof is not None:
            prof.disable()
    stepping = r.wall_time_s - r.setup_time_s
    info = {"cpu_s": time.process_time() - cpu, "t_final": sc.t_final}
    if prof is not None:
        info["split_s"] = split(pstats.Stats(prof), stepping)
    return stepping, info


def seconds(stats: pstats.Stats, suffix: str, name: str, own: bool = False) -> float:
    """The profiled seconds of the functions ``name`` of the files ending in ``suffix``:
    their own time (``own``) or their cumulative time."""
    return sum(v[2] if own else v[3] for (f, _, fn), v in stats.stats.items()
               if fn == name and f.replace(os.sep, "/").endswith(suffix))


def split(stats: pstats.Stats, stepping: float) -> dict[str, float]:
    """The stepping's seconds by part: ``kernel`` (the binding's calls), ``engine`` (the
    engine's calls less the kernel's), ``network``, ``recorder`` and ``loop`` (the
    rest of the stepping)."""
    out = {"kernel": seconds(stats, *KERNEL, own=True)}
    for label, suffix, name in PARTS:
        out[label] = out.get(label, 0.0) + seconds(stats, suffix, name)
    out["engine"] -= out["kernel"]
    out["loop"] = stepping - sum(out.values())
    return out


def amdahl(split_s: dict[str, float], threads: int, rtf: float) -> dict[str, float]:
    """What ``threads`` threads can give by Amdahl's law, from a one-thread split: the
    kernel's share p, the bound 1 / (1 − p + p / k) on the speed-up and the real-time
    factor it allows, and the speed-up and the kernel share that ``TARGET`` needs."""
    total = sum(split_s.values())
    p = split_s["kernel"] / total
    bound = 1.0 / (1.0 - p + p / threads)
    need = TARGET / rtf
    return {"kernel_share": p, "speedup_bound": bound, "rtf_bound": rtf * bound,
            "speedup_needed": need, "speedup_bound_all_threads": 1.0 / (1.0 - p),
            # the kernel's share that ``need`` asks for on k threads: 1 - p + p/k = 1/need
            "kernel_share_needed": (1.0 - 1.0 / need) / (1.0 - 1.0 / threads)}


def run(threads: int = 2, repeats: int = 3, t_final: float | None = None) -> dict:
    """1 and ``threads`` threads side by side (the module's docstring), as a dict."""
    counts = (1, threads)
    for k in counts:           # warm-up: builds or loads each kernel
        one_run(k, t_final)
    times: dict[int, list[float]] = {k: [] for k in counts}
    cpu: dict[int, list[float]] = {k: [] for k in counts}
    for _ in range(repeats):
        for k in counts:
            s, info = one_run(k, t_final)
            times[k].append(s)
            cpu[k].append(info["cpu_s"])
    horizon = info["t_final"]
    med = {k: statistics.median(v) for k, v in times.items()}
    profiles = {k: one_run(k, t_final, profile=True) for k in counts}
    rtf = {k: horizon / med[k] for k in counts}
    return {"scenario": SCENARIO, "t_final": horizon, "threads": counts,
            "load_average": os.getloadavg(), "repeats": repeats,
            "stepping_s": {str(k): med[k] for k in counts},
            "runs_s": {str(k): v for k, v in times.items()},
            "cpu_s": {str(k): statistics.median(v) for k, v in cpu.items()},
            "real_time_factor": {str(k): rtf[k] for k in counts},
            "ratio": med[1] / med[threads],
            "profiled_stepping_s": {str(k): p[0] for k, p in profiles.items()},
            "split_s": {str(k): p[1]["split_s"] for k, p in profiles.items()},
            "amdahl": amdahl(profiles[1][1]["split_s"], threads, rtf[1])}


def lines(res: dict) -> list[str]:
    """The printed lines of ``run``'s result."""
    k = res["threads"][-1]
    out = [f"{res['scenario']} ({res['t_final']:.0f} s), 1 and {k} threads, median of "
           f"{res['repeats']} alternating runs; load average {res['load_average'][0]:.2f}"]
    for t in map(str, res["threads"]):
        out.append(f"  {t} thread(s): {res['stepping_s'][t]:8.2f} s of stepping, "
                   f"{res['real_time_factor'][t]:5.2f}x real time "
                   f"({res['cpu_s'][t]:.2f} s of CPU for the whole run)")
    out.append(f"  {k} threads / 1: {res['ratio']:.2f}x faster")
    for t in map(str, res["threads"]):
        s = res["split_s"][t]
        total = sum(s.values())
        out.append(f"  profiled, {t} thread(s): " + ", ".join(
            f"{name} {v:.2f} s ({100 * v / total:.0f} %)" for name, v in s.items()))
    a = res["amdahl"]
    out.append(f"  Amdahl: kernel share {100 * a['kernel_share']:.0f} % on one thread; {k} "
               f"threads at best {a['speedup_bound']:.2f}x ({a['rtf_bound']:.1f}x real "
               f"time), any number {a['speedup_bound_all_threads']:.2f}x; {TARGET:.0f}x "
               f"real time needs {a['speedup_needed']:.2f}x, a kernel share of "
               f"{100 * a['kernel_share_needed']:.0f} % on {k} threads"
               + (" (over 100 %: out of reach by threads alone)"
                  if a["kernel_share_needed"] > 1 else ""))
    return out
