"""The swarm kernel found by its recipe (codegen/recipe.py): no source generation on a
cache hit, the same library as the full build, and every doubt sends it to the build."""
from __future__ import annotations

import dataclasses
import warnings

import pytest

from auvswarm.codegen import build, recipe, swarm_kernel
from auvswarm.model.registry import METHODS, VEHICLES
from auvswarm.sim.loop import backends

pytestmark = pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")

M1, PAPER = METHODS["M1"], VEHICLES["paper-5dof"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache for the module with Method 1's kernel built and its recipe recorded."""
    root = tmp_path_factory.mktemp("auvswarm-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("AUVSWARM_CACHE", str(root))
        lib = backends.kernel_library(M1, PAPER, build.find_compiler())
        yield root, lib


def _no_generation(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the kernel's source was generated on a cache hit")

    monkeypatch.setattr(swarm_kernel, "swarm_kernel", refuse)


def test_a_hit_generates_nothing_and_gives_the_built_library(cache, monkeypatch):
    root, lib = cache
    full = build.build(swarm_kernel.swarm_kernel(M1, PAPER)).library
    assert lib == full and lib.is_relative_to(root)
    _no_generation(monkeypatch)
    assert backends.kernel_library(M1, PAPER, build.find_compiler()) == lib


def test_the_key_covers_the_method_the_compiler_and_the_cpu(cache, monkeypatch):
    cc = build.find_compiler()
    key = recipe.recipe_key(M1, PAPER, cc)
    assert key == recipe.recipe_key(M1, PAPER, cc) and len(key) == 64
    assert recipe.recipe_key(METHODS["M2"], PAPER, cc) != key
    assert recipe.recipe_key(M1, PAPER, cc, threaded=True) != key
    monkeypatch.setattr(build, "_cpu_flags", lambda: "fpu sse2")   # another CPU
    assert recipe.recipe_key(M1, PAPER, cc) != key


def test_a_description_of_ones_own_has_no_recipe():
    # its law may come from anywhere: only the registered methods and vehicles are
    # covered by the hash of model/ and codegen/
    own = dataclasses.replace(M1, name="M1")
    assert recipe.recipe_key(own, PAPER, build.find_compiler()) is None
    assert recipe.recipe_key(M1, dataclasses.replace(PAPER), build.find_compiler()) is None


def test_a_damaged_or_foreign_record_is_no_hit(cache, tmp_path):
    root, lib = cache
    key = recipe.recipe_key(M1, PAPER, build.find_compiler())
    assert recipe.library(key, root) == lib
    assert recipe.library("0" * 64, root) is None                # never recorded
    other = tmp_path / "cache"
    (other / recipe.FOLDER).mkdir(parents=True)
    for text in ("../outside/libx.so", "/etc/passwd", ""):
        (other / recipe.FOLDER / key).write_text(text)
        assert recipe.library(key, other) is None
    # a library outside the cache (a fallback build) is not recorded
    recipe.record(key, tmp_path / "elsewhere" / "lib.so", other)
    assert (other / recipe.FOLDER / key).read_text() == ""


def test_a_truncated_library_is_rebuilt_by_the_full_path(tmp_path, monkeypatch):
    monkeypatch.setenv("AUVSWARM_CACHE", str(tmp_path))
    cc = build.find_compiler()
    lib = backends.kernel_library(M1, PAPER, cc)
    data = lib.read_bytes()
    lib.write_bytes(data[: len(data) // 2])
    key = recipe.recipe_key(M1, PAPER, cc)
    assert recipe.library(key) is None            # the sha256 check refuses it
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        again = backends.kernel_library(M1, PAPER, cc)
    assert again == lib and lib.read_bytes() == data
    assert [w.category for w in caught] == [build.CacheWarning]
