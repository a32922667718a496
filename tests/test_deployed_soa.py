"""The deployed kernel's vectorized loops (codegen/deployed_soa.py, codegen/sil_driver.c):
the symbolic blocks' and messages' numbers, padding lanes and groups included, and the
loop over the followers vectorized by the compiler."""
import subprocess

import numpy as np
import pytest

from auvswarm.codegen import binding, build, deployed_kernels, deployed_soa
from auvswarm.model import deployed_swarm, protocol, swarm
from auvswarm.model.vehicle6dof import SIXDOF

CC = build.find_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")

#: (n, m, lengths, vehicle, nav): the paper's plant, and the truth plant with its
#: sensors, navigation filter and fault input; n not a whole number of vectors.
CASES = [(3, 2, (4, 1), swarm.PLANT, False), (5, 2, (3, 1), SIXDOF, True)]


def _inputs(shapes: list[tuple[str, tuple[int, int]]], rng: np.random.Generator
            ) -> list[np.ndarray]:
    """Inputs near a real state: small values, a time well inside the run, no fault."""
    out = []
    for name, shape in shapes:
        value = rng.normal(size=shape) * 0.1
        if name == "t":
            value = 3.0 + 0.01 * np.arange(shape[1]).reshape(shape)
        elif name == deployed_swarm.FAULT_INPUT:
            value = np.tile(deployed_swarm.no_fault(SIXDOF, 1), (1, shape[1]))
        out.append(value)
    return out


@needs_cc
@pytest.mark.parametrize("n, m, lengths, veh, nav", CASES)
def test_the_loops_compute_the_symbolic_blocks_and_messages(n, m, lengths, veh, nav):
    lib = deployed_kernels.deployed_library(n, m, lengths, protocol.M1, veh, True, False, CC,
                                            nav)
    fns = deployed_kernels.deployed_functions(n, m, lengths, protocol.M1, veh, True, nav=nav)
    bound = binding.load(lib, deployed_kernels.deployed_names(n, m, lengths, protocol.M1))
    rng = np.random.default_rng(5)
    for f in fns:
        ins = _inputs([(f.name_in(i), f.size_in(i)) for i in range(f.n_in())], rng)
        want = [np.array(o) for o in f.call(ins)]
        got = bound[f.name()].evaluate(*ins)
        assert np.isfinite(np.concatenate([w.ravel() for w in want])).all()
        for k, (w, g) in enumerate(zip(want, got)):
            scale = max(np.abs(w).max(), 1.0)
            assert np.abs(g - w).max() <= 1e-11 * scale, (f.name(), f.name_out(k))


@needs_cc
def test_groups_give_one_groups_numbers_bit_for_bit():
    n, m, lengths = 3, 2, (4, 1)
    one = binding.load(deployed_kernels.deployed_library(
        2 * n, m, lengths, protocol.M1, swarm.PLANT, True, False, CC),
        deployed_kernels.deployed_names(2 * n, m, lengths, protocol.M1))
    two = binding.load(deployed_kernels.deployed_library(
        n, m, lengths, protocol.M1, swarm.PLANT, True, False, CC, threads=2),
        deployed_kernels.deployed_names(n, m, lengths, protocol.M1, 2))
    f, g = (next(iter(b.values())) for b in (one, two))      # the block of 4 ticks
    assert list(f.inputs) == list(g.inputs)
    rng = np.random.default_rng(8)
    ins = _inputs([(k, v.shape) for k, v in f.inputs.items()], rng)
    # the groups' layout of the disturbances: group by group, tick-major within each
    d = ins[list(f.inputs).index("dist")]
    rows = d.shape[0]
    grouped = d.reshape(rows, 4, 2, n, m).transpose(0, 2, 1, 3, 4).reshape(rows, -1)
    ins_g = [grouped if k == "dist" else v for k, v in zip(f.inputs, ins)]
    a, b = f.evaluate(*ins), g.evaluate(*ins_g)
    for name, x, y in zip(f.outputs, a, b):
        if name not in swarm.LEADER_OUTPUTS:   # group by group, tick-major within each
            y = y.reshape(y.shape[0], 2, 4, n).transpose(0, 2, 1, 3).reshape(y.shape)
        assert np.array_equal(x, y), name


@needs_cc
@pytest.mark.parametrize("veh, nav", [(swarm.PLANT, False), (SIXDOF, True)])
def test_the_loop_over_the_followers_is_vectorized(veh, nav, tmp_path):
    """gcc reports the loop of one follower's tick vectorized under the kernel's flags
    (a loop left scalar would still be right, and several times slower)."""
    kernel = deployed_kernels.deployed_kernel(4, 2, (2, 1), protocol.M1, veh, True, False, nav)
    src = kernel.sources()[f"{kernel.name}.c"]
    path = tmp_path / "k.c"
    path.write_bytes(src)
    lines = src.decode().splitlines()
    head = next(i for i, s in enumerate(lines) if s.startswith("static void k_follower("))
    loop = next(i for i in range(head, len(lines)) if lines[i].startswith("  for (")) + 1
    report = subprocess.run([CC, *build.CFLAGS, *deployed_soa.CFLAGS, "-c", str(path), "-o",
                             str(tmp_path / "k.o"), "-fopt-info-vec-optimized"],
                            capture_output=True, text=True, check=True).stderr
    assert any(f"k.c:{loop + 1}:" in s and "loop vectorized" in s
               for s in report.splitlines()), report[:2000]


def test_the_kernel_bench_divides_by_the_5dof_kernel(monkeypatch):
    from auvswarm.sim.tools import bench_truth
    seconds = {"a": (1.0, 9.0, 1000), "b": (3.0, 99.0, 1000)}   # kernel, profiled, steps
    monkeypatch.setattr(bench_truth, "kernel_seconds", lambda run, case: seconds[case])
    monkeypatch.setattr(bench_truth, "CASES", ("base", "truth"))
    out = bench_truth.run(None, {"base": "a", "truth": "b"}, {"base": 2.0, "truth": 30.0})
    assert out["base"]["kernel_vs_5dof"] == 1.0
    assert out["truth"]["kernel_ns_per_vehicle_step"] == pytest.approx(3e6)
    assert out["truth"]["kernel_vs_5dof"] == pytest.approx(3.0)
    assert out["truth"]["stepping_vs_5dof"] == pytest.approx(15.0)
    assert out["truth"]["kernel_share"] == pytest.approx(0.1)
    assert "3.00x the 5-DOF kernel's" in bench_truth.lines(out)[1]


@needs_cc
@pytest.mark.parametrize("threads", [1, 2])
def test_a_block_runs_its_times_before_the_first_nan(threads):
    """A block of L given fewer times (the rest NaN) runs those ticks: their outputs
    those of the whole block's first ticks bit for bit, in the layout of a block of
    that length (group by group), and the columns past them left as they were."""
    n, m, L, short = 3, 2, 4, 2
    f = next(iter(binding.load(deployed_kernels.deployed_library(
        n, m, (L, 1), protocol.M1, swarm.PLANT, True, False, CC, threads=threads),
        deployed_kernels.deployed_names(n, m, (L, 1), protocol.M1, threads)).values()))
    rng = np.random.default_rng(9)
    ins = _inputs([(k, v.shape) for k, v in f.inputs.items()], rng)
    names = list(f.inputs)
    full = f.evaluate(*ins)
    d, t = ins[names.index("dist")], ins[names.index("t")].copy()
    rows = d.shape[0]
    # the short block's draws: each group's first ticks, then the groups one after another
    part = d.reshape(rows, threads, L, n * m)[:, :, :short].reshape(rows, -1)
    t[0, short:] = np.nan
    for o in f.outputs.values():
        o[...] = -1.0
    given = [t if k == "t" else
             np.hstack([part, np.zeros((rows, d.shape[1] - part.shape[1]))]) if k == "dist"
             else v for k, v in zip(names, ins)]
    got = f.evaluate(*given)
    for name, a, b in zip(f.outputs, full, got):
        if name in swarm.LEADER_OUTPUTS:
            want, cols = a[:, :short], short
        else:   # (rows, groups, ticks, followers): the first ticks of each group
            want = a.reshape(len(a), threads, L, n)[:, :, :short].reshape(len(a), -1)
            cols = want.shape[1]
        assert np.array_equal(b[:, :cols], want), name
        assert (b[:, cols:] == -1.0).all(), name
