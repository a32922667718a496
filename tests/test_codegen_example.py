"""The standalone C example (c_example/, plain cc) against Python, to 1e-12."""
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from auvswarm.sim.tools import c_example as example, kernels

ROOT = Path(__file__).resolve().parent.parent
CC = shutil.which("cc")


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_c_example_matches_python(tmp_path):
    data = example.record()
    (tmp_path / "inputs.h").write_text(example.header(data))
    kernel = kernels.repo_generated() / "follower_onboard_method1"
    exe = tmp_path / "example"
    subprocess.run([CC, "-O2", "-Wall", "-Wextra", "-Wno-unused-parameter", "-Werror",
                    f"-I{tmp_path}", f"-I{kernel}", "-o", str(exe),
                    str(ROOT / "c_example" / "main.c"),
                    str(kernel / "follower_onboard_method1.c"), "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    rows = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    np.testing.assert_array_equal(rows[:, 0], np.arange(example.STEPS))
    ref = example.reference(data)
    assert rows[:, 1:].shape == ref.shape
    scale = np.maximum(np.abs(ref), 1.0)
    assert np.max(np.abs(rows[:, 1:] - ref) / scale) <= 1e-12


def test_onboard_rate_equals_the_swarm_coupling():
    """With the neighbours' exact rates, Eq. (12) on the vehicle gives the swarm's dη̂/dt."""
    from auvswarm.model import kernels, swarm
    from auvswarm.sim.loop.runner import leader_parameters, model_parameters
    from auvswarm.sim.scenario import load_scenario
    data = example.record(steps=1)
    sc = load_scenario(example.SCENARIO)
    F = swarm.swarm_functions(sc.n_followers)
    X = np.array(swarm.initial_function(sc.n_followers)(sc.initial.T))
    topo = sc.schedule.active(0.0)
    Xd = np.array(F["rhs"](X, 0.0, leader_parameters(sc), topo.A, topo.b.reshape(1, -1),
                           np.linalg.inv(topo.H), np.zeros((5, sc.n_followers)),
                           sc.offsets.T, model_parameters(sc)))
    f = kernels.onboard_function()
    vals = {k: data[k][0] for k in example.PER_STEP}
    vals.update(c=data["c0"], d=data["d"], prm=data["prm"], dt=data["dt"])
    res = dict(zip(f.name_out(), f.call([vals[n] for n in kernels.ONBOARD_INPUTS])))
    i, e0 = example.FOLLOWER, swarm.ETA0
    np.testing.assert_allclose(np.array(res["eta_hat_dot"]).ravel(), Xd[e0:e0 + 6, i],
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(np.array(res["c_dot"]).ravel()[6:], Xd[e0 + 6:, i],
                               rtol=1e-10, atol=1e-10)


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_standalone_swarm_matches_the_python_driver(tmp_path):
    """c_example/swarm.c: onboard programs exchanging messages through a C array."""
    from auvswarm.sim.tools import c_swarm_example as swarm_example
    data = swarm_example.record()
    (tmp_path / "swarm_inputs.h").write_text(swarm_example.header(data))
    gen = kernels.repo_generated()
    program, plant = gen / "follower_program_method1", gen / "plant_step_paper_5dof_m2"
    exe = tmp_path / "swarm"
    subprocess.run([CC, "-O2", "-Wall", "-Wextra", "-Wno-unused-parameter", "-Werror",
                    f"-I{tmp_path}", f"-I{program}", f"-I{plant}", "-o", str(exe),
                    str(ROOT / "c_example" / "swarm.c"),
                    str(program / "follower_program_method1.c"),
                    str(plant / "plant_step_paper_5dof_m2.c"), "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    rows = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    np.testing.assert_array_equal(rows[:, 0], np.arange(1, swarm_example.TICKS + 1))
    ref = swarm_example.reference()                    # (ticks, N, NXF)
    got = rows[:, 1:].reshape(ref.shape)
    scale = np.maximum(np.abs(ref), 1.0)
    assert np.max(np.abs(got - ref) / scale) <= 1e-12
    assert np.abs(ref[-1] - ref[0]).max() > 0.1        # the swarm moved
