"""Underwater communication: range-limited, lossy, periodic, delayed messages.

Sec. III assumes every message arrives at once. Acoustic modems talk at about 1 Hz over a
limited range and lose messages, so here:

* every ``period`` s each follower j broadcasts (η̂_j, dη̂_j/dt, p_j) and the leader
  (p0, s0);
* the link model (sim/links.py; ``comms.model``) draws which links carry a broadcast:
  by default those within ``range`` (``leader_range`` for the leader) whose message is
  not lost (probability ``drop``, independent per undirected link and period, from a
  seeded generator);
* the broadcast is delivered ``delay`` s after it was sent. A(t), b(t) are the links
  that delivered the latest broadcast: a follower runs on that information until the
  next one, and with no link at all it holds its estimate (model/observer.py);
* received values are extrapolated to the present with the sender's velocity over
  ground R_j ν̂_j (from its ESO; it travels with the message): p_j + τ R_j ν̂_j, and
  p̂_ej + τ (R_j ν̂_j − ṗ^e_0(ŝ_j)); p0 with the velocity implied by s0. Extrapolating
  with the transmitted dη̂_j/dt instead — the observer's own correction rate, large
  in its transient — made the 100-follower swarm diverge;
* relative positions are the received ones under global positioning, measured (exact,
  at the present) under relative positioning (Sec. III);
* a decentralization schedule switches followers between global and relative
  positioning and between distributed leader links and a centralized star (every
  follower hears the leader) mid-run.

Assumption 2 is monitored on the delivered graph, not assumed.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.sparse.csgraph import connected_components

from ..model import eso
from .links import DEFAULT_LINK_MODEL, LINK_MODELS, LinkModel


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
    link model (sim/links.py)."""

    range: float
    leader_range: float
    drop: float
    period: float
    delay: float
    seed: int
    model: str = DEFAULT_LINK_MODEL


@dataclass
class Broadcast:
    """One message period: what was sent and which links carried it."""

    t: float
    eta: np.ndarray        # (6, N)
    eta_dot: np.ndarray    # (6, N)
    p: np.ndarray          # (3, N)
    p0: np.ndarray         # (3,)
    s0: np.ndarray         # (3,)
    A: np.ndarray          # (N, N) 0/1
    b: np.ndarray          # (N,) 0/1
    v: np.ndarray          # (3, N) sender's velocity over ground, R_j ν̂_j
    v_e: np.ndarray        # (3, N) rate of p̂_ej implied by it: R_j ν̂_j − ṗ^e_0(ŝ_j)
    v0: np.ndarray         # (3,) leader velocity implied by s0


def assumption2(A: np.ndarray, b: np.ndarray) -> bool:
    """Follower graph connected and at least one follower hears the leader."""
    n_comp, _ = connected_components(A, directed=False)
    return n_comp == 1 and bool(np.any(b > 0))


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


def _p0_dot_function() -> ca.Function:
    """Eq. (19)'s ṗ^e_0 from s = [χ, υ, U]: the velocity implied by a leader estimate."""
    s = ca.SX.sym("s", 3)
    return ca.Function("p0_dot_hat", [s], [eso.p0_dot_hat(s)])


class Network:
    """The message state of one run: the broadcasts in flight and delivered.

    Explicit and owned by the run loop; ``rng`` is the run's link-drop generator.
    """

    def __init__(self, model: CommsModel, schedule: tuple[Mode, ...], n: int,
                 links: LinkModel | None = None) -> None:
        self.model, self.schedule, self.n = model, schedule, n
        # a link model of the caller's own, or the registered one the scenario names
        self._links = links or LINK_MODELS[model.model]
        self.rng = np.random.default_rng(model.seed)
        self.sent: list[Broadcast] = []
        self._p0_dot = _p0_dot_function().map(n)
        self._p0_dot_1 = _p0_dot_function()

    def broadcast(self, t: float, eta: np.ndarray, eta_dot: np.ndarray, P: np.ndarray,
                  v: np.ndarray, p0: np.ndarray, s0: np.ndarray) -> Broadcast:
        """Send one period's messages; the links are drawn now (range at send time).

        ``v`` (3 × N) is each sender's estimated velocity over ground.
        """
        n = self.n
        A, b = self._links.links(self.model, P, p0, self.rng)
        _, star = modes_at(self.schedule, t, n)
        b = ((b > 0) | star).astype(float)
        v_e = v - np.array(self._p0_dot(eta[3:6]))
        v0 = np.array(self._p0_dot_1(s0)).ravel()
        msg = Broadcast(t, eta.copy(), eta_dot.copy(), P.copy(), p0.copy(), s0.copy(), A, b,
                        v.copy(), v_e, v0)
        self.sent.append(msg)
        return msg

    def delivered(self, t: float) -> Broadcast | None:
        """The latest broadcast delivered by time t, or None before the first."""
        for msg in reversed(self.sent):
            if msg.t + self.model.delay <= t + 1e-9:
                return msg
        return None

    def inputs(self, t: float, P: np.ndarray, p0: np.ndarray) -> dict[str, np.ndarray]:
        """What each follower has at t: the arguments of ``swarm.local_functions``.

        ``P`` and ``p0`` are the true present positions, used only for what the
        followers measure (relative positioning).
        """
        n = self.n
        msg = self.delivered(t)
        if msg is None:
            z3, z6 = np.zeros((3, n)), np.zeros((6, n))
            return {"nbr_eta": z6, "nbr_eta_dot": z6, "nbr_rel": z3, "deg": np.zeros((1, n)),
                    "b": np.zeros((1, n)), "rel0": z3, "s0_rx": z3}
        age = t - msg.t
        A, b = msg.A, msg.b
        eta_now = msg.eta.copy()
        eta_now[0:3] += age * msg.v_e
        p_rx = msg.p + age * msg.v
        p0_rx = msg.p0 + age * msg.v0
        relative, _ = modes_at(self.schedule, t, n)
        # column i: Σ_j a_ij (p_i − p_j); measured under relative positioning
        p_nbr = np.where(relative[None, :], P @ A, p_rx @ A)
        deg = A.sum(axis=0)
        nbr_rel = P * deg[None, :] - p_nbr
        rel0 = P - np.where(relative[None, :], p0[:, None], p0_rx[:, None])
        return {"nbr_eta": eta_now @ A, "nbr_eta_dot": msg.eta_dot @ A, "nbr_rel": nbr_rel,
                "deg": deg[None, :], "b": b[None, :], "rel0": rel0,
                "s0_rx": np.repeat(msg.s0[:, None], n, axis=1)}

    def report(self, t_final: float) -> dict:
        """Assumption 2 over the run: time broken, longest interval, link statistics."""
        period = self.model.period
        ok = np.array([assumption2(m.A, m.b) for m in self.sent])
        broken = ~ok
        longest, run = 0, 0
        for flag in broken:
            run = run + 1 if flag else 0
            longest = max(longest, run)
        return {
            "assumption2_broken_s": float(broken.sum() * period),
            "assumption2_longest_broken_s": float(longest * period),
            "mean_degree": float(np.mean([m.A.sum() / self.n for m in self.sent])),
            "mean_leader_links": float(np.mean([m.b.sum() for m in self.sent])),
            "periods": int(len(self.sent)),
        }
