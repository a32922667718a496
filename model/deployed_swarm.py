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

A vehicle with sensors (``Vehicle.sample``) is stepped as on the prescribed path
(model/swarm.py ``sampled``): after each RK4 step its sensors due in that step sample
the truth with that step's noise rows of ``dist`` (``Vehicle.noise``, after the
disturbance's) and hold it; the programs then read only the held rows
(``Vehicle.sensed_attitude``, ``Vehicle.sensed_offset``), never the truth, and a truth
plant's own parameters (``Vehicle.own_parameters``) follow the controller's in ``prm``
(``swarm.prm_size``), read by the plant alone.

With ``nav`` (the scenario's ``navigation`` section) each follower's program also runs
the navigation filter (model/navigation.py) on its held AHRS, depth, DVL and acoustic
rows, its state (``navigation.NAV_LAYOUT``) stacked under the controller's in X, and
the programs (and the messages) read the filter's offset r̂ instead of the held
fixes, and its attitude (model/attitude.py: the held AHRS angles while its attitude
filter is off); the functions then take the filter's parameters as the input ``nav``.

The swarm's tick is one follower's (``follower_tick_function``) over the followers, the
message function likewise (``follower_message_function``): what codegen/deployed_soa.py
emits as one loop over the followers. The followers of a block are independent (the
network couples them only between blocks), so a block of k·n followers is k blocks of n
side by side (``grouped_name``), one a thread, the same numbers bit for bit as one
group's.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from auvswarm.model import actuators, leader, navigation, onboard, protocol, recovery
from auvswarm.model import sensors, swarm, vehicle
from auvswarm.model.spec import Method, Vehicle, block_offset, split_blocks

TICK_INPUTS = ("X", "rx", "t", "lp", "plan", "dist", "D_off", "prm", "T", "rec")
#: The input a navigating swarm's functions take after theirs: ``navigation.NAV_PARAMETERS``.
NAV_INPUT = "nav"
#: The input of a vehicle with actuators or sensors to fault (``Vehicle.fault_layout``,
#: one column a follower, fixed over a run: instants and values): last of the tick's and
#: the plant step's.
FAULT_INPUT = "fault"
TICK_OUTPUTS = ("X_next", *swarm.LOG_OUTPUTS)
#: The logged outputs of one follower (``follower_tick_function``): all but the leader's.
FOLLOWER_LOGS = tuple(k for k in swarm.LOG_OUTPUTS if k not in swarm.LEADER_OUTPUTS)
MESSAGE_INPUTS = ("X", "rx", "t", "D_off", "prm", "T", "plan", "rec")
#: The inputs with a column (block) per follower (side by side over the groups of a
#: threaded kernel); the others are the same for every follower.
PER_FOLLOWER = ("X", "rx", "dist", "D_off", FAULT_INPUT)


def nx_deployed(method: Method, veh: Vehicle, nav: bool = False) -> int:
    """Rows of the deployed swarm's state X: the plant's, the controller's and, with
    ``nav``, the navigation filter's (``navigation.NNAV``)."""
    return swarm.nxf(method, veh) + (navigation.NNAV if nav else 0)


def tick_inputs(nav: bool = False, veh: Vehicle | None = None) -> tuple[str, ...]:
    """``TICK_INPUTS``, ``NAV_INPUT`` with ``nav``, ``FAULT_INPUT`` for a vehicle with
    a plant fault input (``Vehicle.n_fault``)."""
    return (TICK_INPUTS + ((NAV_INPUT,) if nav else ())
            + ((FAULT_INPUT,) if veh is not None and veh.n_fault else ()))


def shapes(n: int, m: int, L: int, method: Method, veh: Vehicle, nav: bool = False
           ) -> dict[str, tuple[int, int]]:
    """The shape of each input of a block of L ticks of n followers (the tick's: L = 1;
    one follower's: n = L = 1), by name."""
    return {"X": (nx_deployed(method, veh, nav), n), "rx": (onboard.NRX, n), "t": (1, L),
            "lp": (leader.NLP, 1), "plan": (leader.NLP, 1), "dist": (veh.n_dist, n * m * L),
            "D_off": (3, n), "prm": (swarm.prm_size(method, veh), 1), "T": (1, 1),
            "rec": (recovery.NREC, 1), NAV_INPUT: (navigation.NPRM, 1),
            FAULT_INPUT: (veh.n_fault, n)}


def _symbols(n: int, m: int, L: int, method: Method, veh: Vehicle, nav: bool = False
             ) -> dict[str, ca.MX]:
    sizes = shapes(n, m, L, method, veh, nav)
    return {k: ca.MX.sym(k, *sizes[k]) for k in tick_inputs(nav, veh)}


def no_fault(veh: Vehicle, n: int):
    """The plant fault input of n healthy followers (``Vehicle.fault_layout``): no
    actuator sticks, no sensor is silent (every instant inf)."""
    out = np.full((veh.n_fault, n), np.inf)
    k = block_offset(veh.fault_layout, "held") if veh.actuators else 0
    out[k:k + len(veh.actuators)] = 0.0
    return out


def _faulted(veh: Vehicle, fault: ca.SX, t: ca.SX):
    """(stick, dropped): ``stick(x, x_dot) -> (x, x_dot)`` with the actuators stuck by
    the tick's time ``t`` held (``actuators.stuck``), and ``dropped(t_next)``, 1 for
    each sensor silent at the sample instant t_next (``sensors.silent``); for a vehicle
    with neither, the identity and zeros."""
    F = split_blocks(veh.fault_layout, fault) if veh.n_fault else {}
    rows = [r for _, r in veh.actuators]

    def stick(x, x_dot):
        if not rows:
            return x, x_dot
        mask = t >= F["stuck_at"] - sensors.INDEX_TOL
        a, a_dot = actuators.stuck(x[rows], x_dot[rows], mask, F["held"])
        x, x_dot = ca.SX(x), ca.SX(x_dot)
        x[rows], x_dot[rows] = a, a_dot
        return x, x_dot

    def dropped(t_next):
        if "dropped_from" not in F:
            return ca.SX.zeros(len(veh.sensor_rates))
        return sensors.silent(t_next, F["dropped_from"], F["dropped_to"])
    return stick, dropped


def navigates(veh: Vehicle) -> bool:
    """Whether ``veh`` has the sensors the navigation filter reads (model/sensors.py's
    held rows: AHRS, depth, DVL, acoustic fixes and their sample counts)."""
    return veh.sample is not None and set(sensors.STATES) <= set(veh.states)


def navigation_function(veh: Vehicle) -> ca.Function:
    """``nav_program(x, nav, v0, T, prm) -> (nav_next, r_hat, att_hat)``: one follower's
    filter tick (``navigation.onboard_step``) on the held rows of its plant state ``x``,
    ``v0`` the leader's velocity as the program knows it."""
    x, nav = ca.SX.sym("x", veh.nx), ca.SX.sym("nav", navigation.NNAV)
    v0, T, prm = ca.SX.sym("v0", 3), ca.SX.sym("T"), ca.SX.sym("prm", navigation.NPRM)

    def held(*names: str) -> ca.SX:
        return ca.vertcat(*[x[veh.states.index(k)] for k in names])
    nav_next, r_hat, _, att_hat = navigation.onboard_step(
        nav, held("theta_m", "psi_m"), held("q_m", "r_m"), held("u_m", "v_m", "w_m"), v0,
        held("rx_m", "ry_m", "rz_m"), held(*sensors.SAMPLE_COUNTS), T, prm)
    return ca.Function("nav_program", [x, nav, v0, T, prm], [nav_next, r_hat, att_hat],
                       ["x", "nav", "v0", "T", "prm"], ["nav_next", "r_hat", "att_hat"])


def tick_name(n: int, m: int, method: Method = protocol.M1) -> str:
    """``sil_tick_<law>_n{n}_m{m}``: the tick's name (a block's is ``<tick>_l{L}``)."""
    return f"sil_tick_{method.law.__name__}_n{n}_m{m}"


def message_name(n: int, method: Method = protocol.M1) -> str:
    """``sil_message_<law>_n{n}``: the message function's name."""
    return f"sil_message_{method.law.__name__}_n{n}"


def c_name(veh: Vehicle) -> str:
    """The vehicle's name as a C identifier part."""
    return "".join(ch if ch.isalnum() else "_" for ch in veh.name)


def message_inputs(veh: Vehicle = swarm.PLANT, nav: bool = False) -> tuple[str, ...]:
    """The message function's inputs: ``MESSAGE_INPUTS``, ``lp`` for a vehicle whose
    positions are sensed as offsets to the leader (``Vehicle.sensed_offset``), and
    ``NAV_INPUT`` with ``nav``."""
    return (MESSAGE_INPUTS + (("lp",) if veh.sensed_offset else ())
            + ((NAV_INPUT,) if nav else ()))


def _read(S: dict, p0, method: Method, veh: Vehicle) -> tuple:
    """(x, C, P, att, P_m, nav_next) of one follower (``S``: ``_symbols`` with n = 1):
    its plant and controller rows, its true position P, and what its programs read: the
    held attitude and p0 + the held offsets where the vehicle has such sensors
    (``swarm.sensed_positions``; ``p0`` None where it has none), else the true ones; or,
    where the swarm navigates (``S`` has ``NAV_INPUT``), the filter's attitude and
    p0 + r̂, with the filter's next state (``nav_next``; None without).

    The filter's leader velocity v0 is that of the leader's plan the programs hold at t
    (the path parameters given at launch, model/startup.py; ``plan``): known at every
    tick, where the leader's messages arrive once a round and the follower's own
    estimate ŝ_i (Eq. (12)) errs by its consensus error, which dead reckoning over a fix
    period would integrate. A leader off its plan (``leader.deviation``) makes v0 err by
    the deviation's rate, which the filter's bias b takes up while it is slow.
    """
    x, C = S["X"][0:veh.nx, :], S["X"][veh.nx:swarm.nxf(method, veh), :]
    P = swarm.rows(x, veh.position)
    att = swarm.rows(x, veh.sensed_attitude or veh.attitude)
    P_m = swarm.sensed_positions(x, P, p0, 1, veh)
    if NAV_INPUT not in S:
        return x, C, P, att, P_m, None
    v0 = leader.leader_function()(S["t"], S["plan"])[1]
    nav_next, r_hat, att_hat = navigation_function(veh)(
        x, S["X"][swarm.nxf(method, veh):, :], v0, S["T"], S[NAV_INPUT])
    return x, C, P, att_hat, r_hat + p0, nav_next


def plant_step_function(veh: Vehicle = swarm.PLANT, m: int = 2) -> ca.Function:
    """``plant_step_<vehicle>_m{m}``: one vehicle over one tick, the torques held.

    Inputs ``x``, ``tau``, ``d`` (``Vehicle.n_dist`` rows × m: the disturbance and the
    sensor noise of each RK4 step), ``t`` the tick's time, ``prm`` (``vehicle.prm_size``),
    ``T``, for a vehicle with sensors ``lp`` (the flown path: the sensors measure the
    offset to the true leader), and for one with actuators or sensors to fault ``fault``
    (``Vehicle.fault_layout``: an actuator stuck by the tick's time t is held at its
    value over the whole tick, a sensor silent at a step's end takes no sample there;
    ``no_fault``: none). m classical RK4 steps of T/m of
    the vehicle's ``plant`` (model/spec.py) with the ocean current
    (``vehicle.current``), each followed by the sample-and-hold of the sensors due in it
    (``swarm.sample_function``). Outputs ``x_next`` and, at t, ``D`` (the lumped
    uncertainties) and ``tau_applied``.
    """
    x, t, T = ca.SX.sym("x", veh.nx), ca.SX.sym("t"), ca.SX.sym("T")
    tau = ca.SX.sym("tau", len(veh.inputs))
    d = ca.SX.sym("d", veh.n_dist, m)
    prm = ca.SX.sym("prm", vehicle.prm_size(veh))
    lp, fault = ca.SX.sym("lp", leader.NLP), ca.SX.sym("fault", veh.n_fault)
    P, nd = vehicle.named_parameters(prm, veh), len(veh.disturbances)
    stick, dropped = _faulted(veh, fault, t)

    def f(xk, tk, dk):
        x_dot, D_k, tau_k = veh.plant(xk, tau, dk, P, vehicle.current(tk, P))
        return stick(xk, x_dot)[1], D_k, tau_k

    x_s = stick(x, ca.SX.zeros(veh.nx))[0]
    x_dot0, D, tau_applied = f(x_s, t, d[0:nd, 0])
    h, xk = T / m, x_s
    for j in range(m):
        xk = swarm.rk4(lambda xs, ts, ds: f(xs, ts, ds)[0], xk, t + j * h, [d[0:nd, j]], h,
                       k1=x_dot0 if j == 0 else None)
        if veh.sample is not None:
            t_next = t + (j + 1) * h
            p0 = leader.leader_function()(t_next, lp)[0]
            xk = swarm.sample_function(veh)(xk, d[nd:, j], t + j * h, t_next, 0, p0, prm,
                                            dropped(t_next))
    names = (["x", "tau", "d", "t", "prm", "T"] + (["lp"] if veh.sample is not None else [])
             + ([FAULT_INPUT] if veh.n_fault else []))
    args = {"x": x, "tau": tau, "d": d, "t": t, "prm": prm, "T": T, "lp": lp,
            FAULT_INPUT: fault}
    return ca.Function(f"plant_step_{c_name(veh)}_m{m}", [args[k] for k in names],
                       [xk, D, tau_applied], names, ["x_next", "D", "tau_applied"])


def _follower_parts(S: dict, m: int, method: Method, veh: Vehicle, predict: bool,
                    shield: bool) -> tuple[dict, ca.MX]:
    """(logs, X_next) of one follower's tick from its symbols ``S`` (``_symbols``
    with n = 1): the programs' reading of the held sensors or the filter, the onboard
    program, the plant over the tick (``plant_step_function``), the formation error."""
    t, T = S["t"], S["T"]
    p0, _, s0, _ = leader.leader_function()(t, S["lp"])
    x, C, P, att, P_m, nav_next = _read(S, p0, method, veh)
    prm = swarm.controller_prm(S["prm"], method, veh)
    if method.centralized:   # the leader heard by every follower at every tick
        tau, c_next, tau_cmd, ref = onboard.central_program(method)(
            att, swarm.rows(x, veh.velocity), C, P_m - p0, s0, S["D_off"], prm, T)
    else:
        tau, c_next, _msg, tau_cmd, ref = onboard.program(method, predict, shield)(
            att, P_m, C, S["rx"], t, S["D_off"], prm, T, S["plan"], S["rec"])
    sensed = ([S["lp"]] if veh.sample is not None else []) + (
        [S[FAULT_INPUT]] if veh.n_fault else [])
    x_next, D, tau_applied = plant_step_function(veh, m)(
        x, tau, S["dist"], t, swarm.vehicle_prm(S["prm"], method), T, *sensed)
    logs = {"tau_cmd": tau_cmd, "tau": tau_applied, "ref": ref, "D": D,
            "e_p": swarm.formation_error_function()(P, p0, S["D_off"], s0),
            "eta": ca.vertcat(P - p0, s0)}
    X_next = ca.vertcat(x_next, c_next, *([] if nav_next is None else [nav_next]))
    return logs, X_next


def follower_tick_function(m: int, method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                           predict: bool = True, shield: bool = False, nav: bool = False
                           ) -> ca.Function:
    """``sil_follower_<law>_m{m}``: one follower's control tick, the tick's inputs
    (``tick_inputs``) with one column of the per-follower ones (``PER_FOLLOWER``;
    ``dist`` its m RK4 steps), outputs ``X_next`` and its logged outputs at ``t``
    (``FOLLOWER_LOGS``). The swarm's tick is its map over the followers
    (``tick_function``); a vectorizing emitter reads it as one follower's loop body."""
    S = _symbols(1, m, 1, method, veh, nav)
    logs, X_next = _follower_parts(S, m, method, veh, predict, shield)
    names = tick_inputs(nav, veh)
    return ca.Function(f"sil_follower_{method.law.__name__}_m{m}", [S[k] for k in names],
                       [X_next] + [logs[k] for k in FOLLOWER_LOGS], list(names),
                       ["X_next", *FOLLOWER_LOGS])


def follower_message_function(method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                              predict: bool = True, nav: bool = False) -> ca.Function:
    """``sil_follower_message_<law>``: one follower's message (``onboard.NMSG``) at
    (x, rx, t), the message function's inputs (``message_inputs``) of one follower."""
    S = _symbols(1, 1, 1, method, veh, nav)
    names = message_inputs(veh, nav)
    p0 = leader.leader_function()(S["t"], S["lp"])[0] if "lp" in names else None
    _, C, _, att, P_m, _ = _read(S, p0, method, veh)
    out = onboard.program(method, predict)(
        att, P_m, C, S["rx"], S["t"], S["D_off"], swarm.controller_prm(S["prm"], method, veh),
        S["T"], S["plan"], S["rec"])
    return ca.Function(f"sil_follower_message_{method.law.__name__}", [S[k] for k in names],
                       [out[2]], list(names), ["msg"])


def _mapped(f: ca.Function, n: int, S: dict) -> list:
    """``f`` (one follower's) over n followers on the swarm's symbols ``S``: the inputs of
    ``PER_FOLLOWER`` one column (block) a follower, the others shared."""
    shared = [i for i, k in enumerate(f.name_in()) if k not in PER_FOLLOWER]
    return f.map(f"{f.name()}_n{n}", "serial", n, shared, []).call(
        [S[k] for k in f.name_in()])


def tick_function(n: int, m: int, method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                  predict: bool = True, shield: bool = False, nav: bool = False
                  ) -> ca.Function:
    """``sil_tick_<law>_n{n}_m{m}``: one control tick of the swarm, one follower's
    (``follower_tick_function``) over the followers.

    A centralized method (Method 3) reads its measured velocities and the leader's
    true p0, s0 (its centralized link) instead of a receive buffer; ``shield``: the
    programs with the safety filter (``onboard.program``). Inputs ``X``
    (NXF × N), ``rx`` (``onboard.NRX`` × N, held over the tick), ``t`` the tick's
    time, ``lp`` (the path the leader flies: the logged p0, s0, e_p and Method 3's
    link), ``plan`` (the leader's plan the programs hold; the same as ``lp`` unless
    ``leader.deviation``), ``dist`` (rows × N·m, column block i = follower i's m RK4 steps),
    ``D_off``, ``prm``, ``T``, ``rec`` (model/recovery.py), and with ``nav`` the
    navigation filter's parameters (``NAV_INPUT``). Outputs ``X_next`` and the logged
    outputs at ``t``.
    """
    S = _symbols(n, m, 1, method, veh, nav)
    outs = _mapped(follower_tick_function(m, method, veh, predict, shield, nav), n, S)
    p0, _, s0, _ = leader.leader_function()(S["t"], S["lp"])
    logs = {"p0": p0, "s0": s0, **dict(zip(FOLLOWER_LOGS, outs[1:]))}
    names = tick_inputs(nav, veh)
    return ca.Function(tick_name(n, m, method), [S[k] for k in names],
                       [outs[0]] + [logs[k] for k in swarm.LOG_OUTPUTS],
                       list(names), list(TICK_OUTPUTS))


def block_function(tick: ca.Function, n: int, m: int, L: int, method: Method = protocol.M1,
                   veh: Vehicle = swarm.PLANT) -> ca.Function:
    """``<tick>_l{L}``: L ticks chained, the buffer held (no network event inside).

    Inputs as the tick's with ``t`` (1 × L) and ``dist`` (rows × N·m·L, tick-major,
    then follower, then RK4 step).
    Outputs ``X_ticks`` (NXF × N·L, the state after each tick) and the logged outputs of
    each tick's start, stacked horizontally (``p0``, ``s0``: 3 × L).
    """
    names = tuple(tick.name_in())
    S = _symbols(n, m, L, method, veh, NAV_INPUT in names)
    acc = tick.mapaccum(f"{tick.name()}_acc{L}", L, [0], [0])
    args = [S[k] if k in ("X", "t", "dist") else ca.repmat(S[k], 1, L) for k in names]
    res = acc(*args)
    return ca.Function(f"{tick.name()}_l{L}", [S[k] for k in names],
                       [ca.densify(r) for r in res], list(names),
                       ["X_ticks", *swarm.LOG_OUTPUTS])


def message_function(n: int, method: Method = protocol.M1, veh: Vehicle = swarm.PLANT,
                     predict: bool = True, nav: bool = False) -> ca.Function:
    """``sil_message_<law>_n{n}``: the followers' messages (``onboard.NMSG`` × N) at
    (X, rx, t): what the network samples at a send instant (with ``nav``, from the
    filter's r̂ of that tick, as the tick's program reads it); one follower's
    (``follower_message_function``) over the followers."""
    S = _symbols(n, 1, 1, method, veh, nav)
    f = follower_message_function(method, veh, predict, nav)
    return ca.Function(message_name(n, method), [S[k] for k in f.name_in()],
                       _mapped(f, n, S), f.name_in(), ["msg"])


def grouped_name(f_name: str, k: int) -> str:
    """``<f>_g{k}``: the name of ``f`` over k groups of followers side by side (the
    inputs of ``PER_FOLLOWER`` and the outputs one group's block after another, ``dist``
    each group's whole block, tick-major within it; the leader's outputs, the same in
    every group, once)."""
    return f"{f_name}_g{k}"
