"""The distributed observer, Eqs. (11)-(12), against Theorem 1 on a fixed topology."""
import casadi as ca
import numpy as np

from auvswarm.model import observer
from auvswarm.sim.comms.topology import Topology

N = 4
TOPO = Topology.from_edges("path", N, leader=[1], edges=[[1, 2], [2, 3], [3, 4]])


def _swarm_observer(beta: float, eps: float) -> ca.Function:
    """η̂ rates of N followers: H dη̂ = g (the exact solve of model/swarm.py)."""
    Eta = ca.SX.sym("Eta", 6, N)
    P = ca.SX.sym("P", 3, N)
    p0 = ca.SX.sym("p0", 3)
    s0 = ca.SX.sym("s0", 3)
    A, b = TOPO.A, TOPO.b
    G = []
    for i in range(N):
        nbr_eta = sum(A[i, j] * Eta[:, j] for j in range(N))
        nbr_rel = sum(A[i, j] * (P[:, i] - P[:, j]) for j in range(N))
        mu = observer.mu(Eta[:, i], nbr_eta, nbr_rel, A[i].sum(), b[i], P[:, i] - p0, s0)
        G.append(observer.drive(mu, 100.0 * np.ones(6), beta, eps))
    rate = ca.mtimes(ca.horzcat(*G), ca.DM(np.linalg.inv(TOPO.H)))
    return ca.Function("obs", [Eta, P, p0, s0], [rate])


def _truth(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Followers and leader in slow, smooth relative motion (|M_η| < 0.05)."""
    p0 = np.array([0.5 * t, 10 + 0.01 * np.sin(t), 5.0])
    P = np.stack([p0 + [-2.0 * (i + 1) + 0.01 * np.cos(0.5 * t + i), 1.0 * i, 0.3 * i]
                  for i in range(N)], axis=1)
    s0 = np.array([0.02 * np.cos(t), 0.0, 0.5])
    return P, p0, s0


def _run(beta: float, eps: float, t_end: float = 2.0, dt: float = 1e-3) -> tuple:
    f = _swarm_observer(beta, eps)
    Eta = np.zeros((6, N))
    errs, ts = [], []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        P, p0, s0 = _truth(t)
        eta = np.vstack([P - p0[:, None], np.repeat(s0[:, None], N, axis=1)])
        errs.append(np.linalg.norm(Eta - eta, axis=0))
        ts.append(t)
        Eta = Eta + dt * np.array(f(Eta, P, p0, s0))  # explicit Euler, truth held per step
    return np.array(ts), np.array(errs)


def test_theorem1_exponential_convergence_when_beta_exceeds_gamma_M():
    t, e = _run(beta=0.1, eps=0.0)
    e0 = e[0].max()
    assert e0 > 5.0
    # Rate K_η = 100 through H⁻¹ on a path graph: well below 1 % of the start by 0.2 s
    assert e[np.searchsorted(t, 0.2)].max() < 1e-2 * e0
    # β > γ_M: sliding on μ = 0, error at the integrator's chatter level, not a lag
    assert e[t > 1.0].max() < 2e-3


def test_without_sign_term_error_is_a_lag_bounded_by_gamma_M_over_K():
    t, e = _run(beta=1e-9, eps=0.0)
    steady = e[t > 1.0].max()
    assert 1e-5 < steady < 0.05 * np.linalg.norm(np.linalg.inv(TOPO.H), 2)


def test_local_form_of_eq12_equals_the_exact_swarm_solve():
    """Eq. (12) as printed (neighbours' rates) is the fixed point of H dη̂ = g."""
    rng = np.random.default_rng(3)
    G = rng.normal(size=(6, N))
    rates = G @ np.linalg.inv(TOPO.H)
    A, b = TOPO.A, TOPO.b
    for i in range(N):
        nbr_rate = sum(A[i, j] * rates[:, j] for j in range(N))
        local = np.array(ca.evalf(observer.eta_hat_dot_local(
            ca.DM(G[:, i]), ca.DM(nbr_rate), A[i].sum(), b[i]))).ravel()
        assert np.allclose(local, rates[:, i], atol=1e-12)
