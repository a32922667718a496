"""The swarm as deployed (software in the loop): N onboard programs and N plants.

One control tick of period T: every follower runs its onboard program
(model/onboard.py) on its sensors and its receive buffer, mapped over the followers
(no coupling: the network couples them, between ticks, in sim/comms/network.py); then the
plants (the vehicle description's ``plant``, model/spec.py: any vehicle) integrate
continuously over the tick with the torques held, by m RK4 steps of T/m, with the
disturbance of each step and the ocean current. A *block* is L ticks chained by
``mapaccum``: the stretch between two network events, entered once from Python.

The swarm state X is the prescribed path's (plant rows stacked on the controller's,
one column a follower), so the recorder and the metrics read it alike. The logged
outputs (``swarm.LOG_OUTPUTS``) are those at each tick's start.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model import leader, onboard, params, protocol, recovery, swarm, vehicle
from auvswarm.model.spec import Method, Vehicle

TICK_INPUTS = ("X", "rx", "t", "lp", "plan", "dist", "D_off", "prm", "T", "rec")
TICK_OUTPUTS = ("X_next", *swarm.LOG_OUTPUTS)
MESSAGE_INPUTS = ("X", "rx", "t", "D_off", "prm", "T", "plan", "rec")


def _symbols(n: int, m: int, L: int, method: Method, veh: Vehicle) -> dict[str, ca.MX]:
    sizes = {"X": (swarm.nxf(method, veh), n), "rx": (onboard.NRX, n), "t": (1, L),
             "lp": (leader.NLP, 1), "plan": (leader.NLP, 1), "dist": (len(veh.disturbances), n * m * L),
             "D_off": (3, n), "prm": (params.size(method.gain_layout), 1), "T": (1, 1),
             "rec": (recovery.NREC, 1)}
    return {k: ca.MX.sym(k, *sizes[k]) for k in TICK_INPUTS}


def c_name(veh: Vehicle) -> str:
    """The vehicle's name as a C identifier part."""
    return "".join(ch if ch.isalnum() else "_" for ch in veh.name)


def plant_step_function(veh: Vehicle = swarm.PLANT, m: int = 2) -> ca.Function:
    """``plant_step_<vehicle>_m{m}``: one vehicle over one tick, the torques held.

    Inputs ``x``, ``tau``, ``d`` (rows × m: the disturbance of each RK4 step), ``t`` the
    tick's time, ``prm``, ``T``. m classical RK4 steps of T/m of the vehicle's ``plant``
    (model/spec.py) with the ocean current (``vehicle.current``). Outputs ``x_next`` and,
    at t, ``D`` (the lumped uncertainties) and ``tau_applied``.
    """
    x, t, T = ca.SX.sym("x", veh.nx), ca.SX.sym("t"), ca.SX.sym("T")
    tau = ca.SX.sym("tau", len(veh.inputs))
    d = ca.SX.sym("d", len(veh.disturbances), m)
    prm = ca.SX.sym("prm", params.SIZE)
    P = params.unpack(prm)

    def f(xk, tk, dk):
        return veh.plant(xk, tau, dk, P, vehicle.current(tk, P))

    x_dot0, D, tau_applied = f(x, t, d[:, 0])
    h, xk = T / m, x
    for j in range(m):
        xk = swarm.rk4(lambda xs, ts, ds: f(xs, ts, ds)[0], xk, t + j * h, [d[:, j]], h,
                       k1=x_dot0 if j == 0 else None)
    return ca.Function(f"plant_step_{c_name(veh)}_m{m}", [x, tau, d, t, prm, T],
                       [xk, D, tau_applied], ["x", "tau", "d", "t", "prm", "T"],
                       ["x_next", "D", "tau_applied"])


def tick_function(n: int, m: int, method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                  predict: bool = True, shield: bool = False) -> ca.Function:
    """``sil_tick_<law>_n{n}_m{m}``: one control tick of the swarm.

    A centralized method (Method 3) reads its measured velocities and the leader's
    true p0, s0 (its centralized link) instead of a receive buffer; ``shield``: the
    programs with the safety filter (``onboard.program``). Inputs ``X``
    (NXF × N), ``rx`` (``onboard.NRX`` × N, held over the tick), ``t`` the tick's
    time, ``lp`` (the path the leader flies: the logged p0, s0, e_p and Method 3's
    link), ``plan`` (the leader's plan the programs hold; the same as ``lp`` unless
    ``leader.deviation``), ``dist`` (rows × N·m, column block i = follower i's m RK4 steps),
    ``D_off``, ``prm``, ``T``, ``rec`` (model/recovery.py). Outputs ``X_next`` and the logged outputs at ``t``.
    """
    S = _symbols(n, m, 1, method, veh)
    X, t, T = S["X"], S["t"], S["T"]
    x, C = X[0:veh.nx, :], X[veh.nx:, :]
    att, P = swarm.rows(x, veh.attitude), swarm.rows(x, veh.position)
    p0, _, s0, _ = leader.leader_function()(t, S["lp"])
    if method.centralized:   # the leader heard by every follower at every tick
        tau, c_next, tau_cmd, ref = onboard.central_program(method).map(n)(
            att, swarm.rows(x, veh.velocity), C, P - ca.repmat(p0, 1, n), s0, S["D_off"],
            S["prm"], T)
    else:
        tau, c_next, _msg, tau_cmd, ref = onboard.program(method, predict, shield).map(n)(
            att, P, C, S["rx"], t, S["D_off"], S["prm"], T, S["plan"], S["rec"])
    x_next, D, tau_applied = plant_step_function(veh, m).map(n)(
        x, tau, S["dist"], t, swarm.vehicle_prm(S["prm"], method), T)
    e_p = swarm.formation_error_function().map(n)(P, p0, S["D_off"], s0)
    logs = {"tau_cmd": tau_cmd, "tau": tau_applied, "ref": ref, "D": D, "p0": p0, "s0": s0,
            "e_p": e_p, "eta": ca.vertcat(P - ca.repmat(p0, 1, n), ca.repmat(s0, 1, n))}
    return ca.Function(f"sil_tick_{method.law.__name__}_n{n}_m{m}",
                       [S[k] for k in TICK_INPUTS],
                       [ca.vertcat(x_next, c_next)] + [logs[k] for k in swarm.LOG_OUTPUTS],
                       list(TICK_INPUTS), list(TICK_OUTPUTS))


def block_function(tick: ca.Function, n: int, m: int, L: int, method: Method = protocol.M1,
                   veh: Vehicle = swarm.PLANT) -> ca.Function:
    """``<tick>_l{L}``: L ticks chained, the buffer held (no network event inside).

    Inputs as the tick's with ``t`` (1 × L) and ``dist`` (rows × N·m·L, tick-major,
    then follower, then RK4 step).
    Outputs ``X_ticks`` (NXF × N·L, the state after each tick) and the logged outputs of
    each tick's start, stacked horizontally (``p0``, ``s0``: 3 × L).
    """
    S = _symbols(n, m, L, method, veh)
    acc = tick.mapaccum(f"{tick.name()}_acc{L}", L, [0], [0])
    args = [S[k] if k in ("X", "t", "dist") else ca.repmat(S[k], 1, L) for k in TICK_INPUTS]
    res = acc(*args)
    return ca.Function(f"{tick.name()}_l{L}", [S[k] for k in TICK_INPUTS],
                       [ca.densify(r) for r in res], list(TICK_INPUTS),
                       ["X_ticks", *swarm.LOG_OUTPUTS])


def message_function(n: int, method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                     predict: bool = True) -> ca.Function:
    """``sil_message_<law>_n{n}``: the followers' messages (``onboard.NMSG`` × N) at
    (X, rx, t): what the network samples at a send instant."""
    S = _symbols(n, 1, 1, method, veh)
    x, C = S["X"][0:veh.nx, :], S["X"][veh.nx:, :]
    prog = onboard.program(method, predict).map(n)
    out = prog(swarm.rows(x, veh.attitude), swarm.rows(x, veh.position), C, S["rx"], S["t"],
               S["D_off"], S["prm"], S["T"], S["plan"], S["rec"])
    return ca.Function(f"sil_message_{method.law.__name__}_n{n}",
                       [S[k] for k in MESSAGE_INPUTS], [out[2]], list(MESSAGE_INPUTS), ["msg"])
