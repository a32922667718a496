"""The deployed kernels found in the cache by their structure and the model's content
(codegen/deployed_kernels.py ``deployed_key``, ``deployed_library``), bound from what
their library says of itself (codegen/binding.py ``Signature``); the receivers' checks
(``receive_library``) by the model's content alone."""
import dataclasses
import hashlib

import numpy as np
import pytest

from auvswarm.codegen import binding, build, deployed_kernels, recipe
from auvswarm.model import method3, protocol, swarm, vehicle

CC = build.find_compiler()
#: n, m, block lengths: a small kernel (compiled once into the cache).
SMALL = (2, 1, (10, 1))


def _key(**change):
    args = {"n": 2, "m": 1, "lengths": (10, 1), "method": protocol.M1, "veh": swarm.PLANT,
            "predict": True, "shield": False, "cc": CC, **change}
    return deployed_kernels.deployed_key(**args)


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_every_part_of_the_structure_changes_the_key():
    keys = [_key(), _key(n=3), _key(m=2), _key(lengths=(100, 10, 1)), _key(predict=False),
            _key(shield=True), _key(method=protocol.M2), _key(veh=vehicle.PAPER_5DOF)]
    assert len(keys[0]) == 64 and keys[-1] == keys[0]     # the same vehicle, by another path
    assert len(set(keys[:-1])) == 7


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_a_changed_model_gives_another_key(monkeypatch):
    """A change to any file of model/ or codegen/ changes the key: a library built from
    the old model is never looked up."""
    before = _key()
    real = recipe._tree_digest

    def edited(h, root):
        real(h, root)
        h.update(b"one edited line of model/")
    monkeypatch.setattr(recipe, "_tree_digest", edited)
    assert _key() != before


def test_a_description_of_the_callers_own_has_no_key():
    own = dataclasses.replace(swarm.PLANT)      # equal, but not the registered one
    assert _key(veh=own) is None and _key(method=dataclasses.replace(protocol.M1)) is None


@pytest.mark.parametrize("method", [protocol.M1, method3.M3])
def test_the_names_are_those_of_the_functions(method):
    n, m, lengths = SMALL
    fns = deployed_kernels.deployed_functions(n, m, lengths, method, swarm.PLANT, True)
    assert deployed_kernels.deployed_names(n, m, lengths, method) == tuple(
        f.name() for f in fns)


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_a_cached_kernel_is_found_and_bound_without_its_casadi_functions(monkeypatch):
    n, m, lengths = SMALL
    args = (n, m, lengths, protocol.M1, swarm.PLANT, True, False, CC)
    lib = deployed_kernels.deployed_library(*args)      # built (or found) and recorded

    def no_build(*a, **k):
        raise AssertionError("the symbolic blocks were built for a cached kernel")
    monkeypatch.setattr(deployed_kernels, "deployed_kernel", no_build)
    assert deployed_kernels.deployed_library(*args) == lib
    fns = deployed_kernels.deployed_functions(n, m, lengths, protocol.M1, swarm.PLANT, True)
    names = deployed_kernels.deployed_names(n, m, lengths, protocol.M1)
    bound = binding.load(lib, names)
    for f in fns:
        c = bound[f.name()]
        assert list(c.inputs) == f.name_in() and list(c.outputs) == f.name_out()
        assert [b.shape for b in c.inputs.values()] == [f.size_in(i) for i in range(f.n_in())]
        assert [b.shape for b in c.outputs.values()] == [f.size_out(i)
                                                         for i in range(f.n_out())]
    # bound from the library alone, it computes what the function does
    tick = next(f for f in fns if "_l" not in f.name())
    rng = np.random.default_rng(3)
    ins = [rng.normal(size=tick.size_in(i)) * 0.1 for i in range(tick.n_in())]
    want = [np.array(o) for o in tick(*ins)]
    got = bound[tick.name()].evaluate(*ins)
    for w, g in zip(want, got):
        np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-12)


def test_the_receive_names_are_those_of_the_batch_checks():
    batches = deployed_kernels.receive_kernel().functions[2:]
    assert deployed_kernels.receive_names() == tuple(f.name() for f in batches)


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_a_cached_receive_check_is_found_without_its_casadi_functions(monkeypatch):
    lib = deployed_kernels.receive_library(CC)          # built (or found) and recorded

    def no_build(*a, **k):
        raise AssertionError("the symbolic checks were built for a cached kernel")
    monkeypatch.setattr(deployed_kernels, "receive_kernel", no_build)
    assert deployed_kernels.receive_library(CC) == lib
    bound = binding.load(lib, deployed_kernels.receive_names())
    monkeypatch.undo()
    for f in deployed_kernels.receive_kernel().functions[2:]:
        c = bound[f.name()]
        assert list(c.inputs) == f.name_in() and list(c.outputs) == f.name_out()
        assert [b.shape for b in c.inputs.values()] == [f.size_in(i) for i in range(f.n_in())]


def test_the_tree_digest_reads_every_file_in_the_order_of_its_parts(tmp_path):
    """Every file but the caches, by relative path and content, ordered by the paths'
    parts ("a/z" before "a-b/x", which a string sort puts the other way round): the
    digest a walk with pathlib gives, byte for byte, so that no recorded key moves."""
    for rel, text in {"a/z.py": "1", "a-b/x.py": "2", "a.py": "3", "b/c/d.txt": "4",
                      "a/__pycache__/z.pyc": "5"}.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    expected = hashlib.sha256()
    for p in sorted(p for p in tmp_path.rglob("*")
                    if p.is_file() and "__pycache__" not in p.parts):
        expected.update(str(p.relative_to(tmp_path)).encode() + b"\0" + p.read_bytes() + b"\0")
    h = hashlib.sha256()
    recipe._tree_digest(h, tmp_path)
    assert h.hexdigest() == expected.hexdigest()
