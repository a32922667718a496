"""The scenario's ``faults`` on the deployed swarm: the vehicles' side, and the network's.

``network_parts`` turns the section (sim/scenario/faults.py) and ``recovery.checks``
into the network's ``Faults`` and ``Guard`` (sim/comms/faults.py). ``Vehicles`` acts on
the swarm state between the engine's blocks (sim/loop/deployed.py splits the blocks at
its instants): a follower that dies is held where it stopped, its velocities zero; one
that joins is held out of the water (its launch state, out of every distance:
sim/loop/metrics.py) until its instant t_j, then released from the plan: at rest at its
planned slot p0p(t_j) + d_i, level, heading along the plan's course χ0p(t_j), with the
plan's estimates η̂ = [d_i; s0p(t_j)] and the translational ESO's first measurement
ξ̂p = R^B_I (d_i − o d_i) (model/startup.py's launch, at t_j). The slots are apart, so
it meets nobody on its way in; it dead-reckons on the plan (its leader information is
older than ``recovery.age_bound``) until it hears the swarm.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvswarm.model import deployed_swarm, eso, leader, startup, swarm
from auvswarm.model.spec import Method, Vehicle, block_offset
from auvswarm.sim.comms.faults import (CheckSettings, Corruption, Faults, GilbertElliott,
                                       Guard, Window)
from auvswarm.sim.scenario import Scenario
from auvswarm.sim.scenario.faults import FAULTY_KINDS, PLANT_KINDS

#: The faults' burst draws: the comms seed plus this, apart from the link draws (a
#: Gilbert–Elliott burst's: [comms seed, this, its index among them]).
BURST_SEED_OFFSET = 7919


def _who(follower: int | str, n: int) -> int:
    """0-based follower, or n for the leader."""
    return n if follower == "leader" else int(follower) - 1


def network_faults(sc: Scenario) -> Faults | None:
    """The network's side of the scenario's faults, None without any."""
    faults, n = sc.document.faults, sc.n_followers
    if not faults:
        return None
    mute, deaf, bursts, garbage, chains = [], [], [], [], []
    for f in faults:
        if f.kind in ("dies", "leaves"):
            i = _who(f.follower, n)
            mute.append(Window(i, f.at, np.inf))
            deaf.append(Window(i, f.at, np.inf))
        elif f.kind == "joins":
            i = _who(f.follower, n)
            mute.append(Window(i, 0.0, f.at))
            deaf.append(Window(i, 0.0, f.at))
        elif f.kind == "silent":
            mute.append(Window(_who(f.follower, n), f.start, f.end))
        elif f.kind == "burst" and f.model == "iid":
            bursts.append((f.start, f.end, f.loss))
        elif f.kind == "burst":
            chains.append(GilbertElliott(
                f.start, f.end, f.p_gb, f.p_bg, f.loss_good, f.loss_bad,
                np.random.default_rng([sc.comms.seed, BURST_SEED_OFFSET, len(chains)])))
        elif f.kind == "garbage":
            garbage.append(Corruption(_who(f.follower, n), f.at,
                                      None if f.value is None else float(f.value),
                                      f.offset, f.field))
    return Faults(tuple(mute), tuple(deaf), tuple(bursts), tuple(garbage),
                  seed=sc.comms.seed + BURST_SEED_OFFSET, chains=tuple(chains))


def plant_input(sc: Scenario, veh: Vehicle) -> np.ndarray | None:
    """The plant fault input (``Vehicle.fault_layout`` × N, model/deployed_swarm.py) of
    the scenario's ``stuck`` and ``sensor-dropout`` events: each stuck actuator's
    instant and value, each silent sensor's window; None for a vehicle without one."""
    if not veh.n_fault:
        return None
    out = deployed_swarm.no_fault(veh, sc.n_followers)
    names = [a for a, _ in veh.actuators]

    def row(block: str, k: int) -> int:
        return block_offset(veh.fault_layout, block) + k
    for f in sc.document.faults:
        i = f.follower - 1 if f.kind in PLANT_KINDS else None
        if f.kind == "stuck":
            k = names.index(f.actuator)
            out[row("stuck_at", k), i], out[row("held", k), i] = f.at, f.value
        elif f.kind == "sensor-dropout":
            k = veh.sensors.index(f.sensor)
            out[row("dropped_from", k), i], out[row("dropped_to", k), i] = f.start, f.end
    return out


def speed_bound(sc: Scenario) -> float:
    """The fastest a vehicle moves over ground (m/s): ‖[u, v, w]‖ of ``limits.physical``
    plus the current's mean and amplitude."""
    ph, cur = sc.document.limits.physical, sc.document.current
    return float(np.linalg.norm([ph.u, ph.v, ph.w]) + np.linalg.norm(cur.V0)
                 + np.linalg.norm(cur.amplitude))


def guard_of(sc: Scenario) -> Guard | None:
    """The receivers' checks (``recovery.checks``), None when off."""
    c = sc.document.recovery.checks
    if not c.enabled:
        return None
    # the schedule delivers the prescribed graphs whatever the distance: no range to check
    far = sc.comms.model == "schedule"
    ranges = (np.inf, np.inf) if far else (sc.comms.range, sc.comms.leader_range)
    s = CheckSettings(c.isolate_after, c.readmit_after, c.timeout, c.accel, c.margin,
                      c.estimate, *ranges, speed_bound(sc))
    return Guard(s, sc.n_followers)


def network_parts(sc: Scenario) -> dict:
    """``Network``'s ``faults`` and ``guard`` keywords (sim/comms/network.py)."""
    return {"faults": network_faults(sc), "guard": guard_of(sc)}


def release(sc: Scenario, method: Method, veh: Vehicle, plan: np.ndarray, i: int,
            t: float) -> tuple[np.ndarray, np.ndarray]:
    """(rows, values) of follower i's state set when it is released at t (module text)."""
    p0, _, s0, _ = (np.asarray(v, dtype=float).ravel() for v in leader.leader_function()(t, plan))
    d = np.asarray(sc.offsets, dtype=float)[i]
    att = np.array([0.0, s0[0]])                      # [θ, ψ]: level, along χ0p(t)
    origin = float(sc.document.gains.eso.origin == "formation")
    xi = np.asarray(eso.xi_p(att[1], att[0], eso.observed_position(d, d, origin)),
                    dtype=float).ravel()
    e0, e1 = swarm.eta_rows(method, veh)
    x0, x1 = startup.eso_output_rows(method, veh)
    rows = np.concatenate([list(veh.position), list(veh.attitude), np.arange(e0, e1),
                           np.arange(x0, x1)]).astype(int)
    return rows, np.concatenate([p0 + d, att, d, s0, xi])


@dataclass
class Vehicles:
    """The vehicles' side (module text): ``dies`` {i: t}, ``joins`` {i: (t, rows,
    values)} (the state rows a release sets), the velocity rows, the columns held."""

    T: float
    dies: dict[int, float]
    joins: dict[int, tuple[float, np.ndarray, np.ndarray]]
    velocity: list[int]
    held: dict[int, np.ndarray] = field(default_factory=dict)

    @classmethod
    def of(cls, sc: Scenario, method: Method, veh: Vehicle, plan: np.ndarray,
           T: float) -> "Vehicles":
        """From the scenario's faults; ``plan`` the leader's plan the followers hold."""
        dies = {f.follower - 1: f.at for f in sc.document.faults if f.kind == "dies"}
        joins = {f.follower - 1: (f.at, *release(sc, method, veh, plan, f.follower - 1, f.at))
                 for f in sc.document.faults if f.kind == "joins"}
        return cls(T, dies, joins, list(veh.velocity))

    def _tick(self, t: float) -> int:
        return int(np.ceil(t / self.T - 1e-9))

    def next_tick(self, k: int) -> int | float:
        """The first tick ≥ k at which a vehicle dies or joins (inf: none)."""
        ticks = [self._tick(t) for t in (*self.dies.values(), *(j[0] for j in self.joins.values()))]
        later = [j for j in ticks if j >= k]
        return min(later) if later else np.inf

    def at_tick(self, k: int, X: np.ndarray) -> np.ndarray:
        """The state at tick k after the events due by then, the held columns held."""
        if k == 0:
            for i in self.joins:
                self.held[i] = X[:, i].copy()
        for i, t in self.dies.items():
            if self._tick(t) == k:
                col = X[:, i].copy()
                col[self.velocity] = 0.0
                self.held[i] = col
        for i, (t, rows, values) in self.joins.items():
            if self._tick(t) == k and i in self.held:
                col = self.held.pop(i)
                col[rows] = values
                X[:, i] = col
        for i, col in self.held.items():
            X[:, i] = col
        return X

    def hold(self, states: np.ndarray) -> np.ndarray:
        """States (..., N, rows: a block's ticks, each follower's state a row) with the
        held followers' held, in place."""
        for i, col in self.held.items():
            states[..., i, :] = col
        return states


def present(sc: Scenario, t: np.ndarray) -> np.ndarray:
    """(T, N) whether each follower is in the water at each sample (not before it joins)."""
    out = np.ones((len(t), sc.n_followers), bool)
    for f in sc.document.faults:
        if f.kind == "joins":
            out[:, f.follower - 1] = t >= f.at - 1e-9
    return out


def healthy(sc: Scenario) -> list[int]:
    """The followers (0-based) no fault of ``FAULTY_KINDS`` names."""
    bad = {f.follower - 1 for f in sc.document.faults if f.kind in FAULTY_KINDS}
    return [i for i in range(sc.n_followers) if i not in bad]


def _detections(f, who: int, log: dict, good: set[int]) -> dict:
    """When ``who``'s fault was first noticed, by which healthy receivers, and the
    intervals each isolated it (1-based receivers)."""
    start = f.window[0]
    hits = [(t, r) for t, e, r, s in zip(log["t"], log["event"], log["receiver"], log["sender"])
            if s == who and r in good and t >= start - 1e-9 and e in ("isolated", "silent")]
    iso: dict[int, list] = {}
    for t, e, r, s in zip(log["t"], log["event"], log["receiver"], log["sender"]):
        if s != who:
            continue
        if e in ("isolated", "silent"):     # refused, or silent past the timeout
            iso.setdefault(r, []).append([t, None])
        elif e in ("readmitted", "heard") and iso.get(r):
            iso[r][-1][1] = t
    first = min(t for t, _ in hits) if hits else None
    return {"detected_t": first, "detected_after_s": None if first is None else first - start,
            "detected_by": sorted({r + 1 for t, r in hits if t == first}),
            "noticed_by": sorted({r + 1 for _, r in hits}),
            "isolated": [{"by": r + 1, "from": a, "to": b} for r, v in sorted(iso.items())
                         for a, b in v]}


def _max(x: np.ndarray) -> float | None:
    return float(np.max(x)) if x.size and np.isfinite(x).all() else None


def plant_effect(f, run: dict, E_P: np.ndarray | None) -> dict:
    """What a ``stuck`` or ``sensor-dropout`` event did, from the run's log ``run``:
    the value held and the follower's largest E_P from the fault on (m); a dropout's
    navigation error ‖r̂ − r‖ at its start and its largest in the window (m; None when
    the swarm does not navigate)."""
    t, i = np.asarray(run["t"], dtype=float), f.follower - 1
    start, end = f.window
    after = t >= start - 1e-9
    if f.kind == "stuck":
        return {"actuator": f.actuator, "held": f.value,
                "EP_max_after": None if E_P is None else _max(E_P[after, i])}
    out = {"sensor": f.sensor, "nav_error_at_start": None, "nav_error_max": None}
    if "nav_r" in run:
        err = np.linalg.norm(run["nav_r"][:, i] - (run["p"][:, i] - run["p0"]), axis=1)
        inside = after & (t < end - 1e-9)
        out.update(nav_error_at_start=_max(err[after][:1]), nav_error_max=_max(err[inside]))
    return out


def fault_summary(sc: Scenario, comms: dict | None, converged: list,
                  run: dict | None = None, E_P: np.ndarray | None = None) -> dict:
    """The summary's ``faults``: each event with its detection and isolations (a
    truth plant's with what it did, ``plant_effect``, from the run's log ``run`` and
    E_P), the healthy followers and those lost (1-based), from the network's ``faults``
    log (sim/comms/faults.py) and each follower's convergence time (None: never)."""
    n, log = sc.n_followers, (comms or {}).get("faults")
    good = healthy(sc)
    events = []
    for f in sc.document.faults:
        # a burst names no sender, and a join is no fault of the sender's to detect
        who = None if f.kind in ("burst", "joins") else _who(getattr(f, "follower", "leader"), n)
        start, end = f.window
        e = {"kind": f.kind, "follower": getattr(f, "follower", None), "from": start,
             "to": None if np.isinf(end) else end}
        if log is not None and who is not None:
            e.update(_detections(f, who, log, set(good)))
        if f.kind in PLANT_KINDS and run is not None:
            e.update(plant_effect(f, run, E_P))
        events.append(e)
    lost = [{"follower": f.follower, "t": f.at, "why": f.kind}
            for f in sc.document.faults if f.kind in ("dies", "leaves")]
    gone = {x["follower"] for x in lost}
    lost += [{"follower": i + 1, "t": None, "why": "never converged"}
             for i in range(n) if converged[i] is None and i + 1 not in gone]
    return {"events": events, "healthy": [i + 1 for i in good], "lost": lost}
