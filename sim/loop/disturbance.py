"""Seeded lumped disturbances d_(.)i of Eq. (1) (setup.md, "Constraints and disturbances").

Each follower gets a disturbance in each of the five channels (u, v, w, q, r): Gaussian
with standard deviation ``sigma``, clipped to [-bound, bound], drawn at ``rate_hz`` and
held between draws (zero-order hold), independent per channel and follower.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Channels of Eq. (1), the order of the last axis of ``Disturbance.table``.
CHANNELS = ("u", "v", "w", "q", "r")

#: Slack in floor(t * rate_hz): t = k * dt carries round-off, and a draw instant reached
#: a hair early must still select its own draw.
INDEX_TOL = 1e-9
#: Values drawn per chunk of ``Disturbance.table`` (8 MB).
CHUNK_VALUES = 1 << 20


@dataclass(frozen=True)
class Disturbance:
    """Piecewise-constant clipped Gaussian disturbance generator.

    Parameters
    ----------
    sigma : float
        Standard deviation before clipping, >= 0 (0 gives no disturbance).
    bound : float
        Clipping bound, > 0.
    rate_hz : float
        Draw rate, > 0; draw k holds on [k / rate_hz, (k + 1) / rate_hz).
    seed : int
        Seed of ``numpy.random.default_rng``.
    n_followers : int
        Number of followers N, >= 1.
    """

    sigma: float
    bound: float
    rate_hz: float
    seed: int
    n_followers: int

    def __post_init__(self) -> None:
        if not (self.sigma >= 0 and self.bound > 0 and self.rate_hz > 0 and self.n_followers >= 1):
            raise ValueError(
                "Disturbance needs sigma >= 0, bound > 0, rate_hz > 0 and n_followers >= 1, "
                f"got {self.sigma}, {self.bound}, {self.rate_hz}, {self.n_followers}"
            )

    @classmethod
    def of(cls, sc) -> "Disturbance":
        """The disturbance of a scenario: its ``disturbance`` section, seed and N."""
        d = sc.disturbance
        return cls(sigma=d.sigma, bound=d.bound, rate_hz=d.rate_hz, seed=sc.seed,
                   n_followers=sc.n_followers)

    def index(self, t: float | np.ndarray) -> int | np.ndarray:
        """Row of ``table`` that holds at time t >= 0; for an array of times, the array of
        rows (a block of steps looks its rows up in one call, not one call per step)."""
        x = t * self.rate_hz + INDEX_TOL
        # a float stays a Python int: the step-by-step loops call this once per step
        return math.floor(x) if isinstance(x, float) else np.floor(x).astype(np.int64)

    def n_draws(self, t_final: float) -> int:
        """Number of draws covering [0, t_final], including the one at t_final."""
        return self.index(t_final) + 1

    def table(self, t_final: float) -> np.ndarray:
        """All draws for the horizon [0, t_final].

        Returns
        -------
        numpy.ndarray
            Shape (n_draws, N, 5): row k holds on [k / rate_hz, (k + 1) / rate_hz),
            channels ordered as ``CHANNELS``.

        Notes
        -----
        One generator draws one (N, 5) block per row, in time order, so the table for a
        longer horizon extends the one for a shorter horizon without changing it.
        """
        rng = self.generator()
        out = np.empty((self.n_draws(t_final), self.n_followers, len(CHANNELS)))
        # filled chunk by chunk, in place: the same numbers as one (N, 5) draw per row
        # (the generator's stream does not depend on how it is cut), without the two
        # temporaries of the whole table that sigma * rows and clip would make (gigabytes at
        # N = 10,000)
        step = self.chunk_rows()
        for k in range(0, len(out), step):
            self.draw(rng, out[k:k + step])
        return out

    def generator(self) -> np.random.Generator:
        """A generator at the start of the draws (``draw`` takes the rows from it)."""
        return np.random.default_rng(self.seed)

    def chunk_rows(self) -> int:
        """Rows of a chunk of ``CHUNK_VALUES`` values."""
        return max(1, CHUNK_VALUES // (self.n_followers * len(CHANNELS)))

    def draw(self, rng: np.random.Generator, out: np.ndarray) -> None:
        """The next ``len(out)`` rows of the table from ``rng``, into ``out`` (k, N, 5)."""
        rng.standard_normal(out.shape, out=out)
        np.multiply(out, self.sigma, out=out)
        np.clip(out, -self.bound, self.bound, out=out)
