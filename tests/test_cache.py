"""The kernel cache verifies what it loads: damaged entries are rebuilt, an unwritable
cache is replaced by a temporary folder, each with exactly one warning; a library never
comes from another CPU's entry."""
from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from auvswarm.codegen import binding, build, generate

pytestmark = pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")


@pytest.fixture(autouse=True)
def fresh_fallback(monkeypatch):
    """Each test its own fallback folder (the module keeps one per process)."""
    monkeypatch.setattr(build, "_FALLBACK", [])


def _tiny() -> generate.Kernel:
    x = ca.SX.sym("x", 2)
    return generate.Kernel("tiny", (ca.Function("tiny", [x], [2.0 * x]),), {})


def _works(built: build.Built) -> None:
    f = binding.load(built.library, _tiny().functions)["tiny"]
    np.testing.assert_array_equal(f.evaluate(np.array([1.0, -2.0]))[0].ravel(), [2.0, -4.0])


def _build_warnings(root: Path) -> tuple[build.Built, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        built = build.build(_tiny(), root=root)
    return built, [str(w.message) for w in caught if w.category is build.CacheWarning]


def _truncate(lib: Path) -> None:
    lib.write_bytes(lib.read_bytes()[: lib.stat().st_size // 2])


DAMAGES = {
    "empty": lambda lib: lib.write_bytes(b""),
    "garbage": lambda lib: lib.write_bytes(os.urandom(4096)),
    "truncated": _truncate,
    "one byte flipped": lambda lib: lib.write_bytes(
        lib.read_bytes()[:-1] + bytes([lib.read_bytes()[-1] ^ 1])),
    "library deleted": lambda lib: lib.unlink(),
    "digest deleted": lambda lib: build.digest_path(lib).unlink(),
    "digest garbage": lambda lib: build.digest_path(lib).write_text("\x00not hex\n"),
    "source edited": lambda lib: (lib.parent / "tiny.c").write_bytes(b"/* edited */"),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_damaged_entry_is_rebuilt_with_one_warning(tmp_path, damage):
    first, caught = _build_warnings(tmp_path)
    assert first.compiled and caught == []
    assert build.digest_path(first.library).read_text().strip() == \
        build.file_sha256(first.library)
    DAMAGES[damage](first.library)
    again, caught = _build_warnings(tmp_path)
    assert again.compiled and again.library == first.library
    assert len(caught) == 1 and "damaged" in caught[0] and str(tmp_path) in caught[0]
    _works(again)
    third, caught = _build_warnings(tmp_path)     # now whole again: used, silently
    assert not third.compiled and caught == []
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no leftovers


def test_load_refuses_a_damaged_library(tmp_path):
    built = build.build(_tiny(), root=tmp_path)
    _truncate(built.library)
    with pytest.raises(build.DamagedLibrary, match="sha256 differs"):
        binding.load(built.library, _tiny().functions)


def _child(tmp_path: Path, code: str) -> subprocess.CompletedProcess:
    prelude = ("import pathlib; from auvswarm.codegen import build, binding;"
               f"import test_cache as t; root = pathlib.Path({str(tmp_path)!r});")
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True,
                          text=True, cwd=Path(__file__).parent, check=False)


def test_truncated_library_never_reaches_dlopen(tmp_path):
    """A truncated library would give dlopen a SIGBUS; in child processes they must end normally."""
    built = build.build(_tiny(), root=tmp_path)
    _truncate(built.library)
    direct = _child(tmp_path, f"binding.load(pathlib.Path({str(built.library)!r}), "
                              "t._tiny().functions)")
    assert direct.returncode == 1 and "DamagedLibrary" in direct.stderr, direct.stderr
    cached = _child(tmp_path, "t._works(build.build(t._tiny(), root=root))")
    assert cached.returncode == 0, cached.stderr
    assert cached.stderr.count("CacheWarning") == 1 and "damaged" in cached.stderr


def test_cache_under_a_file_falls_back(tmp_path):
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    built, caught = _build_warnings(blocker / "cache")
    assert built.compiled and not built.library.is_relative_to(tmp_path)
    assert len(caught) == 1 and "cannot be written" in caught[0]
    _works(built)


def test_damaged_entry_in_unwritable_cache_falls_back(tmp_path, monkeypatch):
    """Damaged and not replaceable (read-only): one warning says both."""
    first = build.build(_tiny(), root=tmp_path)
    _truncate(first.library)
    real_mkdtemp = build.tempfile.mkdtemp

    def mkdtemp(suffix=None, prefix=None, dir=None):   # the cache refuses new folders,
        if dir is not None and Path(dir).is_relative_to(tmp_path):   # as EROFS does
            raise OSError(30, "Read-only file system", str(dir))
        return real_mkdtemp(suffix, prefix, dir)

    monkeypatch.setattr(build.tempfile, "mkdtemp", mkdtemp)
    built, caught = _build_warnings(tmp_path)
    assert built.compiled and built.library != first.library
    assert len(caught) == 1
    assert "damaged" in caught[0] and "Read-only file system" in caught[0]
    _works(built)
    again, caught = _build_warnings(tmp_path)   # the temporary build is reused
    assert not again.compiled and again.library == built.library and len(caught) == 1


def test_key_names_the_cpu(tmp_path, monkeypatch):
    first = build.build(_tiny(), root=tmp_path)
    monkeypatch.setattr(build, "_cpu_flags", lambda: "fpu sse2")   # another CPU
    other = build.build(_tiny(), root=tmp_path)
    assert other.compiled and other.key != first.key and other.library != first.library
    monkeypatch.setattr(build.platform, "machine", lambda: "aarch64")
    assert build.build(_tiny(), root=tmp_path).key not in (first.key, other.key)


def test_key_names_the_flags(tmp_path):
    a = build.build_key({"tiny.c": b""}, build.find_compiler(), build.CFLAGS)
    b = build.build_key({"tiny.c": b""}, build.find_compiler(), build.CFLAGS + ("-O3",))
    assert a != b


def test_target_id_is_specific():
    tid = build.target_id(build.find_compiler())
    machine, triple, flags = tid.split("\n")
    assert machine and triple and flags
    if Path("/proc/cpuinfo").exists() and machine == "x86_64":
        assert "sse2" in flags.split()
