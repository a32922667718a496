"""The swarm kernel's library from its recipe, without generating its source.

``build.build`` keys a library by the sha256 of its generated C source, so finding a
library already in the cache means generating that source first (the CasADi graph and
the code generator: a sizeable part of each run's start, seconds at N = 1000). A recipe key is
known before any generation: the content of every file of ``model/`` and ``codegen/``
(the equations, the kernel's structure, its flags), the method and vehicle by name, the
compiler (path, size and modification time of the executable), CasADi's version and
the machine (architecture and the CPU's instruction-set flags). The cache records,
under ``recipes/<key>``, which library the build of that recipe gave; ``library``
returns it, after the cache's usual sha256 check, or None, and then the caller builds
as before and ``record`` remembers the result.

Only registered methods and vehicles (model/registry.py) have a recipe: a description
of the caller's own may carry code from anywhere, which no hash of model/ covers.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import tempfile
from pathlib import Path
from typing import Any

from auvswarm.model import registry
from auvswarm.model.spec import Method, Vehicle
from auvswarm.codegen import build

#: Bumped when what a recipe covers changes.
VERSION = b"auvswarm-kernel-recipe-1"
#: Folder of the cache root that holds the recipes.
FOLDER = "recipes"


def _tree_digest(h: Any, root: Path) -> None:
    """Every file below ``root`` (no caches), by relative path and content, in the order
    of their paths' parts (``Path``'s). Walked with ``os.walk``: each run keys its
    kernels by this, and pathlib's walk took twice as long as the reading and hashing."""
    files = []
    for folder, subfolders, names in os.walk(root):
        subfolders[:] = [d for d in subfolders if d != "__pycache__"]
        rel = os.path.relpath(folder, root)
        files += [n if rel == os.curdir else os.path.join(rel, n) for n in names
                  if os.path.isfile(os.path.join(folder, n))]
    for rel in sorted(files, key=lambda f: f.split(os.sep)):
        with open(os.path.join(root, rel), "rb") as f:
            h.update(rel.encode() + b"\0" + f.read() + b"\0")


def recipe_key(method: Method, veh: Vehicle, cc: str, threaded: bool = False) -> str | None:
    """The sha256 (hex) of everything that determines the swarm kernel's library, or
    None for a method or vehicle that is not the registered one of its name."""
    if (registry.METHODS.get(method.name) is not method
            or registry.VEHICLES.get(veh.name) is not veh):
        return None
    return content_key((method.name, veh.name, str(threaded)), cc)


def content_key(what: tuple[str, ...], cc: str) -> str:
    """The sha256 (hex) of ``what`` (the kernel's own description: names, flags) and of
    everything else that determines a library of model/'s functions: every file of
    model/ and codegen/, the compiler ``cc``, CasADi's version, the machine."""
    import casadi   # already loaded by model/; its version shapes the generated code

    h = hashlib.sha256(VERSION)
    for root in (Path(registry.__file__).parent, Path(build.__file__).parent):
        _tree_digest(h, root)
    exe = os.stat(os.path.realpath(cc))
    h.update("\0".join((*what, cc, str(exe.st_size), str(exe.st_mtime_ns),
                        casadi.__version__, platform.machine(), build._cpu_flags(),
                        " ".join(build.CFLAGS + build.LIBS))).encode())
    return h.hexdigest()


def library(key: str, root: Path | None = None) -> Path | None:
    """The library recorded for recipe ``key`` in the cache ``root`` (default
    ``build.cache_root()``), if recorded and intact (``build.check_library``)."""
    root = root or build.cache_root()
    try:
        rel = (root / FOLDER / key).read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        return None
    lib = root / rel
    # a recorded path leads into the cache only (the record is a file anyone may edit)
    if not rel or ".." in Path(rel).parts or Path(rel).is_absolute():
        return None
    return lib if build.check_library(lib) is None else None


def record(key: str, lib: Path, root: Path | None = None) -> None:
    """Remember that recipe ``key`` built ``lib``; nothing when ``lib`` is not in the
    cache ``root`` (a fallback build) or the cache cannot be written."""
    root = root or build.cache_root()
    try:
        rel = Path(lib).resolve().relative_to(root.resolve())
    except (OSError, ValueError):
        return
    folder = root / FOLDER
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{key[:16]}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(f"{rel}\n")
        os.replace(tmp, folder / key)   # atomic: a reader sees no record or a whole one
    except OSError:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
