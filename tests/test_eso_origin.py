"""The translational ESO's origin (model/eso.py ``observed_position``): the printed
leader origin against the formation point, on a follower far behind the leader."""
from __future__ import annotations

import numpy as np
import pytest

import auvswarm as aw
from auvswarm.model import eso, params, registry, startup, swarm
from auvswarm.sim.loop.runner import leader_parameters, model_parameters

#: F6 moved 80 m back and 40 m down, the lever arm of a 100-vehicle wedge's back rows,
#: and launched within a metre of its place (p0(0) + d = [-79.8, 10, 45.6]).
FAR = {"followers[5].offset": [-80.0, 0.0, 40.0],
       "followers[5].initial": [-79.0, 10.5, 45.0, 0.1, -0.2]}


def _far(origin: str):
    sc = aw.load("paper-dy2").replace({**FAR, "gains.eso.origin": origin})
    return aw.simulate(sc, progress=False).summary


def test_the_formation_origin_removes_the_offset_lever_arm():
    """With the printed origin the far follower's ν̂ errs by the rate errors times |d|;
    with the formation point by the rate errors times its tracking error."""
    leader_, formation = _far("leader"), _far("formation")
    assert leader_["EV_steady_max"][5] > 0.3                 # m/s (measured 0.66)
    assert formation["EV_steady_max"][5] < 0.05              # (0.009)
    # steady E_P max 0.467 m against 0.053 m
    assert formation["EP_steady_max"][5] < 0.25 * leader_["EP_steady_max"][5]
    # the near followers' lever arms are 3-7 m either way: within 20 % of each other
    for k in (0, 1):
        assert formation["EP_steady_max"][k] == pytest.approx(leader_["EP_steady_max"][k],
                                                             rel=0.2)


def test_leader_is_the_default_and_the_papers_equation():
    sc = aw.load("paper-dy2")
    assert sc.document.gains.eso.origin == "leader"
    P = params.unpack(model_parameters(sc)[:params.SIZE])
    assert P["eso_origin"] == 0.0
    assert aw.load("swarm-100").document.gains.eso.origin == "formation"


@pytest.mark.parametrize("estimates", ["zero", "plan"])
def test_the_start_is_the_first_measurement_from_the_formation_point(estimates):
    sc = aw.load("paper-dy2").replace({**FAR, "gains.eso.origin": "formation"})
    m = registry.resolve_method("M1")
    f = startup.startup_function(sc.n_followers, m, swarm.PLANT, estimates)
    D = np.asarray(sc.offsets, dtype=float).T
    pose = np.asarray(sc.initial, dtype=float)
    X = np.array(f(pose.T, leader_parameters(sc), D, model_parameters(sc)[:params.SIZE]))
    e0, _ = swarm.eta_rows()
    x0, x1 = startup.eso_output_rows()
    for i in range(sc.n_followers):
        p_e = X[e0:e0 + 3, i]
        want = np.array(eso.xi_p(pose[i, 4], pose[i, 3], p_e - D[:, i])).ravel()
        assert np.max(np.abs(X[x0:x1, i] - want)) < 1e-12


def test_an_unknown_origin_is_one_line():
    with pytest.raises(aw.ScenarioError) as err:
        aw.load("paper-dy2").replace({"gains.eso.origin": "follower"})
    msg = str(err.value)
    assert "gains.eso.origin" in msg and "leader" in msg and "formation" in msg
    assert "\n" not in msg
