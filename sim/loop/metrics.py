"""Performance metrics of Eq. (34) and the content of ``summary.json``.

Eq. (34) defines, per follower i, the total formation tracking error
E_Pi = ||e_pi|| and the total estimation errors E_etai, E_Vi, E_Di. The summary
condenses them over the steady window (the 70-100 s insets of Figs. 4d-f) and adds
the constraint figures discussed around Fig. 5.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from auvswarm.sim.loop import faults
from auvswarm.sim.loop.saturation import saturation

if TYPE_CHECKING:
    from auvswarm.sim.loop.recorder import SimResult
    from auvswarm.sim.scenario import Scenario
    from auvswarm.sim.scenario.schema import Physical

# eta = [p_i - p0, chi0, upsilon0, U0]: chi0 and upsilon0 are angles.
_ETA_ANGLES = (3, 4)
# nu = [u, v, w, q, r]
_NU_INDEX = {"u": 0, "q": 3, "r": 4}
_TAU_AXES = ("u", "q", "r")


def wrap_angle(x: np.ndarray) -> np.ndarray:
    """Wrap angles to the interval (-pi, pi].

    Parameters
    ----------
    x : ndarray
        Angles in radians.

    Returns
    -------
    ndarray
        ``x`` shifted by multiples of 2 pi into (-pi, pi].
    """
    return np.pi - np.mod(np.pi - np.asarray(x, dtype=float), 2.0 * np.pi)


#: Longest last axis that ``row_norms`` sums itself: numpy's sum along an axis is pairwise
#: from 8 terms on, one term after the other below.
_SEQUENTIAL_TERMS = 8


def row_norms(x: np.ndarray) -> np.ndarray:
    """The Euclidean norms along the last axis of ``x``: the same floats as
    ``np.linalg.norm(x, axis=-1)``, its squares summed in the same order, one column at a
    time (numpy's sum along a last axis of 3 to 6 terms is strided, about 4 times
    slower, and each run's summary and figures take these norms of its whole log)."""
    x = np.asarray(x, dtype=float)
    if not 0 < x.shape[-1] < _SEQUENTIAL_TERMS:
        return np.linalg.norm(x, axis=-1)
    s = x[..., 0] * x[..., 0]
    for k in range(1, x.shape[-1]):
        s += x[..., k] * x[..., k]
    return np.sqrt(s, out=s)


def tracking_errors(log: dict[str, np.ndarray]) -> dict[str, np.ndarray | None]:
    """Total tracking and estimation errors of Eq. (34).

    Parameters
    ----------
    log : dict of ndarray
        A simulation log (see ``auvswarm.sim.loop.runner.SimResult``).

    Returns
    -------
    dict
        ``E_P``, ``E_eta``, ``E_V``, ``E_D``: arrays of shape (T, N). The estimation
        errors are None when the log has no estimates (methods without observers).
    """
    out: dict[str, np.ndarray | None] = {"E_P": row_norms(log["e_p"])}
    if "eta_hat" in log:
        err = np.asarray(log["eta_hat"], dtype=float) - log["eta"]
        # An estimate of chi0 near -pi is close to a true chi0 near +pi.
        err[..., _ETA_ANGLES] = wrap_angle(err[..., _ETA_ANGLES])
        out["E_eta"] = row_norms(err)
    else:
        out["E_eta"] = None
    for key, hat, true in (("E_V", "nu_hat", "nu"), ("E_D", "D_hat", "D")):
        out[key] = row_norms(log[hat] - log[true]) if hat in log else None
    return out


def errors_of(result: SimResult) -> dict[str, np.ndarray | None]:
    """``tracking_errors`` of a run's log: those the runner computed (``result.errors``),
    else computed now (a run read back from its directory)."""
    return tracking_errors(result.log) if result.errors is None else result.errors


def convergence_time(t: np.ndarray, E_P: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """First time after which each follower's E_P stays below a threshold.

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times.
    E_P : ndarray, shape (T, N)
        Tracking error per follower.
    threshold : float
        Bound that E_P must stay strictly below, in metres.

    Returns
    -------
    ndarray, shape (N,)
        Convergence time per follower; NaN if E_P is not below the threshold at the
        last sample. Non-finite samples count as above the threshold.
    """
    above = ~(np.asarray(E_P) < threshold)
    out = np.full(above.shape[1], np.nan)
    for i in range(above.shape[1]):
        idx = np.flatnonzero(above[:, i])
        if idx.size == 0:
            out[i] = t[0]
        elif idx[-1] < len(t) - 1:
            out[i] = t[idx[-1] + 1]
    return out


#: Above this many followers the pairwise distances come from a k-d tree per sample
#: (measured crossover near 150 followers).
_DENSE_MAX_FOLLOWERS = 160
#: Pair-samples per chunk of the dense path (about 1 MB: cache-sized).
_CHUNK_PAIR_SAMPLES = 1 << 17


def proximity(p: np.ndarray, safety_distance: float) -> tuple[np.ndarray, int]:
    """Minimum inter-follower distance and encounters below a safety distance.

    Parameters
    ----------
    p : ndarray, shape (T, N, 3)
        Follower positions per sample.
    safety_distance : float
        An encounter starts at a sample where a pair is closer than this and was not
        at the previous sample (a pair already closer at the first sample counts once).

    Returns
    -------
    min_distance : ndarray, shape (N,)
        Per follower, the smallest distance to any other follower over the samples
        (NaN with a single follower). Non-finite samples are ignored.
    encounters : int
        Number of (pair, onset) events.
    """
    p = np.asarray(p, dtype=float)
    n = p.shape[1]
    if n < 2 or p.shape[0] == 0:
        return np.full(n, np.nan), 0
    if n > _DENSE_MAX_FOLLOWERS:
        return _proximity_tree(p, safety_distance)
    i, j = np.triu_indices(n, k=1)
    # by vehicle, the samples contiguous: (n, T) a coordinate
    axes = [np.ascontiguousarray(p[..., k].T) for k in range(3)]
    pair_min = np.empty(i.size)
    limit = safety_distance**2
    encounters = 0
    # vehicle a's pairs (a, b > a), a block of triu_indices' order: their differences one
    # broadcast subtraction of whole rows, no gather; in chunks over time of a few vector
    # ops on (pairs, step) arrays that stay in cache, several times faster than one pass
    for a in range(n - 1):
        k, lo = n - a - 1, int(np.searchsorted(i, a))
        best = np.full(k, np.inf)            # squared distances until the end
        below_prev = np.zeros(k, dtype=bool)
        step = max(1, _CHUNK_PAIR_SAMPLES // k)
        for start in range(0, p.shape[0], step):
            d2 = np.zeros((k, min(step, p.shape[0] - start)))
            for x in axes:
                diff = x[a, start:start + step] - x[a + 1:, start:start + step]
                d2 += diff * diff
            best = np.fmin(best, np.fmin.reduce(d2, axis=1))
            below = d2 < limit
            onset = below.copy()
            onset[:, 1:] &= ~below[:, :-1]
            onset[:, 0] &= ~below_prev
            encounters += int(np.count_nonzero(onset))
            below_prev = below[:, -1]
        pair_min[lo:lo + k] = best
    full = np.full((n, n), np.inf)
    full[i, j] = full[j, i] = pair_min
    out = np.sqrt(full.min(axis=1))
    out[~np.isfinite(out)] = np.nan
    return out, encounters


def _proximity_tree(p: np.ndarray, safety_distance: float) -> tuple[np.ndarray, int]:
    """``proximity`` for large swarms: O(N log N) per sample instead of O(N^2)."""
    # Imported here: scipy.spatial would slow every command's start, and only
    # swarms above _DENSE_MAX_FOLLOWERS need it. It imports nothing of this package.
    from scipy.spatial import cKDTree

    n = p.shape[1]
    best = np.full(n, np.inf)
    prev = np.empty(0, dtype=np.int64)
    encounters = 0
    # query_pairs keeps pairs at distance <= r; the metric is strictly below.
    radius = np.nextafter(safety_distance, 0.0)
    for frame in p:
        ok = np.isfinite(frame).all(axis=1)
        index = np.flatnonzero(ok)
        if index.size < 2:
            prev = np.empty(0, dtype=np.int64)
            continue
        tree = cKDTree(frame[index])
        dist, _ = tree.query(frame[index], k=2)
        best[index] = np.minimum(best[index], dist[:, 1])
        pairs = index[tree.query_pairs(radius, output_type="ndarray")]
        codes = np.sort(pairs, axis=1) @ np.array([n, 1], dtype=np.int64) if pairs.size else prev[:0]
        encounters += int(np.setdiff1d(codes, prev, assume_unique=True).size)
        prev = codes
    best[~np.isfinite(best)] = np.nan
    return best, encounters


def floats(x: Any) -> Any:
    """Plain Python floats (lists for arrays) with NaN and Inf as None."""
    if x is None:
        return None
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else None
    return [floats(v) for v in arr]


def _reduce(E: np.ndarray | None, mask: np.ndarray, how: str) -> list | None:
    """Per-follower max or RMS of E over the samples selected by mask."""
    if E is None:
        return None
    sel = E[mask]
    if sel.shape[0] == 0:
        return [None] * E.shape[1]
    val = np.max(sel, axis=0) if how == "max" else np.sqrt(np.mean(sel**2, axis=0))
    return floats(val)


def _max_abs(x: np.ndarray) -> list:
    return floats(np.max(np.abs(x), axis=0))


def time_outside(t: np.ndarray, outside: np.ndarray) -> list:
    """Seconds per follower with the condition true, each sample held until the next."""
    hold = np.diff(t, append=t[-1])
    return floats(hold @ outside.astype(float))


def _steady(E: dict[str, np.ndarray | None], steady: np.ndarray) -> dict[str, list | None]:
    """Per-follower maxima and RMS of the Eq. (34) errors over the steady window."""
    return {
        "EP_steady_max": _reduce(E["E_P"], steady, "max"),
        "EP_steady_rms": _reduce(E["E_P"], steady, "rms"),
        "Eeta_steady_max": _reduce(E["E_eta"], steady, "max"),
        "EV_steady_max": _reduce(E["E_V"], steady, "max"),
        "EV_steady_rms": _reduce(E["E_V"], steady, "rms"),
        "ED_steady_max": _reduce(E["E_D"], steady, "max"),
        "ED_steady_rms": _reduce(E["E_D"], steady, "rms"),
    }


def _peaks(nu: np.ndarray, tau_cmd: np.ndarray, tau: np.ndarray) -> dict[str, list]:
    """Per-follower peak |value| of u, q, r and of the commanded and applied torques
    (each array's peaks in one pass over its samples, not one strided pass a column)."""
    nu_max, cmd_max, tau_max = (_max_abs(x) for x in (nu, tau_cmd, tau))
    peaks = {k: [row[j] for row in nu_max] for k, j in _NU_INDEX.items()}
    for j, axis in enumerate(_TAU_AXES):
        peaks[f"tau_{axis}_cmd"] = [row[j] for row in cmd_max]
    for j, axis in enumerate(_TAU_AXES):
        peaks[f"tau_{axis}"] = [row[j] for row in tau_max]
    return peaks


def _outside_bounds(t: np.ndarray, nu: np.ndarray, tau: np.ndarray,
                    physical: Physical) -> dict[str, list]:
    """Seconds per follower beyond the physical bounds of q, r, u and of tau (any axis)."""
    outside = {k: np.abs(nu[..., _NU_INDEX[k]]) > getattr(physical, k) for k in ("q", "r", "u")}
    outside["tau"] = np.any(np.abs(tau) > physical.tau, axis=-1)
    return {k: time_outside(t, v) for k, v in outside.items()}


def _vehicles(log: dict[str, np.ndarray], present: np.ndarray) -> np.ndarray:
    """(T, N + 1, 3): every vehicle in the water, the leader the last (a follower that
    joins late, ``present`` false, is out of every distance before it)."""
    p = np.where(present[..., None], log["p"], np.nan)
    return np.concatenate([p, np.asarray(log["p0"], dtype=float)[:, None, :]], axis=1)


def _health(scenario: Scenario, ep_max: list, conv: list, comms: dict | None,
            log: dict | None = None, E_P: np.ndarray | None = None) -> dict:
    """The healthy followers' (no fault names them: sim/loop/faults.py) worst steady
    E_P max and whether they all converge, and the faults (None without)."""
    good = [ep_max[i] for i in faults.healthy(scenario)]
    return {"healthy_EP_steady_max": floats(max((v for v in good if v is not None),
                                                default=None)),
            "healthy_converged": all(conv[i] is not None for i in faults.healthy(scenario)),
            "faults": faults.fault_summary(scenario, comms, conv, log, E_P)
            if scenario.document.faults else None}


def summarize(result: SimResult, scenario: Scenario) -> dict[str, Any]:
    """Content of ``summary.json`` for one run.

    Parameters
    ----------
    result : SimResult
        The simulation output (possibly truncated at a divergence).
    scenario : Scenario
        The scenario that was run, with any overrides applied.

    Returns
    -------
    dict
        JSON-serialisable summary: per-follower lists of steady-window maxima and
        RMS of E_P, E_eta, E_V, E_D (null when not estimated), convergence times,
        peak velocities and torques, E_P at the steady window's ends, time spent
        outside the physical bounds, the fraction of the steady window and of the run
        each actuator sits at its limit (sim/loop/saturation.py), the minimum distance
        of each follower to any other vehicle, the leader included, the leader's own,
        and the number of encounters of any pair closer than the safety distance
        (``proximity``), E_P and convergence of the healthy followers and the faults
        (sim/loop/faults.py), wall time and divergence.
    """
    log = result.log
    t = np.asarray(log["t"], dtype=float)
    E = errors_of(result)
    lo, hi = (float(w) for w in scenario.steady_window)
    safety = float(scenario.safety_distance)
    distance, encounters = proximity(_vehicles(log, faults.present(scenario, t)), safety)
    min_distance, conv = distance[:-1], floats(convergence_time(t, E["E_P"]))
    window = (t >= lo) & (t <= hi)
    steady = _steady(E, window)
    div = result.divergence
    return {
        "method": result.meta.get("method"),
        "scenario": scenario.name,
        "seed": int(scenario.seed),
        "dt": float(scenario.dt),
        "t_final": float(scenario.t_final),
        "n_followers": int(scenario.n_followers),
        "steady_window": [lo, hi],
        **steady,
        "convergence_time": conv,
        "max_abs": _peaks(log["nu"], log["tau_cmd"], log["tau"]),
        "EP_at": {str(w): floats(E["E_P"][np.argmin(np.abs(t - w))]) for w in (lo, hi)},
        "time_outside": _outside_bounds(t, log["nu"], log["tau"], scenario.limits.physical),
        "saturation": saturation(log, scenario, window),
        "min_distance": floats(min_distance),
        "leader_min_distance": floats(distance[-1]),
        "encounters": encounters,
        **_health(scenario, steady["EP_steady_max"], conv, result.meta.get("comms"), log,
                  E["E_P"]),
        "safety_distance": safety,
        # the communication model's report (Assumption 2 broken, longest interval, link
        # statistics; sim/comms/network.py); null under a prescribed topology
        "comms": result.meta.get("comms"),
        "wall_time_s": floats(result.wall_time_s),
        "diverged": None if div is None else {
            "t": floats(div.t), "follower": int(div.follower), "quantity": str(div.quantity)},
    }
