"""The deployed kernel on threads: the followers in groups, one a thread
(codegen/deployed_soa.py, codegen/sil_driver.c, sim/loop/groups.py),
the same results bit for bit as on one thread; a bad thread count is one line."""
import numpy as np
import pytest

from auvswarm.codegen import build, deployed_kernels
from auvswarm.model import protocol, swarm
from auvswarm.sim.cli import main as cli
from auvswarm.sim.errors import RunError
from auvswarm.sim.loop.groups import Groups
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.scenario import load_scenario

CC = build.find_compiler()


def _same_runs(a, b) -> None:
    """Every logged array and the comms report equal bit for bit (NaN where NaN)."""
    assert a.log.keys() == b.log.keys()
    for key in a.log:
        x, y = np.asarray(a.log[key]), np.asarray(b.log[key])
        assert x.dtype == y.dtype and x.shape == y.shape, key
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), key
    assert a.meta.get("comms") == b.meta.get("comms")


@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("name, method, t_final, threads", [
    ("swarm-100", "M1", 1.0, 2),           # two groups of 50
    ("swarm-100", "M1", 0.5, 3),           # three groups of 34, two places padded
    ("remus-acoustic-6", "M1", 1.0, 2),    # the navigation filter and the fault input
    ("paper-dy2", "M3", 1.0, 4),           # centralized, no messages: three groups of 2
])
def test_threads_give_the_one_thread_run_bit_for_bit(name, method, t_final, threads):
    sc = load_scenario(name).replace(t_final=t_final)
    one = simulate(sc, method=method, progress=False)
    many = simulate(sc, method=method, progress=False, threads=threads)
    assert one.meta["backend"] == many.meta["backend"] == "c"
    _same_runs(one, many)


@pytest.mark.parametrize("bad", [0, 65, -1, 2.0, True, "2", None])
def test_a_bad_thread_count_is_refused_in_one_line(bad):
    with pytest.raises(RunError) as err:
        simulate(load_scenario("range-comms").replace(t_final=0.1), progress=False,
                 threads=bad)
    assert str(err.value).startswith("threads: an integer in 1..64, got ")
    assert "\n" not in str(err.value)


def test_the_command_line_refuses_a_bad_thread_count(capsys):
    assert cli.main(["run", "swarm-100", "--threads", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "auvswarm: error: argument --threads: must be an integer in 1..64, got 0"


@pytest.mark.parametrize("n, threads, k, size", [(100, 2, 2, 50), (100, 3, 3, 34),
                                                 (6, 4, 3, 2), (3, 8, 3, 1), (7, 1, 1, 7)])
def test_groups_of_followers(n, threads, k, size):
    g = Groups.of(n, threads)
    assert (g.k, g.size) == (k, size) and g.padded >= n > g.padded - g.size


def test_the_groups_layout_round_trips():
    """The disturbances in the groups' layout (group-major, then tick, follower, step),
    the padding the last follower's; an output in it read back in the run's."""
    rng = np.random.default_rng(1)
    n, L, m, rows, g = 7, 3, 2, 4, Groups.of(7, 3)      # 3 groups of 3, 2 places padded
    ds = rng.standard_normal((L, m, n, rows))              # tick j, step s, follower i
    out = np.zeros((rows, g.padded * L * m), order="F")
    g.dist(ds, out)
    for grp in range(g.k):
        for j in range(L):
            for i in range(g.size):
                who = min(grp * g.size + i, n - 1)
                for s in range(m):
                    col = ((grp * L + j) * g.size + i) * m + s
                    assert np.array_equal(out[:, col], ds[j, s, who])
    full = rng.standard_normal((rows, L, g.padded))       # tick j, follower i
    v = np.zeros((rows, g.padded * L), order="F")
    for grp in range(g.k):
        for j in range(L):
            lo = (grp * L + j) * g.size
            v[:, lo:lo + g.size] = full[:, j, grp * g.size:(grp + 1) * g.size]
    want = full[:, :, :n].transpose(1, 2, 0)               # (tick, follower, row)
    for at in (slice(None), slice(1, L, 2), slice(L - 1, L), slice(L, L)):
        assert np.array_equal(g.picked(v, L, at), want[at])
    assert np.array_equal(g.last(v, L), full[:, -1, :n]) and g.last(v, L).flags.c_contiguous


def test_one_group_keeps_the_kernels_layout():
    rng = np.random.default_rng(2)
    n, L, m, rows, g = 5, 4, 2, 3, Groups.of(5, 1)
    ds = rng.standard_normal((L, m, n, rows))
    out = np.zeros((rows, L * n * m), order="F")
    g.dist(ds, out)            # column (j·n + i)·m + s: tick j, follower i, step s
    assert np.array_equal(out, ds.transpose(3, 0, 2, 1).reshape(rows, -1))
    v = np.asfortranarray(rng.standard_normal((rows, L * n)))
    assert np.array_equal(g.picked(v, L, slice(None)), v.T.reshape(L, n, rows))
    into = np.full((2, n, rows), np.nan)
    g.picked(v, L, slice(0, L, 3), into)
    assert np.array_equal(into, v.reshape(rows, L, n)[:, ::3].transpose(1, 2, 0))


@pytest.mark.parametrize("threads", [1, 3])
def test_a_block_copies_the_ticks_read_as_the_whole_blocks_thinning(threads):
    """``engines._pick``: the starting states and outputs of the ticks ``at`` and the
    last state, as picked out of every tick's; every tick's states only where one is
    not finite."""
    from auvswarm.model import swarm
    from auvswarm.sim.loop.engines import _pick

    rng = np.random.default_rng(3)
    n, L, nx, g = 7, 6, 4, Groups.of(7, threads)
    X = rng.standard_normal((nx, n))
    full = {"X": rng.standard_normal((nx, L, g.padded))}      # row, tick j, follower i
    full.update({k: rng.standard_normal((3, L) if k in swarm.LEADER_OUTPUTS
                                        else (2, L, g.padded)) for k in swarm.LOG_OUTPUTS})

    def buffer(v):          # the kernel's layout: column (group · L + tick) · size + i
        if v.ndim == 2:
            return v
        cols = v.reshape(len(v), L, g.k, g.size).transpose(0, 2, 1, 3)
        return np.asfortranarray(cols.reshape(len(v), -1))
    outs = [buffer(full["X"])] + [buffer(full[k]) for k in swarm.LOG_OUTPUTS]
    # the state at each tick's start: X, then the state after the tick before
    starts = np.concatenate([X[:, None], full["X"][:, :-1, :n]], axis=1).transpose(1, 2, 0)
    for at in (slice(0, L, 3), slice(2, L, 3), slice(0, 1), slice(L, L, 10)):
        b = _pick(g, outs, X, L, at)
        assert np.array_equal(b.starts, starts[at]) and b.ticks is None
        assert np.array_equal(b.last, full["X"][:, -1, :n])
        for k in swarm.LOG_OUTPUTS:
            want = (full[k][:, at].T if k in swarm.LEADER_OUTPUTS
                    else full[k][:, at, :n].transpose(1, 2, 0))
            assert np.array_equal(b.logs[k], want), k
    outs[0][1, 3] = np.nan
    b = _pick(g, outs, X, L, slice(0, L, 3))
    x = outs[0].T.reshape(g.k, L, g.size, nx).transpose(1, 0, 2, 3).reshape(L, -1, nx)[:, :n]
    assert np.array_equal(b.ticks, x, equal_nan=True) and np.isnan(b.ticks).sum() == 1


def test_the_threads_change_the_key_and_the_names():
    if CC is None:
        pytest.skip("no C compiler")
    args = (2, 1, (10, 1), protocol.M1, swarm.PLANT, True, False, CC)
    keys = {deployed_kernels.deployed_key(*args, threads=k) for k in (1, 2, 3)}
    assert len(keys) == 3
    assert deployed_kernels.deployed_key(*args) == deployed_kernels.deployed_key(*args,
                                                                                 threads=1)
    names = deployed_kernels.deployed_names(2, 1, (10, 1), protocol.M1, 2)
    kernel = deployed_kernels.deployed_kernel(2, 1, (10, 1), threads=2)
    src = kernel.sources()[f"{kernel.name}.c"].decode()
    assert all(name.endswith("_g2") and f"int {name}(const double** arg" in src
               for name in names)


def test_a_threaded_kernel_shares_its_groups_among_its_threads():
    one, three = (deployed_kernels.deployed_kernel(2, 1, (10, 1), threads=k) for k in (1, 3))
    src = {k: kern.sources()[f"{kern.name}.c"].decode() for k, kern in ((1, one), (3, three))}
    assert "#define SIL_K 3\n" in src[3] and "#define SIL_K 1\n" in src[1]
    # one parallel loop, over the groups, with the kernel's thread count
    assert src[3].count("#pragma omp parallel for num_threads(SIL_K)") == 1
    assert "-fopenmp" in three.cflags and "-fopenmp" not in one.cflags


def test_bench_deployed_passes_its_threads(monkeypatch):
    from auvswarm.sim.tools import bench_deployed

    calls = []
    monkeypatch.setattr(bench_deployed, "report", lambda *a, **kw: calls.append((a, kw)))
    assert cli.main(["bench-deployed", "--threads", "2", "--repeats", "1"]) == 0
    (args, kw), = calls
    assert args[0] == 1 and kw["threads"] == 2


def test_the_split_and_amdahls_bound():
    from auvswarm.sim.tools import bench_threads

    class Stats:       # pstats.Stats' table: (file, line, name) -> (cc, nc, own, cumulative, callers)
        stats = {("/x/codegen/binding.py", 80, "__call__"): (0, 0, 8.0, 8.0, {}),
                 ("/x/sim/loop/engines.py", 1, "block"): (0, 0, 0.1, 7.5, {}),
                 ("/x/sim/loop/engines.py", 2, "message"): (0, 0, 0.1, 1.0, {}),
                 ("/x/sim/comms/network.py", 3, "send"): (0, 0, 0.2, 0.5, {}),
                 ("/x/sim/comms/network.py", 4, "deliver"): (0, 0, 0.2, 0.25, {}),
                 ("/x/sim/loop/deployed.py", 5, "_record"): (0, 0, 0.1, 0.25, {}),
                 ("/x/sim/loop/other.py", 6, "block"): (0, 0, 9.0, 9.0, {})}
    s = bench_threads.split(Stats(), 10.0)
    assert s == {"kernel": 8.0, "engine": 0.5, "network": 0.75, "recorder": 0.25, "loop": 0.5}
    a = bench_threads.amdahl(s, 2, 2.5)
    assert a["kernel_share"] == 0.8 and a["speedup_bound"] == pytest.approx(1 / 0.6)
    assert a["speedup_bound_all_threads"] == pytest.approx(5.0)
    assert a["speedup_needed"] == 4.0 and a["kernel_share_needed"] == pytest.approx(1.5)
