"""``auvswarm bench``: a smoke run of its JSON (the timings themselves are not tested)."""
import json

from auvswarm.sim import cli


def test_bench_writes_rows(tmp_path, capsys):
    """Interpreters only (compiling is covered elsewhere and takes seconds)."""
    out = tmp_path / "bench.json"
    code = cli.main(["bench", "--sizes", "6", "--sim-seconds", "0.2", "--repeats", "1",
                     "--backends", "casadi", "numpy", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    rows = {(r["backend"], r["n_followers"]): r for r in data["rows"]}
    assert set(rows) == {("casadi", 6), ("numpy", 6)}
    for r in rows.values():
        for key in ("vehicle_steps_per_s", "wall_s_per_sim_s"):
            assert r[key] > 0
    assert data["instructions_per_vehicle_step"] > 0
    assert "veh-steps/s" in capsys.readouterr().out
