"""The safety filter (model/safety.py), its slots (sim/comms/nearest.py) and its settings."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from auvswarm.model import onboard, safety
from auvswarm.sim.cli import main as cli
from auvswarm.sim.comms.nearest import Nearest
from auvswarm.sim.loop.runner import simulate
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario import build_scenario, load_scenario

ON = np.array([1.0, 0.5, 1.0, 0.0, 0.0, 100.0])     # on, D, γ, margin, ε, τ_max


def _slots(entries):
    """Slots from (p, v, t_send, share) entries, the rest empty."""
    x = np.zeros(safety.K * safety.NSLOT)
    for j, (p, v, t, share) in enumerate(entries):
        x[j * safety.NSLOT:(j + 1) * safety.NSLOT] = [*(np.subtract(p, np.multiply(t, v))),
                                                      *v, 1.0, t, share]
    return x


def _filter(cmd, p, v, t, cfg, slots, u_max=3.5, theta_max=1.0,
            iterations=safety.ITERATIONS):
    out = safety.filter_function(iterations)(cmd, p, v, t, cfg, slots, u_max, theta_max)
    return np.array(out).ravel()


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.integers(1, safety.K))
def test_the_qp_is_solved_as_scipy_solves_it(seed, n):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, 3))
    v0 = rng.normal(size=3)                        # feasible by construction
    b = A @ v0 - rng.uniform(0, 1, n) * (rng.random(n) < 0.5)
    v_d = rng.normal(scale=3.0, size=3)
    v = np.array(safety.qp_function(n)(A, b, v_d)).ravel()
    ref = minimize(lambda x: np.sum((x - v_d) ** 2), v0, jac=lambda x: 2 * (x - v_d),
                   constraints=[{"type": "ineq", "fun": lambda x: A @ x - b, "jac": lambda x: A}],
                   method="SLSQP", options={"ftol": 1e-12, "maxiter": 500})
    assert ref.success
    assert np.all(A @ v - b >= -1e-8)
    assert np.allclose(v, ref.x, atol=1e-6)


def test_hildreth_converges_to_the_same_and_stands_in_where_infeasible():
    A = np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.2, 0.0, 1.0], [0.0, 0.0, 0.0]])
    b, v_d = np.array([1.0, 0.5, -0.2, -1.0]), np.array([-1.0, -1.0, 0.0])
    exact = np.array(safety.qp_function()(A, b, v_d)).ravel()
    assert np.allclose(np.array(safety.qp_function(4, 500, exact=False)(A, b, v_d)).ravel(),
                       exact, atol=1e-9)
    # x ≥ 1 and x ≤ −1: no velocity meets both; the sweeps' finite answer stands
    A, b = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 0], [0, 0, 0]]), np.array([1.0, 1.0, -1, -1])
    v = np.array(safety.qp_function()(A, b, v_d)).ravel()
    assert np.all(np.isfinite(v)) and np.allclose(
        v, np.array(safety.qp_function(4, exact=False)(A, b, v_d)).ravel())


_FINITE = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=80, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.tuples(_FINITE, _FINITE, _FINITE),
                          st.tuples(_FINITE, _FINITE, _FINITE),
                          st.floats(-10, 10), st.sampled_from([0.5, 1.0])), max_size=safety.K),
       st.tuples(_FINITE, _FINITE, _FINITE), st.floats(-50, 50), st.floats(-np.pi, np.pi))
def test_any_buffer_gives_a_finite_command_within_the_bounds(entries, p, u_d, psi_d):
    """Neighbours anywhere (on top of the vehicle, behind its send time, racing): the
    command is finite, its surge within ±ū (or the guidance's own, floored at 0), its
    heading within 90° of ψ_d (backing off, never turned about), its pitch within
    ±θ_max (or the guidance's own)."""
    slots = _slots([(np.add(p, d), v, t, s) for d, v, t, s in entries])
    u, theta, psi = _filter([u_d, 0.3, psi_d], np.array(p), [0.5, 0, 0], 1.0, ON, slots)
    assert np.all(np.isfinite([u, theta, psi]))
    assert abs(u) <= max(3.5, u_d) and abs(theta) <= 1.0 + 1e-12 and abs(psi) <= np.pi
    assert np.cos(psi - psi_d) >= -1e-9


def test_one_constraint_is_the_projection():
    A, b, v_d = np.array([[0.0, 2.0, 0.0]]), np.array([1.0]), np.array([1.0, -1.0, 0.0])
    v = np.array(safety.qp_function(1, 1)(A, b, v_d)).ravel()
    assert np.allclose(v, [1.0, 0.5, 0.0])         # one sweep: exact
    assert np.allclose(np.array(safety.qp_function(1, 1)(A, b, [0.0, 1.0, 0.0])).ravel(),
                       [0.0, 1.0, 0.0])            # already safe: unchanged


def test_head_on_with_the_leader_slows_to_the_barrier():
    # the leader 2 m ahead at rest (share 1), the follower asking for 1 m/s:
    # 2 Δᵀ v ≥ −γ h, Δ = [−2, 0, 0], h = 4 − 0.25: −4 u ≥ −3.75, u = 15/16
    slots = _slots([([2.0, 0, 0], [0.0, 0, 0], 0.0, 1.0)])
    u, theta, psi = _filter([1.0, 0.0, 0.0], np.zeros(3), [1.0, 0, 0], 0.0, ON, slots)
    assert u == pytest.approx(15 / 16)
    assert theta == pytest.approx(0.0) and psi == pytest.approx(0.0)
    # coming at 1 m/s: −4 u ≥ 4 − 3.75, u = −1/16, the filter's own back-off (a torpedo
    # reverses its thrust faster than it turns), heading kept
    slots = _slots([([2.0, 0, 0], [-1.0, 0, 0], 0.0, 1.0)])
    u, theta, psi = _filter([1.0, 0.0, 0.0], np.zeros(3), [1.0, 0, 0], 0.0, ON, slots)
    assert u == pytest.approx(-1 / 16) and psi == pytest.approx(0.0, abs=1e-12)
    # the guidance's own negative surge (ahead of its target) is floored at 0 first: the
    # same leader asks u ≤ −1/16 still, but one at rest 2 m ahead none (−4 u ≥ −3.75)
    slots = _slots([([2.0, 0, 0], [0.0, 0, 0], 0.0, 1.0)])
    assert _filter([-2.0, 0.0, 0.0], np.zeros(3), [1.0, 0, 0], 0.0, ON, slots).tolist() == [
        0.0, 0.0, 0.0]
    # the leader at rest 2 m ahead, 0.5 m aside: a = [−4, −1, 0], b = −γ h = −4; u_d = 5
    # asks for v_d = [3.5, 0, 0] (ū = 3.5), so v* = v_d + (10/17) a = [39, −20, 0]/34,
    # turned away from it; then within ū
    slots = _slots([([2.0, 0.5, 0], [0.0, 0, 0], 0.0, 1.0)])
    u, theta, psi = _filter([5.0, 0.0, 0.0], np.zeros(3), [1.0, 0, 0], 0.0, ON, slots)
    assert u == pytest.approx(np.sqrt(39**2 + 20**2) / 34)
    assert psi == pytest.approx(np.arctan2(-20, 39))
    assert theta == pytest.approx(0.0, abs=1e-12)


def test_the_age_inflates_the_radius_and_extrapolates():
    # a follower (share 1/2) 3 m ahead, heard at t = 0 at 4 m and coming back at 0.5 m/s,
    # seen at t = 2, the reference velocity 0: with ε = 0.5 the radius is 0.5 + 0.5·2 =
    # 1.5; Δ = [−3, 0, 0], h = 9 − 2.25: −6 u ≥ −3.375 + 2·3·0.5, i.e. u ≤ 1/16
    cfg = ON.copy()
    cfg[4] = 0.5
    slots = _slots([([4.0, 0, 0], [-0.5, 0, 0], 0.0, 0.5)])
    u, _, _ = _filter([1.0, 0.0, 0.0], np.zeros(3), np.zeros(3), 2.0, cfg, slots)
    assert u == pytest.approx(1 / 16)
    # the formation moving at the reference velocity: the same pair is not slowed
    slots = _slots([([1.0, 0, 0], [1.0, 0, 0], 0.0, 0.5)])
    v_ref = np.array([1.0, 0, 0])
    assert _filter([1.0, 0.0, 0.0], np.zeros(3), v_ref, 2.0, cfg, slots)[0] == 1.0


def test_off_passes_the_command_itself():
    slots = _slots([([0.1, 0, 0], [-1.0, 0, 0], 0.0, 0.5)])
    cmd = [1.234, 0.1, -2.9]
    off = ON.copy()
    off[0] = 0.0
    assert _filter(cmd, np.zeros(3), [1.0, 0, 0], 0.0, off, slots).tolist() == cmd
    for u in (1.234, 9.0):                         # no neighbour: the command itself
        cmd = [u, 0.1, -2.9]
        assert _filter(cmd, np.zeros(3), [1.0, 0, 0], 0.0, ON, np.zeros_like(slots),
                       u_max=3.5).tolist() == cmd
    # on, a negative surge (the guidance ahead of its target) is floored at 0; off, kept
    assert _filter([-0.7, 0.1, -2.9], np.zeros(3), [1.0, 0, 0], 0.0, ON,
                   np.zeros_like(slots)).tolist() == [0.0, 0.1, -2.9]
    assert _filter([-0.7, 0.1, -2.9], np.zeros(3), [1.0, 0, 0], 0.0, off,
                   slots).tolist() == [-0.7, 0.1, -2.9]


def test_entries_older_than_max_age_are_dropped_not_inflated():
    # a formation pair 2 m abreast moving at v_ref, the neighbour's message 12 s old:
    # with ε = 0.1 its radius 0.7 + 1.2 = 1.9 m leaves h = 0.39 < 4 d ε / γ = 0.8, so the
    # formation itself breaks the barrier; τ_max = 6 s drops the entry (at 6 s, r = 1.3 m,
    # h = 2.31: met, the command passes)
    cfg, v_ref, t = np.array([1.0, 0.5, 1.0, 0.2, 0.1, 100.0]), np.array([1.0, 0, 0]), 20.0
    for age, max_age, passes in ((12.0, 100.0, False), (12.0, 6.0, True), (6.0, 6.0, True)):
        cfg[5] = max_age
        slots = _slots([([-age, 2.0, 0.0], v_ref, t - age, 0.5)])   # now at [0, 2, 0]
        out = _filter([1.0, 0.0, 0.0], np.zeros(3), v_ref, t, cfg, slots)
        assert (out.tolist() == [1.0, 0.0, 0.0]) == passes
    assert out.tolist() == [1.0, 0.0, 0.0]


def test_nearest_keeps_the_k_nearest_latest_messages():
    n, K = 2, safety.K
    near = Nearest(n, max_age=3.0)
    P = np.zeros((3, n))
    # follower 0 hears senders 1 (1 m), the leader (index n, 2 m) and 4 others farther
    far = np.arange(10, 10 + 2 * K)
    src = np.concatenate([[1, n], far])
    lines = np.zeros((6, len(src)))
    lines[0] = np.concatenate([[1.0, 2.0], np.linspace(3, 9, len(far))])
    near.add(0.0, 0.0, P, np.zeros(len(src), dtype=int), src, lines)
    assert near.sender[:, 0].tolist() == [1, n, *far[:K - 2]]
    assert near.sender[:, 1].tolist() == [-1] * K
    slots = near.rows.reshape(K, safety.NSLOT, n)
    assert slots[1, 8, 0] == safety.LEADER_SHARE and slots[0, 8, 0] == safety.FOLLOWER_SHARE
    # a newer message of sender 1 replaces its old one; old entries expire
    new = np.zeros((6, 1))
    new[0] = 0.5
    near.add(2.0, 2.0, P, np.array([0]), np.array([1]), new)
    assert near.sender[:, 0].tolist().count(1) == 1
    assert slots[0, 0, 0] == 0.5 and slots[0, 7, 0] == 2.0
    near.expire(4.0, P)                            # the t = 0 ones are 4 s old
    assert near.sender[:, 0].tolist() == [1, -1, -1, -1]


def test_the_buffer_keeps_its_sums_and_gains_the_slots_at_the_end():
    names = [name for name, _ in onboard.RX_LAYOUT]
    assert names[-2:] == ["safety", "nearest"]
    assert [name for name, _ in onboard.MSG_LAYOUT] == ["eta", "eta_rate", "rate", "p", "p_rate",
                                                        "w", "age"]
    assert onboard.NRX == onboard.rx_offset("nearest") + safety.K * safety.NSLOT


def _head_on(enabled: bool, distance: float = 1.6) -> dict:
    """Two followers whose formation targets cross, 3 m behind the leader: each starts at
    the other's target, 6 m apart abreast (0.3 m apart in depth)."""
    raw = load_scenario("range-comms").raw
    raw.update(name="head-on", startup={"estimates": "plan"},
               safety={"enabled": enabled, "distance": distance})
    raw["time"].update(t_final=30.0, steady_window=[25.0, 30.0])
    raw["followers"] = [
        {"initial": [-2.8, 13.0, 5.9, 0.0, 0.0], "offset": [-3.0, -3.0, 0.0]},
        {"initial": [-2.8, 7.0, 5.6, 0.0, 0.0], "offset": [-3.0, 3.0, 0.0]}]
    raw["topology"] = {"graphs": {"G1": {"leader": [1, 2], "edges": [[1, 2]]}},
                       "schedule": [{"graph": "G1", "duration": 5.0}], "repeat": True,
                       "dwell_min": 5.0}
    return raw


def _min_pair(log: dict) -> float:
    """The smallest distance between any two vehicles, the leader included."""
    p = np.concatenate([log["p"], log["p0"][:, None, :]], axis=1)      # (T, N + 1, 3)
    d = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)
    d[:, np.arange(p.shape[1]), np.arange(p.shape[1])] = np.inf
    return float(d.min())


def test_the_filter_keeps_a_head_on_encounter_apart():
    off = simulate(build_scenario(_head_on(False)), "M1", backend="casadi", progress=False)
    on = simulate(build_scenario(_head_on(True)), "M1", backend="casadi", progress=False)
    assert _min_pair(off.log) < 1.6 <= _min_pair(on.log)
    assert off.divergence is None and on.divergence is None


def test_acoustic6_seed26_keeps_its_formation_with_the_filter_on():
    """With the filter on, F3 of acoustic-6 seed 26 reversed after its start-up
    (u_d < 0 ahead of its target) and ran away (steady E_P max 215 m); forward only and
    τ_max, every follower stays in formation and every pair 0.5 m apart."""
    sc = load_scenario("acoustic-6").replace({"safety.enabled": True}, seed=26)
    run = simulate(sc, "M1", progress=False)
    ep = np.array(run.log["e_p"])
    steady = run.log["t"] >= sc.steady_window[0]
    assert np.linalg.norm(ep[steady], axis=-1).max() < 0.5
    assert _min_pair(run.log) >= 0.5
    assert run.log["nu"][:, 2, 0].min() > -0.5        # F3 never reverses (start-up sway only)


@pytest.mark.parametrize("change, field", [
    ({"gamma": 0.0}, "safety.gamma"), ({"margin": -0.1}, "safety.margin"),
    ({"speed_error": "fast"}, "safety.speed_error"), ({"enabled": "yes"}, "safety.enabled"),
    ({"distance": -1.0}, "safety.distance"), ({"k": 4}, "safety.k"),
    ({"max_age": 0.0}, "safety.max_age")])
def test_bad_settings_are_one_line_errors(change, field):
    raw = _head_on(True)
    raw["safety"].update(change)
    with pytest.raises(ScenarioError, match=f"^{field}: ") as err:
        build_scenario(raw)
    assert "\n" not in str(err.value)


def test_where_the_filter_cannot_run_it_is_refused():
    paper = load_scenario("paper").raw
    paper["safety"] = {"enabled": True}
    with pytest.raises(ScenarioError, match="^safety.enabled: true needs a comms section"):
        build_scenario(paper)
    relative = _head_on(True)
    relative["positioning"] = "relative"
    with pytest.raises(ScenarioError, match="^safety.enabled: true needs global positioning"):
        build_scenario(relative)
    with pytest.raises(ScenarioError, match="^safety.enabled: method M1-delta's onboard"):
        simulate(build_scenario(_head_on(True)), "M1-delta", backend="casadi", progress=False)


def test_the_command_line_refuses_in_one_line(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("base: paper\nsafety: {enabled: true}\n")
    code = cli.main(["run", str(path), "--no-figures", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("auvswarm: error: safety.enabled: ") and "\n" not in err
