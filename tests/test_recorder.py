"""The recorder's log (sim/recorder.py)."""
import numpy as np

from auvswarm.model import swarm
from auvswarm.model.registry import METHODS, VEHICLES
from auvswarm.sim.recorder import Recorder, log_rows


def test_recorder_log_joins_the_chunks_once_and_again():
    # the chunks are replaced by the joined series (memory): a second log is the same
    m, veh = METHODS["M1"], VEHICLES["paper-5dof"]
    rec = Recorder(log_rows(m, veh))
    rng = np.random.default_rng(0)
    nxf = swarm.nxf(m, veh)
    for k in range(3):
        outs = {key: rng.standard_normal((3, 2) if key in swarm.LEADER_OUTPUTS else (2, 4, 3))
                for key in swarm.LOG_OUTPUTS}
        rec.add_block(np.array([2.0 * k, 2.0 * k + 1]), np.array([k, k]),
                      rng.standard_normal((2, 4, nxf)), outs)
    first = rec.log()
    assert first["t"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert first["sigma"].tolist() == [0, 0, 1, 1, 2, 2] and first["sigma"].dtype == int
    again = rec.log()
    assert all(np.array_equal(first[k], again[k]) for k in first)
