"""The seeded, clipped, zero-order-held Gaussian disturbance (setup.md)."""

import numpy as np
import pytest

from auvswarm.sim.loop.disturbance import Disturbance

PAPER = dict(sigma=0.2 / 3, bound=0.2, rate_hz=100.0, n_followers=6)


def test_shape_and_draw_index():
    dist = Disturbance(**PAPER, seed=1)
    assert dist.table(100.0).shape == (10001, 6, 5)
    assert dist.table(0.0).shape == (1, 6, 5)
    assert dist.index(0.0) == 0
    assert dist.index(0.0099) == 0
    assert dist.index(0.01 - 1e-13) == 1  # a draw instant reached a hair early (round-off)
    assert dist.index(0.5) == 50


def test_index_of_times_is_the_index_of_each_time():
    dist = Disturbance(**PAPER, seed=1)
    ts = np.arange(0, 20001) * 0.005
    rows = dist.index(ts)
    assert rows.dtype == np.int64
    assert rows.tolist() == [dist.index(float(t)) for t in ts]
    assert rows[[0, 1, 2, 20000]].tolist() == [0, 0, 1, 10000]


def test_table_is_one_draw_per_row_in_time_order():
    dist = Disturbance(**PAPER, seed=5)
    rng = np.random.default_rng(5)
    rows = np.stack([rng.standard_normal((6, 5)) for _ in range(dist.n_draws(3.0))])
    assert np.array_equal(dist.table(3.0), np.clip(dist.sigma * rows, -0.2, 0.2))


def test_same_seed_same_table_other_seed_other_table():
    a = Disturbance(**PAPER, seed=7).table(10.0)
    assert np.array_equal(a, Disturbance(**PAPER, seed=7).table(10.0))
    assert not np.allclose(a, Disturbance(**PAPER, seed=8).table(10.0))


def test_longer_horizon_extends_the_table():
    dist = Disturbance(**PAPER, seed=3)
    short, long = dist.table(2.5), dist.table(40.0)
    assert np.array_equal(long[: len(short)], short)


def test_bound_is_respected_and_reached():
    table = Disturbance(sigma=1.0, bound=0.2, rate_hz=100.0, n_followers=6, seed=0).table(10.0)
    assert np.abs(table).max() == 0.2
    assert (np.abs(table) == 0.2).mean() > 0.5  # mostly clipped at sigma = 5 * bound


def test_empirical_std_matches_sigma():
    unclipped = Disturbance(sigma=0.05, bound=10.0, rate_hz=100.0, n_followers=6, seed=2).table(200.0)
    assert unclipped.std() == pytest.approx(0.05, rel=0.01)
    assert abs(unclipped.mean()) < 0.001
    # Clipping at 3 sigma removes about 1.3 % of the standard deviation.
    clipped = Disturbance(**PAPER, seed=2).table(200.0)
    assert 0.97 * PAPER["sigma"] < clipped.std() < PAPER["sigma"]


def test_channels_followers_and_draws_are_independent():
    table = Disturbance(**PAPER, seed=4).table(500.0)
    series = table.reshape(len(table), -1)  # one column per (follower, channel)
    corr = np.corrcoef(series, rowvar=False)
    assert np.abs(corr - np.eye(corr.shape[0])).max() < 0.03
    lag1 = [np.corrcoef(col[:-1], col[1:])[0, 1] for col in series.T]
    assert np.abs(lag1).max() < 0.03


def test_zero_sigma_gives_zeros():
    assert not Disturbance(**{**PAPER, "sigma": 0.0}, seed=5).table(5.0).any()


@pytest.mark.parametrize("bad", [{"sigma": -0.1}, {"bound": 0.0}, {"rate_hz": 0.0}, {"n_followers": 0}])
def test_invalid_parameters_are_rejected(bad):
    with pytest.raises(ValueError):
        Disturbance(**{**PAPER, **bad}, seed=0)


def test_table_drawn_in_chunks_is_the_one_draw(monkeypatch):
    # the table is filled chunk by chunk in place (memory): the same numbers, bit for bit
    dist = Disturbance(**PAPER, seed=5)
    whole = np.clip(dist.sigma * np.random.default_rng(5).standard_normal((301, 6, 5)),
                    -dist.bound, dist.bound)
    from auvswarm.sim.loop import disturbance

    for values in (1, 7, 30, 1 << 20):     # one row per chunk, ragged chunks, one chunk
        monkeypatch.setattr(disturbance, "CHUNK_VALUES", values)
        assert np.array_equal(dist.table(3.0), whole)

