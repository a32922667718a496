"""``auvswarm bench``: smoke runs of its JSON and its pieces (timings are not tested)."""
import ctypes
import json

import casadi as ca
import numpy as np
import pytest

from auvswarm.codegen import build, calibrate, soa, swarm_kernel
from auvswarm.model import swarm
from auvswarm.model.registry import METHODS
from auvswarm.sim.tools import bench, roofline
from auvswarm.sim.cli import main as cli


def test_bench_writes_rows(tmp_path, capsys):
    """Interpreters only (compiling is covered elsewhere and takes seconds)."""
    out = tmp_path / "bench.json"
    code = cli.main(["bench", "--sizes", "6", "--sim-seconds", "0.2", "--repeats", "1",
                     "--backends", "casadi", "numpy", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    rows = {(r["backend"], r["n_followers"]): r for r in data["runs"]}
    assert set(rows) == {("casadi", 6), ("numpy", 6)}
    assert all(r["vehicle_steps_per_s"] > 0 and not r["diverged"] for r in rows.values())
    assert data["kernel"] == []
    assert "veh-steps/s" in capsys.readouterr().out


@pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")
def test_kernel_point_and_roofline(tmp_path, monkeypatch):
    monkeypatch.setenv("AUVSWARM_CACHE", str(tmp_path / "cache"))
    lib = build.build(swarm_kernel.swarm_kernel(METHODS["M1"])).library
    r = bench.kernel_point(13, lib, 0.02, 1)
    assert r["steps"] == 4 and r["n_followers"] == 13 and r["vehicle_steps_per_s"] > 0
    costs = calibrate.costs(tmp_path)
    assert set(costs) == {"scalar", "simd"}
    assert all(v >= 0 for per in costs.values() for v in per.values())
    counts = roofline.operations_per_vehicle_step(2)
    assert counts["tanh"] == 4 * 6   # 6 tanh in a rate (the ESO gains), none logged
    roof = roofline.bound(counts, costs)
    assert roof["scalar"] == pytest.approx(sum(c * costs["scalar"][k] for k, c in counts.items()))
    assert r["work_bytes"] == 8 * lib_work(lib, 13)
    rates = calibrate.bandwidth(tmp_path, [r["work_bytes"]], repeats=1)
    assert rates[r["work_bytes"]] > 0
    row = dict(r)
    roofline.fractions(row, {"simd": 1e-9, "scalar": 3e-9}, 2e-9)
    assert row["roofline_s"]["simd"] == 2e-9 and row["roofline_s"]["scalar"] == 3e-9
    assert row["roofline_fraction"]["simd"] == pytest.approx(2.0 / r["ns_per_vehicle_step"])


def lib_work(lib, n: int) -> int:
    """The kernel's work buffer at n followers, in doubles (its ``auvswarm_work``)."""
    work = ctypes.CDLL(str(lib)).auvswarm_work
    work.restype, work.argtypes = ctypes.c_longlong, [ctypes.c_longlong]
    return work(n)


def test_loop_bytes_counts_each_element_once():
    """x[0] read by both results and x[1] by one, two results written: 4 elements."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(x[0] * x[1], x[0] + 1.0)])
    text = soa.vector_loop(f, "k")
    assert calibrate.loop_bytes(text) == 8 * (2 + 2)


def test_bytes_per_vehicle_step_covers_every_rate_loop():
    """Every rate reads the state and writes a rate: 2 NX elements a rate at least."""
    moved = roofline.bytes_per_vehicle_step(2)
    assert moved > 8 * 2 * swarm.nxf(METHODS["M1"]) * 4


def test_op_counts_by_class():
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(ca.sin(x[0]) * x[1] / 3.0, ca.atan2(x[0], x[1]))])
    c = calibrate.op_counts(f)
    assert c == {"memory": 4, "sin": 1, "arith": 1, "div": 1, "atan2": 1}


def test_lattice_and_chain_shapes():
    pose, d = bench.lattice(23)
    A, b = bench.chain(23, 5)
    assert pose.shape == (5, 23) and d.shape == (3, 23)
    assert A.nnz == 2 * 22 and np.flatnonzero(b).tolist() == [5, 15]


@pytest.mark.parametrize("sizes, sim_s, message", [
    ([0], None, "--sizes: must be follower counts in 1..10000, got 0"),
    ([10001], None, "--sizes: must be follower counts in 1..10000, got 10001"),
    ([6], 0.0, "--sim-seconds: must be a number in (0, 100] s, got 0.0")])
def test_bench_refuses_bad_sizes(sizes, sim_s, message, capsys):
    assert bench.size_problem(sizes, sim_s) == message
    argv = ["bench", "--sizes", *map(str, sizes)] + ([] if sim_s is None else
                                                   ["--sim-seconds", str(sim_s)])
    assert cli.main(argv) == 2
    assert capsys.readouterr().err == f"auvswarm: error: {message}\n"


def test_loop_operations_count_the_loop_body_once_per_expression():
    """Hoisted (shared-only) work, loads and stores are not counted; an expression that
    occurs twice (sin(x0); x1*y and y*x1) counts once, as gcc would compute it once."""
    x, y, p = ca.SX.sym("x", 2), ca.SX.sym("y"), ca.SX.sym("p")
    outs = [ca.sin(x[0]) * y, ca.sin(x[0]) + x[1] * y, y * x[1] / ca.cos(p), ca.atan2(x[0], y)]
    text = soa.vector_loop(ca.Function("f", [x, y, p], [ca.vertcat(*outs)], ["x", "y", "p"], ["o"]),
                           "k", ("p",))
    c = calibrate.loop_operations(text)
    assert c == {"sin": 1, "arith": 3, "div": 1, "atan2": 1}   # cos(p) hoisted


def test_scenario_points_time_the_run_idle_and_busy():
    from auvswarm.sim.tools import bench, roofline

    rows = bench.scenario_points("paper", 0.05)
    assert [r["busy_core"] for r in rows] == [False, True]
    for r in rows:
        assert r["n_followers"] == 6 and r["sim_s"] == 0.05 and r["loop_s"] > 0
        assert r["real_time_factor"] == 0.05 / r["loop_s"]


def test_each_probe_is_priced_against_the_move_of_its_own_inputs():
    """A probe's price is its time less a move of the same inputs (a copy, or a sum of
    two): so the probes that read y are the two-input ones; the chained ones hold DEPTH
    operations an element; the rows are not a multiple of 4 KiB apart (512 doubles)."""
    for cls in ["arith", "div", "sqrt", *calibrate._TRANSCENDENTAL]:
        f = calibrate._probe(cls)
        x, y = (ca.SX.sym(k, calibrate.WIDTH) for k in "xy")
        out = f(x, y)
        assert ca.depends_on(out, y) == (cls in calibrate._TWO_INPUTS), cls
        ops = calibrate.op_counts(f)
        assert ops["memory"] == 2 * calibrate.WIDTH + (calibrate.WIDTH if ca.depends_on(out, y)
                                                       else 0), cls
        depth = calibrate.DEPTH if cls in calibrate._CHAINED else 1
        assert ops[cls] == depth * calibrate.WIDTH, cls
    assert calibrate.STRIDE >= calibrate.N and calibrate.STRIDE % 512 != 0
