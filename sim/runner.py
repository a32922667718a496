"""The stepping loop: a scenario in, a logged trajectory out.

Thin by design: every equation lives in ``auvswarm.model``; this module only packs
numbers, switches the topology, draws the disturbance, steps and logs.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from ..model import method3, params, protocol, swarm, vehicle
from . import backends
from .disturbance import Disturbance
from .scenario import Scenario

METHODS = {"M1": protocol.method1, "M2": protocol.method2, "M3": method3.method3}
BACKENDS = backends.NAMES
#: Methods whose layout the generated and NumPy swarms do not cover: CasADi only.
CASADI_ONLY = ("M3",)


class RunError(RuntimeError):
    """A run that cannot start: unknown method or backend."""


@dataclass(frozen=True)
class Divergence:
    """Where a run stopped on a NaN or an Inf."""

    t: float
    follower: int
    quantity: str

    @property
    def message(self) -> str:
        return (f"diverged at t = {self.t:.4f} s: follower F{self.follower}, "
                f"{self.quantity} is not finite")


@dataclass
class SimResult:
    """A logged run: ``log`` arrays (see sim/metrics.py for keys), ``meta`` (JSON-able)."""

    log: dict[str, np.ndarray]
    meta: dict
    wall_time_s: float
    divergence: Divergence | None = field(default=None)
    #: Of ``wall_time_s``, the time before the first step (backend, initial state,
    #: disturbance table): ``auvswarm bench`` times the stepping loop without it.
    setup_time_s: float = 0.0


def model_parameters(sc: Scenario) -> np.ndarray:
    """The parameter vector of model/params.py from a scenario."""
    g = sc.gains
    phys, des = sc.limits["physical"], sc.limits["designed"]
    cf = g["command_filter"]
    values = dict(sc.vehicle)
    values.update(
        tau_max=phys["tau"], u_bar=des["u"], q_bar=des["q"], r_bar=des["r"],
        tau_bar=des["tau"], nu_max=[phys["u"], phys["v"], phys["w"]],
        K_eta=g["observer"]["K_eta"], beta_eta=g["observer"]["beta_eta"],
        sign_eps=g["observer"].get("sign_eps", 0.0),
        kq=g["eso"]["kq"], kr=g["eso"]["kr"], Kp1=g["eso"]["Kp1"], Kp2=g["eso"]["Kp2"],
        Kp3=g["eso"]["Kp3"], D_max=g["eso"]["D_max"],
        Delta_y=g["guidance"]["Delta_y"], U_eps=g["guidance"]["U_eps"],
        gamma_max=g["guidance"]["gamma_max"],
        b_x=g["kinematic"]["b_x"], b_theta=g["kinematic"]["b_theta"],
        b_psi=g["kinematic"]["b_psi"],
        omega_n=cf["omega_n"], zeta=cf["zeta"], rate_u=cf["rate"]["u"],
        rate_theta=cf["rate"]["theta"], rate_psi=cf["rate"]["psi"],
        mag_u=cf["magnitude"]["u"], mag_theta=cf["magnitude"]["theta"],
        **{k: g["dynamic"][k] for k in ("c_u", "c_q", "c_r", "w1", "w2", "l1", "l2")},
        **{f"m3_{k}": v for k, v in g["method3"].items()},
        vc0=sc.current["V0"], vc_amp=sc.current["amplitude"], vc_omega=sc.current["omega"],
    )
    return params.pack(values)


def leader_parameters(sc: Scenario) -> np.ndarray:
    """The leader vector of model/leader.py: [ω, then offset, rate, cos, sin per axis]."""
    L = sc.leader
    return np.array([L["omega"]] + [L[a][k] for a in "xyz"
                                    for k in ("offset", "rate", "cos", "sin")], dtype=float)


def _log_slices(method: str = "M1") -> dict[str, np.ndarray]:
    """Rows of X behind each logged state quantity.

    Method 3 has no estimator and no compensators: only the plant is logged.
    """
    nx = vehicle.NX
    plant = {"p": np.arange(0, 3), "theta": np.array(3), "psi": np.array(4),
             "nu": np.arange(5, 10)}
    if method in CASADI_ONLY:
        return plant

    def rows(block: str, idx) -> np.ndarray:
        return nx + protocol.offset(block) + np.asarray(idx)

    return {
        **plant,
        "eta_hat": rows("eta_hat", range(6)),
        "nu_hat": np.concatenate([rows("eso_p", [3, 4, 5]), rows("eso_q", [1]),
                                  rows("eso_r", [1])]),
        "D_hat": np.concatenate([rows("eso_p", [6, 7, 8]), rows("eso_q", [2]),
                                 rows("eso_r", [2])]),
        "phi": rows("phi", range(3)), "phi_tau": rows("phi_tau", range(3)),
    }


def step_counts(sc: Scenario) -> tuple[int, int]:
    """(steps in the run, steps between two log samples) of the fixed-step loop."""
    n_steps = int(round(sc.t_final / sc.dt))
    log_every = max(1, int(round(sc.log_dt / sc.dt)))
    return n_steps, log_every


def _switch_steps(sc: Scenario, n_steps: int) -> np.ndarray:
    """Steps k at which the active graph differs from the one at step k − 1.

    The candidates are the steps nearest to ``switch_times``; ``index_at`` decides, so
    this agrees with the step-by-step lookup.
    """
    ks = set()
    for ts in sc.schedule.switch_times(sc.t_final):
        c = int(round(ts / sc.dt))
        for k in (c - 1, c, c + 1):
            if 0 < k <= n_steps and (sc.schedule.index_at(k * sc.dt)
                                     != sc.schedule.index_at((k - 1) * sc.dt)):
                ks.add(k)
    return np.array(sorted(ks), dtype=int)


def simulate(sc: Scenario, method: str = "M1", backend: str = backends.DEFAULT,
             progress: bool = True, keep_state: bool = False) -> SimResult:
    """Run ``sc`` with ``method`` on ``backend``; deterministic for a given scenario.

    ``keep_state`` also logs the whole swarm state as ``X`` (T, N, rows of X): every
    filter and ESO state, for the verification's Lyapunov terms. Off by default: at
    N = 600 it is gigabytes.

    Backends (sim/backends.py) that have a block kernel advance several log intervals
    per call where the topology is constant; the log is the same as step by step.
    """
    if method not in METHODS:
        raise RunError(f"method: unknown '{method}', allowed: {', '.join(METHODS)}")
    if backend not in BACKENDS:
        raise RunError(f"backend: unknown '{backend}', allowed: {', '.join(BACKENDS)}")
    if method in CASADI_ONLY and backend != "casadi":
        # Method 3's controller layout is not in the generated kernels: say so, and
        # run it on the interpreter rather than refuse a default command line.
        warnings.warn(f"method {method} runs on the casadi backend (requested "
                      f"'{backend}')", stacklevel=2)
        backend = "casadi"
    t_wall = time.perf_counter()
    n = sc.n_followers
    prm, lp = model_parameters(sc), leader_parameters(sc)
    if sc.comms is not None:
        return _simulate_networked(sc, method, prm, lp, progress, t_wall)
    D_off = np.asarray(sc.offsets, dtype=float).T
    n_steps, log_every = step_counts(sc)
    be = backends.make(backend, n, log_every,
                       backends.Constants(lp, D_off, prm, sc.schedule.topologies),
                       METHODS[method])
    X = np.array(swarm.initial_function(n, METHODS[method])(
        np.asarray(sc.initial, dtype=float).T))
    dist = Disturbance.of(sc)
    table = dist.table(sc.t_final)
    slices = _log_slices(method)
    if keep_state:
        slices["X"] = np.arange(swarm.nxf(METHODS[method]))
    names = swarm.state_names(METHODS[method])
    rec: dict[str, list] = {k: [] for k in ("t", "sigma", *slices, "tau_cmd", "tau", "ref",
                                            "D", "p0", "s0", "e_p", "eta")}
    switches = _switch_steps(sc, n_steps)
    single_until = -1                 # replay step by step up to here (a non-finite block)
    topo_idx, topo_args = None, None
    # (A, b, H⁻¹) once per graph, before the steps
    topo_cache = {i: (top.A, top.b.reshape(1, -1), np.linalg.inv(top.H))
                  for i, top in enumerate(sc.schedule.topologies)}
    setup_s = time.perf_counter() - t_wall
    divergence = None
    bar = tqdm(total=n_steps, disable=not progress, unit="step", mininterval=0.5,
               desc=f"{sc.name} {method}", leave=False)
    k = 0
    while True:
        t = k * sc.dt
        idx = sc.schedule.index_at(t)
        if idx != topo_idx:
            topo_idx = idx
            topo_args = topo_cache[idx]
        # the largest block that ends before the next switch and the end, if any
        span = 0
        if be.block_sizes and k % log_every == 0 and k >= single_until:
            nxt = switches[switches > k]
            room = min(n_steps, nxt[0] if nxt.size else n_steps) - k
            span = next((L * log_every for L in be.block_sizes if L * log_every <= room), 0)
        if span:
            L = span // log_every
            ks = range(k, k + span)
            ts = np.array([j * sc.dt for j in ks])
            ds = table[np.minimum([dist.index(j * sc.dt) for j in ks], len(table) - 1)]
            X_next, X_log, out = be.block(X, ts, np.transpose(ds, (0, 2, 1)), topo_args,
                                          sc.dt)
            if np.isfinite(X_next).all() and np.isfinite(X_log).all():
                # chunks with a leading time axis, joined once at the end
                rec["t"].append(ts[::log_every])
                rec["sigma"].append(np.full(L, idx))
                X_tn = X_log.transpose(1, 2, 0)     # (L, N, NXF): rows last, as logged
                for key, rows in slices.items():
                    rec[key].append(X_tn[:, :, rows])
                for key in ("tau_cmd", "tau", "ref", "D", "e_p", "eta"):
                    rec[key].append(out[key].transpose(1, 2, 0))
                rec["p0"].append(out["p0"].T)
                rec["s0"].append(out["s0"].T)
                X = X_next
                k += span
                bar.update(span)
                continue
            single_until = k + span   # find the first bad step one step at a time
        d = table[min(dist.index(t), len(table) - 1)].T
        if k % log_every == 0 or k == n_steps:
            out = be.outputs(X, t, d, topo_args)
            rec["t"].append([t])
            rec["sigma"].append([idx])
            for key, rows in slices.items():
                rec[key].append(X[rows].T[None])
            for key in ("tau_cmd", "tau", "ref", "D", "e_p", "eta"):
                rec[key].append(out[key].T[None])
            rec["p0"].append(out["p0"].reshape(1, -1))
            rec["s0"].append(out["s0"].reshape(1, -1))
        if k == n_steps:
            break
        X_next = be.step(X, t, d, topo_args, sc.dt)
        bad = ~np.isfinite(X_next)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            divergence = Divergence(t=t + sc.dt, follower=int(col) + 1, quantity=names[row])
            break
        X = X_next
        k += 1
        bar.update(1)
    bar.close()
    log = {k: np.concatenate(v) for k, v in rec.items()}
    log["sigma"] = log["sigma"].astype(int)
    meta = {"scenario": sc.name, "method": method, "backend": be.name, "seed": sc.seed,
            "dt": sc.dt, "t_final": sc.t_final, "n_followers": n,
            "graphs": list(sc.schedule.names)}
    return SimResult(log=log, meta=meta, wall_time_s=time.perf_counter() - t_wall,
                     divergence=divergence, setup_time_s=setup_s)


def _simulate_networked(sc: Scenario, method: str, prm: np.ndarray, lp: np.ndarray,
                        progress: bool, t_wall: float) -> SimResult:
    """A scenario with a ``comms`` section: messages instead of the prescribed σ(t)."""
    from . import networked
    if method in CASADI_ONLY:
        raise RunError(f"method: {method} hears the leader directly; the comms model "
                       "(section comms) applies to M1 and M2")
    law = METHODS[method]
    log, report, div = networked.run(sc, method, law, prm, lp, _log_slices(method),
                                     swarm.state_names(law), progress)
    meta = {"scenario": sc.name, "method": method, "backend": "casadi", "seed": sc.seed,
            "dt": sc.dt, "t_final": sc.t_final, "n_followers": sc.n_followers,
            "graphs": ["comms"], "comms": report}
    return SimResult(log=log, meta=meta, wall_time_s=time.perf_counter() - t_wall,
                     divergence=None if div is None else Divergence(*div))
