"""The record of a run, shared by every stepping loop (sim/runner.py, sim/networked.py).

A loop hands the recorder what it has at each log instant (or a block of instants):
the time, the active graph, the swarm state and the logged outputs of
``swarm.LOG_OUTPUTS``. The recorder keeps the rows of X that are logged (the plant's
from the vehicle description, the estimators' from the method description) and joins
the chunks once at the end. ``SimResult`` and ``Divergence`` are what a run returns.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..model import swarm
from ..model.spec import Method, Vehicle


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
    """A logged run: ``log`` arrays (see sim/metrics.py for keys), ``meta`` (JSON-able)."""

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
    #: runner for the summary and the figures alike (0.2 s at N = 1000); None: not yet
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

    ``keep_state`` adds ``X``, every row (every filter and ESO state), which the
    verification's Lyapunov terms need; at N = 600 it is gigabytes, hence optional.
    """
    att = veh.attitude
    out = {"p": np.array(veh.position), "theta": np.array(att[0]), "psi": np.array(att[1]),
           "nu": np.array(veh.velocity)}
    for name, parts in method.logged.items():
        out[name] = np.concatenate([veh.nx + method.offset(block) + np.asarray(idx)
                                    for block, idx in parts])
    if keep_state:
        out["X"] = np.arange(swarm.nxf(method, veh))
    return out


def step_counts(t_final: float, dt: float, log_dt: float) -> tuple[int, int]:
    """(steps in the run, steps between two log samples) of the fixed-step loop."""
    return int(round(t_final / dt)), max(1, int(round(log_dt / dt)))


class Recorder:
    """Collects a run's log, chunk by chunk, in one layout for every loop.

    Parameters
    ----------
    rows : mapping
        Logged state quantities: name -> rows of X (``log_rows``).
    extra : tuple of str
        Further per-instant series a loop records (e.g. the network's degrees).
    """

    def __init__(self, rows: Mapping[str, np.ndarray], extra: tuple[str, ...] = ()) -> None:
        self._rows = dict(rows)
        self._extra = extra
        self._chunks: dict[str, list] = {k: [] for k in ("t", "sigma", *self._rows,
                                                         *swarm.LOG_OUTPUTS, *extra)}

    def add_block(self, t: np.ndarray, sigma: np.ndarray, X_tn: np.ndarray,
                  outs: Mapping[str, np.ndarray], **extra: np.ndarray) -> None:
        """L instants: ``t``, ``sigma`` (L,), the state (L, N, rows of X) and the outputs,
        (L, N, k) per follower, (L, 3) for the leader's; ``extra`` series (L, N)."""
        self._chunks["t"].append(np.asarray(t, dtype=float))
        self._chunks["sigma"].append(np.asarray(sigma))
        for key, idx in self._rows.items():
            self._chunks[key].append(X_tn[:, :, idx])
        for key in swarm.LOG_OUTPUTS:
            self._chunks[key].append(outs[key])
        for key in extra:
            self._chunks[key].append(np.asarray(extra[key]))

    def add(self, t: float, sigma: int, X: np.ndarray, outs: Mapping[str, np.ndarray],
            **extra: np.ndarray) -> None:
        """One instant: the state (rows of X × N) and outputs as the model returns them
        (rows × N per follower, 3 × 1 for the leader's), ``extra`` series (N,)."""
        per = {k: (outs[k].reshape(1, -1) if k in swarm.LEADER_OUTPUTS else outs[k].T[None])
               for k in swarm.LOG_OUTPUTS}
        self.add_block(np.array([t]), np.array([sigma]), X.T[None], per,
                       **{k: np.asarray(extra[k]).ravel()[None] for k in self._extra})

    def log(self) -> dict[str, np.ndarray]:
        """The log: each series joined along time (T, ...); ``sigma`` as int."""
        out = {}
        for key, chunks in self._chunks.items():
            out[key] = np.concatenate(chunks)
            # each series' chunks go once it is joined: the log is held once, not twice
            chunks[:] = [out[key]]
        out["sigma"] = out["sigma"].astype(int)
        return out
