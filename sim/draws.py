"""A run's draws made as the run goes: the disturbance of Eq. (1) and the sensors' noise.

``Disturbance.table`` and ``sensors.noise_table`` make every draw of the horizon at once,
(n_draws, N, rows). The prescribed loop (sim/prescribed.py) reads them instead from a
``Draws``: the same numbers (each generator's stream does not depend on how it is cut),
made in time order as the blocks need them into one buffer that is used again, channels
first, (rows, N) per draw, the layout the C kernel reads (codegen/swarm_driver.c), so a
block passes its draws without a copy. At N = 10,000 over 20 s the whole table was
800 MB, made before the first step; a block's window is a few tens of MB.
"""
from __future__ import annotations

import threading

import numpy as np

from .disturbance import CHANNELS, Disturbance
from .sensors import noise_generator


class Draws:
    """The draws of rows ``lo``..``hi`` − 1 on demand, in time order.

    Parameters
    ----------
    dist : Disturbance
        The disturbance (its seed, N, rate).
    n_draws : int
        Draws in the run (``dist.n_draws(t_final)``); none past it is made.
    noise : int
        Sensor-noise rows after the disturbance's (``len(Vehicle.noise)``; 0: none).
    seed : int
        The scenario's seed (the noise generator's, ``sensors.noise_generator``).
    """

    def __init__(self, dist: Disturbance, n_draws: int, noise: int, seed: int) -> None:
        self.dist, self.n_draws, self.noise = dist, n_draws, noise
        self.rows_per_draw = len(CHANNELS) + noise
        self._rng = dist.generator()
        self._noise_rng = noise_generator(seed) if noise else None
        n = dist.n_followers
        self._scratch = (np.empty((dist.chunk_rows(), n, len(CHANNELS))),
                         np.empty((dist.chunk_rows(), n, noise)))
        # the held draws (lo..hi - 1 from its start) and the buffer the next are made in
        self._bufs = (np.empty((0, self.rows_per_draw, n)),) * 2
        self._lo = self._hi = 0
        self._pending: tuple[threading.Thread, list[BaseException]] | None = None

    def window(self, lo: int, hi: int) -> np.ndarray:
        """Draws ``lo``..``hi`` − 1, (hi − lo, rows, N): a view, valid until the next call.

        Raises
        ------
        ValueError
            For a draw already let go (before an earlier call's ``lo``) or past the run.
        """
        self._wait()
        if not self._lo <= lo < hi <= self.n_draws:
            raise ValueError(f"draws {lo}..{hi - 1}: held from {self._lo}, "
                             f"{self.n_draws} in the run")
        if hi > self._hi:
            self._make(lo, hi)
        return self._bufs[0][lo - self._lo:hi - self._lo]

    def at(self, k: int) -> np.ndarray:
        """Draw ``k`` (clamped to the last), (rows, N)."""
        k = min(k, self.n_draws - 1)
        return self.window(k, k + 1)[0]

    def ahead(self, lo: int, hi: int) -> None:
        """Start making draws ``lo``..``hi`` − 1 in a thread, for the next ``window``:
        the generators release the GIL, so the draws are made while the caller steps
        (in the C kernel) with the window it holds, which stays valid. A range that
        ``window`` would refuse, or holds already, starts nothing."""
        self._wait()
        if not self._lo <= lo < hi <= self.n_draws or hi <= self._hi:
            return
        errors: list[BaseException] = []
        thread = threading.Thread(target=self._make, args=(lo, hi, errors), daemon=True,
                                  name="auvswarm-draws")
        self._pending = (thread, errors)
        thread.start()

    def _wait(self) -> None:
        """Join the thread ``ahead`` started, raising what it raised."""
        if self._pending is not None:
            thread, errors = self._pending
            thread.join()
            self._pending = None
            if errors:
                raise errors[0]

    def _make(self, lo: int, hi: int, errors: list[BaseException] | None = None) -> None:
        """Draws lo..hi - 1 into the other buffer (those held copied, the rest made, and
        those between made and dropped: the streams go in order); it becomes the held
        one. ``errors``: where a thread puts what it raised."""
        try:
            held, spare = self._bufs
            keep = max(0, self._hi - lo)
            if len(spare) < hi - lo:
                spare = np.empty((hi - lo, *held.shape[1:]))
            spare[:keep] = held[self._hi - self._lo - keep:self._hi - self._lo]
            k = self._hi
            while k < hi:
                c = min(len(self._scratch[0]), hi - k)
                d, z = self._scratch[0][:c], self._scratch[1][:c]
                self.dist.draw(self._rng, d)
                if self._noise_rng is not None:
                    self._noise_rng.standard_normal(z.shape, out=z)
                skip = max(0, lo - k)
                if skip < c:
                    dst = spare[k + skip - lo:k + c - lo]
                    dst[:, :len(CHANNELS)] = d[skip:].transpose(0, 2, 1)
                    if self.noise:
                        dst[:, len(CHANNELS):] = z[skip:].transpose(0, 2, 1)
                k += c
            self._bufs = (spare, held)
            self._lo, self._hi = lo, hi
        except BaseException as exc:   # noqa: BLE001 - raised again by _wait
            if errors is None:
                raise
            errors.append(exc)
