"""The truth plant's generated kernel beside the 5-DOF kernel, per vehicle-step.

What ``auvswarm bench-deployed`` adds to its rows of the truth plant: for the prescribed
``paper-dy2`` (the 5-DOF swarm kernel), ``acoustic-6`` on the truth plant and
``remus-acoustic-6`` (the truth plant with its sensors, the navigation filter and the
onboard programs), one run each profiled with ``cProfile``, held to one core: the
seconds inside the generated kernel (the deployed kernel's calls through
codegen/binding.py, the prescribed one's ``SwarmKernel.run`` and ``outputs``), over the
run's vehicle-steps (followers × plant RK4 steps), and each over the prescribed
kernel's; and the seconds of stepping per vehicle-step of the same runs unprofiled (the
bench's medians), each over the 5-DOF run's. A kernel call is one C call, so the
profiler adds nothing inside it; the Python around the kernel (the network, the
recorder) is what the stepping adds to it.
"""
from __future__ import annotations

import cProfile
import pstats
from typing import Callable

from auvswarm.sim.tools.bench_threads import KERNEL, cores, seconds

#: The cases (bench_deployed's labels), the 5-DOF kernel's first.
CASES = ("paper-dy2 prescribed C", "acoustic-6 6dof C", "remus-acoustic-6 C")
#: The prescribed kernel's functions (file suffix, name), their cumulative time; the
#: deployed kernel's is ``bench_threads.KERNEL``'s own time (a C call).
PRESCRIBED = (("codegen/swarm_binding.py", "run"), ("codegen/swarm_binding.py", "outputs"))


def kernel_seconds(stepping_s: Callable[..., tuple[float, dict]], case: tuple
                   ) -> tuple[float, float, int]:
    """(seconds in the kernel, seconds of stepping (profiled), vehicle-steps) of one run
    of ``case`` by ``stepping_s`` (``bench_deployed.stepping_s`` and a case of its
    ``CASES`` less the label)."""
    prof = cProfile.Profile()
    with cores(1):
        prof.enable()
        stepping, info = stepping_s(*case)
        prof.disable()
    stats = pstats.Stats(prof)
    kernel = (seconds(stats, *KERNEL, own=True)
              + sum(seconds(stats, *f) for f in PRESCRIBED))
    return kernel, stepping, info["vehicle_steps"]


def run(stepping_s: Callable[..., tuple[float, dict]], cases: dict[str, tuple],
        stepping: dict[str, float]) -> dict:
    """For each of ``CASES`` in ``cases`` (label -> case, run by ``stepping_s``): the
    kernel's ns per vehicle-step (a profiled run), its share of the stepping (the
    unprofiled seconds ``stepping`` by label: the profiler slows the Python around
    the kernel) and both over the 5-DOF kernel's."""
    out = {}
    for label in CASES:
        if label not in cases or label not in stepping:
            continue
        kernel, _, steps = kernel_seconds(stepping_s, cases[label])
        out[label] = {"kernel_ns_per_vehicle_step": 1e9 * kernel / steps,
                      "stepping_ns_per_vehicle_step": 1e9 * stepping[label] / steps,
                      "kernel_share": kernel / stepping[label]}
    base = out.get(CASES[0])
    for v in out.values():
        if base is not None:
            v["kernel_vs_5dof"] = (v["kernel_ns_per_vehicle_step"]
                                   / base["kernel_ns_per_vehicle_step"])
            v["stepping_vs_5dof"] = (v["stepping_ns_per_vehicle_step"]
                                     / base["stepping_ns_per_vehicle_step"])
    return out


def lines(result: dict) -> list[str]:
    """The table rows of ``run``'s result."""
    return [f"  {label:28s} kernel {v['kernel_ns_per_vehicle_step']:7.0f} ns/vehicle-step "
            f"({100 * v['kernel_share']:4.0f} % of the stepping), "
            f"{v.get('kernel_vs_5dof', float('nan')):5.2f}x the 5-DOF kernel's; stepping "
            f"{v.get('stepping_vs_5dof', float('nan')):5.2f}x" for label, v in result.items()]
