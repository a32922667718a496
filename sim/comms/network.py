"""Underwater communication: range-limited, lossy, periodic, delayed messages, as events.

Sec. III assumes every message arrives at once. Acoustic modems talk at about 1 Hz over a
limited range and lose messages, so here, on the followers' control ticks
(sim/loop/deployed.py):

* every ``period`` s a round begins; each follower j sends its onboard program's
  message (model/onboard.py: η̂_j and its drift, its transmitted rate, p_j and its
  velocity over ground R_j ν̂_j) at its slot, and the leader (p0, the velocity s0
  implies, s0, ṡ0) at the round's start and its further slots, if any (the acoustic
  super-frame: a later leader message of the round replaces the one held);
* the link model (sim/comms/links.py; ``comms.model``) draws which links carry each message
  and with what delay; every link is delivered at the first control tick at or after
  its send time plus its delay;
* a follower runs on the messages of the latest round it heard: the first delivery of a
  newer round replaces its received information, later ones of that round add to it,
  and a follower that heard nothing of a round is cleared when the round closes (the
  round's last slot plus ``delay``): it then holds or dead-reckons its estimate
  (model/observer.py);
* what a follower holds is its receive buffer (``onboard.RX_LAYOUT``): sums over its
  links of the received values written as lines in time, value − t_send · rate and
  rate, so that its program extrapolates them to the present itself (p_j + τ R_j ν̂_j,
  p̂_ej + τ (R_j ν̂_j − ṗ^e_0(ŝ_j)), ŝ_j + τ ŝ'_j, p0 + τ v0, s0 + τ ṡ0) whatever each
  message's send time;
* under relative positioning the relative positions Σ_j a_ij (p_i − p_j) and p_i − p0
  are measured when the message arrives (acoustic ranging rides on the message) and
  held; under global positioning they are formed from the received positions and the
  follower's own (measured) one;
* a decentralization schedule switches followers between global and relative
  positioning and between distributed leader links and a centralized star (every
  follower hears the leader) mid-run.

Everything is sparse: per round only the links that carried a message are kept (the
comms log is an edge list), and Assumption 2 is monitored on each round's delivered
graph, not assumed.
"""
from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sps

from auvswarm.model import onboard
from auvswarm.sim.comms.edges import assumption2_rounds
from auvswarm.sim.comms.faults import Faults, Guard, Outage
from auvswarm.sim.comms.links import DEFAULT_LINK_MODEL, LINK_MODELS, LinkModel, Links, Round
from auvswarm.sim.comms.nearest import Nearest
from auvswarm.sim.comms.sums import link_sums

#: Rows of the receive buffer that a follower's message adds to (``onboard.RX_LAYOUT``).
_F0 = onboard.rx_offset("eta")
_F1 = onboard.rx_offset("p0")
_W, _AGE = onboard.rx_offset("w"), onboard.rx_offset("age")   # model/recovery.py
_DEG, _B, _REL = (onboard.rx_offset(k) for k in ("deg", "b", "relative"))
_RELM, _REL0M = onboard.rx_offset("rel_m"), onboard.rx_offset("rel0_m")
_SAFE, _NEAR = onboard.rx_offset("safety"), onboard.rx_offset("nearest")
_MSG_P = onboard.msg_offset("p")       # a message's [p − t v; v] rows
#: A sender's entry in the nearest slots lasts this many rounds (sim/comms/nearest.py).
NEAREST_ROUNDS = 3


@dataclass(frozen=True)
class Mode:
    """The decentralization in force from ``t`` on, for ``followers`` (0-based)."""

    t: float
    positioning: str          # "global" | "relative"
    leader: str               # "distributed" | "star"
    followers: tuple[int, ...] | None = None   # None: every follower


@dataclass(frozen=True)
class CommsModel:
    """Link and message parameters (scenario section ``comms``); ``model`` names the
    link model (sim/comms/links.py)."""

    range: float
    leader_range: float
    drop: float
    period: float
    delay: float
    seed: int
    model: str = DEFAULT_LINK_MODEL
    channel: Any = None        # the link model's own section (comms.acoustic, ...), or None
    outage: Outage | None = None   # recovery.outage: a fault injected for tests


@dataclass
class _Batch:
    """Links of one round delivered at one tick: receivers' buffer rows to add."""

    round: int
    t: float                   # the send time (the leader's information is 0 s old then)
    src: np.ndarray
    dst: np.ndarray
    payload: np.ndarray        # (rows _F0:_F1, N): each sender's contribution
    leader: np.ndarray         # followers hearing the leader in this batch
    lead_payload: np.ndarray   # (12,): [p0 − t v0, v0, s0 − t ṡ0, ṡ0]


@dataclass
class CommsLog:
    """The sparse comms log: send instants, and per carried link its round."""

    t: list = field(default_factory=list)
    rounds: list = field(default_factory=list)
    src: list = field(default_factory=list)
    dst: list = field(default_factory=list)
    lead_rounds: list = field(default_factory=list)
    lead: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """``comms_t`` (sends), ``comms_round``/``comms_src``/``comms_dst`` (carried
        follower links) and ``comms_leader_round``/``comms_leader`` (leader links)."""
        def cat(parts, dtype):
            return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)
        return {"comms_t": np.array(self.t, dtype=float),
                "comms_round": cat(self.rounds, np.int32), "comms_src": cat(self.src, np.int32),
                "comms_dst": cat(self.dst, np.int32),
                "comms_leader_round": cat(self.lead_rounds, np.int32),
                "comms_leader": cat(self.lead, np.int32)}


def _clear(rx: np.ndarray, cols) -> None:
    """Clear followers' buffers but their ``age`` line: what a follower heard last
    keeps ageing while it hears nothing (model/recovery.py)."""
    rx[:_AGE, cols] = 0.0
    rx[_AGE + 1:, cols] = 0.0


def _read_only(*arrays):
    """``arrays`` (a tuple) made read-only: shared by every tick that asks for them."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return arrays


def modes_at(schedule: tuple[Mode, ...], t: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(relative positioning?, star leader link?) per follower at time t."""
    relative = np.zeros(n, dtype=bool)
    star = np.zeros(n, dtype=bool)
    for m in schedule:
        if m.t <= t + 1e-9:
            idx = slice(None) if m.followers is None else list(m.followers)
            relative[idx] = m.positioning == "relative"
            star[idx] = m.leader == "star"
    return relative, star


def ticks(seconds, T: float):
    """Control ticks of period T in ``seconds`` (a number or an array), rounded up: a
    delivery waits for the first tick at or after its instant."""
    n = np.ceil(np.asarray(seconds) / T - 1e-9).astype(int)
    return int(n) if n.ndim == 0 else n


class Network:
    """The message state of one run: the links in flight, the rounds, the log.

    Explicit and owned by the run loop; ``rng`` is the run's link-drop generator, ``T``
    the control period (events fall on ticks), ``graph(t)`` the prescribed graph, A
    sparse (``Topology.adjacency``) or dense, and b (the ``schedule`` link model);
    ``safety`` the safety filter's settings (``safety.CONFIG_LAYOUT``; None: off, its
    rows stay 0), with which the network also keeps each follower's nearest senders;
    ``plan(t)`` the leader's planned line [p0 − t v0; v0] at t where the messages are
    written relative to the plan (``recovery.extrapolate: plan``), None otherwise;
    ``faults`` the scenario's faults and ``guard`` the receivers' checks
    (sim/comms/faults.py), None: none. The
    followers' receive buffer ``rx`` (``onboard.NRX`` × N) is the loop's and is updated
    in place by ``deliver``.
    """

    def __init__(self, model: CommsModel, schedule: tuple[Mode, ...], n: int, T: float,
                 graph: Callable[[float], tuple[sps.spmatrix | np.ndarray, np.ndarray]]
                 | None = None,
                 links: LinkModel | None = None, safety: np.ndarray | None = None,
                 plan: Callable[[float], np.ndarray] | None = None,
                 faults: Faults | None = None, guard: Guard | None = None) -> None:
        self.model, self.schedule, self.n, self.T = model, schedule, n, T
        self._faults, self.guard = faults, guard
        # the faults' loss draws apart from the links': runs without a burst unchanged
        self._fault_rng = np.random.default_rng(faults.seed if faults else 0)
        # the safety filter's settings (model/safety.py CONFIG_LAYOUT) and slots, or None
        self._safety, self._plan = safety, plan
        self._nearest = (None if safety is None
                         else Nearest(n, NEAREST_ROUNDS * model.period + model.delay))
        # a link model of the caller's own, or the registered one the scenario names
        self._links = links or LINK_MODELS[model.model]
        self._graph = graph
        self.rng = np.random.default_rng(model.seed)
        self.per_round = max(1, int(round(model.period / T)))
        slots = self._links.slots(model, n) if self._links.slots else np.zeros(n)
        self._slot = np.round(np.asarray(slots) / T).astype(int) % self.per_round
        lead = self._links.leader_slots(model, n) if self._links.leader_slots else [0.0]
        # the leader's ticks in a round, the round's start (0) always among them
        self._lead_slot = np.unique(np.append(np.round(np.asarray(lead) / T).astype(int)
                                              % self.per_round, 0))
        self._offsets = np.unique(np.append(self._slot, self._lead_slot))
        # asked on every event tick: each offset's senders and the modes, found once
        self._sends = {int(off): _read_only(np.flatnonzero(self._slot == off),
                                            bool(np.isin(off, self._lead_slot)))
                       for off in self._offsets}
        self._switches = sorted(m.t for m in schedule)
        self._modes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._close_after = int(self._offsets.max()) + ticks(model.delay, T)
        self._mode_ticks = sorted({ticks(m.t, T) for m in schedule})
        self._pending: dict[int, list[_Batch]] = {}
        self._close: dict[int, int] = {}
        self._heard = np.full(n, -1)       # latest round each follower heard
        self.log = CommsLog()

    def sends_at(self, k: int) -> tuple[np.ndarray, bool] | None:
        """(senders, leader sends?) at tick k, or None when nobody sends."""
        return self._sends.get(k % self.per_round)

    def modes(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``modes_at(schedule, t, n)``, read-only, found once for each set of switches
        in force (those at or before t)."""
        key = bisect.bisect_right(self._switches, t + 1e-9)
        if key not in self._modes:
            self._modes[key] = _read_only(*modes_at(self.schedule, t, self.n))
        return self._modes[key]

    def nominal_spans(self) -> list[int]:
        """Ticks between the events of a round (sends, deliveries after ``delay``, the
        close), cyclically: the block lengths an engine is built for."""
        d = ticks(self.model.delay, self.T)
        at = np.unique(np.concatenate([self._offsets, self._slot + d, [self._close_after]])
                       % self.per_round)
        return np.diff(np.append(at, at[0] + self.per_round)).tolist()

    def next_event(self, k: int) -> int:
        """The first tick ≥ k with a send, a delivery, a round's close or a mode switch."""
        base, off = divmod(k, self.per_round)
        later = self._offsets[self._offsets >= off]
        nxt = [base * self.per_round + (later[0] if later.size else self.per_round)]
        nxt += [j for j in (*self._pending, *self._close, *self._mode_ticks) if j >= k]
        return min(nxt)

    def send(self, k: int, msg: np.ndarray, P: np.ndarray, lead: np.ndarray,
             p0: np.ndarray) -> None:
        """Send tick k's messages: ``msg`` (``onboard.NMSG`` × N) the followers'
        program outputs, ``lead`` the leader's (``onboard.leader_message``); ``P``
        (3, N) and ``p0`` the true positions, for the link draw."""
        sends = self.sends_at(k)
        if sends is None:
            return
        senders, leader = sends
        t, r = k * self.T, k // self.per_round
        links = self._links.links(self.model, Round(t, P, p0, senders, leader, self.rng,
                                                    self._graph))
        links = self._with_star(links, t, leader)
        if self.model.outage is not None:
            links = self.model.outage.cut(links, t, self.n)
        if self.guard is not None:   # a receiver knows its own estimate, whatever it sends
            self.guard.sent(senders, msg)
        if self._faults is not None:
            links = self._faults.cut(links, t, self.n, self._fault_rng)
            msg = self._faults.corrupt(msg, t)
        if k % self.per_round == 0:   # the round's start (the leader speaks first)
            self.log.t.append(t)
            self._close[r * self.per_round + self._close_after] = r
        self.log.rounds.append(np.full(len(links.src), r))
        self.log.src.append(links.src)
        self.log.dst.append(links.dst)
        self.log.lead_rounds.append(np.full(len(links.leader), r))
        self.log.lead.append(links.leader)
        payload, lead_payload = msg.copy(), lead.copy()
        e = len(links.src)
        at = k + ticks(np.concatenate([np.asarray(links.delay, dtype=float),
                                       np.asarray(links.leader_delay, dtype=float)]), self.T)
        arrive = np.unique(at)
        for j in arrive:
            if arrive.size == 1:    # one delivery tick (a model's fixed delay): every link
                src, dst, lead_to = links.src, links.dst, links.leader
            else:
                sel, sel0 = at[:e] == j, at[e:] == j
                src, dst, lead_to = links.src[sel], links.dst[sel], links.leader[sel0]
            self._pending.setdefault(int(j), []).append(
                _Batch(r, t, src, dst, payload, lead_to, lead_payload))

    def _with_star(self, links: Links, t: float, leader: bool) -> Links:
        """Add the leader links of followers in star mode (centralized: always heard)."""
        _, star = self.modes(t)
        if not (leader and star.any()):
            return links
        extra = np.setdiff1d(np.flatnonzero(star), links.leader)
        if not extra.size:
            return links
        return Links(links.src, links.dst, links.delay,
                     np.concatenate([links.leader, extra]),
                     np.concatenate([links.leader_delay, np.full(extra.size, self.model.delay)]))

    def deliver(self, k: int, rx: np.ndarray, P: np.ndarray, p0: np.ndarray) -> None:
        """Deliver what arrives at tick k into ``rx``; close rounds; set the modes.

        ``P`` and ``p0`` are the true present positions, used only for what the
        followers measure (relative positions).
        """
        for batch in self._pending.pop(k, []):
            batch = self._checked(batch, k * self.T, P)
            self._apply(batch, rx, P, p0)
            self._hear_nearest(batch, k * self.T, P)
        r = self._close.pop(k, None)
        if r is not None and self.guard is not None:
            self.guard.expire(k * self.T)
        if r is not None:    # heard nothing of round r: isolated until the next one
            silent = self._heard < r
            if silent.any():
                _clear(rx, silent)
                self._heard[silent] = r
        relative, _ = self.modes(k * self.T)
        rx[_REL] = relative
        if self._nearest is not None:   # after any clearing: the slots outlive rounds
            self._nearest.expire(k * self.T, P)
            rx[_SAFE:_SAFE + len(self._safety)] = self._safety[:, None]
            rx[_NEAR:_NEAR + self._nearest.rows.shape[0]] = self._nearest.rows

    def _plan_line(self, t: float) -> np.ndarray | None:
        """The plan's line [p0 − t v0; v0] at t (a column), None off the plan frame."""
        return None if self._plan is None else self._plan(t)[:, None]

    def _checked(self, batch: _Batch, t: float, P: np.ndarray) -> _Batch:
        """The batch without the links its receivers refuse (sim/comms/faults.py)."""
        if self.guard is None:
            return batch
        ok, ok0 = self.guard.check(t, batch.t, batch.src, batch.dst, batch.payload, batch.leader,
                                   batch.lead_payload, P, self._plan_line(batch.t))
        return _Batch(batch.round, batch.t, batch.src[ok], batch.dst[ok], batch.payload,
                      batch.leader[ok0], batch.lead_payload)

    def _hear_nearest(self, batch: _Batch, t: float, P: np.ndarray) -> None:
        """The batch's messages into the nearest slots (sim/comms/nearest.py)."""
        if self._nearest is None:
            return
        lead = np.full(len(batch.leader), self.n)
        # a sender's own [p − t v; v]: its message's rows without the freshness weight and,
        # along the plan, with the plan's line at the send time added back (model/recovery.py)
        own = batch.payload[_MSG_P:_MSG_P + 6, batch.src] / batch.payload[_W - _F0, batch.src]
        if self._plan is not None:
            own = own + self._plan(batch.t)[:, None]
        lines = np.concatenate([own,
                                np.repeat(batch.lead_payload[:6, None], len(lead), 1)], axis=1)
        self._nearest.add(t, batch.t, P, np.concatenate([batch.dst, batch.leader]),
                          np.concatenate([batch.src, lead]), lines)

    def _apply(self, batch: _Batch, rx: np.ndarray, P: np.ndarray, p0: np.ndarray) -> None:
        r, n = batch.round, self.n
        # the receivers first hearing round r (one twice is cleared twice: the same)
        to = np.concatenate((batch.dst, batch.leader))
        new = to[self._heard[to] < r]
        if new.size:
            _clear(rx, new)
            self._heard[new] = r
        src, dst = batch.src, batch.dst
        keep = self._heard[dst] == r         # a late message of an older round: dropped
        if not keep.all():
            src, dst = src[keep], dst[keep]
        # one pass of the links over the rows summed: the message's and w_j p_j, w the
        # senders' freshness weights (1 without weighting)
        a, w = _AGE - _F0, _W - _F0
        sums = link_sums(np.vstack([batch.payload[:a], P * batch.payload[w]]), src, dst)
        rx[_F0:_AGE] += sums[:a]
        np.minimum.at(rx[_AGE], dst, batch.payload[a, src])   # the freshest
        rx[_DEG] += np.bincount(dst, minlength=n)
        rx[_RELM:_RELM + 3] += P * sums[w] - sums[a:]        # Σ_j w_j (p_i − p_j)
        lead = batch.leader[self._heard[batch.leader] == r]
        if not lead.size:
            return
        rx[_AGE, lead] = np.minimum(rx[_AGE, lead], -batch.t)
        rx[_B, lead] = 1.0
        rx[_F1:_F1 + onboard.NLEADER_MSG, lead] = batch.lead_payload[:, None]
        rx[_REL0M:_REL0M + 3, lead] = P[:, lead] - p0[:, None]

    def report(self, t_final: float) -> dict:
        """Assumption 2 over the run: time broken, longest interval, link statistics."""
        a = self.log.arrays()
        R, n = len(a["comms_t"]), self.n
        ok = assumption2_rounds(a, n)
        longest, run = 0, 0
        for flag in ~ok:
            run = run + 1 if flag else 0
            longest = max(longest, run)
        period = self.model.period
        return {
            "assumption2_broken_s": float((~ok).sum() * period),
            "assumption2_longest_broken_s": float(longest * period),
            "mean_degree": float(len(a["comms_src"]) / n / max(R, 1)),
            "mean_leader_links": float(len(a["comms_leader"]) / max(R, 1)),
            "periods": int(R),
            **({} if self.guard is None else {"faults": self.guard.report()}),
        }
