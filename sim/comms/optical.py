"""Short-range optical links: Mbit/s, tens of metres, loss rising with distance and turbidity.

An extension of the paper (Sec. III: messages at once) and of the ``range`` link model
(sim/comms/links.py): ``comms.model: optical``, parameters in ``comms.optical``
(sim/scenario/schema.py ``Optical``).

The link, as this model states it:

* **who.** Every follower within ``comms.range`` of a sender (``comms.leader_range`` of
  the leader) may receive it; the modems are taken as omnidirectional (an assumption:
  real LED modems have cones of 60-180°; a swarm would carry several heads) and without
  contention (at Mbit/s a round of 101 messages of 928 bits lasts 94 ms, and the beams
  are narrow), so every vehicle sends at the round's start;
* **delay.** ``bits / bit_rate + d / c_w``, c_w = 2.25e8 m/s (light in sea water,
  refractive index 1.33): under a millisecond, delivered at the next control tick;
* **loss.** The received power falls as Beer-Lambert attenuation times spherical
  spreading, P(d) ∝ exp(−c d) / d², c the beam attenuation coefficient (1/m; it is what
  turbidity raises), so the link margin in dB is ``M(d) = budget_db − 10 log10(e) · c ·
  (d − 1) − 20 log10(d)`` (d in m, ≥ 1; ``budget_db`` the margin at 1 m). Each directed
  link is lost with probability ``p(d) = drop + (1 − drop) · σ(−M(d) / fade_db)``, σ
  the logistic function: the margin fluctuates by about ``fade_db`` (scattering, ambient
  light, pointing; an assumption, as the acoustic model's). The range where M = 0 is
  ``nominal_range``: about 27 m for 46 dB in clear ocean (c = 0.15 /m), 14 m in coastal
  water (0.4 /m), 4.5 m in a turbid harbour (2.17 /m).

Published numbers behind the defaults and the scenarios:

* Sonardyne BlueComm (J. Muth, "Building a 'deeper' understanding of underwater optical
  communications", Laser Focus World, May 2017): LED systems of 1-5 Mbit/s over 10 m
  and 1-12.5 Mbit/s over 150 m; sonardyne.com, "The science behind BlueComm": range
  falls with turbidity, BlueComm 200 > 100 m in the open sea;
* AquaOptical (Doniec et al., MIT/NUS): 1.2 Mbit/s up to 30 m in clear water, 0.6 Mbit/s
  up to 9 m where the visibility was about 3 m;
* OptoCOMM (Bartolini et al., OCEANS 2016): 10 Mbit/s over 7.5 m in harbour water of
  about 1 FTU in full sunlight;
* beam attenuation coefficients of Petzold's water types (clear ocean 0.15 /m, coastal
  0.40 /m, turbid harbour 2.17 /m), as tabulated by Kaushal and Kaddoum, "Underwater
  optical wireless communication", IEEE Access 4 (2016), DOI 10.1109/ACCESS.2016.2552538.
"""
from __future__ import annotations

from typing import Any

import numpy as np


#: Light in sea water, m/s (c / 1.33).
LIGHT_SPEED = 2.25e8
_DB_PER_NEPER = 10.0 * np.log10(np.e)   # exp(−c d) in dB of power: 4.34 c d


def margin_db(d: np.ndarray | float, ch: Any) -> np.ndarray:
    """M(d) = budget_db − 4.34 c (d − 1) − 20 log10 d, d clipped to ≥ 1 m (the budget's
    reference distance: closer links are as good as at 1 m)."""
    d = np.maximum(np.asarray(d, dtype=float), 1.0)
    return ch.budget_db - _DB_PER_NEPER * ch.attenuation * (d - 1.0) - 20.0 * np.log10(d)


def loss_probability(d: np.ndarray | float, drop: float, ch: Any) -> np.ndarray:
    """p(d) = drop + (1 − drop) σ(−M(d) / fade_db)."""
    from scipy.special import expit   # here: a run without it never imports scipy

    return drop + (1.0 - drop) * expit(-margin_db(d, ch) / ch.fade_db)


def nominal_range(ch: Any) -> float:
    """The distance where the margin is zero (m); 1 m when the budget is spent there."""
    if margin_db(1.0, ch) <= 0:
        return 1.0
    hi = 2.0
    while margin_db(hi, ch) > 0:   # M falls monotonically: bracket the root
        hi *= 2.0
    from scipy.optimize import brentq   # here: a run without it never imports scipy

    return float(brentq(lambda d: float(margin_db(d, ch)), 1.0, hi, xtol=1e-9))


def link_delay(d: np.ndarray | float, ch: Any) -> np.ndarray:
    """Send to decode over d (m): the bits, then the light's flight."""
    return ch.bits / ch.bit_rate + np.asarray(d, dtype=float) / LIGHT_SPEED


def optical_links(params: Any, rnd: Any) -> tuple[np.ndarray, ...]:
    """Links within ``range`` (``leader_range`` to the leader), each direction kept with
    probability 1 − p(d). Draws: one per directed follower link in (src, dst) order,
    then one per follower for the leader's.

    ``rnd`` a ``links.Round``; returns the fields of a ``links.Links`` (links.py wraps
    them: this file imports nothing from there, so that links.py can register it).
    """
    from scipy.spatial import cKDTree   # here: a run without it never imports scipy

    ch = params.channel
    pairs = cKDTree(rnd.P.T).query_pairs(params.range, output_type="ndarray").reshape(-1, 2)
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])     # both directions
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    d = np.linalg.norm(rnd.P[:, src] - rnd.P[:, dst], axis=0)
    keep = rnd.rng.random(len(src)) >= loss_probability(d, params.drop, ch)
    src, dst, d = src[keep], dst[keep], d[keep]
    d0 = np.linalg.norm(rnd.P - rnd.p0[:, None], axis=0)
    ok = (d0 <= params.leader_range) & (rnd.rng.random(len(d0)) >= loss_probability(
        d0, params.drop, ch))
    leader = np.flatnonzero(ok) if rnd.leader else np.zeros(0, dtype=int)
    return src, dst, link_delay(d, ch), leader, link_delay(d0[leader], ch)
