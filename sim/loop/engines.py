"""Engines of the deployed swarm (software in the loop): who evaluates the ticks.

Both evaluate the same functions of model/deployed_swarm.py, a block of L control ticks with the
receive buffers held and the followers' messages, so the network (sim/comms/network.py)
sees the same messages from either:

* ``c``: the generated kernel (codegen/deployed_kernels.py) compiled into the cache, one call per
  block of up to ``lengths[0]`` ticks with preallocated buffers; with ``Setup.threads`` > 1
  the followers in that many groups, one a thread (sim/loop/groups.py), the same
  numbers whatever their count; a vehicle or method with an operation the kernel's
  emitter has no C for (``soa.UnsupportedOperation``) runs on the interpreter, with a
  warning;
* ``casadi``: the CasADi interpreter on the (expanded) tick, tick by tick: the check
  (on one thread, whatever ``Setup.threads``).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from auvswarm.codegen import binding, build, soa
from auvswarm.codegen import deployed_kernels
from auvswarm.model import deployed_swarm, recovery, swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.sim.loop.backends import BackendUnavailable
from auvswarm.sim.loop.groups import Groups

NAMES = ("c", "casadi")

@dataclass(frozen=True)
class Setup:
    """What an engine is built for and holds fixed over a run."""

    n: int
    m: int                      # plant RK4 steps per tick
    method: Method
    vehicle: Vehicle
    predict: bool
    lp: np.ndarray
    D_off: np.ndarray           # (3, N)
    prm: np.ndarray
    T: float                    # control period
    lengths: tuple[int, ...]    # ticks per block call, largest first
    rec: np.ndarray = field(default_factory=lambda: recovery.settings_vector())
    shield: bool = False        # the programs with the safety filter (model/safety.py)
    #: the leader's plan the programs hold (None: ``lp``, the path the leader flies)
    plan: np.ndarray | None = None
    #: the navigation filter's parameters (model/navigation.py ``NAV_PARAMETERS``;
    #: None: the programs read the held fixes, no filter code)
    nav: np.ndarray | None = None
    #: the plant fault input (``Vehicle.fault_layout`` × N: the stuck actuators and
    #: silent sensors of sim/loop/faults.py; None: none)
    fault: np.ndarray | None = None
    #: threads the C engine's kernel shares the followers among (codegen/deployed_soa.py)
    threads: int = 1

    @property
    def held(self) -> np.ndarray:
        """The plan the onboard programs are given."""
        return self.lp if self.plan is None else self.plan


@dataclass(frozen=True)
class Block:
    """What the loop reads of a block of L ticks: the ticks ``at`` (a slice of range(L):
    those on the log's instants) and the state after the last tick, not every tick's
    (ten a logged instant at swarm sizes). ``last`` and ``starts`` are copies; the logs
    and ``ticks``, with one group, views of the engine's outputs (the C engine's are its
    buffers, overwritten by its next call: read them before it)."""

    starts: np.ndarray              # (J, N, NXF): the state at the start of each tick ``at``
    logs: dict[str, np.ndarray]     # their logged outputs: (J, N, rows), the leader's (J, rows)
    last: np.ndarray                # (NXF, N): the state after the last tick
    #: (L, N, NXF) the state after every tick where the states hold a NaN or an Inf (the
    #: loop finds where it diverged), else None
    ticks: np.ndarray | None = None


def _pick(groups: Groups, outs: list, X: np.ndarray, L: int, at: slice) -> Block:
    """The ``Block`` of L ticks from X, ``outs`` the outputs (X after each tick, then
    ``swarm.LOG_OUTPUTS``; those of a block of L or more ticks, its first L read)."""
    x, j = outs[0][:, :groups.k * L * groups.size], range(L)[at]
    starts = np.empty((len(j), groups.n, x.shape[0]))
    if len(j) and j.start == 0:    # the first tick's start is X, the others' the state before
        starts[0] = X.T
        groups.picked(x, L, slice(j.step - 1, j.stop - 1, j.step), starts[1:])
    else:
        groups.picked(x, L, slice(j.start - 1, j.stop - 1, j.step), starts)
    logs = {k: v[:, :L][:, at].T if k in swarm.LEADER_OUTPUTS else groups.picked(v, L, at)
            for k, v in zip(swarm.LOG_OUTPUTS, outs[1:])}
    last = groups.last(x, L)
    # every tick scanned: a state may turn non-finite between the ticks read
    ticks = None if np.isfinite(x).all() else groups.picked(x, L, slice(None))
    return Block(starts, logs, last, ticks)


def _fault_argument(setup: Setup) -> list[np.ndarray]:
    """The plant fault input as the tick takes it: [``Setup.fault``] (``no_fault``
    where None) for a vehicle with one (``Vehicle.n_fault``), else nothing."""
    s = setup
    if not s.vehicle.n_fault:
        return []
    return [deployed_swarm.no_fault(s.vehicle, s.n) if s.fault is None else s.fault]


class CasadiEngine:
    """The CasADi interpreter on the tick function, one tick per call."""

    name = "casadi"
    #: Above this many followers the tick is interpreted as MX rather than expanded.
    EXPAND_MAX = 200

    def __init__(self, setup: Setup) -> None:
        self.setup = setup
        self.lengths = setup.lengths
        s = setup
        nav = s.nav is not None
        self._tick = deployed_swarm.tick_function(s.n, s.m, s.method, s.vehicle, s.predict,
                                                  s.shield, nav)
        self._msg = (None if s.method.centralized
                     else deployed_swarm.message_function(s.n, s.method, s.vehicle, s.predict,
                                                          nav))
        if s.n <= self.EXPAND_MAX:
            self._tick = self._tick.expand()
            self._msg = self._msg and self._msg.expand()

    def block(self, X: np.ndarray, rx: np.ndarray, ts: np.ndarray, ds: np.ndarray,
              at: slice) -> Block:
        """len(ts) ticks from X with ``rx`` held, the draws ``ds`` (L, m, N, rows); the
        ticks ``at`` read (``Block``)."""
        s = self.setup
        extra = ([] if s.nav is None else [s.nav]) + _fault_argument(s)
        parts: list[list] = []
        x = X
        for j, t in enumerate(ts):
            # the tick's draws (rows, N·m), column i·m + s: follower i, plant step s
            d = ds[j].transpose(2, 1, 0).reshape(ds.shape[3], -1)
            out = self._tick(x, rx, t, s.lp, s.held, d, s.D_off, s.prm, s.T, s.rec, *extra)
            x = np.array(out[0])
            parts.append([np.array(o) for o in out])
        return _pick(Groups.of(s.n, 1), [np.hstack(col) for col in zip(*parts)], X, len(ts), at)

    def message(self, X: np.ndarray, rx: np.ndarray, t: float) -> np.ndarray:
        """The followers' messages (NMSG, N) at (X, rx, t)."""
        s = self.setup
        given = {"X": X, "rx": rx, "t": t, "D_off": s.D_off, "prm": s.prm, "T": s.T,
                 "plan": s.held, "rec": s.rec, "lp": s.lp, "nav": s.nav}
        return np.array(self._msg.call({k: given[k] for k in self._msg.name_in()})["msg"])


class CEngine:
    """The generated kernel: one call per block of up to ``lengths[0]`` ticks (the
    shortest block of ``lengths`` that holds them, its times past them NaN:
    codegen/sil_driver.c runs those before the first); the followers in ``groups`` (one
    a thread)."""

    name = "c"

    def __init__(self, setup: Setup, cc: str) -> None:
        self.setup = s = setup
        self.groups = g = Groups.of(s.n, s.threads)
        lib = deployed_kernels.deployed_library(g.size, s.m, s.lengths, s.method,
                                                s.vehicle, s.predict, s.shield, cc,
                                                s.nav is not None, g.k)
        # the functions' rows and block lengths as the library describes them
        fns = binding.load(lib, deployed_kernels.deployed_names(g.size, s.m, s.lengths,
                                                                s.method, g.k))
        self._msg = next((f for name, f in fns.items() if name.startswith("sil_message")),
                         None)   # a centralized method sends none
        self._blocks = {f.inputs["t"].shape[1]: f for f in fns.values() if f is not self._msg}
        self.lengths = tuple(sorted(self._blocks, reverse=True))
        for f in fns.values():   # the constants are written once
            g.pad(s.D_off, f.inputs["D_off"])
            f.inputs["prm"][:, 0] = s.prm
            f.inputs["T"][0, 0] = s.T
            if "lp" in f.inputs:
                f.inputs["lp"][:, 0] = s.lp
            if "plan" in f.inputs:
                f.inputs["plan"][:, 0] = s.held
            if "rec" in f.inputs:
                f.inputs["rec"][:, 0] = s.rec
            if "nav" in f.inputs:
                f.inputs["nav"][:, 0] = s.nav
            for value in _fault_argument(s):
                if deployed_swarm.FAULT_INPUT in f.inputs:   # not the message's
                    g.pad(value, f.inputs[deployed_swarm.FAULT_INPUT])

    def block(self, X: np.ndarray, rx: np.ndarray, ts: np.ndarray, ds: np.ndarray,
              at: slice) -> Block:
        """len(ts) ticks (at most ``lengths[0]``) in one call, the draws ``ds`` (L, m,
        N, rows); the ticks ``at`` read."""
        g, L = self.groups, len(ts)
        f = self._blocks[min(n for n in self.lengths if n >= L)]
        g.pad(X, f.inputs["X"])
        g.pad(rx, f.inputs["rx"])
        f.inputs["t"][0, :L] = ts
        f.inputs["t"][0, L:] = np.nan     # the ticks past the L: not run
        g.dist(ds, f.inputs["dist"])
        f()
        return _pick(g, list(f.outputs.values()), X, L, at)

    def message(self, X: np.ndarray, rx: np.ndarray, t: float) -> np.ndarray:
        f = self._msg
        self.groups.pad(X, f.inputs["X"])
        self.groups.pad(rx, f.inputs["rx"])
        f.inputs["t"][0, 0] = t
        f()
        return self.groups.followers(f.outputs["msg"])


def make(name: str, setup: Setup) -> CasadiEngine | CEngine:
    """The engine ``name`` (one of ``NAMES``); ``c`` without a compiler warns once and
    returns the interpreter."""
    if name not in NAMES:
        raise ValueError(f"backend: '{name}' does not run the deployed swarm; "
                         f"allowed: {', '.join(NAMES)}")
    if name == "c":
        cc = build.find_compiler()
        if cc is None:
            warnings.warn("backend 'c': no C compiler found (set $CC or install cc); using "
                          "the CasADi interpreter instead", BackendUnavailable, stacklevel=3)
            return CasadiEngine(setup)
        try:
            return CEngine(setup, cc)
        except soa.UnsupportedOperation as exc:
            warnings.warn(f"backend 'c': {exc}; using the CasADi interpreter instead",
                          BackendUnavailable, stacklevel=3)
    return CasadiEngine(setup)

