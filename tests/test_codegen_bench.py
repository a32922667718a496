"""``auvswarm bench``: a smoke run of its JSON (the timings themselves are not tested)."""
import json

import pytest

from auvswarm.codegen import build
from auvswarm.sim import cli


@pytest.mark.skipif(build.find_compiler() is None, reason="no C compiler")
def test_bench_writes_rows(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("AUVSWARM_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "bench.json"
    code = cli.main(["bench", "--sizes", "6", "--sim-seconds", "0.5", "--repeats", "1",
                     "--backends", "c", "numpy", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    rows = {(r["backend"], r["n_followers"]): r for r in data["rows"]}
    assert set(rows) == {("c", 6), ("numpy", 6)}
    for r in rows.values():
        assert r["vehicle_steps_per_s"] > 0 and r["wall_s_per_sim_s"] > 0
    assert rows["numpy", 6]["c_speedup"] > 0
    assert data["paper_kernels"]["compile_s"] > 0
    assert "C speed-up" in capsys.readouterr().out
