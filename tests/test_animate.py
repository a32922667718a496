"""``auvswarm animate``: frames of a short run, the live topology, and clean errors."""
from __future__ import annotations

import numpy as np
import xarray as xr
import pytest
from PIL import Image

from auvswarm.sim.output import animation, animation_frames
from auvswarm.sim.cli import main as cli
from auvswarm.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """paper-dy2, Method 1, 5 s: a run directory (501 samples at 0.01 s)."""
    out = tmp_path_factory.mktemp("anim") / "run"
    assert cli.main(["run", "paper-dy2", "--t-final", "5", "--out", str(out),
                     "--no-progress"]) == 0
    return out


def _main(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_gif_frames(short_run, tmp_path, capsys):
    gif = tmp_path / "a.gif"
    code, out, err = _main(capsys, "animate", str(short_run), "--out", str(gif),
                           "--every", "50", "--fps", "5")
    assert code == 0, err
    assert str(gif) in out and gif.stat().st_size > 0
    with xr.open_dataset(short_run / "timeseries.nc") as ds:
        n = ds.sizes["time"]
    assert n == 501
    with Image.open(gif) as im:
        assert im.format == "GIF"
        assert im.n_frames == len(range(0, n, 50)) == 11
        assert im.info["duration"] == pytest.approx(200, abs=10)   # 5 fps
    assert not list(tmp_path.glob(".*"))     # no temporary left behind


def test_default_output_next_to_run(short_run):
    path = animation.animate(short_run, frames=4)
    assert path == short_run / "animation.gif"
    with Image.open(path) as im:
        assert im.n_frames == 4


def test_frame_indices():
    idx = animation.frame_indices(10001)
    assert 95 <= len(idx) <= 101 and idx[0] == 0 and idx[-1] == 10000
    assert list(animation.frame_indices(10, every=4)) == [0, 4, 8, 9]
    assert list(animation.frame_indices(1)) == [0]


def _links(fig, label):
    """Number of segments drawn by the line labelled ``label`` (NaN-separated pairs)."""
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == label]
    x = np.asarray(line.get_data_3d()[0], dtype=float)
    return int(np.isfinite(x).sum()) // 2


def _fake_log(sc, t):
    sigma = np.array([sc.schedule.index_at(s) for s in t])
    p0 = np.stack([0.5 * t, 10 + 0 * t, 5 + 0 * t], axis=1)
    p = p0[:, None] + np.asarray(sc.offsets)[None] + 0.3
    return {"t": t, "sigma": sigma, "p": p, "p0": p0}


def test_topology_links_follow_the_schedule():
    sc = load_scenario("paper-dy2")
    t = np.array([1.0, 6.0, 11.0])          # G1, G2, G3 (setup.md)
    log = _fake_log(sc, t)
    fig, update = animation_frames.build_animation(log, sc, np.arange(3))
    expect = []
    for k in range(3):
        update(k)
        g = sc.schedule.active(t[k])
        title = fig._suptitle.get_text()
        expect.append((g.name, int(g.A.sum()) // 2, int(g.b.sum())))
        assert f"graph {g.name}" in title and f"t = {t[k]:6.2f} s" in title
        assert _links(fig, "Follower link (A)") == int(g.A.sum()) // 2
        assert _links(fig, "Leader link (b)") == int(g.b.sum())
    assert expect == [("G1", 5, 1), ("G2", 5, 2), ("G3", 6, 2)]
    # The view is centred on the leader; z points down (Eq. (35)).
    ax = fig.axes[0]
    assert np.mean(ax.get_xlim()) == pytest.approx(log["p0"][2, 0])
    assert ax.get_zlim()[0] > ax.get_zlim()[1]
    # The desired places are p0 + d_i (inertial offsets).
    (f1,) = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_mfc() == "none"
             and ln.get_label().startswith("_")][:1]
    np.testing.assert_allclose(np.ravel(f1.get_data_3d()),
                               log["p0"][2] + np.asarray(sc.offsets)[0])


def test_centralized_method_draws_every_leader_link():
    sc = load_scenario("paper-dy2")
    fig, update = animation_frames.build_animation(_fake_log(sc, np.array([1.0])), sc, np.arange(1),
                                          centralized=True)
    update(0)
    assert _links(fig, "Leader link (b)") == 6 and _links(fig, "Follower link (A)") == 0
    assert "centralized" in fig._suptitle.get_text()


def test_missing_dir(tmp_path, capsys):
    code, _, err = _main(capsys, "animate", str(tmp_path / "nope"))
    assert code == 2 and err.startswith("auvswarm: error:") and "no such run directory" in err


def test_corrupt_and_incomplete_runs(short_run, tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "summary.json").write_text((short_run / "summary.json").read_text())
    code, _, err = _main(capsys, "animate", str(bad))
    assert code == 2 and "timeseries.nc: missing" in err
    (bad / "timeseries.nc").write_bytes(b"not hdf5")
    code, _, err = _main(capsys, "animate", str(bad))
    assert code == 2 and "unreadable" in err
    xr.Dataset(coords={"time": np.zeros(3)}).to_netcdf(bad / "timeseries.nc", engine="netcdf4")
    code, _, err = _main(capsys, "animate", str(bad))
    assert code == 2 and "no array" in err
    (bad / "timeseries.nc").write_bytes((short_run / "timeseries.nc").read_bytes())
    (bad / "summary.json").write_text("{broken")
    code, _, err = _main(capsys, "animate", str(bad))
    assert code == 2 and "summary.json" in err


def test_older_npz_run_still_animates(short_run, tmp_path, capsys):
    """A run directory of the format before timeseries.nc: the same arrays in an .npz."""
    old = tmp_path / "old"
    old.mkdir()
    (old / "summary.json").write_text((short_run / "summary.json").read_text())
    with xr.open_dataset(short_run / "timeseries.nc") as ds:
        np.savez(old / "timeseries.npz", t=ds["time"].values,
                 **{k: ds[k].values for k in ("sigma", "p", "p0")})
    code, _, err = _main(capsys, "animate", str(old), "--every", "100")
    assert code == 0, err
    (old / "timeseries.npz").write_bytes(b"not a zip")
    code, _, err = _main(capsys, "animate", str(old))
    assert code == 2 and "timeseries.npz: unreadable" in err


def test_bad_output_names(short_run, tmp_path, capsys, monkeypatch):
    code, _, err = _main(capsys, "animate", str(short_run), "--out", str(tmp_path / "a.avi"))
    assert code == 2 and ".gif" in err
    monkeypatch.setattr(animation.shutil, "which", lambda name: None)
    code, _, err = _main(capsys, "animate", str(short_run), "--out", str(tmp_path / "a.mp4"))
    assert code == 2 and "ffmpeg" in err
    code, _, err = _main(capsys, "animate", str(short_run), "--every", "0")
    assert code == 2 and "--every" in err


def test_comms_run_draws_the_last_message_round():
    sc = load_scenario("paper-dy2")
    log = _fake_log(sc, np.array([0.5, 1.5, 2.5]))
    # round 0: the link 1-2 and the leader to 1; round 1: every link, leader to 1-3
    src1, dst1 = np.nonzero(np.ones((6, 6)) - np.eye(6))
    log |= {"comms_t": np.array([1.0, 2.0]),
            "comms_round": np.array([0, 0] + [1] * 30), "comms_src": np.r_[0, 1, src1],
            "comms_dst": np.r_[1, 0, dst1], "comms_leader_round": np.array([0, 1, 1, 1]),
            "comms_leader": np.array([0, 0, 1, 2])}
    fig, update = animation_frames.build_animation(log, sc, np.arange(3))
    counts = []
    for k in range(3):
        update(k)
        counts.append((_links(fig, "Follower link (A)"), _links(fig, "Leader link (b)")))
    assert counts == [(0, 0), (1, 1), (15, 3)]
    assert "comms" in fig._suptitle.get_text()
