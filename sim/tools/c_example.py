"""Inputs for the standalone C example, recorded from a Python run, and its reference.

``record`` runs the swarm (CasADi interpreter) for a few steps of paper-dy2 and keeps,
for one follower, exactly what its computer would receive at each step: its attitude,
its neighbours' summed messages (η̂_j and dη̂_j/dt), relative positions, degree, leader
link and the leader's message. The C program (c_example/main.c) starts from the
follower's initial controller state and advances it with ``c_next`` of the onboard
kernel, as a vehicle would; ``reference`` does the same in Python.

Run ``auvswarm c-inputs follower OUT.h`` to write the inputs as a C header.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from auvswarm.model import kernels, protocol, swarm
from auvswarm.sim.loop.runner import leader_parameters, model_parameters
from auvswarm.sim.scenario import load_scenario

SCENARIO, FOLLOWER, STEPS = "paper-dy2", 1, 20
#: Per-step inputs of the onboard kernel (``c`` is the C program's own state).
PER_STEP = ("att", "nbr_eta", "nbr_eta_dot", "nbr_rel", "deg", "b", "rel0", "s0")


def record(steps: int = STEPS, follower: int = FOLLOWER) -> dict[str, np.ndarray]:
    """Per-step inputs (steps × size) and the constants (``c0``, ``d``, ``prm``, ``dt``)."""
    sc = load_scenario(SCENARIO)
    n, i = sc.n_followers, follower
    F = swarm.swarm_functions(n)
    step, rhs, outputs = F["step"].expand(), F["rhs"].expand(), F["outputs"].expand()
    prm, lp = model_parameters(sc), leader_parameters(sc)
    D_off = sc.offsets.T
    X = np.array(swarm.initial_function(n)(sc.initial.T))
    topo = sc.schedule.active(0.0)
    A, b, Hinv = topo.A, topo.b.reshape(1, -1), np.linalg.inv(topo.H)
    rec: dict[str, list] = {k: [] for k in PER_STEP}
    e0 = swarm.ETA0
    for k in range(steps):
        t = k * sc.dt
        d = np.zeros((5, n))   # the controller never sees the disturbance
        args = (X, t, lp, A, b, Hinv, d, D_off, prm)
        Xd = np.array(rhs(*args))
        out = dict(zip(outputs.name_out(), (np.array(o) for o in outputs(*args))))
        P = X[0:3]
        deg, nbr_eta, nbr_rel = (np.array(v) for v in
                                 swarm.neighbour_sums(ca.DM(X[e0:e0 + 6]), ca.DM(P), ca.DM(A), n))
        rec["att"].append(X[3:5, i])
        rec["nbr_eta"].append(nbr_eta[:, i])
        rec["nbr_eta_dot"].append((Xd[e0:e0 + 6] @ A)[:, i])
        rec["nbr_rel"].append(nbr_rel[:, i])
        rec["deg"].append([deg[0, i]])
        rec["b"].append([b[0, i]])
        rec["rel0"].append(P[:, i] - out["p0"].ravel())
        rec["s0"].append(out["s0"].ravel())
        X = np.array(step(*args, sc.dt))
    c0 = np.array(swarm.initial_function(n)(sc.initial.T))[swarm.NXF - protocol.NC:, i]
    data = {k: np.array(v, dtype=float) for k, v in rec.items()}
    data.update(c0=c0, d=D_off[:, i].copy(), prm=prm, dt=np.array([sc.dt]))
    return data


def reference(data: dict[str, np.ndarray]) -> np.ndarray:
    """What the C example prints: per step, every output of the onboard kernel."""
    f = kernels.onboard_function()
    c = data["c0"]
    rows = []
    for k in range(len(data["att"])):
        vals = {key: data[key][k] for key in PER_STEP}
        vals.update(c=c, d=data["d"], prm=data["prm"], dt=data["dt"])
        res = [np.array(r).ravel() for r in f.call([vals[n] for n in kernels.ONBOARD_INPUTS])]
        rows.append(np.concatenate(res))
        c = res[kernels.ONBOARD_OUTPUTS.index("c_next")]
    return np.array(rows)


def c_array(name: str, a: np.ndarray) -> str:
    vals = ", ".join(repr(float(v)) for v in np.ravel(a))   # repr: exact round trip
    return f"static const double {name}[{a.size}] = {{{vals}}};\n"


def header(data: dict[str, np.ndarray]) -> str:
    """The inputs as a C header (per-step arrays flattened step-major)."""
    steps = len(data["att"])
    out = ["/* Inputs of one follower's onboard controller, recorded by\n"
           f" * `auvswarm c-inputs follower` from {SCENARIO}"
           f" (follower F{FOLLOWER + 1}, {steps} steps). */\n",
           f"#define EXAMPLE_STEPS {steps}\n"]
    for key in PER_STEP:
        out.append(f"#define {key.upper()}_SIZE {data[key].shape[1]}\n")
        out.append(c_array(f"in_{key}", data[key]))
    for key in ("c0", "d", "prm", "dt"):
        out.append(c_array(f"in_{key}", data[key]))
    return "".join(out)


def write_header(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (its folder made if missing); returns the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def write_inputs(path: Path) -> Path:
    """Record the inputs and write them as the C header ``path``; returns the path."""
    return write_header(path, header(record()))
