"""The scenario's ``leader`` section: the leader's path (Sec. VI) and, an extension of
the paper, its ``deviation`` from the plan the followers are given.

The path per axis is c0 + c1 t + a cos(ω t) + b sin(ω t) (model/leader.py). The
leader FLIES ``plan + deviation`` (each term added, the same ω): what it transmits and
what the metrics measure against; the followers hold only the plan (their start-up
estimates, the onboard programs' ``lp``, the network's plan line). With the default
deviation (every term 0) both are the paper's single path.
"""
from __future__ import annotations

import numpy as np

from auvswarm.sim.scenario.types import NONNEGATIVE, REAL, Section

#: The terms of one axis, in the order of the leader vector (model/leader.py).
TERMS = ("offset", "rate", "cos", "sin")


class Axis(Section):
    """One axis of the leader's path c0 + c1 t + a cos(omega t) + b sin(omega t)."""
    offset: REAL
    rate: REAL
    cos: REAL
    sin: REAL


class DeviationAxis(Axis):
    """One axis of the leader's departure from its plan, each term 0 unless given."""
    offset: REAL = 0.0
    rate: REAL = 0.0
    cos: REAL = 0.0
    sin: REAL = 0.0


class Deviation(Section):
    """What the flown path adds to the plan, per axis (the plan's ω)."""
    x: DeviationAxis = DeviationAxis()
    y: DeviationAxis = DeviationAxis()
    z: DeviationAxis = DeviationAxis()


def _vector(omega: float, axes: tuple[Axis, Axis, Axis]) -> np.ndarray:
    return np.array([omega] + [getattr(a, k) for a in axes for k in TERMS], dtype=float)


class Leader(Section):
    """The leader's plan (``omega``, ``x``, ``y``, ``z``) and its ``deviation``."""
    omega: NONNEGATIVE
    x: Axis
    y: Axis
    z: Axis
    deviation: Deviation = Deviation()

    def vector(self) -> np.ndarray:
        """The plan's leader vector of model/leader.py: [ω, then offset, rate, cos, sin
        per axis]: what the followers are given."""
        return _vector(self.omega, (self.x, self.y, self.z))

    def flown(self) -> np.ndarray:
        """The leader vector of the path the leader flies: the plan's plus the
        deviation's terms (ω unchanged; the path is linear in the terms)."""
        dev = self.deviation
        return self.vector() + _vector(0.0, (dev.x, dev.y, dev.z))
