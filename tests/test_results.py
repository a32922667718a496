"""Atomic writes, run directories and the written run."""
from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest
from test_metrics import FakeScenario, fake_result

from auvswarm.sim import results
from auvswarm.sim.results import (
    atomic_savefig,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_npz,
    run_dir,
    write_run,
)


class FailingFigure:
    """Writes part of its output, then fails, as an interrupted savefig would."""

    def savefig(self, f, **kwargs):
        f.write(b"\x89PNG half")
        raise RuntimeError("disk full")


@pytest.fixture
def old_file(tmp_path):
    path = tmp_path / "out.png"
    path.write_bytes(b"old")
    return path


def test_atomic_write_bytes_replaces(old_file):
    atomic_write_bytes(old_file, b"new")
    assert old_file.read_bytes() == b"new"
    assert os.listdir(old_file.parent) == ["out.png"]
    assert oct(old_file.stat().st_mode & 0o777) == oct(0o644)


def test_failed_write_keeps_old_file_and_no_temp(old_file):
    with pytest.raises(RuntimeError, match="disk full"):
        atomic_savefig(FailingFigure(), old_file)
    assert old_file.read_bytes() == b"old"
    assert os.listdir(old_file.parent) == ["out.png"]


def test_failed_replace_removes_temp(old_file, monkeypatch):
    def broken_replace(src, dst):
        raise OSError("rename failed")

    monkeypatch.setattr(results.os, "replace", broken_replace)
    with pytest.raises(OSError, match="rename failed"):
        atomic_write_bytes(old_file, b"new")
    assert old_file.read_bytes() == b"old"
    assert os.listdir(old_file.parent) == ["out.png"]


def test_json_is_strict(tmp_path):
    path = tmp_path / "s.json"
    atomic_write_json(path, {"a": [1.5, None]})
    assert json.loads(path.read_text()) == {"a": [1.5, None]}
    with pytest.raises(ValueError):
        atomic_write_json(path, {"a": float("nan")})
    assert json.loads(path.read_text()) == {"a": [1.5, None]}
    assert os.listdir(tmp_path) == ["s.json"]


def test_npz_round_trip(tmp_path):
    log = fake_result().log
    atomic_write_npz(tmp_path / "ts.npz", log)
    with np.load(tmp_path / "ts.npz") as data:  # no pickles: plain numeric arrays
        assert set(data.files) == set(log)
        for k, v in log.items():
            np.testing.assert_array_equal(data[k], v)


def test_run_dir_default_is_unique(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    a = run_dir(None, FakeScenario(), "M1")
    b = run_dir(None, "fake", "M1")
    assert a != b and a.is_dir() and b.is_dir()
    assert a.parent.name == "runs"
    assert re.fullmatch(r"fake-M1-\d{8}-\d{6}(-\d+)?", a.name)


def test_run_dir_explicit(tmp_path):
    path = run_dir(tmp_path / "a" / "b", "fake", "M1")
    assert path == tmp_path / "a" / "b" and path.is_dir()
    assert run_dir(path, "fake", "M1") == path  # reusing a directory is allowed


def test_write_run(tmp_path):
    summary = write_run(fake_result(), FakeScenario(), tmp_path / "run")
    out = tmp_path / "run"
    assert json.loads((out / "summary.json").read_text()) == summary
    assert summary["EP_steady_max"] == pytest.approx([0.1, 0.2, 0.3])
    assert np.load(out / "timeseries.npz")["p"].shape == (201, 3, 3)
    assert sorted(p.name for p in out.iterdir()) == [
        "fig4a_trajectories.png", "fig4d_tracking_error.png", "fig5_pitch.png",
        "fig6_estimation.png", "summary.json", "timeseries.npz"]
