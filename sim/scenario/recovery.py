"""The scenario's ``recovery`` section (model/recovery.py): a follower that
hears nothing, the age of relayed information, and a comms outage to test them."""
from __future__ import annotations

from typing import Optional

from auvswarm.model.recovery import DEAD_RECKONING, EXTRAPOLATE
from auvswarm.sim.scenario.types import (NONNEGATIVE, POSITIVE, Section, choice, integer, optional,
    sequence)


class Outage(Section):
    """A comms fault (sim/comms/network.py): every message sent in [t, t + duration) to
    ``followers`` (1-based; None: all) is lost, the leader's and the neighbours'."""
    t: NONNEGATIVE
    duration: POSITIVE
    followers: optional(sequence(integer(1), what="follower indices")) = None


class Recovery(Section):
    """A follower that hears nothing, and the age of relayed information
    (model/recovery.py): ``dead_reckoning`` off (the paper's) or on the leader's
    ``plan``, its relaxation rate ``relax`` (1/s), the freshness scale ``age_scale``
    (s; 0: no age weighting), whether held values are extrapolated on lines or along
    the ``plan`` (``extrapolate``), and an ``outage`` to test them (deployed path
    only)."""
    dead_reckoning: choice(*DEAD_RECKONING) = "off"
    relax: NONNEGATIVE = 10.0
    age_scale: NONNEGATIVE = 0.0
    extrapolate: choice(*EXTRAPOLATE) = "line"
    outage: Optional[Outage] = None

