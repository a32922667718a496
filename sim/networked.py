"""The stepping loop under the communication model of sim/network.py.

Used by ``runner.simulate`` when a scenario has a ``comms`` section. Each follower runs
Eq. (12) as printed on its messages (``swarm.local_functions``), so the coupling is what
the network delivers and the cost per step is linear in N.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from tqdm import tqdm

from ..model import frames, leader, swarm
from ..model.spec import Method, Vehicle
from .disturbance import Disturbance
from .network import CommsModel, Mode, Network
from .recorder import Divergence, Recorder, first_divergence, log_rows, step_counts
from .scenario import Scenario

#: Above this many followers the step is interpreted rather than expanded to SX.
EXPAND_MAX = 200
#: Series the networked loop records beside the state and outputs.
EXTRA = ("deg", "b_link")
#: The inputs of ``swarm.local_functions`` that the network supplies.
NETWORK_INPUTS = swarm.LOCAL_INPUTS[3:10]


def network_of(sc: Scenario) -> Network:
    """The run's network from the scenario's ``comms`` and ``decentralization``."""
    c = sc.comms
    model = CommsModel(range=c.range, leader_range=c.leader_range, drop=c.drop,
                       period=c.period, delay=c.delay, seed=c.seed, model=c.model)
    modes = tuple(Mode(t=m.t, positioning=m.positioning, leader=m.leader,
                       followers=None if m.followers is None
                       else tuple(i - 1 for i in m.followers))
                  for m in sc.decentralization)
    if not modes or modes[0].t > 0:
        modes = (Mode(0.0, sc.positioning, "distributed"),) + modes
    return Network(model, modes, sc.n_followers)


@dataclass
class _Loop:
    """What the loop holds fixed, and the arguments of the model's functions."""

    sc: Scenario
    veh: Vehicle
    net: Network
    lp: np.ndarray
    prm: np.ndarray
    D_off: np.ndarray
    lead: ca.Function

    def args(self, X: np.ndarray, t: float, d: np.ndarray) -> tuple[dict, tuple]:
        """(network inputs, arguments of ``step``/``outputs``) at (X, t) with d."""
        p0_true = np.array(self.lead(t, self.lp)[0]).ravel()
        inp = self.net.inputs(t, X[list(self.veh.position)], p0_true)
        return inp, (X, t, self.lp, *(inp[key] for key in NETWORK_INPUTS), d, self.D_off,
                     self.prm)


def run(sc: Scenario, method: Method, veh: Vehicle, X: np.ndarray, prm: np.ndarray,
        lp: np.ndarray, rec: Recorder, progress: bool) -> tuple[dict, Divergence | None]:
    """Step the scenario with messages, recording into ``rec`` (made with ``EXTRA``).

    Returns the comms log (``comms_t``, ``comms_A``, ``comms_b``) with the comms report
    under ``report``, and the divergence or None.
    """
    n = sc.n_followers
    F = swarm.local_functions(n, method, predict=sc.comms.predict, veh=veh)
    step, outputs = F["step"], F["outputs"]
    if n <= EXPAND_MAX:
        step, outputs = step.expand(), outputs.expand()
    loop = _Loop(sc, veh, network_of(sc), lp, prm, np.asarray(sc.offsets, dtype=float).T,
                 leader.leader_function())
    net, ground = loop.net, _ground_velocity().map(n)
    dist = Disturbance.of(sc)
    table = dist.table(sc.t_final)
    n_steps, log_every = step_counts(sc.t_final, sc.dt, sc.log_dt)
    per_msg = int(round(net.model.period / sc.dt))
    rows, names = log_rows(method, veh), swarm.state_names(method, veh)
    psi, theta = veh.attitude[1], veh.attitude[0]
    divergence = None
    bar = tqdm(total=n_steps, disable=not progress, unit="step", mininterval=0.5,
               desc=f"{sc.name} {method.name} (comms)", leave=False)
    for k in range(n_steps + 1):
        t = k * sc.dt
        d = table[min(dist.index(t), len(table) - 1)].T
        inp, args = loop.args(X, t, d)
        logged = k % log_every == 0 or k == n_steps
        if logged or k % per_msg == 0:
            out = dict(zip(outputs.name_out(), (np.array(o) for o in outputs(*args))))
        if k % per_msg == 0:
            v = np.array(ground(X[psi:psi + 1], X[theta:theta + 1], X[rows["nu_hat"][0:3]]))
            net.broadcast(t, X[rows["eta_hat"]], out["eta_hat_dot"], X[list(veh.position)],
                          v, out["p0"].ravel(), out["s0"].ravel())
            if net.model.delay == 0:   # delivered at once: use it from this step on
                inp, args = loop.args(X, t, d)
        if logged:
            rec.add(t, 0, X, out, deg=inp["deg"], b_link=inp["b"])
        if k == n_steps:
            break
        X_next = np.array(step(*args, sc.dt))
        divergence = first_divergence(X_next, t + sc.dt, names)
        if divergence is not None:
            break
        X = X_next
        bar.update(1)
    bar.close()
    comms = {"comms_t": np.array([m.t for m in net.sent]),
             "comms_A": np.array([m.A for m in net.sent], dtype=np.uint8),
             "comms_b": np.array([m.b for m in net.sent], dtype=np.uint8)}
    return {**comms, "report": net.report(sc.t_final)}, divergence


def _ground_velocity() -> ca.Function:
    """R^I_B(ψ, θ) ν̂: a follower's estimated velocity over ground (Eq. (6))."""
    psi, theta, nu = ca.SX.sym("psi"), ca.SX.sym("theta"), ca.SX.sym("nu", 3)
    return ca.Function("ground", [psi, theta, nu], [ca.mtimes(frames.R_IB(psi, theta), nu)])
