"""The stepping loop of a prescribed topology schedule σ(t) (the paper's setting).

Backends that have a block kernel (the generated C) advance several log intervals per
call where the topology is constant; elsewhere, and to locate the first non-finite
step of a block, the loop steps one step at a time. The log is the same either way.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from auvswarm.model import swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.sim.loop.backends import Backend, Topo
from auvswarm.sim.loop import sensors
from auvswarm.sim.loop.disturbance import Disturbance
from auvswarm.sim.loop.draws import Draws
from auvswarm.sim.loop.recorder import Divergence, Recorder, first_divergence, step_counts
from auvswarm.sim.scenario import Scenario


#: Most values of the draws a block reads (sim/loop/draws.py: 64 MB of doubles, 160 draws of
#: 10,000 followers).
MAX_DRAW_VALUES = 8_000_000


@dataclass
class _Loop:
    """What the loop holds fixed: the scenario's clock, graphs, disturbance, backend."""

    sc: Scenario
    be: Backend
    draws: Draws
    topos: dict[int, Topo]
    n_steps: int
    log_every: int
    switches: np.ndarray
    names: list[str]

    def disturbance(self, t: float) -> np.ndarray:
        """The disturbance (and sensor noise) held at t, (rows, N)."""
        return self.draws.at(self.draws.dist.index(t))


class _NoBar:
    """The progress bar's interface, doing nothing: a run without a bar (the API's
    default) does not import tqdm."""

    def update(self, n: int) -> None:
        """Ignore ``n`` more steps."""

    def close(self) -> None:
        """Nothing to close."""


class _LateBar:
    """A tqdm bar that appears only once the run has taken ``delay`` seconds: a run
    shorter than that (the paper's) neither imports tqdm nor prints a
    bar that would be gone before it is read. The steps done before it appears are its
    initial count."""

    def __init__(self, total: int, desc: str, delay: float = 0.5) -> None:
        self.total, self.desc, self.done = total, desc, 0
        self.start, self.delay = time.perf_counter(), delay
        self.bar = None

    def update(self, n: int) -> None:
        """``n`` more steps done."""
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif time.perf_counter() - self.start >= self.delay:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, initial=self.done, unit="step",
                            mininterval=0.5, desc=self.desc, leave=False)

    def close(self) -> None:
        """Close the bar if it appeared."""
        if self.bar is not None:
            self.bar.close()


def _bar(progress: bool, total: int, desc: str) -> _NoBar | _LateBar:
    """A progress bar over ``total`` steps (``_LateBar``), or a ``_NoBar`` when
    ``progress`` is off."""
    return _LateBar(total, desc) if progress else _NoBar()


def switch_steps(sc: Scenario, n_steps: int) -> np.ndarray:
    """Steps k at which the active graph differs from the one at step k − 1.

    The candidates are the steps nearest to ``switch_times``; ``index_at`` decides, so
    this agrees with the step-by-step lookup.
    """
    ks = set()
    for ts in sc.schedule.switch_times(sc.t_final):
        c = int(round(ts / sc.dt))
        for k in (c - 1, c, c + 1):
            if 0 < k <= n_steps and (sc.schedule.index_at(k * sc.dt)
                                     != sc.schedule.index_at((k - 1) * sc.dt)):
                ks.add(k)
    return np.array(sorted(ks), dtype=int)


def _block_span(lp: _Loop, k: int) -> int:
    """Steps of the largest block that starts at k and ends before the next switch and
    the end (0: none), of at most ``MAX_DRAW_VALUES`` drawn values but one interval."""
    if not lp.be.max_block or k % lp.log_every:
        return 0
    nxt = lp.switches[lp.switches > k]
    room = min(lp.n_steps, nxt[0] if nxt.size else lp.n_steps) - k
    dist = lp.draws.dist
    per_draw = dist.n_followers * lp.draws.rows_per_draw
    per_interval = dist.rate_hz * lp.sc.dt * lp.log_every      # draws an interval spans
    draws = max(1, int((MAX_DRAW_VALUES / per_draw - 1) / per_interval))
    return min(lp.be.max_block, draws, room // lp.log_every) * lp.log_every


def _times_rows(lp: _Loop, k: int, span: int) -> tuple[np.ndarray, np.ndarray]:
    """The times of steps k..k + span − 1 and the draw each reads."""
    ts = np.arange(k, k + span) * lp.sc.dt     # the same floats as k * dt step by step
    return ts, np.minimum(lp.draws.dist.index(ts), lp.draws.n_draws - 1)


def _block(lp: _Loop, rec: Recorder, X: np.ndarray, k: int, span: int,
           idx: int) -> np.ndarray | None:
    """Advance ``span`` steps in one call and record them; None if the block is not
    finite (then nothing is recorded)."""
    sc = lp.sc
    ts, rows = _times_rows(lp, k, span)
    # made here, not in a thread while the kernel steps: a third thread on the two cores
    # misled the kernel's adaptive choice into serial steps (measured on swarm-10000)
    ds = lp.draws.window(int(rows[0]), int(rows[-1]) + 1)
    X_next, X_log, out = lp.be.block(X, ts, ds, rows - rows[0], lp.topos[idx], sc.dt)
    if not (np.isfinite(X_next).all() and np.isfinite(X_log).all()):
        return None
    L = span // lp.log_every
    outs = {key: (out[key].T if key in swarm.LEADER_OUTPUTS else out[key].transpose(1, 2, 0))
            for key in swarm.LOG_OUTPUTS}
    # (L, N, NXF): rows last, as logged
    rec.add_block(ts[::lp.log_every], np.full(L, idx), X_log.transpose(1, 2, 0), outs)
    return X_next


def run(sc: Scenario, be: Backend, X: np.ndarray, method: Method, veh: Vehicle,
        rec: Recorder, progress: bool) -> Divergence | None:
    """Step ``sc`` from X on the backend, recording into ``rec``; the divergence or None."""
    n_steps, log_every = step_counts(sc.t_final, sc.dt, sc.log_dt)
    dist = Disturbance.of(sc)
    # each graph in the backend's form once, before the steps
    topos = {i: be.topology(top) for i, top in enumerate(sc.schedule.topologies)}
    draws = Draws(dist, dist.n_draws(sc.t_final), len(veh.noise), sc.seed)
    lp = _Loop(sc, be, draws, topos, n_steps, log_every,
               switch_steps(sc, n_steps), swarm.state_names(method, veh))
    X = sensors.first_sample(X, method, veh, be.const.lp, be.const.prm, draws.at(0))
    bar = _bar(progress, n_steps, f"{sc.name} {method.name}")
    single_until, k = -1, 0        # step by step up to single_until (a non-finite block)
    divergence = None
    while True:
        t = k * sc.dt
        idx = sc.schedule.index_at(t)
        span = _block_span(lp, k) if k >= single_until else 0
        if span:
            X_next = _block(lp, rec, X, k, span, idx)
            if X_next is not None:
                X, k = X_next, k + span
                bar.update(span)
                continue
            single_until = k + span   # find the first bad step one step at a time
        d = lp.disturbance(t)
        if k % log_every == 0 or k == n_steps:
            rec.add(t, idx, X, be.outputs(X, t, d, topos[idx]))
        if k == n_steps:
            break
        X_next = be.step(X, t, d, topos[idx], sc.dt)
        divergence = first_divergence(X_next, t + sc.dt, lp.names)
        if divergence is not None:
            break
        X, k = X_next, k + 1
        bar.update(1)
    bar.close()
    return divergence
