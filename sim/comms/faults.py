"""Faults on the network's side, and the receivers' checks of what they hear.

``Faults`` injects the scenario's ``faults`` (sim/scenario/faults.py, converted by
sim/loop/faults.py) into the rounds of sim/comms/network.py, above any link model: a
sender muted (dies, leaves, absent before it joins, silent), a receiver deaf (dies,
leaves, absent), a burst of loss on every link (independent, or a Gilbert–Elliott
chain), a sender's messages corrupted (garbage). Its loss draws come from a generator
of their own (each Gilbert–Elliott burst from one of its own besides), so the link
model's draws, and with them every run without a burst, are unchanged.

``Guard`` is each receiver's side (``recovery.checks``): every message, the leader's
included, passes the generated ``receive_check`` (model/receive.py, compiled from
``generated/receive_check``: model/recovery.py's ``message_check`` and the isolation
rule) before it enters the receiver's sums: a sender that fails ``isolate_after`` in a
row is isolated by that receiver (its messages dropped) until ``readmit_after`` in a row
pass. The records it advances (``receive.STATE_LAYOUT``) are arrays here, one per
(receiver, sender); the sums themselves are still formed by sim/comms/network.py. A
sender heard before and silent past ``timeout`` is reported. Its log of events is the
summary's (sim/loop/metrics.py). The leader is sender ``n``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvswarm.codegen import binding, build, deployed_kernels
from auvswarm.model import onboard, receive
from auvswarm.model.spec import block_offset
from auvswarm.sim.comms.links import Links

_MSG_ETA, _MSG_P = onboard.msg_offset("eta"), onboard.msg_offset("p")
_MSG_W = onboard.msg_offset("w")
_ISOLATED = block_offset(receive.STATE_LAYOUT, "isolated")


@dataclass(frozen=True)
class Outage:
    """Every message sent in [t, t + duration) to ``followers`` (0-based; None: all)
    is lost (scenario ``recovery.outage``)."""

    t: float
    duration: float
    followers: tuple[int, ...] | None = None

    def cut(self, links: Links, t: float, n: int) -> Links:
        """``links`` without those to the silenced followers when t is in the window."""
        if not self.t - 1e-9 <= t < self.t + self.duration - 1e-9:
            return links
        deaf = np.ones(n, bool) if self.followers is None else np.isin(np.arange(n),
                                                                       self.followers)
        keep, keep0 = ~deaf[links.dst], ~deaf[links.leader]
        return Links(links.src[keep], links.dst[keep], links.delay[keep],
                     links.leader[keep0], links.leader_delay[keep0])


@dataclass(frozen=True)
class Window:
    """``who`` (0-based; ``n``: the leader) over [start, end)."""

    who: int
    start: float
    end: float

    def on(self, t: float) -> bool:
        """Whether t lies in the window (to a tick's rounding)."""
        return self.start - 1e-9 <= t < self.end - 1e-9


@dataclass(frozen=True)
class Corruption:
    """From ``at`` the sender ``who``'s messages carry ``value`` in every row, or its
    ``rows`` ("position": p, "estimate": p̂_e) moved by ``offset``."""

    who: int
    at: float
    value: float | None = None
    offset: tuple[float, float, float] | None = None
    rows: str = "position"


@dataclass
class GilbertElliott:
    """A burst of the two-state Markov (Gilbert–Elliott) form over [start, end): one
    chain for the medium, stepped once at each send instant of the window (Gilbert 1960,
    Bell Syst. Tech. J. 39, 1253-1265; Elliott 1963, ibid. 42, 1977-1997).

    Good → bad with probability ``p_gb``, bad → good with ``p_bg``; in each state every
    link loses its message with ``loss_good`` or ``loss_bad``. Stationary: π_B = p_gb /
    (p_gb + p_bg), the mean loss π_G loss_good + π_B loss_bad; a bad spell lasts 1 / p_bg
    send instants on average (geometric), a good one 1 / p_gb. The chain's first state
    (at the window's first send) is drawn from (π_G, π_B). ``rng`` is the chain's own
    generator (its state and its links' draws), ``bad`` its state: −1 before the window,
    then 0 or 1.
    """

    start: float
    end: float
    p_gb: float
    p_bg: float
    loss_good: float
    loss_bad: float
    rng: np.random.Generator
    bad: int = -1

    @property
    def stationary_bad(self) -> float:
        """π_B = p_gb / (p_gb + p_bg)."""
        return self.p_gb / (self.p_gb + self.p_bg)

    def step(self, t: float) -> float | None:
        """The loss probability of every link sent at t (the chain stepped once), None
        outside the window."""
        if not self.start - 1e-9 <= t < self.end - 1e-9:
            return None
        u = self.rng.random()
        if self.bad < 0:
            self.bad = int(u < self.stationary_bad)
        else:
            self.bad = int(u >= self.p_bg) if self.bad else int(u < self.p_gb)
        return self.loss_bad if self.bad else self.loss_good


@dataclass(frozen=True)
class Faults:
    """The network's faults: ``mute`` senders, ``deaf`` receivers (windows), ``bursts``
    (start, end, loss) of independent loss, ``chains`` (``GilbertElliott`` bursts, each
    with its generator), ``garbage`` (``Corruption``), and ``seed`` for the burst draws."""

    mute: tuple[Window, ...] = ()
    deaf: tuple[Window, ...] = ()
    bursts: tuple[tuple[float, float, float], ...] = ()
    garbage: tuple[Corruption, ...] = ()
    seed: int = 0
    chains: tuple[GilbertElliott, ...] = ()

    def cut(self, links: Links, t: float, n: int, rng: np.random.Generator) -> Links:
        """``links`` without those of muted senders and deaf receivers at t, and those a
        burst loses."""
        muted = np.zeros(n + 1, bool)
        deaf = np.zeros(n, bool)
        for w in self.mute:
            muted[w.who] |= w.on(t)
        for w in self.deaf:
            deaf[w.who] |= w.on(t)
        keep = ~(muted[links.src] | deaf[links.dst])
        keep0 = ~deaf[links.leader] & ~muted[n]
        for start, end, loss in self.bursts:
            if start - 1e-9 <= t < end - 1e-9:
                keep &= rng.random(keep.size) >= loss
                keep0 &= rng.random(keep0.size) >= loss
        for chain in self.chains:
            loss = chain.step(t)
            if loss is not None:
                keep &= chain.rng.random(keep.size) >= loss
                keep0 &= chain.rng.random(keep0.size) >= loss
        return Links(links.src[keep], links.dst[keep], links.delay[keep],
                     links.leader[keep0], links.leader_delay[keep0])

    def corrupt(self, msg: np.ndarray, t: float) -> np.ndarray:
        """The messages (``onboard.NMSG`` × N) as sent at t: a copy, corrupted."""
        out = msg.copy()
        for g in self.garbage:
            if t < g.at - 1e-9:
                continue
            col = out[:, g.who]
            if g.value is not None:
                col[:] = g.value
            else:   # rows are lines scaled by the sender's freshness weight
                k = _MSG_P if g.rows == "position" else _MSG_ETA
                col[k:k + 3] += col[_MSG_W] * np.asarray(g.offset)
        return out


@dataclass(frozen=True)
class CheckSettings:
    """``recovery.checks`` with the scenario's bounds (sim/scenario/recovery.py): the
    follower and leader ranges (m), the speed bound (m/s)."""

    isolate_after: int
    readmit_after: int
    timeout: float
    accel: float
    margin: float
    estimate: float
    range: float
    leader_range: float
    speed: float

    def limits(self, leader: bool) -> np.ndarray:
        """``message_check``'s ``lim`` (``recovery.CHECK_LIMITS``)."""
        return np.array([self.leader_range if leader else self.range, self.speed, self.accel,
                         self.margin, self.estimate, 0.0 if leader else 1.0])


class _Links:
    """A ``_batch`` function of ``generated/receive_check`` (model/receive.py) over any
    number of links: ceil(E / ``receive.BATCH``) calls, the last one padded with zeros.

    The compiled C through the binding (codegen/binding.py, the cache and its checks of
    codegen/build.py); without a C compiler, CasADi's interpreter of the same function,
    which gives the same numbers.
    """

    def __init__(self, fn: binding.CFunction | ca.Function) -> None:
        self._fn = fn
        self._names = tuple(fn.inputs if isinstance(fn, binding.CFunction) else fn.name_in())

    def _batch(self, given: dict[str, np.ndarray], a: int, w: int) -> list[np.ndarray]:
        """The outputs of links a to a + w − 1 (w ≤ ``receive.BATCH``), the batch's
        other columns zero: written into the binding's buffers (or, for CasADi's
        function, padded copies)."""
        fn = self._fn
        if not isinstance(fn, binding.CFunction):
            cols = [np.pad(given[k][:, a:a + w], ((0, 0), (0, receive.BATCH - w)))
                    for k in self._names]
            return [np.asarray(o)[:, :w] for o in fn(*cols)]
        for k in self._names:
            buf = fn.inputs[k]
            buf[:, :w] = given[k][:, a:a + w]
            buf[:, w:] = 0.0
        fn()
        return [o[:, :w].copy() for o in fn.outputs.values()]

    def __call__(self, given: dict[str, np.ndarray]) -> list[np.ndarray]:
        """The outputs (add, code, state_next), one column per link of ``given``'s."""
        e, b = given["t"].shape[1], receive.BATCH
        parts = [self._batch(given, a, min(b, e - a)) for a in range(0, e, b)]
        return parts[0] if len(parts) == 1 else [np.hstack(col) for col in zip(*parts)]


def _receive_checks() -> tuple[_Links, _Links]:
    """The batch checks of a follower's message and of the leader's: the generated C
    (the library describes their inputs and outputs) or, without a compiler, CasADi's."""
    cc = build.find_compiler()
    if cc is None:
        batches = deployed_kernels.receive_kernel().functions[2:]
        return _Links(batches[0]), _Links(batches[1])
    names = deployed_kernels.receive_names()
    fns = binding.load(deployed_kernels.receive_library(cc), names)
    return _Links(fns[names[0]]), _Links(fns[names[1]])


@dataclass
class Guard:
    """The receivers' checks (module text): per (receiver, sender) records
    (``receive.STATE_LAYOUT``), and the log."""

    settings: CheckSettings
    n: int
    events: list = field(default_factory=list)   # (t, event, receiver, sender, code)

    def __post_init__(self) -> None:
        shape = (self.n, self.n + 1)
        self._check, self._check0 = _receive_checks()
        self._state = np.zeros((*shape, receive.NSTATE))
        self._heard_t = np.full(shape, -np.inf)
        self._lost = np.zeros(shape, bool)
        self._own = np.full((onboard.NMSG, self.n), np.nan)   # each one's last message sent

    def sent(self, senders: np.ndarray, msg: np.ndarray) -> None:
        """Receivers remember their own last message (``msg``, NMSG × N, as computed,
        before any corruption): their estimate of the leader, as lines in time."""
        self._own[:, senders] = msg[:, senders]

    def check(self, t: float, t_send: float, src: np.ndarray, dst: np.ndarray,
              payload: np.ndarray, leader: np.ndarray, lead_payload: np.ndarray,
              P: np.ndarray, plan: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Which follower links ``src`` → ``dst`` and leader links (to ``leader``) of a
        batch sent at ``t_send`` and delivered at t pass (``admit``); ``payload`` every
        follower's message, ``lead_payload`` the leader's, ``plan`` the plan's line at
        ``t_send`` where the rows are relative to it.

        Each receiver's estimate of the leader is decoded from its own last message at
        the sender's send time, as the sender's (``receive.receive_check``): under TDMA
        the receiver's last message may be a round older than the sender's (61 s on
        acoustic-100), and the leader moves ~90 m in between.
        """
        line = np.zeros((6, 1)) if plan is None else plan
        ok = self.admit(t, t_send, src, dst, P, raw=payload[:, src], own=self._own[:, dst],
                        plan=np.repeat(line, src.size, 1))
        k = leader.size
        ok0 = self.admit(t, t_send, np.full(k, self.n), leader, P,
                         raw=np.repeat(lead_payload[:, None], k, 1))
        return ok, ok0

    def admit(self, t: float, t_send: float, src: np.ndarray, dst: np.ndarray,
              P: np.ndarray, **rows: np.ndarray) -> np.ndarray:
        """Which of the links ``src`` → ``dst`` (E,) sent at ``t_send`` and delivered at
        t may be added: the generated ``receive_check`` (``receive_check_leader`` where
        the sender is the leader, ``n``) on ``rows`` (its per-link inputs: ``raw``, and
        ``own``, ``plan`` for a follower's message) and the receivers' positions ``P``.
        Advances the records and logs isolations and re-admissions."""
        if not src.size:
            return np.zeros(0, bool)
        e, s, leader = src.size, self.settings, bool(src[0] == self.n)
        given = {**rows, "t_send": np.full((1, e), t_send), "t": np.full((1, e), t),
                 "p_rx": P[:, dst], "lim": np.repeat(s.limits(leader)[:, None], e, 1),
                 "rule": np.repeat([[s.isolate_after], [s.readmit_after]], e, 1),
                 "state": self._state[dst, src].T}
        add, code, after = (self._check0 if leader else self._check)(given)
        was = self._state[dst, src, _ISOLATED] > 0.5
        self._state[dst, src] = after.T
        now = after[_ISOLATED] > 0.5
        self._heard_t[dst, src] = t
        back = self._lost[dst, src]
        for i, j in zip(dst[back], src[back]):
            self.events.append((t, "heard", int(i), int(j), 0))
        self._lost[dst, src] = False
        for x in np.flatnonzero(now & ~was):
            self.events.append((t, "isolated", int(dst[x]), int(src[x]), int(code[0, x])))
        for x in np.flatnonzero(was & ~now):
            self.events.append((t, "readmitted", int(dst[x]), int(src[x]), 0))
        return add[0] > 0.5

    def expire(self, t: float) -> None:
        """Report the senders heard before and silent past ``timeout``."""
        late = ~self._lost & np.isfinite(self._heard_t) & (t - self._heard_t > self.settings.timeout)
        for i, j in zip(*np.nonzero(late)):
            self.events.append((t, "silent", int(i), int(j), 0))
        self._lost |= late

    def report(self) -> dict:
        """The log: ``t``, ``event`` (isolated, readmitted, silent, heard), ``receiver``,
        ``sender`` (0-based; n the leader) and ``code`` (``recovery.CHECKS`` bits)."""
        cols = list(zip(*self.events)) if self.events else [(), (), (), (), ()]
        return {"t": [float(v) for v in cols[0]], "event": list(cols[1]),
                "receiver": [int(v) for v in cols[2]], "sender": [int(v) for v in cols[3]],
                "code": [int(v) for v in cols[4]]}
