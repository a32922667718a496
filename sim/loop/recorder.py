"""The record of a run, shared by every stepping loop (sim/loop/runner.py, sim/loop/deployed.py).

A loop hands the recorder what it has at each log instant (or a block of instants):
the time, the active graph, the swarm state and the logged outputs of
``swarm.LOG_OUTPUTS``. The recorder keeps the rows of X that are logged (the plant's
from the vehicle description, the estimators' from the method description), each series
in one array along time. ``SimResult`` and ``Divergence`` are what a run returns.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from auvswarm.model import swarm
from auvswarm.model.spec import Method, Vehicle


@dataclass(frozen=True)
class Divergence:
    """Where a run stopped on a NaN or an Inf."""

    t: float
    follower: int
    quantity: str

    @property
    def message(self) -> str:
        return (f"diverged at t = {self.t:.4f} s: follower F{self.follower}, "
                f"{self.quantity} is not finite")


@dataclass
class SimResult:
    """A logged run: ``log`` arrays (see sim/loop/metrics.py for keys), ``meta`` (JSON-able)."""

    log: dict[str, np.ndarray]
    meta: dict
    wall_time_s: float
    divergence: Divergence | None = field(default=None)
    #: Of ``wall_time_s``, the time before the first step (backend, initial state,
    #: disturbance table): ``auvswarm bench`` times the stepping loop without it.
    setup_time_s: float = 0.0
    #: The method that ran (``meta["method"]`` is its name).
    method: Method | None = None
    #: The Eq. (34) errors of ``log`` (``metrics.tracking_errors``), computed once by the
    #: runner for the summary and the figures alike (real work at N = 1000); None: not yet
    #: computed (a run read back from its directory), each user computes them.
    errors: dict[str, np.ndarray | None] | None = None


def first_divergence(X_next: np.ndarray, t: float, names: list[str]) -> Divergence | None:
    """The first non-finite entry of a state (rows × N) reached at ``t``, or None."""
    bad = ~np.isfinite(X_next)
    if not bad.any():
        return None
    row, col = np.argwhere(bad)[0]
    return Divergence(t=t, follower=int(col) + 1, quantity=names[row])


def log_rows(method: Method, veh: Vehicle, keep_state: bool = False) -> dict[str, np.ndarray]:
    """Rows of X behind each logged state quantity: the plant's, then the method's.

    ``a``, the actuators' states, where the plant has them (``Vehicle.actuators``).
    ``keep_state`` adds ``X``, every row (every filter and ESO state), which the
    verification's Lyapunov terms need; at N = 600 it is gigabytes, hence optional.
    """
    att = veh.attitude
    out = {"p": np.array(veh.position), "theta": np.array(att[0]), "psi": np.array(att[1]),
           "nu": np.array(veh.velocity)}
    if veh.actuators:
        out["a"] = np.array([r for _, r in veh.actuators])
    for name, parts in method.logged.items():
        out[name] = np.concatenate([veh.nx + method.offset(block) + np.asarray(idx)
                                    for block, idx in parts])
    if keep_state:
        out["X"] = np.arange(swarm.nxf(method, veh))
    return out


def step_counts(t_final: float, dt: float, log_dt: float) -> tuple[int, int]:
    """(steps in the run, steps between two log samples) of the fixed-step loop."""
    return int(round(t_final / dt)), max(1, int(round(log_dt / dt)))


def instants(t_final: float, dt: float, log_dt: float) -> int:
    """Log instants of the fixed-step loop: every ``step_counts``'s interval from 0, and
    the last step."""
    steps, every = step_counts(t_final, dt, log_dt)
    return steps // every + 1 + (steps % every != 0)


def _index(rows: np.ndarray) -> int | slice | np.ndarray:
    """Rows of X as the recorder indexes them at every block: a run of consecutive rows
    as a slice, one row as an integer (a view of the block, no gather), else the rows."""
    if rows.ndim == 0:
        return int(rows)
    if rows.size and np.array_equal(rows, np.arange(rows[0], rows[0] + rows.size)):
        return slice(int(rows[0]), int(rows[0]) + rows.size)
    return rows


class Recorder:
    """Collects a run's log, block by block, in one layout for every loop.

    Each series is one array along time, made at the first block with room for
    ``instants`` (grown, doubled, past it): a block is copied once, into place, and the
    log is views of the arrays, not their chunks joined at the end.

    Parameters
    ----------
    rows : mapping
        Logged state quantities: name -> rows of X (``log_rows``).
    extra : tuple of str
        Further per-instant series a loop records (e.g. the network's degrees).
    instants : int
        The instants the loop will record (``instants``), if it knows; 0: grown as they come.
    """

    def __init__(self, rows: Mapping[str, np.ndarray], extra: tuple[str, ...] = (),
                 instants: int = 0) -> None:
        self._rows = {k: np.asarray(v) for k, v in rows.items()}
        self._take = {k: _index(v) for k, v in self._rows.items()}
        self._extra = extra
        self._room = instants
        self._series: dict[str, np.ndarray] = {}
        self._n = 0

    def log_also(self, rows: Mapping[str, np.ndarray]) -> None:
        """More logged state quantities (name -> rows of X), before the first block: a
        loop's own state beside the method's (sim/loop/deployed.py's navigation)."""
        assert not self._series, "rows added after the first block"
        self._rows.update({k: np.asarray(v) for k, v in rows.items()})
        self._take = {k: _index(v) for k, v in self._rows.items()}

    def add_block(self, t: np.ndarray, sigma: np.ndarray, X_tn: np.ndarray,
                  outs: Mapping[str, np.ndarray], **extra: np.ndarray) -> None:
        """L instants: ``t``, ``sigma`` (L,), the state (L, N, rows of X) and the outputs,
        (L, N, k) per follower, (L, 3) for the leader's; ``extra`` series (L, N), or
        (1, N) for a value held over the L."""
        L, n, series = len(t), self._n, self._series
        if not series or n + L > len(series["t"]):
            parts = {"t": np.asarray(t, dtype=float), "sigma": np.asarray(sigma, dtype=int),
                     **{key: np.asarray(outs[key]) for key in swarm.LOG_OUTPUTS},
                     **{key: np.asarray(extra[key]) for key in self._extra}}
            self._reserve(n + L, self._shapes(parts, X_tn))
        # each part straight into its series (cast to the series' dtype): asked at every
        # block, a few microseconds each
        series["t"][n:n + L] = t
        series["sigma"][n:n + L] = sigma
        for key, idx in self._take.items():
            series[key][n:n + L] = X_tn[:, :, idx]
        for key in swarm.LOG_OUTPUTS:
            series[key][n:n + L] = outs[key]
        for key in self._extra:
            series[key][n:n + L] = extra[key]
        self._n = n + L

    def _shapes(self, parts: Mapping[str, np.ndarray], X_tn: np.ndarray
                ) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
        """Each series' shape of one instant and dtype, from a block's parts."""
        shapes = {k: (parts[k].shape[1:], parts[k].dtype) for k in ("t", "sigma")}
        shapes.update({k: ((*X_tn.shape[1:2], *idx.shape), X_tn.dtype)
                       for k, idx in self._rows.items()})
        shapes.update({k: (v.shape[1:], v.dtype) for k, v in parts.items() if k not in shapes})
        return shapes

    def _reserve(self, need: int, shapes: dict[str, tuple[tuple[int, ...], np.dtype]]
                 ) -> None:
        """Room for ``need`` instants in every series (made at the first block)."""
        room = max(need, self._room, 2 * len(self._series.get("t", ())))
        for key, (shape, dtype) in shapes.items():
            grown = np.empty((room, *shape), dtype=dtype)
            if key in self._series:
                grown[:self._n] = self._series[key][:self._n]
            self._series[key] = grown

    def add(self, t: float, sigma: int, X: np.ndarray, outs: Mapping[str, np.ndarray],
            **extra: np.ndarray) -> None:
        """One instant: the state (rows of X × N) and outputs as the model returns them
        (rows × N per follower, 3 × 1 for the leader's), ``extra`` series (N,)."""
        per = {k: (outs[k].reshape(1, -1) if k in swarm.LEADER_OUTPUTS else outs[k].T[None])
               for k in swarm.LOG_OUTPUTS}
        self.add_block(np.array([t]), np.array([sigma]), X.T[None], per,
                       **{k: np.asarray(extra[k]).ravel()[None] for k in self._extra})

    def log(self) -> dict[str, np.ndarray]:
        """The log: each series along time (T, ...), views of the recorder's arrays."""
        return {key: v[:self._n] for key, v in self._series.items()}
