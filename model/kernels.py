"""Functions built for code generation from the swarm and protocol functions.

Nothing new is modelled here: every kernel is a composition of ``swarm_functions`` and
``follower_function`` so that the generated C and the simulation share one definition.

* ``block_function(n, m, L)``: the logged swarm block. One *interval* is the outputs at
  its first instant followed by m RK4 steps (m = steps between two log instants); a
  block chains L intervals. Python enters once per block (L·m steps) and receives the
  states and outputs of every log instant inside it, so logging costs no extra call.
  Time and disturbance differ per step and are inputs (1 × L·m and 5 × N·L·m); the
  topology is constant within a block (the driver splits blocks at switches).
* ``onboard_function()``: one follower's controller as it would run on the vehicle.
"""
from __future__ import annotations

import casadi as ca

from . import leader, observer, params, protocol, swarm

#: Output names of ``swarm_functions(n)["outputs"]`` in order; the block stacks each.
LOG_OUTPUTS = ("tau_cmd", "tau", "ref", "D", "p0", "s0", "e_p", "eta")
#: Inputs of the block and single-step kernels (``t``, ``dist`` per step).
BLOCK_INPUTS = ("X", "t", "lp", "A", "b", "Hinv", "dist", "D_off", "prm", "dt")


def _block_symbols(n: int, steps: int) -> dict[str, ca.MX]:
    sizes = {"X": (swarm.NXF, n), "t": (1, steps), "lp": (leader.NLP, 1), "A": (n, n),
             "b": (1, n), "Hinv": (n, n), "dist": (5, n * steps), "D_off": (3, n),
             "prm": (params.SIZE, 1), "dt": (1, 1)}
    return {k: ca.MX.sym(k, *sizes[k]) for k in BLOCK_INPUTS}


def block_function(n: int, m: int, L: int, law=protocol.method1) -> ca.Function:
    """``swarm_block_<law>_n{n}_m{m}_l{L}``: L logged intervals of m RK4 steps each.

    Inputs ``X`` (NXF × N), ``t`` (1 × L·m, the time of each step), ``lp``, ``A``,
    ``b``, ``Hinv``, ``dist`` (5 × N·L·m, column block j holds step j), ``D_off``,
    ``prm``, ``dt``. Outputs ``X_next`` (after the L·m steps), ``X_log`` (NXF × N·L,
    the state at the start of each interval) and every name of ``LOG_OUTPUTS`` stacked
    horizontally over the L intervals (``p0``, ``s0``: 3 × L; the others rows × N·L).
    Every output is dense so that a binding may treat them as plain arrays.
    """
    F = swarm.swarm_functions(n, law)
    step, outputs = F["step"], F["outputs"]
    S = _block_symbols(n, m * L)
    const = {k: S[k] for k in ("lp", "A", "b", "Hinv", "D_off", "prm")}
    X = S["X"]
    X_log, logs = [], {k: [] for k in LOG_OUTPUTS}
    for j in range(m * L):
        t_j = S["t"][0, j]
        d_j = S["dist"][:, j * n:(j + 1) * n]
        args = dict(const, X=X, t=t_j, dist=d_j)
        if j % m == 0:  # a log instant: outputs at the state before the step
            X_log.append(X)
            outs = outputs(*[args[k] for k in swarm.SWARM_INPUTS])
            for k, o in zip(LOG_OUTPUTS, outs):
                logs[k].append(o)
        X = step(*[args[k] for k in swarm.SWARM_INPUTS], S["dt"])
    res = [X, ca.horzcat(*X_log)] + [ca.horzcat(*logs[k]) for k in LOG_OUTPUTS]
    return ca.Function(f"swarm_block_{law.__name__}_n{n}_m{m}_l{L}", [S[k] for k in BLOCK_INPUTS],
                       [ca.densify(r) for r in res], list(BLOCK_INPUTS),
                       ["X_next", "X_log", *LOG_OUTPUTS])


def step_function(n: int, law=protocol.method1) -> ca.Function:
    """``swarm_step_<law>_n{n}``: one RK4 step, the block kernel's inputs with L·m = 1."""
    step = swarm.swarm_functions(n, law)["step"]
    S = _block_symbols(n, 1)
    X_next = step(*[S[k] for k in swarm.SWARM_INPUTS], S["dt"])
    return ca.Function(f"swarm_step_{law.__name__}_n{n}", [S[k] for k in BLOCK_INPUTS],
                       [ca.densify(X_next)], list(BLOCK_INPUTS), ["X_next"])


def outputs_function(n: int, law=protocol.method1) -> ca.Function:
    """``swarm_outputs_<law>_n{n}``: the logged outputs at one instant, dense."""
    out = swarm.swarm_functions(n, law)["outputs"]
    S = _block_symbols(n, 1)
    res = out(*[S[k] for k in swarm.SWARM_INPUTS])
    return ca.Function(f"swarm_outputs_{law.__name__}_n{n}", [S[k] for k in swarm.SWARM_INPUTS],
                       [ca.densify(r) for r in res], list(swarm.SWARM_INPUTS),
                       list(LOG_OUTPUTS))


ONBOARD_INPUTS = ("att", "c", "nbr_eta", "nbr_eta_dot", "nbr_rel", "deg", "b", "rel0",
                  "s0", "d", "prm", "dt")
ONBOARD_OUTPUTS = ("tau", "eta_hat", "eta_hat_dot", "c_dot", "c_next")


def onboard_function(law=protocol.method1) -> ca.Function:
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
    so that a vehicle with another integrator can use it.
    """
    fol = protocol.follower_function(law)
    S = {k: ca.SX.sym(k, n) for k, n in (
        ("att", 2), ("c", protocol.NC), ("nbr_eta", protocol.NETA),
        ("nbr_eta_dot", protocol.NETA), ("nbr_rel", 3), ("deg", 1), ("b", 1), ("rel0", 3),
        ("s0", 3), ("d", 3), ("prm", params.SIZE), ("dt", 1))}
    g, c_rest, _tau_cmd, tau, _ref = fol(*[S[k] for k in protocol.FOLLOWER_INPUTS])
    eta_hat = S["c"][0:protocol.NETA]
    eta_dot = observer.eta_hat_dot_local(g, S["nbr_eta_dot"], S["deg"], S["b"])
    c_dot = ca.vertcat(eta_dot, c_rest)
    c_next = S["c"] + S["dt"] * c_dot
    return ca.Function(f"follower_onboard_{law.__name__}", [S[k] for k in ONBOARD_INPUTS],
                       [ca.densify(r) for r in (tau, eta_hat, eta_dot, c_dot, c_next)],
                       list(ONBOARD_INPUTS), list(ONBOARD_OUTPUTS))
