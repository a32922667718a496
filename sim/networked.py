"""The stepping loop under the communication model of sim/network.py.

Used by ``runner.simulate`` when a scenario has a ``comms`` section. Each follower runs
Eq. (12) as printed on its messages (``swarm.local_functions``), so the coupling is what
the network delivers and the cost per step is linear in N.
"""
from __future__ import annotations


import numpy as np
from tqdm import tqdm

import casadi as ca

from ..model import frames, leader, swarm
from .disturbance import Disturbance
from .network import CommsModel, Mode, Network
from .runner import step_counts
from .scenario import Scenario

#: Above this many followers the step is interpreted rather than expanded to SX.
EXPAND_MAX = 200


def network_of(sc: Scenario) -> Network:
    """The run's network from the scenario's ``comms`` and ``decentralization``."""
    c = sc.comms
    model = CommsModel(range=c["range"], leader_range=c["leader_range"], drop=c["drop"],
                       period=c["period"], delay=c["delay"], seed=c["seed"])
    modes = tuple(Mode(t=m["t"], positioning=m["positioning"], leader=m["leader"],
                       followers=None if m["followers"] is None
                       else tuple(i - 1 for i in m["followers"]))
                  for m in sc.decentralization)
    if not modes or modes[0].t > 0:
        modes = (Mode(0.0, sc.positioning, "distributed"),) + modes
    return Network(model, modes, sc.n_followers)


def run(sc: Scenario, method: str, law, prm: np.ndarray, lp: np.ndarray,
        slices: dict, names: list[str], progress: bool) -> tuple[dict, dict, tuple | None]:
    """Step the scenario with messages; returns (log, comms report, divergence or None).

    The divergence is ``(t, follower, quantity)`` of the first non-finite state.
    """
    n = sc.n_followers
    F = swarm.local_functions(n, law, predict=sc.comms["predict"])
    step, outputs = F["step"], F["outputs"]
    lead = leader.leader_function()
    ground = _ground_velocity().map(n)
    if n <= EXPAND_MAX:
        step, outputs = step.expand(), outputs.expand()
    net = network_of(sc)
    D_off = np.asarray(sc.offsets, dtype=float).T
    X = np.array(swarm.initial_function(n, law)(np.asarray(sc.initial, dtype=float).T))
    dist = Disturbance.of(sc)
    table = dist.table(sc.t_final)
    n_steps, log_every = step_counts(sc)
    per_msg = int(round(net.model.period / sc.dt))
    keys = ("t", *slices, "tau_cmd", "tau", "ref", "D", "p0", "s0", "e_p", "eta",
            "deg", "b_link")
    rec: dict[str, list] = {k: [] for k in keys}
    eta_rows = slices["eta_hat"]
    divergence = None
    bar = tqdm(total=n_steps, disable=not progress, unit="step", mininterval=0.5,
               desc=f"{sc.name} {method} (comms)", leave=False)
    for k in range(n_steps + 1):
        t = k * sc.dt
        d = table[min(dist.index(t), len(table) - 1)].T
        p0_true = np.array(lead(t, lp)[0]).ravel()
        inp = net.inputs(t, X[0:3], p0_true)
        args = (X, t, lp, *(inp[k] for k in swarm.LOCAL_INPUTS[3:10]), d, D_off, prm)
        need_out = k % log_every == 0 or k == n_steps or k % per_msg == 0
        if need_out:
            out = dict(zip(outputs.name_out(), (np.array(o) for o in outputs(*args))))
        if k % per_msg == 0:
            v = np.array(ground(X[4:5], X[3:4], X[slices["nu_hat"][0:3]]))
            net.broadcast(t, X[eta_rows], out["eta_hat_dot"], X[0:3], v, out["p0"].ravel(),
                          out["s0"].ravel())
            if net.model.delay == 0:   # delivered at once: use it from this step on
                inp = net.inputs(t, X[0:3], p0_true)
                args = (X, t, lp, *(inp[k] for k in swarm.LOCAL_INPUTS[3:10]), d, D_off,
                        prm)
        if k % log_every == 0 or k == n_steps:
            rec["t"].append(t)
            for key, rows in slices.items():
                rec[key].append(X[rows].T)
            for key in ("tau_cmd", "tau", "ref", "D", "e_p", "eta"):
                rec[key].append(out[key].T)
            rec["p0"].append(out["p0"].ravel())
            rec["s0"].append(out["s0"].ravel())
            rec["deg"].append(inp["deg"].ravel())
            rec["b_link"].append(inp["b"].ravel())
        if k == n_steps:
            break
        X_next = np.array(step(*args, sc.dt))
        bad = ~np.isfinite(X_next)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            divergence = (t + sc.dt, int(col) + 1, names[row])
            break
        X = X_next
        bar.update(1)
    bar.close()
    log = {key: np.asarray(v) for key, v in rec.items()}
    log["sigma"] = np.zeros(len(log["t"]), dtype=int)
    log["comms_t"] = np.array([m.t for m in net.sent])
    log["comms_A"] = np.array([m.A for m in net.sent], dtype=np.uint8)
    log["comms_b"] = np.array([m.b for m in net.sent], dtype=np.uint8)
    return log, net.report(sc.t_final), divergence


def _ground_velocity() -> ca.Function:
    """R^I_B(ψ, θ) ν̂: a follower's estimated velocity over ground (Eq. (6))."""
    psi, theta, nu = ca.SX.sym("psi"), ca.SX.sym("theta"), ca.SX.sym("nu", 3)
    return ca.Function("ground", [psi, theta, nu], [ca.mtimes(frames.R_IB(psi, theta), nu)])
