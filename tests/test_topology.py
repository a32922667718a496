"""Topologies H = L + B, Assumption 2 and the switching signal sigma(t) (Sec. II-A)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from auvswarm.sim.scenario import load_scenario
from auvswarm.sim.comms.topology import ScheduleEntry, SwitchingSchedule, Topology
from auvswarm.sim.errors import TopologyError

# setup.md, "Switching topologies": leader links and follower edges (1-based).
PAPER_GRAPHS = {
    "G1": ([1], [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6)]),
    "G2": ([2, 5], [(1, 2), (2, 3), (1, 4), (4, 5), (5, 6)]),
    "G3": ([3, 4], [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 1)]),
}


def paper_topologies() -> tuple[Topology, ...]:
    return tuple(Topology.from_edges(name, 6, *spec) for name, spec in PAPER_GRAPHS.items())


def paper_schedule(repeat: bool = True) -> SwitchingSchedule:
    entries = [("G1", 5.0), ("G2", 5.0), ("G3", 5.0)]
    return SwitchingSchedule(paper_topologies(), entries, repeat, 5.0)


@pytest.mark.parametrize("top", paper_topologies(), ids=lambda t: t.name)
def test_paper_graph_matrices(top):
    assert np.allclose(top.laplacian.sum(axis=1), 0.0)
    assert np.array_equal(top.H, top.H.T)
    assert np.linalg.eigvalsh(top.H).min() > 0
    np.linalg.cholesky(top.H)  # raises unless positive definite
    assert np.array_equal(top.alpha, np.diag(top.H))  # alpha_i = sum_j a_ij + b_i
    assert np.array_equal(top.B, np.diag(top.b))
    top.check_assumption2()


def test_lambda_min_of_path_graph_with_leader_on_first_follower():
    # H of G1 is the path Laplacian plus e1 e1^T; its eigenvalues are
    # 2 - 2 cos((2k - 1) pi / (2N + 1)), k = 1..N, so the smallest is 4 sin^2(pi / 26).
    g1 = paper_topologies()[0]
    assert g1.lambda_min_H == pytest.approx(4 * math.sin(math.pi / 26) ** 2, rel=1e-12)
    assert g1.lambda_min_H == pytest.approx(0.0581163651, rel=1e-9)


def test_scenario_graphs_are_those_of_setup_md():
    schedule = load_scenario("paper").schedule
    for built, expected in zip(schedule.topologies, paper_topologies(), strict=True):
        assert built.name == expected.name
        assert np.array_equal(built.A, expected.A) and np.array_equal(built.b, expected.b)
    assert schedule.entries == (ScheduleEntry("G1", 5.0), ScheduleEntry("G2", 5.0), ScheduleEntry("G3", 5.0))


@pytest.mark.parametrize(
    ("t", "graph"),
    [(0.0, "G1"), (4.999, "G1"), (5.0, "G2"), (14.999, "G3"), (15.0, "G1"), (31.0, "G1"), (44.0, "G3")],
)
def test_sigma_of_t(t, graph):
    schedule = paper_schedule()
    assert schedule.names[schedule.index_at(t)] == graph
    assert schedule.active(t).name == graph


def test_sigma_is_robust_to_round_off_at_switches():
    schedule = paper_schedule()
    t = sum([0.005] * 1000)  # 5 s by accumulation: 4.99999999999992
    assert t != 5.0
    assert schedule.active(t).name == "G2"
    assert schedule.active(3 * 0.1 * 50).name == "G1"  # 15.000000000000002


def test_without_repeat_the_last_graph_holds():
    schedule = paper_schedule(repeat=False)
    assert schedule.active(15.0).name == "G3"
    assert schedule.active(1000.0).name == "G3"
    assert np.allclose(schedule.switch_times(100.0), [5.0, 10.0])


def test_switch_times():
    schedule = paper_schedule()
    assert np.allclose(schedule.switch_times(31.0), [5, 10, 15, 20, 25, 30])
    assert np.allclose(schedule.switch_times(30.0), [5, 10, 15, 20, 25])  # open interval
    assert len(schedule.switch_times(100.0)) == 19


def test_boundary_between_entries_of_the_same_graph_is_no_switch():
    schedule = SwitchingSchedule(paper_topologies(), [("G1", 5.0), ("G1", 5.0), ("G2", 5.0)], True, 5.0)
    assert np.allclose(schedule.switch_times(20.0), [10.0, 15.0])


def test_negative_time_is_rejected():
    with pytest.raises(ValueError, match="t >= 0"):
        paper_schedule().index_at(-1.0)


def test_disconnected_follower_graph_violates_assumption2():
    top = Topology.from_edges("G2", 6, [2, 5], [(1, 2), (2, 3), (4, 5), (5, 6)])
    with pytest.raises(TopologyError, match=r"G2: violates Assumption 2: follower subgraph is not connected"
                                            r", components: \{F1, F2, F3\}; \{F4, F5, F6\}"):
        top.check_assumption2()


def test_missing_leader_link_violates_assumption2():
    top = Topology.from_edges("G1", 6, [], PAPER_GRAPHS["G1"][1])
    with pytest.raises(TopologyError, match="G1: violates Assumption 2: no follower has a leader link"):
        top.check_assumption2()


def test_both_violations_are_reported():
    top = Topology.from_edges("G", 3, [], [(1, 2)])
    with pytest.raises(TopologyError, match=r"components: \{F1, F2\}; \{F3\} and no follower has a leader link"):
        top.check_assumption2()


@pytest.mark.parametrize(
    ("leader", "edges", "field", "problem"),
    [
        ([1], [(1, 2), (2, 7)], "G.edges[1]", "integers in 1..6, got 7"),
        ([1], [(0, 2)], "G.edges[0]", "integers in 1..6, got 0"),
        ([1], [(1, 2), (3, 3)], "G.edges[1]", "self-loop"),
        ([1], [(1, 2), (2, 3), (2, 1)], "G.edges[2]", "duplicate edge [2, 1]"),
        ([1], [(1, 2, 3)], "G.edges[0]", "pair"),
        ([1, 9], [(1, 2)], "G.leader[1]", "got 9"),
        ([2, 2], [(1, 2)], "G.leader[1]", "listed twice"),
        ([True], [(1, 2)], "G.leader[0]", "integers"),
    ],
)
def test_from_edges_rejects_bad_entries(leader, edges, field, problem):
    with pytest.raises(TopologyError) as err:
        Topology.from_edges("G", 6, leader, edges)
    assert err.value.field == field
    assert problem in err.value.problem


def test_topology_rejects_directed_or_weighted_adjacency():
    with pytest.raises(TopologyError, match="symmetric"):
        Topology("G", np.array([[0, 1], [0, 0]]), np.array([1, 0]))
    with pytest.raises(TopologyError, match="only 0 and 1"):
        Topology("G", np.array([[0, 2], [2, 0]]), np.array([1, 0]))


def test_topology_arrays_are_read_only():
    top = paper_topologies()[0]
    with pytest.raises(ValueError):
        top.A[0, 1] = 0.0


def test_dwell_time_violation_is_detected():
    with pytest.raises(TopologyError) as err:
        SwitchingSchedule(paper_topologies(), [("G1", 5.0), ("G2", 2.0)], True, 5.0)
    assert err.value.field == "schedule[1].duration"
    assert "dwell_min = 5.0" in err.value.problem


def test_unknown_graph_in_schedule_is_detected():
    with pytest.raises(TopologyError, match=r"schedule\[0\].graph: unknown graph 'G9'; defined: G1, G2, G3"):
        SwitchingSchedule(paper_topologies(), [("G9", 5.0)], True, 5.0)


def test_empty_schedule_is_rejected():
    with pytest.raises(TopologyError, match="at least one"):
        SwitchingSchedule(paper_topologies(), [], True, 5.0)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.data())
def test_components_are_scipys_connected_components(n, data):
    # the union-find of Topology.components against scipy's (off the run path now)
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    pairs = [(i, j) for i in range(1, n + 1) for j in range(i + 1, n + 1)]
    edges = data.draw(st.lists(st.sampled_from(pairs), unique=True) if pairs else st.just([]))
    top = Topology.from_edges("G", n, [1], edges)
    count, labels = connected_components(top.adjacency, directed=False)
    want = sorted([[i + 1 for i in range(n) if labels[i] == c] for c in range(count)])
    assert top.components() == want
    assert np.array_equal(top.A, top.A.T) and top.A.sum() == 2 * len(edges)
    # the same graph from a scipy matrix and from a dense array
    for given_as in (sp.coo_matrix(top.A), top.A):
        again = Topology("G", given_as, top.b)
        assert np.array_equal(again.indptr, top.indptr)
        assert np.array_equal(again.indices, top.indices)
    assert np.array_equal(top.degree, top.A.sum(axis=1))


def test_topology_is_immutable_and_its_arrays_read_only():
    top = paper_topologies()[0]
    with pytest.raises(AttributeError):
        top.b = np.ones(6)
    for arr in (top.indptr, top.indices, top.b, top.A, top.adjacency.data):
        assert not arr.flags.writeable


def test_loading_a_scenario_imports_no_scipy():
    # scipy is slow to import: only the paths that use it import it
    import subprocess
    import sys

    code = ("import sys; from auvswarm.sim.scenario import load_scenario; "
            "load_scenario('paper'); load_scenario('range-comms'); "
            "print(sorted(m for m in sys.modules if m.startswith('scipy')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
