"""A scenario in, a logged trajectory out: ``simulate``.

Thin by design: every equation lives in ``auvswarm.model``. This module resolves the
method and the vehicle (model/registry.py), packs the scenario's numbers, picks the
backend and hands the stepping to the loop of the scenario's kind: a prescribed
topology schedule (sim/loop/prescribed.py) or the communication model (sim/loop/deployed.py).
Both record through one ``Recorder`` (sim/loop/recorder.py).
"""
from __future__ import annotations

import time
import warnings

import numpy as np

from auvswarm.model import actuators, params, registry, startup, swarm
from auvswarm.model.eso import ESO_ORIGINS
from auvswarm.model.spec import Method, Vehicle
from auvswarm.sim.loop import backends, metrics, prescribed
from auvswarm.sim import limits
from auvswarm.sim.errors import RunError
from auvswarm.sim.loop.recorder import Recorder, SimResult, instants, log_rows, step_counts
from auvswarm.sim.scenario import Scenario, plant
from auvswarm.sim.scenario.rules import multiple

BACKENDS = backends.NAMES


def model_parameters(sc: Scenario, veh: str | Vehicle | None = None,
                     method: str | Method | None = None) -> np.ndarray:
    """The parameter vector of model/params.py from a scenario, followed by the method's
    own gains for a method that has them (``method_gains``), then the plant's own
    parameters for a vehicle that has them (default: the scenario's vehicle)."""
    veh = registry.resolve_vehicle(veh or sc.vehicle.model)
    m = resolve_method(method) if method is not None else None
    own = m.gain_layout if m is not None else ()
    g = sc.gains
    phys, des = sc.limits.physical, sc.limits.designed
    cf = g.command_filter
    values = sc.vehicle.model_dump(exclude={"model", *plant.PREFIXES})
    values.update(
        tau_max=phys.tau, u_bar=des.u, q_bar=des.q, r_bar=des.r,
        tau_bar=des.tau, nu_max=[phys.u, phys.v, phys.w],
        K_eta=g.observer.K_eta, beta_eta=g.observer.beta_eta, sign_eps=g.observer.sign_eps,
        kq=g.eso.kq, kr=g.eso.kr, Kp1=g.eso.Kp1, Kp2=g.eso.Kp2, Kp3=g.eso.Kp3, D_max=g.eso.D_max,
        eso_origin=ESO_ORIGINS.index(g.eso.origin),
        Delta_y=g.guidance.Delta_y, U_eps=g.guidance.U_eps, gamma_max=g.guidance.gamma_max,
        b_x=g.kinematic.b_x, b_theta=g.kinematic.b_theta, b_psi=g.kinematic.b_psi,
        omega_n=cf.omega_n, zeta=cf.zeta, rate_u=cf.rate.u, rate_theta=cf.rate.theta,
        rate_psi=cf.rate.psi, mag_u=cf.magnitude.u, mag_theta=cf.magnitude.theta,
        **g.dynamic.model_dump(),
        vc0=sc.current.V0, vc_amp=sc.current.amplitude, vc_omega=sc.current.omega,
    )
    values.update(_authority(sc, veh))
    if m is not None:
        values.update(method_gains(sc, m))
    if not veh.n_own:
        return params.pack(values, own)
    truth = plant.own_values(sc.vehicle)
    return np.concatenate([params.pack(values, own)] + [
        np.atleast_1d(np.asarray(truth[k], float)) for k, _ in veh.own_parameters])


def _authority(sc: Scenario, veh: Vehicle) -> dict[str, object]:
    """The torque bounds' parameters (model/controller.py ``torque_bounds``): the
    vehicle's authority where the scenario asks for it and the vehicle's depends on what
    the controller is given (``Vehicle.believed``); otherwise the printed constant,
    which is also the authority of a vehicle with none. The belief is the truth plant's
    own coefficients (ones where it has none: read only with the authority on)."""
    n = sum(k for _, k in actuators.AUTHORITY_PARAMETERS)
    on = sc.document.control.authority == "vehicle" and bool(veh.believed)
    belief = np.ones(n)
    if on:
        truth = plant.own_values(sc.vehicle)
        belief = np.concatenate([np.atleast_1d(np.asarray(truth[k], float))
                                 for k, _ in veh.believed])
    return {"authority": float(on), "authority_scale": sc.document.control.authority_scale,
            "belief": belief}


def method_gains(sc: Scenario, m: Method) -> dict[str, object]:
    """A method's own gains (``Method.gains``) by name: the scenario's section
    ``gains.<law>``, or the description's defaults where the scenario has none (a
    method given by description that the scenario was not built with,
    ``load_scenario(..., methods=...)``)."""
    sections = sc.gains.model_dump()
    if m.section in sections:
        return sections[m.section]
    return {g.name: g.default for g in m.gains}


def leader_parameters(sc: Scenario) -> np.ndarray:
    """The leader vector of model/leader.py ([ω, then offset, rate, cos, sin per axis])
    of the path the leader FLIES: its plan plus ``leader.deviation`` (equal to the plan
    by default).

    Which of the two each use of ``lp`` is. The truth, this flown path: the leader's
    motion, the message it transmits (``onboard.leader_message``), the positions the
    network ranges and hears from, the metrics' p0, s0, e_p (the logged outputs), the
    centralized link of Method 3 and the prescribed path's swarm (its b_i links are the
    leader itself). What a follower holds, ``plan_parameters``: the start-up estimates
    (model/startup.py), the onboard programs' ``lp`` (dead reckoning and extrapolation
    along the plan, model/recovery.py), the network's plan line (``network_of``), and
    the launch that places a generated formation at t = 0 (sim/scenario/rules.py).
    """
    return sc.leader.flown()


def plan_parameters(sc: Scenario) -> np.ndarray:
    """The leader vector of the leader's plan, the one the followers are given
    (``leader_parameters`` says where each is used)."""
    return sc.leader.vector()


def resolve_method(method: str | Method, field: str = "method") -> Method:
    """The method of that name (model/registry.py) or the description itself.

    Raises
    ------
    RunError
        Naming ``field``, the unknown method and the registered ones.
    """
    try:
        return registry.resolve_method(method, field)
    except KeyError as err:
        raise RunError(err.args[0]) from None


def check_threads(threads: object) -> int:
    """``threads`` as the run's thread count: an integer in 1..``limits.MAX_THREADS``.

    Raises
    ------
    RunError
        Naming ``threads``, the allowed range and what was given.
    """
    if (isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer))
            or not 1 <= threads <= limits.MAX_THREADS):
        raise RunError(f"threads: an integer in 1..{limits.MAX_THREADS}, got {threads!r:.40}")
    return int(threads)


def check_backend(backend: str) -> None:
    """Refuse a backend that is not one of ``BACKENDS``.

    Raises
    ------
    RunError
        Naming ``backend``, the unknown one and the allowed ones.
    """
    if backend not in BACKENDS:
        raise RunError(f"backend: unknown '{backend}', allowed: {', '.join(BACKENDS)}")


def _backend_for(m: Method, veh: Vehicle, backend: str, deployed: bool = False) -> str:
    """The backend that runs ``m`` on ``veh``; ``deployed``: the swarm as deployed,
    whose kernels are built from any vehicle's description (model/deployed_swarm.py)."""
    check_backend(backend)
    able_veh = BACKENDS if deployed else veh.backends
    for what, able in ((f"vehicle {veh.name}", able_veh), (f"method {m.name}", m.backends)):
        if backend not in able:
            # say so, and run it where both can run rather than refuse a default
            # command line
            both = [b for b in m.backends if b in able_veh]
            if not both:
                raise RunError(f"backend: no backend runs both {m.name} and {veh.name}")
            fallback = "casadi" if "casadi" in both else both[0]
            warnings.warn(f"{what} runs on the {fallback} backend (requested "
                          f"'{backend}')", stacklevel=3)
            return fallback
    return backend


def _deployed_backend(backend: str) -> str:
    """The engine of the deployed swarm (sim/loop/engines.py) for a requested backend: the
    NumPy peer implements only the prescribed path, so it runs on the interpreter."""
    if backend == "numpy":
        warnings.warn("the deployed swarm (section comms) runs on the c or casadi "
                      "backend; using casadi (requested 'numpy')", stacklevel=3)
        return "casadi"
    return backend


def _check_control_rate(sc: Scenario) -> None:
    """The control period must hold whole plant steps and log intervals (the scenario
    rules check it where there is a comms section; a centralized method runs deployed
    without one)."""
    T = 1.0 / sc.document.control.rate
    for what, span, step in (("time.dt", T, sc.dt), ("time.log_dt", sc.log_dt, T)):
        if not multiple(span, step):
            raise RunError(f"control.rate: its period {T:g} s and {what} must fit "
                           f"(whole steps per tick, whole ticks per log interval)")


def check_memory(sc: Scenario, state_rows: int = 0, max_memory: float | None = None,
                 dense: bool = True) -> None:
    """Refuse, before any allocation, a run estimated to need more memory than allowed
    (``max_memory`` GiB; default: what the machine has available), with a RunError.
    ``dense``: the backend holds the graphs as dense N × N matrices (the interpreters;
    the C kernel's graphs are sparse, O(N))."""
    steps, every = step_counts(sc.t_final, sc.dt, sc.log_dt)
    graphs = len(sc.schedule.topologies) if dense else 0
    need = limits.run_bytes(sc.n_followers, steps // every + 1, graphs,
                            state_rows > 0, state_rows)
    problem = limits.memory_problem(need, max_memory)
    if problem is not None:
        raise RunError(f"memory: {problem}")


def _path(sc: Scenario, m: Method, veh: Vehicle, backend: str, keep_state: bool,
          max_memory: float | None) -> tuple[bool, str]:
    """Whether ``m`` on ``veh`` runs as deployed (sim/loop/deployed.py) and on which backend;
    refuses, with a ``RunError``, what neither path runs."""
    # the swarm as deployed: any comms section, and a centralized method (Method 3)
    # whatever the vehicle (model/deployed_swarm.py steps any vehicle's description)
    deployed = sc.comms is not None or m.centralized
    backend = _backend_for(m, veh, backend, deployed)
    # dense N x N graphs only on the interpreters' prescribed path; the C kernel and the
    # deployed swarm (edge lists, sim/comms/network.py) hold them sparse
    check_memory(sc, swarm.nxf(m, veh) if keep_state else 0, max_memory,
                 dense=backend != "c" and not deployed)
    if deployed and m.reads_velocity and not m.centralized:
        raise RunError(f"method: {m.name} reads the measured velocities; the deployed swarm "
                       "(section comms) runs decentralized methods on their ESOs only")
    if sc.comms is not None and m.centralized:
        raise RunError(f"method: {m.name} hears the leader directly; the comms model "
                       "(section comms) applies to decentralized methods")
    return deployed, backend


def simulate(sc: Scenario, method: str | Method = "M1", backend: str = backends.DEFAULT,
             progress: bool = True, keep_state: bool = False,
             vehicle: str | Vehicle | None = None,
             max_memory: float | None = None, threads: int = 1) -> SimResult:
    """Run ``sc`` with ``method`` on ``backend``; deterministic for a given scenario.

    ``method`` is a registered name or a ``Method`` description of the caller's own.
    ``keep_state`` also logs the whole swarm state as ``X`` (T, N, rows of X): every
    filter and ESO state, for the verification's Lyapunov terms. ``vehicle``: a
    registered vehicle's name or a ``Vehicle`` description (default: the scenario's
    ``vehicle.model``). ``max_memory``: the GiB the run may take (default: what the
    machine has available); a run estimated to need more is refused (sim/limits.py).
    ``threads``: the threads the deployed swarm's generated kernel shares its followers
    among (``check_threads``; the same results whatever the count; the interpreter and
    the prescribed path's kernel, which picks its own, ignore it).
    """
    t_wall = time.perf_counter()
    threads = check_threads(threads)
    m = resolve_method(method)
    try:
        veh = registry.resolve_vehicle(vehicle or sc.vehicle.model)
    except KeyError as err:
        raise RunError(err.args[0]) from None
    deployed, backend = _path(sc, m, veh, backend, keep_state, max_memory)
    n = sc.n_followers
    prm, lp, plan = model_parameters(sc, veh, m), leader_parameters(sc), plan_parameters(sc)
    # the launch (model/startup.py): η̂(0) = 0, or the leader's plan and each fix
    init = startup.startup_function(n, m, veh, sc.document.startup.estimates)
    X = np.array(init(np.asarray(sc.initial, dtype=float).T, plan,
                      np.asarray(sc.offsets, dtype=float).T, prm[:params.SIZE]))
    rows = log_rows(m, veh, keep_state)
    meta = {"scenario": sc.name, "method": m.name, "backend": backend, "seed": sc.seed,
            "dt": sc.dt, "t_final": sc.t_final, "n_followers": n}
    if deployed:
        # imported here: the deployed swarm (scipy's k-d tree and graph routines, the
        # engines) would slow a prescribed run's start
        from auvswarm.sim.loop import deployed
        _check_control_rate(sc)
        prep = deployed.prepare(sc, m, veh, prm, lp, _deployed_backend(backend), plan,
                                threads)
        rec = Recorder(rows, deployed.EXTRA if sc.comms else (), prep.loop.instants)
        setup_s = time.perf_counter() - t_wall
        comms, div = deployed.run(prep, X, rec, progress)
        log = rec.log()
        log.update({k: v for k, v in comms.items() if k != "report"})
        meta.update(backend=prep.loop.eng.name, control_rate=sc.document.control.rate,
                    **({"graphs": ["comms"], "comms": comms["report"]} if comms
                       else {"graphs": ["centralized"]}))
    else:
        be = backends.make(backend, n, step_counts(sc.t_final, sc.dt, sc.log_dt)[1],
                           backends.Constants(lp, np.asarray(sc.offsets, dtype=float).T, prm,
                                              sc.schedule.topologies, veh), m)
        rec = Recorder(rows, instants=instants(sc.t_final, sc.dt, sc.log_dt))
        setup_s = time.perf_counter() - t_wall
        div = prescribed.run(sc, be, X, m, veh, rec, progress)
        log = rec.log()
        meta.update(backend=be.name, graphs=list(sc.schedule.names))
    wall = time.perf_counter() - t_wall
    return SimResult(log=log, meta=meta, wall_time_s=wall, divergence=div,
                     setup_time_s=setup_s, method=m, errors=metrics.tracking_errors(log))
