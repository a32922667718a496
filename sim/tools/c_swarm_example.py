"""The standalone swarm of c_example/swarm.c: its inputs and the Python driver's run.

The C program (plain cc, no Python) runs N followers of ``paper-dy2-deployed`` as
deployed: each calls its onboard program (generated/follower_program_method1) at every
control tick, the messages are exchanged through a C array over the graph active at
the start (every tick, no delay, no loss), and each vehicle's plant advances over the
tick (generated/plant_step_paper_5dof_m2), with the committed program's prediction. ``record`` writes what the program needs
(initial state, graph, parameters, the disturbance of every plant step) and
``reference`` is the same run by the Python driver (sim/loop/deployed.py, the generated
blocks), whose states the test compares with the C program's.

Run ``auvswarm c-inputs swarm OUT.h`` to write the inputs as a C header.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from auvswarm.model import onboard, recovery, swarm
from auvswarm.sim.tools.c_example import c_array, write_header
from auvswarm.sim.loop.deployed import control_period, prepare
from auvswarm.sim.loop.runner import leader_parameters, model_parameters, resolve_method, simulate
from auvswarm.sim.scenario import Scenario, load_scenario

SCENARIO, TICKS = "paper-dy2-deployed", 200


def scenario(ticks: int = TICKS) -> Scenario:
    """``SCENARIO`` over ``ticks`` control ticks (within its first graph's dwell), with
    the prediction of the committed program (codegen/deployed_kernels.py's ``program_kernel``)."""
    sc = load_scenario(SCENARIO).with_settings({"comms.predict": True})
    return sc.with_overrides(t_final=ticks * control_period(sc))


def record(ticks: int = TICKS) -> dict[str, np.ndarray]:
    """The C program's inputs: sizes, constants, the initial state, the graph (edges
    in the network's order) and the disturbance of every plant step."""
    sc = scenario(ticks)
    n, method = sc.n_followers, "M1"
    prm, lp = model_parameters(sc), leader_parameters(sc)
    prep = prepare(sc, resolve_method(method), swarm.PLANT, prm, lp, "casadi")
    loop = prep.loop
    A, b = sc.schedule.active(0.0).adjacency, sc.schedule.active(0.0).b
    src, dst = A.nonzero()      # the schedule link model's order (sim/comms/links.py)
    X0 = np.array(swarm.initial_function(n)(np.asarray(sc.initial, dtype=float).T))
    dist = loop.disturbances(0, ticks)        # (rows, ticks·N·m), tick, follower, step
    return {"n": np.array([n]), "m": np.array([loop.m]), "ticks": np.array([ticks]),
            "T": np.array([loop.T]), "prm": prm, "lp": lp, "D_off": sc.offsets.T.copy(),
            "X0": X0, "src": src, "dst": dst, "leader": np.flatnonzero(np.asarray(b)),
            "dist": dist, "rec": recovery.settings_vector()}


def reference(ticks: int = TICKS) -> np.ndarray:
    """The Python driver's swarm state after each tick, (ticks, N, NXF)."""
    r = simulate(scenario(ticks), backend="c", progress=False, keep_state=True)
    return r.log["X"][1:]


def header(data: dict[str, np.ndarray]) -> str:
    """The inputs as a C header."""
    sizes = {"N": data["n"][0], "M": data["m"][0], "TICKS": data["ticks"][0],
             "NXF": data["X0"].shape[0], "NX": swarm.PLANT.nx, "NRX": onboard.NRX,
             "NMSG": onboard.NMSG, "NLEAD": onboard.NLEADER_MSG, "NDIST": data["dist"].shape[0],
             "NEDGES": len(data["src"]), "NLEADER": len(data["leader"]),
             "RX_DEG": onboard.rx_offset("deg"), "RX_B": onboard.rx_offset("b"),
             "RX_MSG": onboard.rx_offset("eta"), "RX_LEADER": onboard.rx_offset("p0")}
    out = [f"/* Inputs of the standalone swarm, written by `auvswarm c-inputs swarm` "
           f"from {SCENARIO}. */\n"]
    out += [f"#define {k} {int(v)}\n" for k, v in sizes.items()]
    out.append(c_array("in_T", data["T"]))
    for key in ("prm", "lp", "D_off", "dist", "rec"):      # column-major, as CasADi reads them
        out.append(c_array(f"in_{key}", np.asarray(data[key]).ravel(order="F")))
    out.append(c_array("in_X0", data["X0"].ravel(order="F")))
    for key in ("src", "dst", "leader"):
        vals = ", ".join(str(int(v)) for v in data[key]) or "0"
        out.append(f"static const int in_{key}[{max(len(data[key]), 1)}] = {{{vals}}};\n")
    return "".join(out)


def write_inputs(path: Path) -> Path:
    """Record the inputs and write them as the C header ``path``; returns the path."""
    return write_header(path, header(record()))
