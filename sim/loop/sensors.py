"""The sensors' seeded noise draws and their first sample (model/sensors.py).

A vehicle with sensors (``Vehicle.noise``) takes unit Gaussian draws as extra rows of the
per-step input ``dist``, after the disturbance channels: one (N, rows) block per row of
the disturbance's draws (held like them, at ``disturbance.rate_hz``; made block by block
by sim/loop/draws.py), from a generator of their own seeded by the scenario's seed
(``noise_generator``), so that adding sensors changes no disturbance draw. A sensor
reads the row of the step at which it samples; ``sensors.rates`` (sim/scenario/plant.py)
keeps every rate at or below the draws'.
"""
from __future__ import annotations

import numpy as np

from auvswarm.model import swarm
from auvswarm.model.spec import Method, Vehicle

#: Second word of the noise generator's seed: the sensors' stream, not the disturbance's.
STREAM = 14


def noise_generator(seed: int) -> np.random.Generator:
    """The sensors' generator of a scenario's seed, at the start of its draws."""
    return np.random.default_rng([seed, STREAM])


def noise_table(seed: int, n_draws: int, n_followers: int, rows: int) -> np.ndarray:
    """Unit normal draws, (n_draws, N, rows); a longer horizon extends a shorter one."""
    # one call fills the rows in order: the same numbers as one (N, rows) draw per row
    return noise_generator(seed).standard_normal((n_draws, n_followers, rows))


def first_sample(X: np.ndarray, method: Method, veh: Vehicle, lp: np.ndarray,
                 prm: np.ndarray, d0: np.ndarray) -> np.ndarray:
    """X with every sensor sampled at t = 0 on the draws ``d0`` (rows × N); X itself for
    a vehicle without sensors."""
    if veh.sample is None:
        return X
    n = X.shape[1]
    return np.array(swarm.first_sample(n, method, veh)(X, 0.0, lp, d0, prm))
