"""Formation generators, generated followers and graphs in scenarios, min-distance metrics."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from auvswarm.sim.scenario import formations
from auvswarm.sim.loop import metrics
from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario import load_scenario

SQ3 = math.sqrt(3.0)
TABLE_II = np.array([[-1.5 * SQ3, 0, 1.5], [-1.5 * SQ3, 0, -1.5], [-2.5 * SQ3, 0, 2.5],
                     [-2.5 * SQ3, 0, -2.5], [-3.5 * SQ3, 0, 3.5], [-3.5 * SQ3, 0, -3.5]])


def _pairwise(d: np.ndarray) -> np.ndarray:
    dist = np.linalg.norm(d[:, None] - d[None], axis=-1)
    np.fill_diagonal(dist, np.inf)
    return dist


# --- Generators. ---

def test_wedge_reproduces_table_ii_exactly():
    np.testing.assert_array_equal(formations.wedge(6, spacing=1.0, start=1.5), TABLE_II)
    np.testing.assert_array_equal(formations.wedge(6), TABLE_II)
    # ... and the offsets of the paper scenario, written out by hand from Table II.
    np.testing.assert_array_equal(formations.wedge(6), load_scenario("paper").offsets)


def test_wedge_rows_spacing_angle_and_plane():
    d = formations.wedge(7, spacing=2.0, start=1.0, half_angle=math.pi / 4, plane="horizontal")
    lateral = np.array([1, -1, 3, -3, 5, -5, 7], dtype=float)
    np.testing.assert_allclose(d[:, 1], lateral)
    np.testing.assert_allclose(d[:, 0], -np.abs(lateral))   # 45 degrees: behind = lateral
    assert not d[:, 2].any()
    with pytest.raises(ValueError, match="half_angle"):
        formations.wedge(4, half_angle=math.pi / 2)


def test_line_abreast_is_centred_and_evenly_spaced():
    d = formations.line_abreast(5, spacing=2.0, behind=3.0)
    np.testing.assert_array_equal(d[:, 0], -3.0)
    np.testing.assert_array_equal(d[:, 1], [-4, -2, 0, 2, 4])
    assert not d[:, 2].any()
    v = formations.line_abreast(4, plane="vertical")
    np.testing.assert_array_equal(v[:, 2], [-1.5, -0.5, 0.5, 1.5])
    np.testing.assert_array_equal(v[:, 0], -1.0)


@pytest.mark.parametrize("plane", ["vertical", "horizontal"])
def test_grid_fills_rows_with_unit_spacing(plane):
    d = formations.grid(10, spacing=1.5, rows=3, plane=plane)
    assert d.shape == (10, 3)
    assert _pairwise(d).min() == pytest.approx(1.5)
    assert len({tuple(r) for r in d}) == 10
    assert (d[:, 0] <= -1.5 + 1e-12).all()                   # all behind the leader
    flat = 0 if plane == "vertical" else 2
    other = d[:, flat]
    assert np.ptp(other) == 0.0                               # a plane


def test_sphere_shell_radius_centre_and_spacing():
    d = formations.sphere_shell(200, radius=5.0, behind=2.0)
    centre = np.array([-7.0, 0.0, 0.0])
    np.testing.assert_allclose(np.linalg.norm(d - centre, axis=1), 5.0)
    np.testing.assert_allclose(d.mean(axis=0), centre, atol=0.05)
    # The radius derived from the spacing gives neighbours about one spacing apart.
    e = formations.sphere_shell(300, spacing=2.0)
    nearest = _pairwise(e).min(axis=1)
    assert 1.4 < nearest.min() and np.median(nearest) == pytest.approx(2.0, rel=0.2)


def test_generate_dispatches_and_rejects_unknown_shapes():
    np.testing.assert_array_equal(formations.generate("wedge", 6), TABLE_II)
    with pytest.raises(ValueError, match="shape must be one of"):
        formations.generate("blob", 3)


def test_graph_generators():
    assert formations.chain_edges(4) == [(1, 2), (2, 3), (3, 4)]
    assert formations.ring_edges(4) == [(1, 2), (2, 3), (3, 4), (4, 1)]
    # Table II wedge, k = 2: along each arm, across row 1, and the arm ends reach back two.
    assert formations.nearest_edges(TABLE_II, 2) == [
        (1, 2), (1, 3), (1, 5), (2, 4), (2, 6), (3, 5), (4, 6)]
    with pytest.raises(ValueError, match="k must be"):
        formations.nearest_edges(TABLE_II, 6)


# --- Scenarios with generated followers and graphs. ---

def _write(tmp_path: Path, body: str, name: str = "gen.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


GENERATED = """\
    base: paper-dy2
    name: gen
    followers:
      formation: {shape: wedge, n: 6, spacing: 1.0, start: 1.5}
      initial: {spread: 2.0, seed: 7, theta: [-0.3, 0.3], psi: [-0.5, 0.5]}
    topology:
      graphs:
        G1: {generator: nearest, k: 2, leader: [1, 2], edges: null}
        G2: {generator: chain, leader: [1], edges: null}
        G3: {generator: ring, leader: [3, 4], edges: null}
    """.rstrip(" ")


def test_generated_followers_are_drawn_around_the_formation(tmp_path):
    sc = load_scenario(str(_write(tmp_path, GENERATED)))
    np.testing.assert_array_equal(sc.offsets, TABLE_II)
    p0 = np.array([0.0 + 0.2, 10.0, 5.0 + 0.6])          # paper leader at t = 0
    noise = sc.initial[:, :3] - (p0 + TABLE_II)
    assert (np.abs(noise) <= 2.0).all() and np.abs(noise).max() > 1.0
    assert (np.abs(sc.initial[:, 3]) <= 0.3).all() and (np.abs(sc.initial[:, 4]) <= 0.5).all()
    # The draw is np.random.default_rng(seed): positions, then theta, then psi.
    rng = np.random.default_rng(7)
    np.testing.assert_allclose(noise, rng.uniform(-2.0, 2.0, (6, 3)), atol=1e-12)
    np.testing.assert_array_equal(sc.initial[:, 3], rng.uniform(-0.3, 0.3, 6))
    again = load_scenario(str(_write(tmp_path, GENERATED, "again.yaml")))
    np.testing.assert_array_equal(again.initial, sc.initial)


def test_generated_topologies_satisfy_assumption_2(tmp_path):
    sc = load_scenario(str(_write(tmp_path, GENERATED)))
    assert [int(t.A.sum()) // 2 for t in sc.schedule.topologies] == [7, 5, 6]
    for top in sc.schedule.topologies:
        top.check_assumption2()
        assert top.lambda_min_H > 0
    np.testing.assert_array_equal(sc.schedule.topologies[0].b, [1, 1, 0, 0, 0, 0])


def test_builtin_swarm_100_loads():
    sc = load_scenario("swarm-100")
    assert sc.n_followers == 100 and sc.offsets.shape == (100, 3)
    np.testing.assert_array_equal(sc.offsets[:6], TABLE_II)
    for top in sc.schedule.topologies:
        top.check_assumption2()


@pytest.mark.parametrize("patch, field", [
    ("formation: {shape: blob, n: 6}", "followers.formation.shape"),
    ("formation: {shape: wedge, n: 0}", "followers.formation.n"),
    ("formation: {shape: wedge, n: 6, spacing: -1.0}", "followers.formation.spacing"),
    ("formation: {shape: wedge, n: 6, radius: 1.0}", "followers.formation.radius"),
    ("formation: {shape: grid, n: 6, plane: diagonal}", "followers.formation.plane"),
    ("initial: {theta: [-2.0, 0.3]}", "followers.initial.theta"),
    ("initial: {psi: [0.5, -0.5]}", "followers.initial.psi"),
    ("initial: {spread: -1.0}", "followers.initial.spread"),
    ("initial: {colour: red}", "followers.initial.colour"),
])
def test_generated_follower_errors_name_the_field(tmp_path, patch, field):
    body = GENERATED.replace("      formation: {shape: wedge, n: 6, spacing: 1.0, start: 1.5}\n"
                             "      initial: {spread: 2.0, seed: 7, theta: [-0.3, 0.3], psi: [-0.5, 0.5]}",
                             "      formation: {shape: wedge, n: 6}\n      " + patch
                             if patch.startswith("initial") else "      " + patch)
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(_write(tmp_path, body)))
    assert err.value.field == field


@pytest.mark.parametrize("graph, field", [
    ("{generator: nearest, k: 1, leader: [1], edges: null}", "topology.graphs.G1"),   # two arms
    ("{generator: nearest, k: 6, leader: [1], edges: null}", "topology.graphs.G1.k"),
    ("{generator: chain, leader: [], edges: null}", "topology.graphs.G1"),
    ("{generator: star, leader: [1], edges: null}", "topology.graphs.G1.generator"),
    ("{generator: chain, leader: [1]}", "topology.graphs.G1.edges"),   # inherited from paper
])
def test_generated_graph_errors(tmp_path, graph, field):
    body = GENERATED.replace("{generator: nearest, k: 2, leader: [1, 2], edges: null}", graph)
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(_write(tmp_path, body)))
    assert err.value.field == field
    if field == "topology.graphs.G1":
        assert "Assumption 2" in str(err.value)


def test_safety_distance_setting(tmp_path):
    assert load_scenario("paper").safety_distance == 0.5
    sc = load_scenario(str(_write(tmp_path, GENERATED + "    safety: {distance: 1.25}\n")))
    assert sc.safety_distance == 1.25
    with pytest.raises(ScenarioError, match="safety.distance"):
        load_scenario(str(_write(tmp_path, GENERATED + "    safety: {distance: 0.0}\n")))


def test_settings_and_with_settings(tmp_path):
    sc = load_scenario(str(_write(tmp_path, GENERATED)))
    known = sc.settings()
    assert known["gains.kinematic.b_x"] == 0.2 and known["followers.initial.spread"] == 2.0
    assert known["safety.distance"] == 0.5 and known["gains.eso.kq[1]"] == 1200.0
    new = sc.with_settings({"followers.initial.spread": 0.0, "safety.distance": 2.0,
                            "gains.eso.kq[0]": 70.0})
    np.testing.assert_allclose(new.initial[:, :3], np.array([0.2, 10.0, 5.6]) + TABLE_II)
    assert new.safety_distance == 2.0 and new.gains.eso.kq == (70.0, 1200.0, 8000.0)
    assert sc.safety_distance == 0.5                              # the original is unchanged
    with pytest.raises(ScenarioError, match="nearby: gains.kinematic.b_x"):
        sc.with_settings({"gains.kinematic.bx": 0.3})


# --- Minimum distance and encounters. ---

def _hand_log() -> np.ndarray:
    """Three followers on the x axis, F2 passing close to F1 twice and F3 far away.

    Distance F1-F2 over the 7 samples: 2.0, 0.4, 0.3, 1.0, 0.45, 2.0, 0.2 (three
    onsets below 0.5 m); F3 at 10 m; the closest approach to F3 is F2 at 8 m.
    """
    gap = np.array([2.0, 0.4, 0.3, 1.0, 0.45, 2.0, 0.2])
    p = np.zeros((gap.size, 3, 3))
    p[:, 1, 0] = gap
    p[:, 2, 0] = 10.0
    p[:, 2, 1] = 0.0
    return p


def test_min_distance_and_encounters_on_a_hand_made_log():
    min_d, enc = metrics.proximity(_hand_log(), 0.5)
    np.testing.assert_allclose(min_d, [0.2, 0.2, 8.0])
    assert enc == 3
    assert metrics.proximity(_hand_log(), 0.35) == (pytest.approx(min_d), 2)
    assert metrics.proximity(_hand_log(), 0.1)[1] == 0
    # Already close at the first sample: one encounter that starts at t = 0.
    p = _hand_log()
    p[0, 1, 0] = 0.1
    assert metrics.proximity(p, 0.5)[1] == 3


def test_proximity_paths_agree_and_chunking_is_invisible(monkeypatch):
    rng = np.random.default_rng(3)
    p = np.cumsum(rng.normal(0, 0.05, (400, 40, 3)), axis=0) + rng.uniform(0, 8, (1, 40, 3))
    dense = metrics.proximity(p, 0.6)
    monkeypatch.setattr(metrics, "_CHUNK_PAIR_SAMPLES", 7)       # chunks of one sample
    assert metrics.proximity(p, 0.6)[1] == dense[1]
    monkeypatch.setattr(metrics, "_DENSE_MAX_FOLLOWERS", 2)        # the k-d tree path
    tree = metrics.proximity(p, 0.6)
    np.testing.assert_allclose(tree[0], dense[0])
    assert tree[1] == dense[1] and dense[1] > 0


def test_proximity_of_one_follower():
    min_d, enc = metrics.proximity(np.zeros((5, 1, 3)), 0.5)
    assert np.isnan(min_d).all() and enc == 0


def test_summary_reports_min_distance():
    from test_metrics import FakeScenario, fake_result

    s = metrics.summarize(fake_result(), FakeScenario())
    assert len(s["min_distance"]) == 3 and s["safety_distance"] == 0.5
    assert isinstance(s["encounters"], int)
