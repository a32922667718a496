"""The distributed observer of the leader's information, Eqs. (11)-(12).

η0 = [p_e, s0] with p_e = p_i − p0 (follower-specific) and s0 = [χ0, υ0, U0]; each
follower i holds η̂_i. Everything here uses only what follower i has:

* its own η̂_i;
* its neighbours' messages, summed with the weights a_ij: Σ a_ij η̂_j;
* relative positions Σ a_ij (p_i − p_j) and, when b_i = 1, p_i − p0. Under global
  positioning (Sec. III) they are formed from received p_j, p0; under relative
  positioning they are measured. The law is the same function of them either way.
* the leader's s0 when b_i = 1.
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.eso import p0_dot_hat
from auvswarm.model.frames import R_IB


def mu(eta_hat: ca.SX, nbr_eta: ca.SX, nbr_rel: ca.SX, deg: ca.SX, b: ca.SX,
       rel0: ca.SX, s0: ca.SX) -> ca.SX:
    """Eq. (11): the neighbourhood estimation error μ_ηi = [μ_pi, μ_si].

    Σ_j a_ij (η̂_i − η̂_j − [p_i − p_j; 0]) + b_i (η̂_i − [p_i − p0; s0]), written with
    the neighbour sums so that the size of the function does not depend on the degree.
    """
    y0 = ca.vertcat(rel0, s0)
    return (deg + b) * eta_hat - nbr_eta - ca.vertcat(nbr_rel, ca.SX.zeros(3)) - b * y0


def sgn(mu_: ca.SX, eps: ca.SX) -> ca.SX:
    """sign(μ) of Eq. (12), optionally as tanh(μ/ε).

    ε > 0 (a scenario setting) replaces the discontinuous sign by a boundary layer of
    width ε so that a fixed-step integrator does not chatter; ε = 0 is the exact sign.
    """
    return ca.if_else(eps > 0, ca.tanh(mu_ / ca.fmax(eps, 1e-300)), ca.sign(mu_))


def drive(mu_: ca.SX, K_eta: ca.SX, beta: ca.SX, eps: ca.SX) -> ca.SX:
    """The local part of Eq. (12): g_i = −K_η μ_ηi − β_η sign(μ_ηi).

    Eq. (12) reads α_i dη̂_i/dt − Σ_j a_ij dη̂_j/dt = g_i; stacked over the swarm this is
    H_σ dη̂/dt = g with H_σ = L_σ + B_σ (``eta_hat_dot_swarm``), or, on a vehicle, α_i
    dη̂_i/dt = g_i + Σ_j a_ij dη̂_j/dt with the neighbours' transmitted rates
    (``eta_hat_dot_local``).
    """
    return -K_eta * mu_ - beta * sgn(mu_, eps)


def eta_hat_dot_local(g: ca.SX, nbr_eta_dot: ca.SX, deg: ca.SX, b: ca.SX) -> ca.SX:
    """Eq. (12) as printed, for one vehicle: (g_i + Σ a_ij dη̂_j/dt) / α_i.

    An isolated follower (α_i = 0: no neighbour, no leader link, Assumption 2 broken)
    has g_i = 0 and no neighbour rates, so it holds its estimate; the floor on α_i only
    keeps that 0/0 finite.
    """
    return (g + nbr_eta_dot) / ca.fmax(deg + b, 1e-9)


def prediction(psi: ca.SX, theta: ca.SX, nu_hat: ca.SX, s_hat: ca.SX) -> ca.SX:
    """The drift of η_i that follower i can predict alone: [R^I_B ν̂ − ṗ^e_0(ŝ); 0].

    Not in the paper. η_i = [p_i − p0; s0] moves with the vehicle's own velocity
    (Eq. (6), from its ESO) minus the leader's (Eq. (19), from its own estimate ŝ).
    Under delayed, lossy messages (sim/comms/network.py) the observer integrates this
    prediction and lets the consensus of Eq. (12) correct it: an isolated follower, or a
    group that has lost the leader, then dead-reckons with the last known leader motion
    instead of holding a position estimate that the leader has left behind.
    """
    return ca.vertcat(ca.mtimes(R_IB(psi, theta), nu_hat) - p0_dot_hat(s_hat), ca.SX.zeros(3))
