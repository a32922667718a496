"""The roofline of ``auvswarm bench`` (sim/tools/bench.py): lower bounds on the time of
a vehicle-step of the swarm kernel, from its emitted loops (codegen/calibrate.py).

* *compute*: the operations one vehicle runs in the loops, by class, each priced at its
  best measured throughput (``bound``);
* *memory*: the bytes of a vehicle's array elements the loops read or write over the
  best read rate of a buffer the size of the kernel's work buffer (``memory_bound``).

The roofline is the larger of the two (``fractions``).
"""
from __future__ import annotations

import re
from collections import Counter

from auvswarm.codegen import calibrate, swarm_kernel
from auvswarm.model import kernels
from auvswarm.model.registry import METHODS


def _weighted_loops(m: int, degree: float) -> list[tuple[str, str, float]]:
    """(name, C text, runs per vehicle-step) of each of the kernel's emitted loops: the
    rates, projections and the last rows of rk4 once a step, the first rate of a logged
    step with the log's outputs in one loop (k_rhs_out) once every ``m`` steps and k_rhs
    in the other steps, the edge term ``degree`` times a sum and a sum for each rate but
    the log's (k_outputs: only for the outputs without a step; k_leader, k_times: once a
    step for the whole swarm; weight 0)."""
    src = swarm_kernel.swarm_kernel(METHODS["M1"]).sources()["swarm_method1.c"].decode()
    loops = {m_.group(1): part.split("\n}\n", 1)[0]
             for part in re.split(r"\n(?=static (?:inline )?void k_)", src)
             if (m_ := re.match(r"static (?:inline )?void k_(\w+)", part))}
    stages = 1 + sum(k.startswith("rate") for k in loops)   # k_rhs, then k_rate1..
    weights = {"rhs": 1.0 - 1.0 / m, "rhs_out": 1.0 / m, "rk4_eta": 1.0, "sample": 1.0,
               "edge": stages * degree}
    return [(key, text, weights.get(key, 1.0 if key.startswith(("rate", "proj")) else 0.0))
            for key, text in loops.items()]


def operations_per_vehicle_step(m: int, degree: float = 2.0) -> Counter:
    """The operations one vehicle runs in a step, by class: the kernel's emitted loops
    (``calibrate.loop_operations``), each as often as a step runs it."""
    counts: Counter = Counter()
    for _, text, w in _weighted_loops(m, degree):
        for cls, c in calibrate.loop_operations(text).items():
            counts[cls] += w * c
    return counts


def bytes_per_vehicle_step(m: int, degree: float = 2.0) -> float:
    """The bytes of one vehicle's array elements that a step's emitted loops read or
    write (``calibrate.loop_bytes``), each loop as often as a step runs it; the edge
    term's once a sum, not once an edge (a neighbour's rows are its own vehicle's)."""
    total = 0.0
    for key, text, w in _weighted_loops(m, degree):
        if key == "edge":   # the edge's own rows (x_i) and its sum, once a sum
            rows = set(re.findall(r"i0\[AUVSWARM_AT\([^)]*, i\)\]", text))
            total += w / degree * 8 * (len(rows) + sum(kernels.SUM_ROWS))
        else:
            total += w * calibrate.loop_bytes(text)
    return total


def bound(counts: Counter, costs: dict[str, dict[str, float]]) -> dict[str, float]:
    """Seconds per vehicle-step of ``counts`` at each build's per-element costs."""
    return {build_name: sum(c * per[cls] for cls, c in counts.items() if cls in per)
            for build_name, per in costs.items()}


def memory_bound(byte_count: float, work_bytes: int, rates: dict[int, float]) -> float:
    """Seconds per vehicle-step to move ``byte_count`` bytes at the read rate measured
    for a buffer of ``work_bytes`` (``rates``: ``calibrate.bandwidth``'s)."""
    return byte_count / rates[work_bytes]


def fractions(row: dict, roof: dict[str, float], memory_s: float) -> None:
    """Into a kernel point's ``row``: its bounds (compute, memory, the larger) and the
    fraction of each build's roofline (the larger of its compute bound and the memory
    bound) that its wall time and its CPU time reach."""
    limit = {k: max(v, memory_s) for k, v in roof.items()}
    row["roofline_s"] = {"compute_simd": roof["simd"], "memory": memory_s,
                         "simd": limit["simd"], "scalar": limit["scalar"]}
    for key, ns in (("roofline_fraction", "ns_per_vehicle_step"),
                    ("roofline_fraction_cpu", "cpu_ns_per_vehicle_step")):
        row[key] = {k: v / (1e-9 * row[ns]) for k, v in limit.items()}
