"""The size of the work a scenario asks for, checked before anything is derived from it.

The schema checks each number for finiteness; these rules keep the counts derived from
several numbers finite and within the limits of sim/limits.py (steps, log samples,
message periods, followers, positions), so that ``round(span / dt)`` never meets an
infinity and no array is allocated for a run that cannot be done. Each raises
ScenarioError naming the field and the allowed range.
"""

from __future__ import annotations

import numpy as np

from auvswarm.sim.limits import (MAX_ANGLE, MAX_FOLLOWERS, MAX_LOG_SAMPLES, MAX_MESSAGE_PERIODS,
    MAX_POSITION, MAX_STEPS)
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario.leader import Axis
from auvswarm.sim.scenario.schema import Document, GeneratedFollowers


def _at_most_steps(field: str, span: float, dt: float) -> None:
    if not span / dt <= MAX_STEPS:
        raise ScenarioError(field, f"must be at most {MAX_STEPS:.0e} steps of time.dt = {dt:g}, "
                            f"i.e. <= {MAX_STEPS * dt:.6g} s, got {span:g}")


def check_time_sizes(d: Document) -> None:
    """Steps, log samples, schedule durations, the disturbance period and message timing
    within the limits (before check_time divides them by dt)."""
    t_final, dt, log_dt = d.time.t_final, d.time.dt, d.time.log_dt
    if not t_final / dt <= MAX_STEPS:
        raise ScenarioError("time.t_final / time.dt", f"must be at most {MAX_STEPS:.0e} steps, got "
                            f"{t_final / dt:.3g} (t_final = {t_final:g} s, dt = {dt:g} s)")
    _at_most_steps("time.log_dt", log_dt, dt)
    if not t_final / log_dt <= MAX_LOG_SAMPLES:
        raise ScenarioError("time.log_dt", f"must be >= time.t_final / {MAX_LOG_SAMPLES:.0e} = "
                            f"{t_final / MAX_LOG_SAMPLES:.6g} s (at most {MAX_LOG_SAMPLES:.0e} log "
                            f"samples), got {log_dt:g}")
    for k, entry in enumerate(d.topology.schedule):
        _at_most_steps(f"topology.schedule[{k}].duration", entry.duration, dt)
    if not 1.0 / d.disturbance.rate_hz / dt <= MAX_STEPS:
        raise ScenarioError("disturbance.rate_hz", f"must be >= 1 / ({MAX_STEPS:.0e} time.dt) = "
                            f"{1.0 / (MAX_STEPS * dt):.6g} Hz, got {d.disturbance.rate_hz:g}")
    if d.comms is not None:
        for key in ("period", "delay"):
            _at_most_steps(f"comms.{key}", getattr(d.comms, key), dt)
        if not t_final / d.comms.period <= MAX_MESSAGE_PERIODS:
            raise ScenarioError("comms.period", f"must be >= time.t_final / {MAX_MESSAGE_PERIODS:.0e} = "
                                f"{t_final / MAX_MESSAGE_PERIODS:.6g} s (at most "
                                f"{MAX_MESSAGE_PERIODS:.0e} message periods), got {d.comms.period:g}")


def check_leader_path(d: Document) -> None:
    """Each axis of the leader's plan, and of its deviation from it, within
    +-MAX_POSITION over the run."""
    for where, part in (("leader", d.leader), ("leader.deviation", d.leader.deviation)):
        for name in "xyz":
            _check_axis(f"{where}.{name}", getattr(part, name), d.time.t_final)


def _check_axis(field: str, axis: Axis, t_final: float) -> None:
    reach = abs(axis.offset) + abs(axis.rate) * t_final + abs(axis.cos) + abs(axis.sin)
    if not reach <= MAX_POSITION:
        raise ScenarioError(field, f"the path must stay within +-{MAX_POSITION:.0e} m "
                            f"over the run (|offset| + |rate| t_final + |cos| + |sin|), got "
                            f"{reach:.3g} m")


def check_followers_size(d: Document) -> None:
    """At most MAX_FOLLOWERS followers; a generated formation's spread within range."""
    followers = d.followers
    if isinstance(followers, GeneratedFollowers):
        spread = followers.initial.spread
        if not spread <= MAX_POSITION:
            raise ScenarioError("followers.initial.spread",
                                f"must be a number in [0, {MAX_POSITION:.0e}] m, got {spread:g}")
        lo, hi = followers.initial.psi
        if not max(abs(lo), abs(hi)) <= MAX_ANGLE:
            raise ScenarioError("followers.initial.psi", f"must be [low, high] within "
                                f"+-{MAX_ANGLE:g} rad, got [{lo:g}, {hi:g}]")
        return
    if len(followers) > MAX_FOLLOWERS:
        raise ScenarioError("followers", f"must be at most {MAX_FOLLOWERS} followers, got {len(followers)}")


def check_yaw(initial: np.ndarray) -> None:
    """Every listed follower's initial yaw (column 4 of (N, 5)) within +-MAX_ANGLE."""
    bad = np.flatnonzero(~(np.abs(initial[:, 4]) <= MAX_ANGLE))
    if bad.size:
        raise ScenarioError(f"followers[{bad[0]}].initial[4]", f"yaw psi must be within "
                            f"+-{MAX_ANGLE:g} rad, got {initial[bad[0], 4]:g}")


def check_positions(field: str, positions: np.ndarray) -> None:
    """Every coordinate of ``positions`` (N, 3) finite and within +-MAX_POSITION."""
    bad = ~(np.abs(positions) <= MAX_POSITION)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ScenarioError(field, f"every coordinate must be within +-{MAX_POSITION:.0e} m, got "
                            f"{positions[i, j]:.3g} (follower {i + 1}, axis {'xyz'[j]})")
