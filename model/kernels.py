"""Functions built for code generation from the swarm and protocol functions.

Nothing new is modelled here: every kernel is a composition of ``swarm.closed_loop``,
``swarm.neighbour_sums``, ``swarm.rk4`` and ``follower_function`` so that the generated
C and the simulation share one definition.

* ``vehicle_functions(method)``: the swarm step cut into what one vehicle computes,
  for the generated kernel's loops over the vehicles (codegen/swarm_kernel.py):

  - ``rhs``: one follower's rate dX_i/dt of ``swarm.closed_loop`` (its plant and its
    controller) given its neighbour sums, with g_i (Eq. (12)'s right-hand side) in the
    η̂ rows, i.e. the closed loop with H_σ⁻¹ replaced by 1: the coupling H_σ dη̂/dt = g
    is a stage of its own (a sparse solve over all followers, the kernel's driver);
  - ``edge``: the term of one edge (i, j) of ``swarm.neighbour_sums`` (deg, η̂, p);
  - ``outputs``: the logged outputs of one follower; ``leader``: p0 and s0;
  - ``stage1..3``, ``times``, ``rk4``: the stage states, stage times and the final
    combination of ``swarm.rk4``, element-wise in the state (derived by running
    ``swarm.rk4`` on symbols in place of the rates);
  - ``sample`` (a vehicle with sensors only): ``swarm.sampled`` after the step, the
    held measurements resampled where due.
* ``onboard_function()``: one follower's controller as it would run on the vehicle.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model import leader, observer, params, protocol, swarm, vehicle
from auvswarm.model.spec import Method, Vehicle

#: Inputs of the per-vehicle rate and outputs (one column each).
VEHICLE_INPUTS = ("x", "deg", "nbr_eta", "nbr_rel", "b", "t", "lp", "D_off", "dist", "prm")
#: Those of ``VEHICLE_INPUTS`` that are the same for every follower.
SHARED_INPUTS = ("t", "lp", "prm")
#: Rows of the neighbour sums the edge term returns: deg, Σ a_ij η̂_j, Σ a_ij (p_i − p_j).
SUM_ROWS = (1, protocol.NETA, 3)
#: The per-follower logged outputs (``swarm.LOG_OUTPUTS`` less the leader's).
FOLLOWER_OUTPUTS = tuple(k for k in swarm.LOG_OUTPUTS if k not in swarm.LEADER_OUTPUTS)


def _one_vehicle(method: Method, veh: Vehicle):
    """The symbols of one follower and ``swarm.closed_loop`` on them (N = 1, the neighbour
    sums as inputs, H_σ⁻¹ = 1)."""
    sizes = {"x": swarm.nxf(method, veh), "deg": 1, "nbr_eta": protocol.NETA, "nbr_rel": 3,
             "b": 1, "t": 1, "lp": leader.NLP, "D_off": 3, "dist": veh.n_dist,
             "prm": swarm.prm_size(method, veh)}
    V = {k: ca.SX.sym(k, sizes[k]) for k in VEHICLE_INPUTS}
    S = {"X": V["x"], "t": V["t"], "lp": V["lp"], "A": ca.SX(1, 1), "b": V["b"],
         "Hinv": ca.SX(ca.DM.eye(1)), "dist": V["dist"], "D_off": V["D_off"],
         "prm": V["prm"]}
    out = swarm.closed_loop(S, 1, method, method.follower(), vehicle.plant_function(veh),
                            leader.leader_function(), veh,
                            sums=(V["deg"], V["nbr_eta"], V["nbr_rel"]))
    return V, out


def _edge_function(method: Method, veh: Vehicle) -> ca.Function:
    """The term of edge (i, j) with weight a of ``swarm.neighbour_sums``: its column i
    for the graph of the one edge."""
    nx = swarm.nxf(method, veh)
    xi, xj, a = ca.SX.sym("x_i", nx), ca.SX.sym("x_j", nx), ca.SX.sym("a")
    X2 = ca.horzcat(xi, xj)
    A2 = ca.SX(ca.Sparsity.triplet(2, 2, [1, 0], [0, 1]), ca.vertcat(a, a))
    e0, e1 = swarm.eta_rows(method, veh)
    # a vehicle with sensors forms p_i − p_j from its held offsets to the leader
    # (swarm.sensed_positions): p0 cancels in the difference, so the edge needs no p0
    deg, nbr_eta, nbr_rel = swarm.neighbour_sums(
        X2[e0:e1, :], swarm.rows(X2, veh.sensed_offset or veh.position), A2, 2)
    term = ca.densify(ca.vertcat(deg[:, 0], nbr_eta[:, 0], nbr_rel[:, 0]))
    return ca.Function("edge", [xi, xj, a], [term], ["x_i", "x_j", "a"], ["term"])


def _rk4_functions(nx: int) -> dict[str, ca.Function]:
    """``swarm.rk4`` with symbols k1..k4 in place of the rates it asks for."""
    x, t, dt = ca.SX.sym("x", nx), ca.SX.sym("t"), ca.SX.sym("dt")
    asked: list[tuple[ca.SX, ca.SX]] = []
    ks: list[ca.SX] = []

    def rate(Xs, ts):
        asked.append((Xs, ts))
        ks.append(ca.SX.sym(f"k{len(ks) + 1}", nx))
        return ks[-1]

    X_next = swarm.rk4(rate, x, t, [], dt)
    F = {f"stage{j}": ca.Function(f"stage{j}", [x, *ks[:j], dt], [asked[j][0]],
                                  ["x", *(f"k{i + 1}" for i in range(j)), "dt"], ["x_s"])
         for j in range(1, len(ks))}
    F["times"] = ca.Function("times", [t, dt], [ca.vertcat(*(ts for _, ts in asked))],
                             ["t", "dt"], ["t_s"])
    F["rk4"] = ca.Function("rk4", [x, *ks, dt], [X_next],
                           ["x", *(f"k{i + 1}" for i in range(len(ks))), "dt"], ["x_next"])
    return F


def _sample_function(method: Method, veh: Vehicle) -> ca.Function:
    """``sample(x, dist, t, dt, lp, prm) -> x_s``: ``swarm.sampled`` for one follower, the
    state after the step (t, t + dt] with its sensors sampled where due."""
    x = ca.SX.sym("x", swarm.nxf(method, veh))
    S = {k: ca.SX.sym(k, n) for k, n in (("dist", veh.n_dist), ("t", 1), ("dt", 1),
                                         ("lp", leader.NLP), ("prm", swarm.prm_size(method, veh)))}
    x_s = swarm.sampled(x, S, 1, method, veh, S["dt"])
    return ca.Function("sample", [x, *S.values()], [ca.densify(x_s)],
                       ["x", *S], ["x_s"])


def vehicle_functions(method: Method = protocol.M1, veh: Vehicle = swarm.PLANT
                      ) -> dict[str, ca.Function]:
    """The per-vehicle pieces of the swarm step (see the module), SX functions.

    ``rhs(VEHICLE_INPUTS) -> x_dot``; ``outputs(VEHICLE_INPUTS) -> FOLLOWER_OUTPUTS``;
    ``leader(t, lp) -> p0, s0``; ``edge(x_i, x_j, a) -> term``; ``stage1..3``,
    ``times``, ``rk4`` of ``_rk4_functions``; for a vehicle with sensors
    (``Vehicle.sample``) also ``sample(x, dist, t, dt, lp, prm) -> x_s``, applied after
    ``rk4``. ``dist`` has ``veh.n_dist`` rows (disturbances, then sensor noise) and
    ``prm`` ``swarm.prm_size(method, veh)`` (``params.LAYOUT``, the method's own gains,
    the plant's own parameters).
    Decentralized methods only.
    """
    if method.centralized:
        raise ValueError(f"{method.name}: the generated kernel is for decentralized methods")
    V, out = _one_vehicle(method, veh)
    args = [V[k] for k in VEHICLE_INPUTS]
    F = {"rhs": ca.Function("rhs", args, [out["X_dot"]], list(VEHICLE_INPUTS), ["x_dot"]),
         "outputs": ca.Function("outputs", args, [ca.densify(out[k]) for k in FOLLOWER_OUTPUTS],
                                list(VEHICLE_INPUTS), list(FOLLOWER_OUTPUTS)),
         "leader": ca.Function("leader", [V["t"], V["lp"]], [out["p0"], out["s0"]],
                               ["t", "lp"], ["p0", "s0"]),
         "edge": _edge_function(method, veh)}
    F.update(_rk4_functions(swarm.nxf(method, veh)))
    if veh.sample is not None:
        F["sample"] = _sample_function(method, veh)
    return F


ONBOARD_INPUTS = ("att", "c", "nbr_eta", "nbr_eta_dot", "nbr_rel", "deg", "b", "rel0",
                  "s0", "d", "prm", "dt")
ONBOARD_OUTPUTS = ("tau", "eta_hat", "eta_hat_dot", "c_dot", "c_next")


def onboard_function(method: Method = protocol.M1) -> ca.Function:
    """``follower_onboard_<law>``: one follower's double-layer protocol for its own computer.

    Inputs, only what the vehicle has: ``att`` [θ, ψ] (measured), ``c`` its controller
    state (NC), ``nbr_eta`` Σ_j a_ij η̂_j and ``nbr_eta_dot`` Σ_j a_ij dη̂_j/dt (its
    neighbours' messages, summed), ``nbr_rel`` Σ_j a_ij (p_i − p_j), ``deg`` Σ_j a_ij,
    ``b`` its leader link, ``rel0`` p_i − p0 and ``s0`` the leader's message (used only
    when b = 1), ``d`` its formation offset, ``prm`` the parameters and ``dt`` the
    controller period.

    Outputs: ``tau`` the torques to the actuators, its messages ``eta_hat`` (η̂_i) and
    ``eta_hat_dot`` (dη̂_i/dt by Eq. (12) as printed, with the neighbours' rates as
    received), ``c_dot`` the controller state's rate and ``c_next = c + dt c_dot``: one
    explicit Euler step of the controller over one period. The rate is returned too
    so that a vehicle with another integrator can use it. A method that
    ``reads_velocity`` also takes its measured ``nu`` [u, v, w, q, r] (last input).
    """
    fol = method.follower()
    names = ONBOARD_INPUTS + (("nu",) if method.reads_velocity else ())
    S = {k: ca.SX.sym(k, n) for k, n in (
        ("att", 2), ("c", method.nc), ("nbr_eta", protocol.NETA),
        ("nbr_eta_dot", protocol.NETA), ("nbr_rel", 3), ("deg", 1), ("b", 1), ("rel0", 3),
        ("s0", 3), ("d", 3), ("prm", params.size(method.gain_layout)), ("dt", 1), ("nu", 5))
        if k in names}
    extra = [S["nu"]] if method.reads_velocity else []
    g, c_rest, _tau_cmd, tau, _ref = fol(*[S[k] for k in protocol.FOLLOWER_INPUTS], *extra)
    e0 = method.offset("eta_hat")
    eta_hat = S["c"][e0:e0 + protocol.NETA]
    eta_dot = observer.eta_hat_dot_local(g, S["nbr_eta_dot"], S["deg"], S["b"])
    c_dot = ca.vertcat(eta_dot, c_rest)
    c_next = S["c"] + S["dt"] * c_dot
    return ca.Function(f"follower_onboard_{method.law.__name__}", [S[k] for k in names],
                       [ca.densify(r) for r in (tau, eta_hat, eta_dot, c_dot, c_next)],
                       list(names), list(ONBOARD_OUTPUTS))
