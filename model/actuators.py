"""Actuators as they are: a propeller and two pairs of fins, lagged and rate-limited.

Not in the paper (its plant applies sat(τ, −τmax, τmax) at once). The controllers
command τ = [τu, τq, τr]; a torpedo AUV of the REMUS 100 class makes them with a
propeller (surge thrust T) and stern planes and rudder (deflections δs, δr), whose
moment is a lift: τq = k_s u_r |u_r| δs, τr = k_r u_r |u_r| δr (Prestero 2001, the fin
lift moments M_uuδs, N_uuδr). The authority of the fins therefore falls with the square
of the speed through the water u_r and vanishes at rest.

The actuator state a = [T, δs, δr] is part of the plant state. Each channel follows its
command through a first-order lag with a rate limit, ȧ = sat((a_c − a) / T_a, −ȧ_max,
ȧ_max), the command a_c being the allocation of τ at the present speed, clipped at the
channel's limit (T_max, δ_max).
"""
from __future__ import annotations

import casadi as ca

from auvswarm.model.frames import sat

#: The actuator states, in order: thrust (N), stern-plane and rudder deflections (rad).
STATES: tuple[str, ...] = ("thrust", "delta_s", "delta_r")
#: The actuators' parameters (names of ``Vehicle.own_parameters``), with their sizes.
PARAMETERS: tuple[tuple[str, int], ...] = (
    ("act_T", 3),          # lag time constants T_a of [T, δs, δr] (s)
    ("act_rate", 3),       # rate limits (N/s, rad/s, rad/s)
    ("act_thrust_max", 1),  # T_max (N)
    ("act_fin_gain", 2),   # [k_s, k_r] = [|M_uuδs|, |N_uuδr|] (kg/rad)
    ("act_fin_max", 1),    # δ_max (rad)
    ("act_fin_arm", 1),    # lever arm l of the fins behind the origin (m)
    ("act_U_alloc", 1),    # speed floor of the allocation (m/s)
)


def fin_speed(u_r: ca.SX) -> ca.SX:
    """u_r |u_r|: the fins' dynamic pressure, signed (reversing reverses the moment)."""
    return u_r * ca.fabs(u_r)


def allocation(tau_cmd: ca.SX, u_r: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """The actuator commands a_c = [T_c, δs_c, δr_c] for τ at surge speed u_r.

    The fins are allocated at the dynamic pressure u_r |u_r|, its magnitude floored at
    U_alloc²: below that speed a fin cannot give the moment asked and saturates, rather
    than being asked 1/u_r² of it; going astern the deflection reverses with the lift.
    """
    k = P["act_fin_gain"]
    q_floor = ca.if_else(u_r < 0, -1, 1) * ca.fmax(u_r**2, P["act_U_alloc"] ** 2)
    dmax = P["act_fin_max"]
    return ca.vertcat(sat(tau_cmd[0], -P["act_thrust_max"], P["act_thrust_max"]),
                      sat(tau_cmd[1] / (k[0] * q_floor), -dmax, dmax),
                      sat(tau_cmd[2] / (k[1] * q_floor), -dmax, dmax))


def rate(a: ca.SX, a_c: ca.SX, P: dict[str, ca.SX]) -> ca.SX:
    """ȧ = sat((a_c − a) / T_a, −ȧ_max, ȧ_max): first-order lag, rate-limited."""
    return sat((a_c - a) / P["act_T"], -P["act_rate"], P["act_rate"])


def forces(a: ca.SX, u_r: ca.SX, P: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
    """(τ6, τ): the generalized forces [X, Y, Z, K, M, N] and the applied [τu, τq, τr].

    The fins sit a lever arm l behind the origin, so their lift makes the moment and a
    force with it: Z = τq / l, Y = −τr / l (Prestero 2001: Z_uuδs / M_uuδs).
    """
    k, q = P["act_fin_gain"], fin_speed(u_r)
    tau_q, tau_r = k[0] * q * a[1], k[1] * q * a[2]
    arm = P["act_fin_arm"]
    tau6 = ca.vertcat(a[0], -tau_r / arm, tau_q / arm, 0, tau_q, tau_r)
    return tau6, ca.vertcat(a[0], tau_q, tau_r)
