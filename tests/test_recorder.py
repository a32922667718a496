"""The recorder's log (sim/loop/recorder.py)."""
import numpy as np

from auvswarm.model import swarm
from auvswarm.model.registry import METHODS, VEHICLES
from auvswarm.sim.loop.recorder import Recorder, log_rows


def test_recorder_log_holds_the_blocks_in_order_whatever_its_room():
    # the series grow past the room given (or none): the same log, and a second log
    # is the same
    m, veh = METHODS["M1"], VEHICLES["paper-5dof"]
    rng = np.random.default_rng(0)
    nxf = swarm.nxf(m, veh)
    blocks = []
    for k in range(3):
        outs = {key: rng.standard_normal((2, 3) if key in swarm.LEADER_OUTPUTS else (2, 4, 3))
                for key in swarm.LOG_OUTPUTS}
        blocks.append((np.array([2.0 * k, 2.0 * k + 1]), np.array([k, k]),
                       rng.standard_normal((2, 4, nxf)), outs))
    logs = []
    for room in (0, 1, 6, 10):
        rec = Recorder(log_rows(m, veh), instants=room)
        for block in blocks:
            rec.add_block(*block)
        logs.append(rec.log())
    first = logs[0]
    assert first["t"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert first["sigma"].tolist() == [0, 0, 1, 1, 2, 2] and first["sigma"].dtype == int
    rows = log_rows(m, veh)
    np.testing.assert_array_equal(first["p"][2:4], blocks[1][2][:, :, rows["p"]])
    np.testing.assert_array_equal(first["theta"][4:], blocks[2][2][:, :, rows["theta"]])
    for other in logs[1:]:
        assert list(other) == list(first)
        assert all(np.array_equal(first[k], other[k]) for k in first)
    again = rec.log()
    assert all(np.array_equal(logs[-1][k], again[k]) for k in first)
