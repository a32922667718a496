"""Structure checks (kind ``structure``): the law is velocity-free and distributed,
proved from the expression graph of the closed loop (Jacobian sparsity).

The control outputs of the closed loop are the controller-state rates (rows NX: of Ẋ)
and the commanded torques τ_cmd. Their structural Jacobian is taken with CasADi after
expanding the swarm functions of model/swarm.py to SX; with A, b given as numbers the
products with a_ij = 0 and b_i = 0 vanish structurally, so a zero block is a proof, not
a sample. The closed-loop functions are arguments so that a test can hand in a broken
loop and see the check fail.
"""
from __future__ import annotations

from collections.abc import Iterable

import casadi as ca
import numpy as np

from auvswarm.model import leader, params, protocol, swarm
from auvswarm.model.verification import layout
from auvswarm.model.verification.common import Check, fmt


def _symbols(n: int) -> dict[str, ca.SX]:
    """SX symbols of the swarm functions' inputs (model/swarm.py SWARM_INPUTS), n followers."""
    sizes = {"X": (swarm.NXF, n), "t": (1, 1), "lp": (leader.NLP, 1), "A": (n, n),
             "b": (1, n), "Hinv": (n, n), "dist": (layout.N_DIST, n), "D_off": (3, n),
             "prm": (params.SIZE, 1)}
    return {k: ca.SX.sym(k, *sizes[k]) for k in swarm.SWARM_INPUTS}


def control_outputs(rhs: ca.Function, outputs: ca.Function, n: int,
                    fixed: dict[str, np.ndarray] | None = None) -> tuple[ca.SX, dict[str, ca.SX]]:
    """(C, symbols): C is (NC + 3) × n, column i follower i's controller rates and τ_cmd.

    ``fixed`` gives numeric values for some inputs (e.g. the topology ``A``, ``b`` and
    ``Hinv``); the others stay symbols.
    """
    S = _symbols(n)
    fixed = fixed or {}
    args = [ca.SX(ca.DM(np.asarray(fixed[k], dtype=float))) if k in fixed else S[k]
            for k in swarm.SWARM_INPUTS]
    X_dot = rhs.expand()(*args)
    out = dict(zip(outputs.name_out(), outputs.expand()(*args)))
    C = ca.vertcat(X_dot[layout.NX:, :], out["tau_cmd"])
    return C, S


def _dependency(C: ca.SX, var: ca.SX) -> np.ndarray:
    """Boolean (numel(C) × numel(var)) structural dependency of vec(C) on vec(var)."""
    sp = ca.jacobian(ca.vec(C), ca.vec(var)).sparsity()
    return np.array(ca.DM(sp, 1), dtype=bool)


def velocity_free(rhs: ca.Function, outputs: ca.Function, n: int) -> Check:
    """No control output depends on any follower's true u, v, w, q, r."""
    C, S = control_outputs(rhs, outputs, n)
    dep = _dependency(C, S["X"])
    cols = [i * swarm.NXF + r for i in range(n) for r in layout.VELOCITY_ROWS]   # column-major
    hits = int(dep[:, cols].sum())
    total = int(dep.sum())
    ins = ", ".join(protocol.FOLLOWER_INPUTS)
    return Check("structure-velocity-free", "Sec. IV, Fig. 2", "structure",
                 "pass" if hits == 0 else "fail",
                 f"structural Jacobian of the {C.numel()} control outputs (controller rates, "
                 f"τ_cmd; {n} followers) w.r.t. the true velocities u, v, w, q, r: {hits} nonzeros "
                 f"(of {total} nonzeros w.r.t. the whole state); the follower function's "
                 f"inputs are ({ins}).", float(hits), {"nonzeros": hits, "total": total})


def _follower_blocks(dep: np.ndarray, n: int, n_rows_in: int) -> np.ndarray:
    """(n × n) boolean: follower i's outputs depend on some input entry of follower j."""
    n_out = dep.shape[0] // n
    B = np.zeros((n, n), dtype=bool)
    for i in range(n):
        rows = dep[i * n_out:(i + 1) * n_out]
        for j in range(n):
            B[i, j] = rows[:, j * n_rows_in:(j + 1) * n_rows_in].any()
    return B


def distributed(rhs: ca.Function, outputs: ca.Function, topologies: Iterable) -> Check:
    """For each topology (A, b as numbers): follower i's control outputs depend on the
    state of follower j only if a_ij = 1 (or j = i), and on the leader (t, lp) only if
    b_i = 1.

    H_σ⁻¹ is set to I: the η̂ rows are then the local drives g_i of Eq. (12). The
    swarm-wide solve dη̂ = g H_σ⁻¹ couples everyone, as Eq. (12) itself does through the
    neighbours' transmitted rates dη̂_j/dt; that coupling is communication, not sensing.
    """
    bad_nbr, bad_leader, lines = 0, 0, []
    for top in topologies:
        A = np.asarray(top.A, dtype=float)
        b = np.asarray(top.b, dtype=float)
        n = A.shape[0]
        C, S = control_outputs(rhs, outputs, n, {"A": A, "b": b.reshape(1, -1),
                                                "Hinv": np.eye(n)})
        blocks = _follower_blocks(_dependency(C, S["X"]), n, swarm.NXF)
        allowed = (A != 0) | np.eye(n, dtype=bool)
        extra = blocks & ~allowed
        lead = _dependency(C, ca.vertcat(S["t"], S["lp"]))
        n_out = lead.shape[0] // n
        hears = np.array([lead[i * n_out:(i + 1) * n_out].any() for i in range(n)])
        extra_lead = hears & (b == 0)
        bad_nbr += int(extra.sum())
        bad_leader += int(extra_lead.sum())
        lines.append(f"{top.name}: {int(blocks.sum() - n)} follower-follower dependencies for "
                     f"{int(A.sum())} directed links, {int(extra.sum())} outside the graph; leader "
                     f"heard by F{','.join(str(i + 1) for i in np.nonzero(hears)[0])} "
                     f"(b_i = 1: F{','.join(str(i + 1) for i in np.nonzero(b)[0])})")
    ok = bad_nbr == 0 and bad_leader == 0
    return Check("structure-distributed", "Sec. III, (11)-(12)", "structure",
                 "pass" if ok else "fail",
                 "structural Jacobian of follower i's control outputs w.r.t. follower j's state "
                 "and the leader's data, A and b fixed, H_σ⁻¹ = I: " + "; ".join(lines) + ".",
                 float(bad_nbr + bad_leader), {"non_neighbour": bad_nbr, "non_leader": bad_leader})


def translation_invariant(rhs: ca.Function, outputs: ca.Function, samples: list[tuple]) -> Check:
    """Relative positioning: the control outputs are invariant under translating every
    position and the leader path together (so they use only p_i − p_j and p_i − p0).

    The exact (AD) derivative w.r.t. a common translation c is evaluated at the given
    samples of swarm inputs (a simulated trajectory): it must vanish.
    """
    X0 = samples[0][0]
    n = X0.shape[1]
    S = _symbols(n)
    c = ca.SX.sym("c", 3)
    # The position rows come first in X; the leader's path moves by its offsets in lp.
    shift = ca.vertcat(c, ca.SX.zeros(swarm.NXF - layout.POSITION.stop))
    X = S["X"] + ca.repmat(shift, 1, n)
    offsets = [c[layout.LEADER_PATH_OFFSETS.index(k)] if k in layout.LEADER_PATH_OFFSETS else 0
               for k in range(leader.NLP)]
    lp = S["lp"] + ca.vertcat(*offsets)
    args = [X if k == "X" else lp if k == "lp" else S[k] for k in swarm.SWARM_INPUTS]
    X_dot = rhs.expand()(*args)
    out = dict(zip(outputs.name_out(), outputs.expand()(*args)))
    C = ca.vertcat(X_dot[layout.NX:, :], out["tau_cmd"])
    J = ca.jacobian(ca.vec(C), c)
    f = ca.Function("J", [S[k] for k in swarm.SWARM_INPUTS] + [c], [J, ca.vec(C)])
    worst, scale = 0.0, 0.0
    for s in samples:
        Jv, Cv = f(*s, np.zeros(3))
        worst = max(worst, float(np.abs(np.array(Jv)).max()))
        scale = max(scale, float(np.abs(np.array(Cv)).max()))
    ok = worst <= 1e-8 * max(1.0, scale)
    return Check("structure-relative-positioning", "Sec. III", "structure",
                 "pass" if ok else "fail",
                 f"∂(control outputs)/∂c for a common translation c of all positions and the "
                 f"leader path: worst |entry| {fmt(worst)} over {len(samples)} trajectory samples "
                 f"(outputs up to {fmt(scale)}).", worst, {"worst": worst, "scale": scale})
