"""Atomic writes (sim/output/atomic.py): the old file or the new one, never half of one."""
from __future__ import annotations

import errno
import json
import os

import pytest

from auvswarm.sim.output import atomic
from auvswarm.sim.output.atomic import (
    atomic_savefig,
    atomic_write_bytes,
    atomic_write_json,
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

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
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


class FullDisk:
    """A figure whose writing fails as a full disk does: an errno and no file name."""

    def savefig(self, f, **kwargs):
        f.write(b"\x89PNG half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_os_error_names_the_target(old_file):
    with pytest.raises(OSError) as info:
        atomic_savefig(FullDisk(), old_file)
    assert info.value.errno == errno.ENOSPC
    assert info.value.filename == str(old_file)     # the target, not the temporary file
    assert old_file.read_bytes() == b"old"
    assert os.listdir(old_file.parent) == ["out.png"]


def test_unwritable_directory_names_the_target(tmp_path):
    target = tmp_path / "missing-dir" / "s.json"   # mkstemp itself fails
    with pytest.raises(FileNotFoundError) as info:
        atomic_write_json(target, {})
    assert info.value.filename == str(target)


def test_interrupt_removes_temp(old_file):
    class Interrupted:
        def savefig(self, f, **kwargs):
            f.write(b"half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_savefig(Interrupted(), old_file)
    assert os.listdir(old_file.parent) == ["out.png"]


def test_writers_import_no_results_module():
    """plots (and the other writers) use sim/output/atomic.py: no plots <-> results cycle."""
    import subprocess
    import sys

    code = ("import sys; import auvswarm.sim.output.figures.plots, auvswarm.sim.output.atomic; "
            "print('auvswarm.sim.output.results' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"

