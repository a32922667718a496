"""Collision avoidance: a control barrier function (CBF) filter on the guidance's commands.

The guidance (Eqs. (20)-(26)) gives a surge, pitch and yaw command (u_d, θ_d, ψ_d). Read
as a desired velocity over ground, v_d = sat(u_d, 0, ū) [cos θ_d cos ψ_d, cos θ_d sin ψ_d,
−sin θ_d] (ū the designed surge bound; the guidance's surge floored at 0, below), the
filter returns the velocity closest to it that keeps every neighbour it knows of outside
a sphere (Ames et al., *Control barrier
function based quadratic programs for safety critical systems*, IEEE TAC 2017; Ames et
al., *Control barrier functions: theory and applications*, ECC 2019):

    v* = argmin ||v − v_d||²  s.t.  a_jᵀ v ≥ b_j  for every valid neighbour slot j,

with h_j = ||p_i − p_j||² − D_j², a_j = 2 (p_i − p_j) and

    b_j = 2 (p_i − p_j)ᵀ m_j − s_j γ h_j + 2 ||p_i − p_j|| ε,     D_j = D + margin + ε τ_j.

p_j = (p_j − t_j v_j) + t v_j is the neighbour's message extrapolated to now with its
own velocity, τ_j = t − t_j ≤ τ_max the message's age (an older one is dropped). The share s_j is the neighbour's part of
the responsibility (Wang, Ames & Egerstedt, *Safety barrier certificates for
collisions-free multirobot systems*, IEEE T-RO 2017): for a follower s_j = 1/2 and m_j =
v_ref, the follower's estimate of the leader's velocity ṗ^e_0(ŝ_i) (Eq. (19)), which
every follower estimates alike: it runs the same filter, and the two constraints of a
pair, 2 Δᵀ (v_i − v_ref) ≥ −γ h / 2 and 2 Δᵀ (v_ref − v_j) ≥ −γ h / 2, add up to ḣ ≥ −γ h
(relative to a common reference, a formation that moves at v_ref is not slowed, as it
would be with absolute velocities); for the leader s_j = 1 and m_j = v_j, its
broadcast velocity (it follows its path and does not react: the follower takes all of
it). The QP is solved exactly, in straight-line code that compiles into the onboard
program (``faces``): in R³ the minimizer is the projection of v_d on the face
of at most three constraints, so it is the closest feasible one of the projections on
the faces of every subset of at most three (15 for K = 4, each a small linear solve).
Dual coordinate ascent (Hildreth 1957: λ_j ← max(0, λ_j + (b_j − a_jᵀ v)/||a_j||²), v =
v_d + Σ λ_j a_j), exact only at convergence, converges slowly where active normals are
nearly dependent (30 sweeps: p95 error 0.19 m/s on random 4-constraint problems; 3,000
sweeps still 1.4 m/s off in 16 of 2,000), so its ``ITERATIONS`` sweeps serve only where
no velocity meets every barrier (an infeasible QP). v* goes back to (u, θ, ψ) within
the surge and pitch bounds (``command``); with no constraint active the command passes
unchanged, its surge floored at 0.

The guidance's surge floored at 0. The LOS guidance steers only a vehicle
that moves forward: backwards its heading and depth loops have the wrong sign. A
follower ahead of its target gets u_d = −b_x ê_x + ... < 0 from Eq. (26) itself; in
acoustic-6 seed 26 the filter's start-up activity (slot entries 2-4 s old,
extrapolated 1-3 m off the turning senders) left F3 10.5 m ahead at t ≈ 17 s, the
guidance (every slot ≥ 9.6 m away) reversed it to u = −ū, nose-up at the pitch bound, and it
ran away in depth and sideways (215 m). With the filter on, v_d and the passed command
take max(u_d, 0): a follower ahead of its target stops and lets it catch up. The
filter's own back-off (u < 0 while a barrier is active, ``command``) stays: a torpedo
reverses its thrust faster than it turns, and a back-off ends with the encounter.

Well-posedness. A formation at spacing d_f moving at v_ref must meet every
barrier with v = v_ref, i.e. s γ h ≥ 2 d_f ε: d_f² − (D + margin + ε τ)² ≥ 4 d_f ε / γ.
Messages 12 s old (acoustic-6: a 4 s round, lost ones) grow the radius to 1.95 m,
which with the 2 m spacing of the paper's wedge fails it: the filter pushed a follower
0.3-0.5 m off in steady state. ``max_age`` τ_max (6 s by default) bounds the age the
filter uses (1.3 m: met from d_f ≥ 1.52 m at the defaults).

Guarantee. Assume (A1) kinematic tracking: every follower's velocity over ground is the
filter's v* (and the leader's its broadcast velocity); (A2) every pair is in each other's
slots with their present positions and velocities (messages of age 0, or neighbours
moving at their broadcast velocity since, ages ≤ τ_max) and the same v_ref; (A3) the QP
is feasible and v* within the surge and pitch bounds and within 90° of ψ_d (``command``
then gives it back exactly). Then every pair has ḣ ≥ −γ h (the shared constraints add
up; the leader's is whole), so h(t) ≥ h(0) e^{−γ t}: a pair that starts at least D + margin
apart stays at least D + margin ≥ D = ``safety.distance`` apart. Robustness terms
(Input-to-state safety, Kolathaya & Ames 2019): with the follower's velocity within ε of
v* and its neighbours' within ε of their broadcast one, the extrapolated position is
off by at most ε τ_j, which the radius D + margin + ε τ_j covers by the triangle
inequality, and the term 2 ||p_i − p_j|| ε covers ε of velocity error in ḣ (and the
radius's growth with the age). What it does not cover: a pair that starts closer than
D; a neighbour not among the K nearest heard (or not heard, or heard longer than τ_max
ago: an asymmetric pair gets one half of the constraint); an AUV cannot turn at once
(its commands pass the command filter and the turn-rate dynamics, so v* is reached only
within some ε that the scenario's ``speed_error`` must bound; in a start-up turn the broadcast velocity is
metres off within seconds); an infeasible QP (neighbours on every side, a neighbour
closing faster than the surge bound allows, or a formation whose own spacing is
inside the barriers) or a v* that ``command`` clips.
Not in the paper (docs/safety.md, docs/departures.md).
"""
from __future__ import annotations

import itertools

import casadi as ca

from auvswarm.model import eso
from auvswarm.model.frames import R_IB, sat
from auvswarm.model.spec import Layout, split_blocks

#: Neighbour slots in the receive buffer (a compile-time constant of the program).
K: int = 4
#: One slot: the sender's position as a line in time (p_j − t_j v_j), its velocity v_j,
#: valid (1) or empty (0), its send time t_j, its share s_j of the responsibility.
SLOT_LAYOUT: Layout = (("p", 3), ("v", 3), ("valid", 1), ("t", 1), ("share", 1))
NSLOT: int = sum(k for _, k in SLOT_LAYOUT)
#: The filter's settings (scenario section ``safety``): on (1) / off (0), D, γ, margin, ε,
#: the oldest message age τ_max (s) the filter uses.
CONFIG_LAYOUT: Layout = (("on", 1), ("distance", 1), ("gamma", 1), ("margin", 1),
                         ("speed_error", 1), ("max_age", 1))
NCONFIG: int = sum(k for _, k in CONFIG_LAYOUT)
#: Hildreth sweeps over the K constraints where the QP is infeasible (``solve``).
ITERATIONS: int = 30
#: Shares of the responsibility: a follower runs the same filter, the leader does not.
FOLLOWER_SHARE, LEADER_SHARE = 0.5, 1.0
#: Below this horizontal speed (m/s) the filtered velocity has no heading: keep ψ_d.
MIN_SPEED = 1e-3


def heading_velocity(u: ca.SX, theta: ca.SX, psi: ca.SX) -> ca.SX:
    """u times the body x axis of attitude (θ, ψ) in the inertial frame (the first
    column of R^I_B(ψ, θ), Eq. (6) with v = w = 0): the velocity the command asks for."""
    return u * R_IB(psi, theta)[:, 0]


def barrier_rows(p: ca.SX, v_ref: ca.SX, t: ca.SX, cfg: ca.SX, slots: ca.SX
                 ) -> tuple[list[ca.SX], list[ca.SX]]:
    """The K constraints a_jᵀ v ≥ b_j (module docstring); an empty slot, or one older than
    τ_max, gives a = 0, b = −1 (always met, λ_j stays 0)."""
    C = split_blocks(CONFIG_LAYOUT, cfg)
    A, b = [], []
    for j in range(K):
        S = split_blocks(SLOT_LAYOUT, slots[j * NSLOT:(j + 1) * NSLOT])
        age = ca.fmax(t - S["t"], 0)
        # a stale entry's radius D + margin + ε τ grows into the formation's own spacing
        # (module docstring, well-posedness): past τ_max it is dropped, not inflated
        valid = S["valid"] * (age <= C["max_age"])
        rel = p - (S["p"] + t * S["v"])
        dist = ca.norm_2(rel)
        radius = C["distance"] + C["margin"] + C["speed_error"] * age
        h = dist**2 - radius**2
        s = S["share"]
        m = (2 * s - 1) * S["v"] + 2 * (1 - s) * v_ref   # s = 1: v_j; s = 1/2: v_ref
        bj = 2 * ca.dot(rel, m) - s * C["gamma"] * h + 2 * dist * C["speed_error"]
        A.append(valid * 2 * rel)
        b.append(valid * bj - (1 - valid))
    return A, b


def hildreth(A: list[ca.SX], b: list[ca.SX], v_d: ca.SX, iterations: int = ITERATIONS
             ) -> tuple[ca.SX, ca.SX]:
    """min ||v − v_d||² s.t. a_jᵀ v ≥ b_j by Hildreth's method, ``iterations`` sweeps:
    (v, Σ λ_j), the latter 0 when no constraint is active.

    Dual coordinate ascent on λ ≥ 0 with v = v_d + Σ λ_j a_j: each step maximizes the
    dual in λ_j alone (Hildreth 1957); at convergence v is the exact minimizer.
    """
    lam = [ca.SX(0) for _ in A]
    v = v_d
    norms = [ca.dot(a, a) + 1e-9 for a in A]   # an empty slot's a = 0: no division by 0
    for _ in range(iterations):
        for j, a in enumerate(A):
            new = ca.fmax(0, lam[j] + (b[j] - ca.dot(a, v)) / norms[j])
            v = v + (new - lam[j]) * a
            lam[j] = new
    return v, sum(lam)


def faces(A: list[ca.SX], b: list[ca.SX], v_d: ca.SX, fallback: ca.SX
          ) -> tuple[ca.SX, ca.SX]:
    """The QP's exact solution: (v*, whether a constraint is active).

    In R³ the minimizer is the projection of v_d on the face of at most three
    constraints with independent normals (KKT and Carathéodory), so it is the closest to
    v_d of the projections on the faces of every subset of at most three constraints that
    meets all of them: K = 4 gives 15 candidates, each a 1-3 dimensional linear solve,
    straight-line code. ``fallback`` where none is feasible (an infeasible QP).
    """
    n = len(A)
    best, best_d, found = fallback, ca.SX(0), ca.SX(0)
    candidates = [()] + [S for r in range(1, min(n, 3) + 1)
                         for S in itertools.combinations(range(n), r)]
    for S in candidates:
        if S:
            A_S = ca.horzcat(*[A[j] for j in S]).T
            G = ca.mtimes(A_S, A_S.T) + 1e-12 * ca.SX.eye(len(S))  # an empty slot: a = 0
            lam = ca.solve(G, ca.vertcat(*[b[j] for j in S]) - ca.mtimes(A_S, v_d))
            v = v_d + ca.mtimes(A_S.T, lam)
        else:
            v = v_d
        ok = ca.SX(1)
        for a_j, b_j in zip(A, b):
            ok = ca.logic_and(ok, ca.dot(a_j, v) >= b_j - 1e-9 * (1 + ca.fabs(b_j)))
        d = ca.sumsqr(v - v_d)
        better = ca.logic_and(ok, ca.logic_or(ca.logic_not(found), d < best_d))
        best = ca.if_else(better, v, best)
        best_d = ca.if_else(better, d, best_d)
        found = ca.logic_or(found, ok)
    return best, ca.logic_or(ca.logic_not(found), best_d > 0)


def solve(A: list[ca.SX], b: list[ca.SX], v_d: ca.SX, iterations: int = ITERATIONS
          ) -> tuple[ca.SX, ca.SX]:
    """min ||v − v_d||² s.t. a_jᵀ v ≥ b_j: (v*, active), exact (``faces``); Hildreth's
    ``iterations`` sweeps stand in where the constraints admit no velocity."""
    return faces(A, b, v_d, hildreth(A, b, v_d, iterations)[0])


def qp_function(n: int = K, iterations: int = ITERATIONS, exact: bool = True
                ) -> ca.Function:
    """``qp(A (n × 3), b (n), v_d (3)) -> v``: the filter's QP alone (tests), solved
    exactly (``solve``) or by Hildreth's sweeps alone."""
    A, b, v_d = ca.SX.sym("A", n, 3), ca.SX.sym("b", n), ca.SX.sym("v_d", 3)
    rows, rhs = [A[j, :].T for j in range(n)], [b[j] for j in range(n)]
    v = (solve if exact else hildreth)(rows, rhs, v_d, iterations)[0]
    return ca.Function("qp", [A, b, v_d], [v], ["A", "b", "v_d"], ["v"])


def command(v: ca.SX, u_max: ca.SX, theta_max: ca.SX, psi_d: ca.SX
            ) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(u, θ, ψ) for velocity v within the vehicle's bounds.

    The axis is ±v, the sign that keeps the heading within 90° of ψ_d (a torpedo turns
    slowly: a neighbour ahead makes it back off, u < 0, not turn about; the horizontal
    part decides, since a steep v_d's horizontal part may reverse while v_d does not),
    its pitch within ±θ_max (``mag_theta``) and u the component of v along that axis
    within ±ū. Below ``MIN_SPEED`` of horizontal speed ψ_d is kept.
    """
    horizontal = ca.norm_2(v[0:2])
    forward = ca.if_else(ca.cos(psi_d) * v[0] + ca.sin(psi_d) * v[1] >= 0, 1, -1)
    x = forward * v / ca.fmax(ca.norm_2(v), MIN_SPEED)
    theta = sat(ca.asin(sat(-x[2], -1, 1)), -theta_max, theta_max)
    psi = ca.if_else(horizontal > MIN_SPEED, ca.atan2(x[1], x[0]), psi_d)
    u = ca.dot(v, heading_velocity(1, theta, psi))
    return sat(u, -u_max, u_max), theta, psi


def filter_function(iterations: int = ITERATIONS) -> ca.Function:
    """``safety_filter(cmd, p, v_ref, t, cfg, slots, u_max, theta_max) -> cmd_safe``.

    ``cmd`` [u_d, θ_d, ψ_d] from the guidance, ``p`` the follower's position, ``v_ref``
    its estimate of the leader's velocity (the followers' common reference), ``t`` now,
    ``cfg`` (``CONFIG_LAYOUT``), ``slots`` (K × ``SLOT_LAYOUT``), ``u_max`` the surge
    bound ū, ``theta_max`` the pitch bound. With ``on`` = 0 ``cmd_safe`` is ``cmd``
    itself (the same value, not a recomputation); on, with no constraint active, ``cmd``
    with its surge floored at 0 (module docstring).
    """
    cmd, p, v_ref = ca.SX.sym("cmd", 3), ca.SX.sym("p", 3), ca.SX.sym("v_ref", 3)
    t, u_max, theta_max = ca.SX.sym("t"), ca.SX.sym("u_max"), ca.SX.sym("theta_max")
    cfg, slots = ca.SX.sym("cfg", NCONFIG), ca.SX.sym("slots", K * NSLOT)
    A, b = barrier_rows(p, v_ref, t, cfg, slots)
    # the guidance's u_d is a gain times an error, tens of m/s far from the target, and
    # negative ahead of it: the velocity the vehicle can be asked for is forward, within
    # its surge bound (backwards, the LOS heading and depth loops are unstable)
    forward = ca.fmax(cmd[0], 0)
    v_d = heading_velocity(ca.fmin(forward, u_max), cmd[1], cmd[2])
    v_star, active = solve(A, b, v_d, iterations)
    safe = ca.vertcat(*command(v_star, u_max, theta_max, cmd[2]))
    # no constraint active: the guidance's command itself (its surge floored at 0), not
    # its round trip
    own = ca.vertcat(forward, cmd[1], cmd[2])
    out = ca.if_else(cfg[0] > 0.5, ca.if_else(active, safe, own), cmd)
    return ca.Function("safety_filter", [cmd, p, v_ref, t, cfg, slots, u_max, theta_max],
                       [out], ["cmd", "p", "v_ref", "t", "cfg", "slots", "u_max",
                               "theta_max"], ["cmd_safe"])


#: The shield's inputs in the follower law (``protocol.follower_function``): its
#: position p, now t, ``CONFIG_LAYOUT`` and the K slots.
SHIELD_LAYOUT: Layout = (("p", 3), ("t", 1), ("cfg", NCONFIG), ("slots", K * NSLOT))
NSHIELD: int = sum(k for _, k in SHIELD_LAYOUT)


def shield(x: ca.SX, G: dict, s0_hat: ca.SX, P: dict[str, ca.SX]) -> dict:
    """The guidance's commands ``G`` (``protocol._guidance``) through the filter:
    ``x`` (``SHIELD_LAYOUT``), the reference velocity ṗ^e_0(ŝ0) from the follower's
    estimate ŝ0 (Eq. (19)), the surge bound ū and the command filter's pitch bound."""
    X = split_blocks(SHIELD_LAYOUT, x)
    cmd = ca.vertcat(G["u_d"], G["theta_d"], G["psi_d"])
    out = filter_function()(cmd, X["p"], eso.p0_dot_hat(s0_hat), X["t"], X["cfg"],
                            X["slots"], P["u_bar"], P["mag_theta"])
    return {**G, "u_d": out[0], "theta_d": out[1], "psi_d": out[2]}
