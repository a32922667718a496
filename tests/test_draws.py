"""sim/loop/draws.py: the draws made block by block are the whole table's, channels first."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvswarm.sim.loop import disturbance, sensors
from auvswarm.sim.loop.disturbance import Disturbance
from auvswarm.sim.loop.draws import Draws

PAPER = {"sigma": 0.2 / 3, "bound": 0.2, "rate_hz": 100.0}


def _whole(dist: Disturbance, n_draws: int, noise: int, seed: int) -> np.ndarray:
    table = dist.table((n_draws - 1) / dist.rate_hz)
    if noise:
        table = np.concatenate(
            [table, sensors.noise_table(seed, n_draws, dist.n_followers, noise)], axis=2)
    return table.transpose(0, 2, 1)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 7), noise=st.integers(0, 3), chunk=st.integers(1, 5),
       cuts=st.lists(st.tuples(st.integers(0, 6), st.integers(1, 9)), min_size=1,
                     max_size=8))
def test_windows_are_the_tables_rows(n, noise, chunk, cuts):
    """Any monotone sequence of windows (overlapping, skipping, growing, with chunks of
    any size) reads the rows of the table made at once, bit for bit."""
    dist = Disturbance(**PAPER, seed=3, n_followers=n)
    n_draws = 60
    whole = _whole(dist, n_draws, noise, 3)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(disturbance, "CHUNK_VALUES", chunk * n * 5)
        draws, lo = Draws(dist, n_draws, noise, 3), 0
    for step, width in cuts:
        lo = min(lo + step, n_draws - 1)
        hi = min(lo + width, n_draws)
        got = draws.window(lo, hi)
        assert got.shape == (hi - lo, 5 + noise, n)
        np.testing.assert_array_equal(got, whole[lo:hi])
    np.testing.assert_array_equal(draws.at(10 ** 6), whole[-1])


def test_a_draw_let_go_or_past_the_run_is_refused():
    draws = Draws(Disturbance(**PAPER, seed=1, n_followers=2), 10, 0, 1)
    draws.window(4, 6)
    with pytest.raises(ValueError, match="draws 3..4: held from 4, 10 in the run"):
        draws.window(3, 5)
    with pytest.raises(ValueError, match="draws 8..10: held from 4, 10 in the run"):
        draws.window(8, 11)
