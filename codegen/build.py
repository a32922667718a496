"""Compile generated kernels into a cache keyed by their content.

The cache folder of a kernel is named after the sha256 of everything that determines
the shared library: the stamped sources, the compiler's identity and the flags. A
changed model gives changed sources, hence another folder: a stale library cannot be
loaded because no lookup ever reaches it. Libraries are built in a temporary folder and
renamed into place, so concurrent builds and interrupted ones leave no half library.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .generate import Kernel

#: The issue's flags: the generated code compiles without warnings under them.
CFLAGS = ("-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Wno-unused-parameter")
LIBS = ("-lm",)


class CompilerMissing(RuntimeError):
    """No C compiler on PATH (or ``$CC``)."""


class BuildError(RuntimeError):
    """The compiler failed on a generated kernel (its stderr is the message)."""


@dataclass(frozen=True)
class Built:
    """A compiled kernel: the library path and how it was obtained."""

    library: Path
    key: str
    compiled: bool        # False: found in the cache
    compile_s: float      # 0 when found in the cache
    code_bytes: int       # size of the generated C source


def cache_root() -> Path:
    """``$AUVSWARM_CACHE`` or ``~/.cache/auvswarm``."""
    env = os.environ.get("AUVSWARM_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "auvswarm"


def find_compiler() -> str | None:
    """The C compiler: ``$CC`` if set and found, else ``cc``; None when there is none."""
    for cand in (os.environ.get("CC"), "cc"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    return None


def _compiler_id(cc: str) -> str:
    out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False)
    return f"{cc}\n{out.stdout.splitlines()[0] if out.stdout else ''}"


def build_key(sources: dict[str, bytes], cc: str, flags: tuple[str, ...] = CFLAGS) -> str:
    """sha256 of the sources, the compiler identity and the flags."""
    h = hashlib.sha256()
    for fname in sorted(sources):
        h.update(fname.encode() + b"\0" + hashlib.sha256(sources[fname]).digest())
    h.update(_compiler_id(cc).encode() + b"\0" + " ".join(flags + LIBS).encode())
    return h.hexdigest()


def build(kernel: Kernel, root: Path | None = None, cc: str | None = None,
          flags: tuple[str, ...] = CFLAGS) -> Built:
    """Compile ``kernel`` into ``root`` (default ``cache_root()``) unless already there.

    Raises
    ------
    CompilerMissing
        If no compiler is found.
    BuildError
        If compilation fails.
    """
    cc = cc or find_compiler()
    if cc is None:
        raise CompilerMissing("no C compiler found (set $CC or install cc)")
    sources = kernel.sources()
    return build_sources(kernel.name, sources, root, cc, flags + kernel.cflags)


def build_sources(name: str, sources: dict[str, bytes], root: Path | None, cc: str,
                  flags: tuple[str, ...] = CFLAGS) -> Built:
    """Compile ``sources`` (``{name}.c`` and its header) into the cache."""
    key = build_key(sources, cc, flags)
    folder = (root or cache_root()) / f"{name}-{key[:20]}"
    lib = folder / f"lib{name}.so"
    c_file = f"{name}.c"
    if _valid(folder, lib, c_file, sources[c_file]):
        return Built(lib, key, False, 0.0, len(sources[c_file]))
    if folder.exists():  # a damaged entry (say, a library deleted by hand): rebuild it
        shutil.rmtree(folder, ignore_errors=True)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=folder.parent))
    try:
        for fname, data in sources.items():
            (tmp / fname).write_bytes(data)
        t0 = time.perf_counter()
        proc = subprocess.run([cc, *flags, c_file, "-o", lib.name, *LIBS], cwd=tmp,
                              capture_output=True, text=True, check=False)
        compile_s = time.perf_counter() - t0
        if proc.returncode != 0:
            raise BuildError(f"{cc} failed on {name}:\n{proc.stderr}")
        try:
            tmp.rename(folder)
        except OSError:  # another process built it first: use theirs, drop ours
            shutil.rmtree(tmp, ignore_errors=True)
            if not _valid(folder, lib, c_file, sources[c_file]):
                raise BuildError(f"cache entry {folder} is unusable; remove it") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Built(lib, key, True, compile_s, len(sources[c_file]))


def _valid(folder: Path, lib: Path, c_file: str, source: bytes) -> bool:
    """A cache entry holds the library and exactly the source it was built from."""
    src = folder / c_file
    return lib.is_file() and src.is_file() and src.read_bytes() == source
