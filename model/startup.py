"""Start-up of the followers' estimates: what a launch gives each vehicle.

An extension of the paper. The paper (setup.md) starts every follower with
η̂_i(0) = 0 = [p̂_e, χ̂0, υ̂0, Û0], so in a large formation the estimates start 50-100 m
off and Eq. (12), run on the held messages of an acoustic or optical network,
converges like a Jacobi iteration (~50 s): the swarm splits before it agrees. A real
launch gives each follower the leader's plan (its path parameters ``lp``) and a surface
position fix p_i(0). With the scenario setting ``startup.estimates: plan`` follower i
starts from them:

* p̂_e,i(0) = p_i(0) − p0(0), its true relative position to the leader's planned start
  (η = [p_i − p0; s0], model/observer.py);
* ŝ_i(0) = s0(0), the leader's planned course, flight-path angle and speed (Eq. (3));
* the translational ESO's output state at its first measurement,
  ξ̂p(0) = R^B_I (p̂_e,i(0) − o d_i) (Eqs. (15), (19); o = ``eso_origin``,
  ``eso.observed_position``), the only other controller state that
  ``protocol.initial_state`` derives from η̂(0); ``startup_function`` sets it whatever
  the start.

``zero`` (the default) is the paper's start, ``swarm.initial_function`` unchanged. A
centralized method (Method 3) has no η̂ and starts as it always does.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model import eso, leader, params, swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.model.swarm import M1, PLANT, eta_rows

#: The values of ``startup.estimates``.
ESTIMATES = ("zero", "plan")


def planned_estimates(pose: ca.SX, lp: ca.SX) -> ca.SX:
    """η̂_i(0) of one follower from its fix and the leader's plan.

    Parameters
    ----------
    pose : SX (5)
        The follower's initial pose [x, y, z, θ, ψ] (its surface fix and attitude).
    lp : SX (leader.NLP)
        The leader's path parameters (model/leader.py), its plan.

    Returns
    -------
    SX (6)
        [p_i(0) − p0(0); s0(0)]: the true η_i(0) of Eq. (11).
    """
    p0, _, s0, _ = leader.leader_function()(0.0, lp)
    return ca.vertcat(pose[0:3] - p0, s0)


def startup_function(n: int, method: Method = M1, veh: Vehicle = PLANT,
                     estimates: str = "zero") -> ca.Function:
    """``startup(pose, lp) -> X0``: the initial swarm state under ``estimates``.

    Parameters
    ----------
    n : int
        Number of followers.
    method, veh : Method, Vehicle
        The method and vehicle whose state X0 is (model/spec.py).
    estimates : {"zero", "plan"}
        ``zero``: ``swarm.initial_function`` (η̂(0) = 0, the paper's start; ``lp``
        unused). ``plan``: η̂ and ξ̂p from ``planned_estimates`` (decentralized methods).

    Returns
    -------
    casadi.Function
        ``(pose 5 × N, lp, D 3 × N, prm) -> X0 (rows of X × N)``: D the offsets d_i and
        prm the first ``params.SIZE`` rows of the parameters. Whatever the start, ξ̂p(0)
        is the ESO's first measurement R^B_I (p̂_e(0) − o d_i), o = ``eso_origin``: 0 with
        the paper's η̂(0) = 0 and o = 0, as ``swarm.initial_function`` has it.
    """
    if estimates not in ESTIMATES:
        raise ValueError(f"startup.estimates: one of {', '.join(ESTIMATES)}, got {estimates!r}")
    pose, lp = ca.MX.sym("pose", 5, n), ca.MX.sym("lp", leader.NLP)
    D, prm = ca.MX.sym("D", 3, n), ca.MX.sym("prm", params.SIZE)
    # through the module: tests that poison the start patch swarm.initial_function
    X0 = swarm.initial_function(n, method, veh)(pose)
    if not method.centralized:
        e0, e1 = eta_rows(method, veh)
        x0, x1 = eso_output_rows(method, veh)
        p1, l1, d1 = ca.SX.sym("pose", 5), ca.SX.sym("lp", leader.NLP), ca.SX.sym("d", 3)
        o, eta_in = ca.SX.sym("origin"), ca.SX.sym("eta", 6)   # η̂(0) of initial_function
        eta1 = planned_estimates(p1, l1) if estimates == "plan" else eta_in
        # the translational ESO's first measurement (Eqs. (15), (19)) from that η̂(0)
        xi1 = eso.xi_p(p1[4], p1[3], eso.observed_position(eta1[0:3], d1, o))
        one = ca.Function("start1", [p1, l1, d1, o, eta_in], [eta1, xi1])
        origin = params.unpack(prm)["eso_origin"]
        eta0, xi0 = one.map(n)(pose, ca.repmat(lp, 1, n), D, ca.repmat(origin, 1, n),
                               X0[e0:e1, :])
        X0 = ca.vertcat(X0[0:e0, :], eta0, X0[e1:x0, :], xi0, X0[x1:, :])
    return ca.Function("swarm_startup", [pose, lp, D, prm], [X0],
                       ["pose", "lp", "D", "prm"], ["X0"])


def eso_output_rows(method: Method = M1, veh: Vehicle = PLANT) -> tuple[int, int]:
    """(first, end) rows of ξ̂p in X (the translational ESO's output state)."""
    x0 = veh.nx + method.offset("eso_p")
    return x0, x0 + 3

