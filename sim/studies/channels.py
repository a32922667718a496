"""Why a swarm on a channel falls short: ``auvswarm report channels``.

This runs one seed of a scenario (with dotted settings, as ``sweep --vary`` names them)
and splits the steady formation error into what the followers' estimates of the leader
contribute and what their tracking does, the way docs/channels.md ("Why the 100-vehicle
channels needed two changes") reads it:

* the closest pair of vehicles, and when (at t = 0: the launch put them there);
* the steady E_η (the error of η̂'s position rows, Eq. (11)) of the followers that hear
  the leader in most rounds and of the others, beside their steady E_P;
* E_η's median over the followers at a few instants in the last message round (a
  dead-reckoning drift between leader messages shows as a sawtooth of the round).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import yaml

from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.loop.metrics import summarize
from auvswarm.sim.scenario import files


def closest_pair(p: np.ndarray, t: np.ndarray) -> dict:
    """The pair of followers closest over the log ``p`` (T, N, 3), 1-based, and when."""
    best = (np.inf, 0, 0, 0)
    for k in range(p.shape[0]):
        d = np.linalg.norm(p[k, :, None] - p[k, None], axis=2)
        np.fill_diagonal(d, np.inf)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        if d[i, j] < best[0]:
            best = (float(d[i, j]), int(min(i, j)) + 1, int(max(i, j)) + 1, float(t[k]))
    return dict(zip(("distance", "i", "j", "t"), best))


def diagnose(log: dict, summary: dict, period: float) -> dict:
    """The diagnosis of one run from its log and ``metrics.summarize`` summary.

    Parameters
    ----------
    log : dict
        The run's log (``p``, ``t``, ``eta``, ``eta_hat``, ``b_link``, ``deg``).
    summary : dict
        Its summary (``EP_steady_max``, ``steady_window``, ``comms``).
    period : float
        The message period (s): the last round is sampled at tenths of it.

    Returns
    -------
    dict
        ``closest`` (``closest_pair``), ``hearing``/``others`` (followers, median steady
        E_η and E_P max), ``round`` ([(t, median E_η)]), ``degree``, ``leader_links``.
    """
    t = np.asarray(log["t"])
    w = (t >= summary["steady_window"][0]) & (t <= summary["steady_window"][1])
    e_eta = np.linalg.norm(log["eta_hat"][..., :3] - log["eta"][..., :3], axis=2)
    ep = np.asarray(summary["EP_steady_max"], dtype=float)
    hear = np.asarray(log["b_link"])[w].mean(axis=0) > 0.5

    def group(mask: np.ndarray) -> dict:
        if not mask.any():
            return {"followers": 0, "E_eta": None, "E_P": None}
        return {"followers": int(mask.sum()), "E_eta": float(np.median(e_eta[w][:, mask].max(axis=0))),
                "E_P": float(np.median(ep[mask]))}

    ticks = [min(np.searchsorted(t, t[-1] - period + f * period), len(t) - 1)
             for f in np.linspace(0.0, 1.0, 11)]
    comms = summary.get("comms") or {}
    return {"closest": closest_pair(np.asarray(log["p"]), t), "hearing": group(hear),
            "others": group(~hear), "round": [(float(t[k]), float(np.median(e_eta[k]))) for k in ticks],
            "degree": comms.get("mean_degree"), "leader_links": comms.get("mean_leader_links")}


def parse_settings(settings: Sequence[str]) -> dict:
    """``KEY=VALUE`` texts as {dotted setting: value}, each value read as YAML (checked
    against the scenario by ``Scenario.with_settings``).

    Raises
    ------
    ScenarioError
        Naming the setting whose value is not YAML.
    """
    over = {}
    for text in settings:
        key, _, value = text.partition("=")
        try:
            over[key.strip()] = files.parse(value)
        except yaml.YAMLError as err:
            # a YAML error spans several lines: its problem alone says what is wrong
            problem = getattr(err, "problem", None) or " ".join(str(err).split())
            raise ScenarioError(key.strip(), f"cannot read the value {value!r} as YAML: "
                                f"{problem}") from None
    return over


def report(scenario: str, seed: int = 1, settings: Sequence[str] = ()) -> None:
    """Run ``scenario`` (a name or a YAML path) with seed ``seed`` and the dotted
    ``settings`` (``KEY=VALUE``, a YAML value each, as ``sweep --vary`` names them), and
    print its diagnosis.

    Raises
    ------
    ScenarioError
        On a bad scenario or setting, before anything runs.
    """
    from auvswarm.sim.loop.runner import simulate
    from auvswarm.sim.scenario import load_scenario

    over = parse_settings(settings)
    sc = load_scenario(scenario).with_settings(over).with_overrides(seed=seed)
    res = simulate(sc, progress=False)
    summary = summarize(res, sc)
    summary["comms"] = res.meta.get("comms")
    d = diagnose(res.log, summary, sc.settings().get("comms.period") or 1.0)
    ep = np.asarray(summary["EP_steady_max"], dtype=float)
    print(f"{sc.name} seed {seed}: steady E_P max median {np.median(ep):.3f} m, worst {ep.max():.3f} m; "
          f"{sum(c is None for c in summary['convergence_time'])} followers not converged")
    c = d["closest"]
    print(f"closest pair F{c['i']}-F{c['j']}: {c['distance']:.3f} m at t = {c['t']:.2f} s")
    for name in ("hearing", "others"):
        g = d[name]
        e_eta, e_p = (f"{x:.3f}" if x is not None else "-" for x in (g["E_eta"], g["E_P"]))
        print(f"{name:8} the leader: {g['followers']} followers, median steady E_eta {e_eta} m, "
              f"E_P max {e_p} m")
    print(f"mean degree {d['degree'] or float('nan'):.1f}, leader links a round {d['leader_links'] or float('nan'):.1f}")
    print("last round, median E_eta: " + ", ".join(f"{tk:.2f} s {e:.3f}" for tk, e in d["round"]))
