"""The closed loop of N followers: plants, protocols and the observer coupling.

Swarm state X (NXF × N, one column per follower): the plant state (model/vehicle.py)
stacked on the controller state (model/protocol.py). Per-follower SX functions are
mapped over the columns, so the expression size does not grow with N.

The coupling of Eq. (12): α_i dη̂_i/dt − Σ_j a_ij dη̂_j/dt = g_i for every i is the
linear system H_σ dη̂/dt = g. It is solved exactly, dη̂/dt = g H_σ⁻¹ (H_σ symmetric
positive definite under Assumption 2), with H_σ⁻¹ an input: the topology is piecewise
constant, so the driver factors it once per switch instead of once per step.

A method without the distributed observer (Method 3, model/method3.py) has its own
controller layout (``nxf``), takes the measured velocities, hears the leader directly
and returns its whole controller rate; A, b and H_σ⁻¹ are then unused inputs.
"""
from __future__ import annotations

import casadi as ca

from . import leader, observer, params, protocol, vehicle
from .frames import sat

NXF: int = vehicle.NX + protocol.NC
ETA0: int = vehicle.NX + protocol.offset("eta_hat")

SWARM_INPUTS = ("X", "t", "lp", "A", "b", "Hinv", "dist", "D_off", "prm")


def nxf(law=protocol.method1) -> int:
    """Rows of the swarm state X for a follower law: plant plus controller state."""
    return vehicle.NX + getattr(law, "nc", protocol.NC)


def follower_of(law) -> ca.Function:
    """The follower Function of a law: its own, or protocol's (Methods 1, 2)."""
    own = getattr(law, "follower_function", None)
    return own() if own is not None else protocol.follower_function(law)


def _symbols(n: int, rows: int = NXF) -> dict[str, ca.MX]:
    sizes = {"X": (rows, n), "t": (1, 1), "lp": (leader.NLP, 1), "A": (n, n), "b": (1, n),
             "Hinv": (n, n), "dist": (5, n), "D_off": (3, n), "prm": (params.SIZE, 1)}
    return {k: ca.MX.sym(k, *sizes[k]) for k in SWARM_INPUTS}


def _closed_loop(S: dict[str, ca.MX], n: int, follower: ca.Function, plant: ca.Function,
                 lead: ca.Function) -> dict[str, ca.MX]:
    X, A, b = S["X"], S["A"], S["b"]
    p0, _, s0, _ = lead(S["t"], S["lp"])
    Xp, C = X[0:vehicle.NX, :], X[vehicle.NX:, :]
    P = Xp[0:3, :]
    rel0 = P - ca.repmat(p0, 1, n)
    if "nu" in follower.name_in():
        c_dot, tau_cmd, tau, ref = follower.map(n)(Xp[3:5, :], Xp[5:10, :], C, rel0, s0,
                                                   S["D_off"], S["prm"])
        return _with_plant(S, n, plant, P, p0, s0, rel0, c_dot, tau_cmd, tau, ref)
    Eta = X[ETA0:ETA0 + protocol.NETA, :]
    deg = ca.mtimes(ca.DM.ones(1, n), A)
    nbr_eta = ca.mtimes(Eta, A)                       # column i: Σ_j a_ij η̂_j (A = Aᵀ)
    nbr_rel = P * ca.repmat(deg, 3, 1) - ca.mtimes(P, A)   # Σ_j a_ij (p_i − p_j)
    fm = follower.map(n)
    g, c_rest, tau_cmd, tau, ref = fm(Xp[3:5, :], C, nbr_eta, nbr_rel, deg, b, rel0,
                                      ca.repmat(s0, 1, n), S["D_off"], S["prm"])
    eta_dot = ca.mtimes(g, S["Hinv"])                 # H_σ dη̂ = g, H_σ⁻¹ = H_σ⁻ᵀ
    return _with_plant(S, n, plant, P, p0, s0, rel0, ca.vertcat(eta_dot, c_rest), tau_cmd,
                       tau, ref)


def _with_plant(S: dict[str, ca.MX], n: int, plant: ca.Function, P, p0, s0, rel0, c_dot,
                tau_cmd, tau, ref) -> dict[str, ca.MX]:
    vc = vehicle.current(S["t"], params.unpack(S["prm"]))
    x_dot, D, tau_applied = plant.map(n)(S["X"][0:vehicle.NX, :], tau, S["dist"], S["prm"], vc)
    X_dot = ca.vertcat(x_dot, c_dot)
    e_p = _formation_error().map(n)(P, p0, S["D_off"], s0)
    eta = ca.vertcat(rel0, ca.repmat(s0, 1, n))
    return {"X_dot": X_dot, "tau_cmd": tau_cmd, "tau": tau_applied, "ref": ref, "D": D,
            "p0": p0, "s0": s0, "e_p": e_p, "eta": eta}


def _formation_error() -> ca.Function:
    p, p0, d, s0 = (ca.SX.sym(k, 3) for k in ("p", "p0", "d", "s0"))
    return ca.Function("e_p", [p, p0, d, s0], [leader.formation_error(p, p0, d, s0)])


def rk4(rhs: ca.Function, X: ca.MX, t: ca.MX, rest: list, dt: ca.MX) -> ca.MX:
    """One classical Runge–Kutta step of ``rhs(X, t, *rest)``, ``rest`` held."""
    k1 = rhs(X, t, *rest)
    k2 = rhs(X + dt / 2 * k1, t + dt / 2, *rest)
    k3 = rhs(X + dt / 2 * k2, t + dt / 2, *rest)
    k4 = rhs(X + dt * k3, t + dt, *rest)
    return X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def swarm_functions(n: int, law=protocol.method1) -> dict[str, ca.Function]:
    """``rhs`` (X_dot), ``step`` (one RK4 step of size dt) and ``outputs`` for N = n.

    The step holds the disturbance and topology over the step: the driver chooses dt so
    that draws and switches fall on step boundaries.
    """
    follower = follower_of(law)
    plant = vehicle.plant_function()
    lead = leader.leader_function()
    S = _symbols(n, nxf(law))
    args = [S[k] for k in SWARM_INPUTS]
    out = _closed_loop(S, n, follower, plant, lead)
    rhs = ca.Function("swarm_rhs", args, [out["X_dot"]], list(SWARM_INPUTS), ["X_dot"])

    dt = ca.MX.sym("dt")
    X_next = rk4(rhs, S["X"], S["t"], args[2:], dt)
    step = ca.Function("swarm_step", args + [dt], [X_next], list(SWARM_INPUTS) + ["dt"],
                       ["X_next"])
    names = ["tau_cmd", "tau", "ref", "D", "p0", "s0", "e_p", "eta"]
    outputs = ca.Function("swarm_outputs", args, [out[k] for k in names],
                          list(SWARM_INPUTS), names)
    return {"rhs": rhs, "step": step, "outputs": outputs}


def initial_function(n: int, law=protocol.method1) -> ca.Function:
    """``init(pose) -> X0`` from the initial poses [x, y, z, θ, ψ] (5 × N), at rest."""
    pose = ca.SX.sym("pose", 5)
    att = pose[3:5]
    init = getattr(law, "initial_state", protocol.initial_state)
    x0 = ca.vertcat(pose, ca.SX.zeros(5), init(att))
    f = ca.Function("init1", [pose], [x0])
    Pm = ca.MX.sym("pose", 5, n)
    return ca.Function("swarm_init", [Pm], [f.map(n)(Pm)], ["pose"], ["X0"])


def state_names(law=protocol.method1) -> list[str]:
    """Names of the rows of X, for logs and error messages."""
    plant = ["x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r"]
    layout = getattr(law, "layout", protocol.CTRL_LAYOUT)
    ctrl = [f"{block}[{k}]" for block, n in layout for k in range(n)]
    return plant + ctrl


LOCAL_INPUTS = ("X", "t", "lp", "nbr_eta", "nbr_eta_dot", "nbr_rel", "deg", "b", "rel0",
                "s0_rx", "dist", "D_off", "prm")


def local_functions(n: int, law=protocol.method1, predict: bool = False
                    ) -> dict[str, ca.Function]:
    """The swarm with message-based coupling: Eq. (12) as printed, on each vehicle.

    With ``predict`` each follower integrates its own prediction f_i of η's drift
    (``observer.prediction``) and Eq. (12) corrects it: dη̂_i/dt = f_i + (g_i +
    Σ_j a_ij c_j) / α_i, where c_j = dη̂_j/dt − f_j is what follower j transmits.
    Without it f ≡ 0 and this is the printed law.

    Each follower uses what its messages and sensors give it (sim/network.py): the
    neighbour sums of η̂_j, dη̂_j/dt and p_i − p_j, its degree, its leader link with
    p_i − p0 and the received s0 (``s0_rx``; one column a follower, held over a step).
    There is no N × N coupling inside, so the cost is linear in N.

    Returns ``step`` (one RK4 step, messages held) and ``outputs`` (the logged outputs
    plus ``eta_hat_dot``, the rate c_i each follower transmits).
    """
    follower = protocol.follower_function(law)
    plant = vehicle.plant_function()
    lead = leader.leader_function()
    rows = nxf(law)
    sizes = {"X": (rows, n), "t": (1, 1), "lp": (leader.NLP, 1), "nbr_eta": (6, n),
             "nbr_eta_dot": (6, n), "nbr_rel": (3, n), "deg": (1, n), "b": (1, n),
             "rel0": (3, n), "s0_rx": (3, n), "dist": (5, n), "D_off": (3, n),
             "prm": (params.SIZE, 1)}
    S = {k: ca.MX.sym(k, *sizes[k]) for k in LOCAL_INPUTS}
    X = S["X"]
    Xp, C = X[0:vehicle.NX, :], X[vehicle.NX:, :]
    g, c_rest, tau_cmd, tau, ref = follower.map(n)(
        Xp[3:5, :], C, S["nbr_eta"], S["nbr_rel"], S["deg"], S["b"], S["rel0"], S["s0_rx"],
        S["D_off"], S["prm"])
    g_s, nd_s, deg_s, b_s = (ca.SX.sym(k, m) for k, m in
                             (("g", 6), ("nd", 6), ("deg", 1), ("b", 1)))
    local = ca.Function("eta_dot_local", [g_s, nd_s, deg_s, b_s],
                        [observer.eta_hat_dot_local(g_s, nd_s, deg_s, b_s)])
    if predict:
        att_s, c_s, p_s = (ca.SX.sym("att", 2), ca.SX.sym("c", protocol.NC),
                           ca.SX.sym("prm", params.SIZE))
        B, P = protocol.split(c_s), params.unpack(p_s)
        # ν̂ at the physical bounds, as where it shapes the commands (model/protocol.py):
        # an isolated follower's ESO then reads its own prediction, a loop that must
        # stay bounded
        nu_g = sat(B["eso_p"][3:6], -P["nu_max"], P["nu_max"])
        pred = ca.Function("prediction", [att_s, c_s, p_s], [observer.prediction(
            att_s[1], att_s[0], nu_g, B["eta_hat"][3:6])])
        f = pred.map(n)(Xp[3:5, :], C, S["prm"])
    else:
        f = ca.MX.zeros(6, n)
    correction = local.map(n)(g, S["nbr_eta_dot"], S["deg"], S["b"])
    eta_dot = f + correction
    p0, _, s0_true, _ = lead(S["t"], S["lp"])
    rel0_true = Xp[0:3, :] - ca.repmat(p0, 1, n)
    out = _with_plant(S, n, plant, Xp[0:3, :], p0, s0_true, rel0_true,
                      ca.vertcat(eta_dot, c_rest), tau_cmd, tau, ref)
    args = [S[k] for k in LOCAL_INPUTS]
    rhs = ca.Function("swarm_rhs_local", args, [out["X_dot"]], list(LOCAL_INPUTS), ["X_dot"])
    dt = ca.MX.sym("dt")
    step = ca.Function("swarm_step_local", args + [dt], [rk4(rhs, X, S["t"], args[2:], dt)],
                       list(LOCAL_INPUTS) + ["dt"], ["X_next"])
    names = ["tau_cmd", "tau", "ref", "D", "p0", "s0", "e_p", "eta"]
    outputs = ca.Function("swarm_outputs_local", args,
                          [out[k] for k in names] + [correction], list(LOCAL_INPUTS),
                          names + ["eta_hat_dot"])
    return {"step": step, "outputs": outputs}
