"""The stepping loop of the swarm as deployed: onboard programs, plants, messages.

Used by ``runner.simulate`` when a scenario has a ``comms`` section. Each follower
runs its onboard program (model/onboard.py) as a discrete-time program at the control
rate (``control.rate``), the plants integrate continuously in between (model/deployed_swarm.py),
and the followers are coupled only by the messages the network (sim/comms/network.py)
carries. Between two network events (a send, a delivery, a round's close, a mode
switch) nothing is stepped in Python: the engine (sim/loop/engines.py) advances the whole
block of ticks in one call, and the loop handles only the events, vectorized over
the followers.

Any vehicle runs here (model/spec.py ``Vehicle``): a truth plant's sensor noise rows
(``Vehicle.noise``) follow the disturbance's in each plant step's draws, made as the
prescribed loop makes them (sim/loop/sensors.py, sim/loop/draws.py), its sensors are
sampled at the start as there, and the network forms the followers' relative
measurements from the positions they sense (``Vehicle.sensed_offset``), its links from
the true ones.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sps
from tqdm import tqdm

from auvswarm.codegen.deployed_kernels import MAX_BLOCK_TICKS, block_lengths
from auvswarm.model import deployed_swarm, leader, navigation, onboard, recovery, safety, swarm
from auvswarm.model import sensors as sensors_model
from auvswarm.model.spec import Method, Vehicle, block_offset
from auvswarm.sim.loop import engines, faults, sensors
from auvswarm.sim.loop.disturbance import Disturbance
from auvswarm.sim.comms.network import CommsModel, Mode, Network, Outage
from auvswarm.sim.loop.recorder import Divergence, Recorder, first_divergence
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario import Scenario
from auvswarm.sim.scenario.channel_rules import channel_of
from auvswarm.sim.scenario import navigation as nav_section

#: Series the networked loop records beside the state and outputs.
EXTRA = ("deg", "b_link")
#: Logged rows of the navigation filter's state (model/navigation.py ``NAV_LAYOUT``),
#: under these names: r̂ (the prior at each logged tick), the fixes' counts, the age
#: of the DVL's last sample, the resets after a run of rejected fixes and the attitude
#: the programs read.
NAV_LOGGED = {"nav_r": ("r",), "nav_fixes": ("accepted", "rejected"),
              "nav_dvl_age": ("dvl_age",), "nav_resets": ("resets",), "nav_att": ("att",)}


def control_period(sc: Scenario) -> float:
    """T = 1 / ``control.rate``: the onboard programs' tick."""
    return 1.0 / sc.document.control.rate


def network_of(sc: Scenario, lp: np.ndarray | None = None) -> Network:
    """The run's network from the scenario's ``comms`` and ``decentralization``; ``lp``
    the leader's plan (its parameters, model/leader.py), needed along the plan."""
    c, out = sc.comms, sc.document.recovery.outage
    model = CommsModel(range=c.range, leader_range=c.leader_range, drop=c.drop,
                       period=c.period, delay=c.delay, seed=c.seed, model=c.model,
                       channel=channel_of(c), outage=None if out is None else Outage(
                           out.t, out.duration, None if out.followers is None
                           else tuple(i - 1 for i in out.followers)))
    modes = tuple(Mode(t=m.t, positioning=m.positioning, leader=m.leader,
                       followers=None if m.followers is None
                       else tuple(i - 1 for i in m.followers))
                  for m in sc.decentralization)
    if not modes or modes[0].t > 0:
        modes = (Mode(0.0, sc.positioning, "distributed"),) + modes
    s = sc.document.safety
    safe = (np.array([1.0] + [getattr(s, name) for name, _ in safety.CONFIG_LAYOUT[1:]])
            if s.enabled else None)     # model/safety.py CONFIG_LAYOUT

    def graph(t: float) -> tuple[sps.csr_matrix, np.ndarray]:
        # the sparse adjacency: the dense A is for the interpreters, O(N^2) at swarm sizes
        top = sc.schedule.active(t)
        return top.adjacency, top.b
    plan = None
    if sc.document.recovery.extrapolate == "plan":
        if lp is None:
            raise ValueError("network_of: recovery.extrapolate: plan needs the plan lp")
        plan = _PlanLines(_Ticks(leader.leader_function(), lp, control_period(sc)))
    return Network(model, modes, sc.n_followers, control_period(sc), graph, safety=safe,
                   plan=plan, **faults.network_parts(sc))


@dataclass
class _Loop:
    """What the loop holds fixed: clock, disturbance per plant step, engine, network."""

    sc: Scenario
    eng: engines.CasadiEngine | engines.CEngine
    net: Network | None        # None: a centralized method, no messages
    table: np.ndarray          # (draws, N, rows)
    draw: np.ndarray           # draw index of every plant step of the run (+ one tick)
    m: int
    T: float
    n_ticks: int
    log_every: int
    names: list[str]
    position: list[int]
    lp: np.ndarray             # the flown path: the leader's messages and position
    faults: faults.Vehicles | None = None   # dies, joins (sim/loop/faults.py)

    @property
    def instants(self) -> int:
        """The instants a whole run logs: the ticks on the log's period before the last,
        and the last (``run``)."""
        return -(-self.n_ticks // self.log_every) + 1

    def draws(self, k: int, L: int) -> np.ndarray:
        """Ticks k..k+L−1's draws: (L, m, N, rows), tick j's plant step s of follower i,
        one gather of the table (the engine lays them out, sim/loop/groups.py)."""
        d = self.table[self.draw[k * self.m:(k + L) * self.m]]    # (L·m, N, rows)
        return d.reshape(L, self.m, *d.shape[1:])

    def disturbances(self, k: int, L: int) -> np.ndarray:
        """Ticks k..k+L−1: (rows, L·N·m), column (j·N + i)·m + s = tick j, follower i,
        plant step s (model/deployed_swarm.py)."""
        d = self.draws(k, L)
        return np.transpose(d, (3, 0, 2, 1)).reshape(d.shape[3], -1)


def navigation_parameters(sc: Scenario, method: Method, veh: Vehicle) -> np.ndarray | None:
    """The navigation filter's parameters (sim/scenario/navigation.py) where the
    scenario's ``navigation`` is on, else None; refuses a method or vehicle it cannot
    run on."""
    d = sc.document
    if not d.navigation.enabled:
        return None
    if method.centralized:
        raise ScenarioError("navigation.enabled", f"method {method.name} reads the true "
                            "offsets over its centralized link, not the onboard filter")
    if not deployed_swarm.navigates(veh):
        raise ScenarioError("navigation.enabled", f"vehicle '{veh.name}' lacks the AHRS, "
                            "depth, DVL and acoustic rows the filter reads (model/sensors.py)")
    return nav_section.parameters(d.navigation, d.vehicle.sensors, d.limits.physical.u)


def _setup(sc: Scenario, method: Method, veh: Vehicle, prm: np.ndarray, lp: np.ndarray,
           net: Network | None, T: float, m: int, plan: np.ndarray, threads: int = 1
           ) -> engines.Setup:
    # without a network (a centralized method) no event splits the run
    spans = net.nominal_spans() if net is not None else [MAX_BLOCK_TICKS]
    r = sc.document.recovery      # dead reckoning on the plan, age weighting
    rec = recovery.settings_vector(r.dead_reckoning, r.relax, r.age_scale, r.extrapolate,
                                   r.age_bound)
    return engines.Setup(sc.n_followers, m, method, veh, net is not None and sc.comms.predict,
                     lp, np.asarray(sc.offsets, dtype=float).T, prm, T, block_lengths(spans),
                     rec,
                     # the filter's code only where it is on: off, the programs as before
                     shield=sc.document.safety.enabled, plan=plan,
                     nav=navigation_parameters(sc, method, veh),
                     fault=faults.plant_input(sc, veh), threads=threads)


@dataclass
class Prepared:
    """A deployed run ready to step: its loop (engine built, disturbance drawn)."""

    loop: _Loop
    lead: ca.Function         # onboard.leader_message


def prepare(sc: Scenario, method: Method, veh: Vehicle, prm: np.ndarray, lp: np.ndarray,
            backend: str = "c", plan: np.ndarray | None = None, threads: int = 1
            ) -> Prepared:
    """Build the engine (sim/loop/engines.py), the network and the disturbance of a run.

    ``lp`` the path the leader flies (the truth: its messages, the metrics), ``plan``
    the one its followers hold (default ``lp``; runner.leader_parameters); ``threads``
    the C engine's (``engines.Setup.threads``)."""
    if sc.document.safety.enabled and not onboard.shielded(method):
        raise ScenarioError("safety.enabled", f"method {method.name}'s onboard program has "
                            "no safety filter (a layered law of model/protocol.py that takes "
                            "a shield)")
    T = control_period(sc)
    m = max(1, int(round(T / sc.dt)))
    plan = lp if plan is None else plan
    net = network_of(sc, plan) if sc.comms is not None else None
    eng = engines.make(backend, _setup(sc, method, veh, prm, lp, net, T, m, plan, threads))
    dist = Disturbance.of(sc)
    table = dist.table(sc.t_final)
    if veh.noise:   # the sensors' draws after the disturbance's, as sim/loop/draws.py
        table = np.concatenate([table, sensors.noise_table(
            sc.seed, len(table), sc.n_followers, len(veh.noise))], axis=2)
    n_ticks = int(round(sc.t_final / T))
    steps = np.arange((n_ticks + 1) * m) * (T / m)
    draw = np.minimum(dist.index(steps), len(table) - 1)
    names = swarm.state_names(method, veh)
    if eng.setup.nav is not None:
        names += [f"nav.{b}[{k}]" for b, n in navigation.NAV_LAYOUT for k in range(n)]
    loop = _Loop(sc, eng, net, table, draw, m, T, n_ticks,
                 max(1, int(round(sc.log_dt / T))), names, list(veh.position), lp,
                 faults.Vehicles.of(sc, method, veh, plan, T) if sc.document.faults
                 else None)
    return Prepared(loop, onboard.leader_message())


def run(prep: Prepared, X: np.ndarray, rec: Recorder, progress: bool
        ) -> tuple[dict, Divergence | None]:
    """Run the deployed swarm from X, recording into ``rec`` (made with ``EXTRA``).

    Returns the comms log (sparse: sim/comms/network.py's ``CommsLog``) with the comms report
    under ``report`` (empty without a network: a centralized method), and the
    divergence or None.
    """
    loop, lead = prep.loop, prep.lead
    eng, net, T, n_ticks = loop.eng, loop.net, loop.T, loop.n_ticks
    s = eng.setup     # every sensor sampled at the start, as the prescribed loop
    X = sensors.first_sample(X, s.method, s.vehicle, s.lp, s.prm, loop.table[loop.draw[0]].T)
    if s.nav is not None:
        X = _with_navigation(loop, X, rec)
    rx = np.zeros((onboard.NRX, loop.sc.n_followers), order="F")
    bar = tqdm(total=n_ticks, disable=not progress, unit="tick", mininterval=0.5,
               desc=f"{loop.sc.name} (deployed)", leave=False)
    k, divergence, leader = 0, None, _Ticks(lead, loop.lp, T)
    while True:
        t = k * T
        if loop.faults is not None:
            X = loop.faults.at_tick(k, X)
        if net is not None:
            msg0, p0 = leader.at(k)
            if net.sends_at(k) is not None:   # the links drawn on the true positions
                net.send(k, eng.message(X, rx, t), X[loop.position], msg0, p0)
            net.deliver(k, rx, _sensed_positions(loop, X, p0), p0)
        if k == n_ticks:    # the last instant logged whatever the log's period
            at = slice(0, 1)
            _record(loop, rec, rx, k, at, eng.block(X, rx, np.array([t]),
                                                    loop.draws(k, 1), at))
            break
        k_next = min(net.next_event(k + 1) if net is not None else n_ticks, n_ticks,
                     loop.faults.next_tick(k + 1) if loop.faults is not None else n_ticks)
        X, divergence = _advance(loop, rec, X, rx, k, k_next)
        if divergence is not None:
            break
        bar.update(k_next - k)
        k = k_next
    bar.close()
    if net is None:
        return {}, divergence
    return {**net.log.arrays(), "report": net.report(loop.sc.t_final)}, divergence


@dataclass
class _Ticks:
    """The outputs of ``fn(t, lp)`` at the ticks t = k T, evaluated ``MAX_BLOCK_TICKS``
    ticks at a time in one call (the function mapped over them: the same values as tick
    by tick) rather than once per event tick: the leader's message and position
    (``onboard.leader_message``), the plan (``leader.leader_function``)."""

    fn: ca.Function
    lp: np.ndarray
    T: float
    k0: int = -MAX_BLOCK_TICKS
    outs: tuple[np.ndarray, ...] = ()    # each (rows, ticks) from tick k0 on

    def at(self, k: int) -> tuple[np.ndarray, ...]:
        """Each output (rows,) at tick k."""
        if not self.k0 <= k < self.k0 + MAX_BLOCK_TICKS:
            ts = (k + np.arange(MAX_BLOCK_TICKS)) * self.T
            self.k0, self.outs = k, tuple(np.array(o) for o in self.fn(ts[None, :], self.lp))
        return tuple(o[:, k - self.k0] for o in self.outs)


@dataclass
class _PlanLines:
    """The plan's line [p0 − t v0; v0] at a send time t (``recovery.extrapolate: plan``):
    on the ticks from the leader's function at the ticks (``_Ticks``), off them from one
    call."""

    plan: _Ticks

    def __call__(self, t: float) -> np.ndarray:
        k = int(round(t / self.plan.T))
        if k * self.plan.T == t:
            p0, v0 = self.plan.at(k)[:2]
        else:
            p0, v0 = (np.array(v, dtype=float).ravel() for v in self.plan.fn(t, self.plan.lp)[:2])
        return np.concatenate([p0 - t * v0, v0])


def _with_navigation(loop: _Loop, X: np.ndarray, rec: Recorder) -> np.ndarray:
    """X with the navigation filter's rows under it, each follower's filter started on
    its first fix (``navigation.initial``: r̂ = the held offsets, the sample counts as
    seen), and those rows logged (``NAV_LOGGED``)."""
    s, cfg = loop.eng.setup, loop.sc.document.navigation
    veh, nxf = s.vehicle, swarm.nxf(s.method, s.vehicle)
    counts = [veh.states.index(k) for k in sensors_model.SAMPLE_COUNTS]
    nav0 = np.column_stack([
        np.array(ca.evalf(navigation.initial(ca.DM(X[list(veh.sensed_offset), i]),
                                             cfg.sigma_offset, cfg.sigma_bias,
                                             ca.DM(X[counts, i]),
                                             ca.DM(X[list(veh.sensed_attitude), i])))).ravel()
        for i in range(X.shape[1])])
    rec.log_also({key: np.concatenate([nxf + block_offset(navigation.NAV_LAYOUT, b)
                                       + np.arange(dict(navigation.NAV_LAYOUT)[b])
                                       for b in blocks])
                  for key, blocks in NAV_LOGGED.items()})
    return np.vstack([X, nav0])


def _sensed_positions(loop: _Loop, X: np.ndarray, p0: np.ndarray) -> np.ndarray:
    """The positions the followers measure (3, N), from which the network forms their
    relative measurements: p0 + the navigation filter's r̂ where it runs (the prior at
    the tick), else the held offsets of a vehicle with such sensors
    (``Vehicle.sensed_offset``, as ``swarm.sensed_positions``), else the true ones."""
    s = loop.eng.setup
    if s.nav is not None:
        k = swarm.nxf(s.method, s.vehicle)
        return X[k:k + 3] + p0[:, None]
    rows = s.vehicle.sensed_offset
    return X[list(rows)] + p0[:, None] if rows else X[loop.position]


def _advance(loop: _Loop, rec: Recorder, X: np.ndarray, rx: np.ndarray, k: int,
             k_end: int) -> tuple[np.ndarray, Divergence | None]:
    """Ticks k..k_end−1 in blocks of at most the engine's longest, recorded; the state
    at k_end or the first non-finite one."""
    while k < k_end:
        L = min(k_end - k, loop.eng.lengths[0])
        ts = (k + np.arange(L)) * loop.T
        # the ticks k + j on the log's instants, j ≡ −k (mod log_every)
        at = slice(-k % loop.log_every, L, loop.log_every)
        blk = loop.eng.block(X, rx, ts, loop.draws(k, L), at)
        if loop.faults is not None:
            for states in (blk.starts, blk.last.T, blk.ticks):
                if states is not None:
                    loop.faults.hold(states)
        if blk.ticks is not None and not np.isfinite(blk.ticks).all():
            j = int(np.argmax(~np.isfinite(blk.ticks).all(axis=(1, 2))))
            _record(loop, rec, rx, k, at, blk, upto=j + 1)
            return X, first_divergence(blk.ticks[j].T, ts[j] + loop.T, loop.names)
        _record(loop, rec, rx, k, at, blk)
        X, k = blk.last, k + L
    return X, None


def _record(loop: _Loop, rec: Recorder, rx: np.ndarray, k: int, at: slice,
            blk: engines.Block, upto: int | None = None) -> None:
    """Record a block's ticks k + j, j in ``at`` (those the engine copied; before
    ``upto`` where given): their starting states and outputs."""
    j = np.arange(at.start, at.stop if upto is None else upto, at.step)
    if not j.size:
        return
    outs = {key: v[:j.size] for key, v in blk.logs.items()}
    t = (k + j) * loop.T
    if loop.net is None:   # centralized: the prescribed graph index, as the prescribed loop
        sigma = np.array([loop.sc.schedule.index_at(ti) for ti in t])
        rec.add_block(t, sigma, blk.starts[:j.size], outs)
        return
    # the buffer's rows, held over the block: one row for every tick
    deg, b = (rx[onboard.rx_offset(key)][None] for key in ("deg", "b"))
    rec.add_block(t, np.zeros(j.size, dtype=int), blk.starts[:j.size], outs, deg=deg,
                  b_link=b)
