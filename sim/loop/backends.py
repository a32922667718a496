"""Backends of the stepping loop: who evaluates the swarm step and the logged outputs.

Every backend offers ``step`` (one RK4 step) and ``outputs`` (the logged quantities at
one instant) with the arguments of ``model/swarm.py``; a backend may also offer
``block``: L logged intervals of m steps in one call (the generated C kernel). The
runner (sim/loop/runner.py) uses ``block`` where the topology is constant over it and falls
back to ``step``/``outputs`` elsewhere, so the log is the same whichever backend ran.

* ``c``: the generated kernels (codegen/), compiled on first use into the cache. Without
  a C compiler it warns once and returns the ``casadi`` backend.
* ``casadi``: the CasADi SX interpreter on the expanded model functions.
* ``numpy``: the plain NumPy implementation (sim/loop/numpy_swarm.py).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from auvswarm.codegen import build, lu_cache, recipe, swarm_binding, swarm_kernel
from auvswarm.model import swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.model.vehicle import PAPER_5DOF

NAMES = ("c", "casadi", "numpy")
DEFAULT = "c"

#: A topology as a backend takes it (``Backend.topology``): (A, b as 1 × N, H⁻¹) for
#: the interpreters, a ``swarm_binding.Graph`` for the C kernel.
Topo = object
#: Largest number of steps in one block call (the paper's dwell: 5 s at dt = 5 ms).
MAX_BLOCK_STEPS = 1000
#: Largest number of logged values a block returns (16 MB of doubles).
MAX_LOG_VALUES = 2_000_000


class BackendUnavailable(RuntimeWarning):
    """The requested backend cannot run here; another one is used (the message says)."""


@dataclass
class Constants:
    """What stays fixed over a run: leader, offsets (3 × N), parameters, and the graphs
    the run may switch between (their union fixes the C kernel's sparsity)."""

    lp: np.ndarray
    D_off: np.ndarray
    prm: np.ndarray
    topologies: tuple = ()
    #: The follower plant (model/registry.py).
    vehicle: Vehicle = PAPER_5DOF


class Backend:
    """Base: ``name``, ``step``, ``outputs`` and optionally ``block`` (``intervals`` > 0).

    Parameters
    ----------
    n : int
        Number of followers.
    m : int
        Steps between two log instants.
    const : Constants
        Leader parameters, offsets and model parameters.
    method : Method
        The followers' method (model/registry.py).
    """

    name = ""
    #: The largest L (intervals per call) that ``block`` accepts; 0: no block.
    max_block = 0

    def __init__(self, n: int, m: int, const: Constants, method: Method) -> None:
        self.n, self.m, self.const, self.method = n, m, const, method

    def topology(self, top) -> Topo:
        """What ``step``, ``outputs`` and ``block`` take for the graph ``top``
        (sim/comms/topology.py), made once per graph before the steps."""
        return (top.A, top.b.reshape(1, -1), np.linalg.inv(top.H))

    def step(self, X: np.ndarray, t: float, d: np.ndarray, topo: Topo,
             dt: float) -> np.ndarray:
        """One RK4 step from X (NXF × N) at t with disturbance d (5 × N)."""
        raise NotImplementedError

    def outputs(self, X: np.ndarray, t: float, d: np.ndarray,
                topo: Topo) -> dict[str, np.ndarray]:
        """The logged outputs at (X, t, d): names of ``swarm.LOG_OUTPUTS``."""
        raise NotImplementedError

    def block(self, X: np.ndarray, ts: np.ndarray, ds: np.ndarray, row: np.ndarray,
              topo: Topo, dt: float) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """L·m steps (L ≤ ``max_block``) at times ``ts``; step q's disturbance is the
        draw ``ds[row[q]]`` (draws (D, rows, N), sim/loop/draws.py).

        Returns
        -------
        X_next : (NXF, N) the state after the block
        X_log : (NXF, L, N) the state at each log instant (start of each interval),
            valid until the next call
        outs : name -> (rows, L, N) (``p0``, ``s0``: (3, L)), valid until the next call
            (the recorder copies them into its series)
        """
        raise NotImplementedError


class CasadiBackend(Backend):
    """The CasADi interpreter on the step and outputs functions.

    Expanded to SX up to ``EXPAND_MAX`` followers; beyond, the MX functions (mapped
    per-follower SX) are interpreted as they are: expanding the dense N × N coupling
    grows as N² and takes longer than the run at N = 600.
    """

    name = "casadi"
    EXPAND_MAX = 60

    def __init__(self, n: int, m: int, const: Constants, method: Method) -> None:
        super().__init__(n, m, const, method)
        F = swarm.swarm_functions(n, method, const.vehicle)
        self._step, self._outputs = F["step"], F["outputs"]
        if n <= self.EXPAND_MAX:
            self._step, self._outputs = self._step.expand(), self._outputs.expand()

    def _args(self, X, t, d, topo):
        c = self.const
        return (X, t, c.lp, *topo, d, c.D_off, c.prm)

    def step(self, X, t, d, topo, dt):
        return np.array(self._step(*self._args(X, t, d, topo), dt))

    def outputs(self, X, t, d, topo):
        out = self._outputs(*self._args(X, t, d, topo))
        return dict(zip(self._outputs.name_out(), (np.array(o) for o in out)))


class NumpyBackend(Backend):
    """The plain NumPy implementation of sim/loop/numpy_swarm.py."""

    name = "numpy"

    def __init__(self, n: int, m: int, const: Constants, method: Method) -> None:
        super().__init__(n, m, const, method)
        if method.layers is None:
            raise ValueError(f"backend 'numpy': no implementation of {method.name}")
        from auvswarm.sim.loop import numpy_swarm   # here: the other backends' runs need not load it

        self._np = numpy_swarm
        self._P = numpy_swarm.unpack(const.prm)
        self._layers = method.layers

    def step(self, X, t, d, topo, dt):
        c = self.const
        return self._np.step(X, t, c.lp, *topo, d, c.D_off, self._P, dt, self._layers)

    def outputs(self, X, t, d, topo):
        c = self.const
        return self._np.outputs(X, t, c.lp, *topo, d, c.D_off, self._P, self._layers)


class CBackend(Backend):
    """The generated swarm kernel (codegen/swarm_kernel.py): one library for every N and
    graph of the method; a topology is A in CSR and the sparse LU factors of H_σ."""

    name = "c"

    def __init__(self, n: int, m: int, const: Constants, method: Method,
                 kernel: swarm_binding.SwarmKernel) -> None:
        super().__init__(n, m, const, method)
        self._k = kernel
        self._factorer = lu_cache.factorer()     # once, not once a graph
        per_interval = n * (kernel.nx + kernel.nout) + kernel.nlead
        self.max_block = max(1, min(MAX_BLOCK_STEPS // max(m, 1),
                                    MAX_LOG_VALUES // per_interval))

    def topology(self, top) -> swarm_binding.Graph:
        return swarm_binding.Graph.csr(top.indptr, top.indices, None, top.b,
                                       by=self._factorer)

    def step(self, X, t, d, topo, dt):
        self._k.use(topo)
        return self._k.run(X, np.array([t]), d[None], np.zeros(1, np.int64), 1, 1, dt,
                           log=False)[0]

    def outputs(self, X, t, d, topo):
        self._k.use(topo)
        out, lead = self._k.outputs(X, t, d)
        named = self._k.split(out, lead)
        return {k: (named[k].reshape(-1, 1) if k in swarm.LEADER_OUTPUTS else named[k])
                for k in swarm.LOG_OUTPUTS}

    def block(self, X, ts, ds, row, topo, dt):
        self._k.use(topo)
        L = len(ts) // self.m
        X_next, X_log, out, lead = self._k.run(X, ts, ds, row, L, self.m, dt)
        named = self._k.split(out, lead)
        outs = {k: (named[k].T if k in swarm.LEADER_OUTPUTS else named[k].transpose(1, 0, 2))
                for k in swarm.LOG_OUTPUTS}
        return X_next, X_log.transpose(1, 0, 2), outs


def c_backend(n: int, m: int, const: Constants, method: Method) -> Backend:
    """The C backend, or the CasADi one (with one warning) where no compiler is found."""
    cc = build.find_compiler()
    if cc is None:
        warnings.warn("backend 'c': no C compiler found (set $CC or install cc); using "
                      "the CasADi interpreter instead", BackendUnavailable, stacklevel=3)
        return CasadiBackend(n, m, const, method)
    return CBackend(n, m, const, method, swarm_binding.SwarmKernel(
        kernel_library(method, const.vehicle, cc), n, const.lp, const.D_off, const.prm,
        swarm_kernel.THREADS, adaptive=True))


def kernel_library(method: Method, veh: Vehicle, cc: str) -> Path:
    """The swarm kernel's library: found by its recipe (codegen/recipe.py) without
    generating its source when the cache has it, else built and recorded."""
    key = recipe.recipe_key(method, veh, cc)
    found = recipe.library(key) if key else None
    if found is not None:
        return found
    built = build.build(swarm_kernel.swarm_kernel(method, veh), cc=cc)
    if key:
        recipe.record(key, built.library)
    return built.library


FACTORIES: dict[str, Callable[..., Backend]] = {
    "c": c_backend, "casadi": CasadiBackend, "numpy": NumpyBackend}


def make(name: str, n: int, m: int, const: Constants, method: Method) -> Backend:
    """The backend ``name`` (one of ``NAMES``) for n followers, logging every m steps.

    Raises
    ------
    ValueError
        If the method or the vehicle of ``const`` is not implemented by that backend.
    """
    for what, able in ((f"method {method.name}", method.backends),
                       (f"vehicle {const.vehicle.name}", const.vehicle.backends)):
        if name not in able:
            raise ValueError(f"backend '{name}': no implementation of {what}")
    return FACTORIES[name](n, m, const, method)
