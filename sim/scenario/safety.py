"""The scenario's ``safety`` section: the minimum distance and the filter that keeps it.

``distance`` is what sim/loop/metrics.py's proximity counts encounters below, and what the
safety filter (model/safety.py, the deployed swarm only) keeps every pair apart by. Its
default, 0.5 m, is the metric's as before: about a third of a REMUS 100's 1.6 m hull
(Prestero 2001, the truth plant's vehicle, sim/scenario/plant.py), above the 0.19 m at
which two hulls abreast touch and below the 1.6 m of nose to tail; a campaign that
wants a whole hull length writes ``distance: 1.6``.
"""
from __future__ import annotations

from auvswarm.sim.scenario.types import FLAG, NONNEGATIVE, POSITIVE, Section


class Safety(Section):
    """``enabled`` the filter (off: the programs' commands pass unchanged), its barrier
    gain ``gamma`` (1/s), a ``margin`` (m) on the distance and ``speed_error`` (m/s), the
    bound on how far a vehicle's velocity is from its command and from its broadcast one
    (the barrier's radius grows with it times a message's age). The number of neighbour
    slots is the onboard program's compile-time ``model.safety.K``. ``max_age`` (s): the
    oldest message the filter uses (older ones are dropped, not inflated, so that the
    radius D + margin + speed_error · age stays inside the formation's spacing; 6 s: one
    lost acoustic-6 round, model/safety.py)."""
    distance: POSITIVE = 0.5
    enabled: FLAG = False
    gamma: POSITIVE = 1.0
    margin: NONNEGATIVE = 0.2
    speed_error: NONNEGATIVE = 0.1
    max_age: POSITIVE = 6.0
