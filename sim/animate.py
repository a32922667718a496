"""A run as an animation: the formation in 3D, following the leader, with the live topology.

Each frame shows the leader (black), the followers (their colours of sim/plots.py) with
a short trail, the desired formation p0 + d_i (hollow markers joined by a dashed
outline; d_i is inertial in Eq. (2), so no rotation), a dotted line from each follower
to its desired place, and the links of the topology active at that instant: follower
edges of A in grey, leader links (b_i = 1) in black. The title gives t and the graph's
name, so the switching can be seen.

The view is a cube centred on the leader, large enough for every follower and desired
place of the frame. GIF through Pillow; MP4 through ffmpeg when it is on the PATH.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvswarm.sim.plots import _outline_order, follower_colors
from auvswarm.sim.results import atomic_write_bytes

if TYPE_CHECKING:
    from auvswarm.sim.scenario import Scenario

DEFAULT_FRAMES = 100
DEFAULT_FPS = 10
TRAIL_S = 10.0           # seconds of path drawn behind each vehicle
_KEYS = ("t", "sigma", "p", "p0")
#: Logged by runs under a communication model (sim/networked.py): the graph of each
#: message round, at its time.
_COMMS_KEYS = ("comms_t", "comms_A", "comms_b")
#: Methods without a communication graph: every follower hears the leader (setup.md,
#: Method 3), so the animation draws all leader links and no follower edges.
CENTRALIZED = ("M3",)


class AnimateError(ValueError):
    """A run directory that cannot be animated, or a bad output name."""


def load_run(run_dir: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays of ``timeseries.npz`` needed for the animation, and ``summary.json``.

    Raises
    ------
    AnimateError
        If the directory, either file or a needed array is missing or unreadable, or
        the arrays' shapes do not agree.
    """
    d = Path(run_dir)
    if not d.is_dir():
        raise AnimateError(f"{d}: no such run directory")
    npz, js = d / "timeseries.npz", d / "summary.json"
    if not npz.is_file() and (d / "comparison.json").is_file():
        methods = sorted(x.name for x in d.iterdir() if (x / "timeseries.npz").is_file())
        raise AnimateError(f"{d} is a comparison directory: animate one of its runs "
                           f"({', '.join(str(d / m) for m in methods) or 'none found'})")
    for f in (npz, js):
        if not f.is_file():
            raise AnimateError(f"{f}: missing (not a run directory written by auvswarm run)")
    if not zipfile.is_zipfile(npz):
        raise AnimateError(f"{npz}: unreadable (not an .npz archive)")
    try:
        with np.load(npz, allow_pickle=False) as data:
            missing = [k for k in _KEYS if k not in data.files]
            if missing:
                raise AnimateError(f"{npz}: no array {', '.join(missing)}")
            log = {k: np.asarray(data[k]) for k in _KEYS}
            if all(k in data.files for k in _COMMS_KEYS):
                log |= {k: np.asarray(data[k]) for k in _COMMS_KEYS}
    except AnimateError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise AnimateError(f"{npz}: unreadable ({exc})") from None
    try:
        summary = json.loads(js.read_text(encoding="utf-8"))
        if not isinstance(summary, dict) or not isinstance(summary.get("scenario"), str):
            raise ValueError("no scenario name")
    except (OSError, ValueError) as exc:
        raise AnimateError(f"{js}: unreadable ({exc})") from None
    t, p, p0, sigma = log["t"], log["p"], log["p0"], log["sigma"]
    T = t.shape[0] if t.ndim == 1 else -1
    if (T < 1 or p.ndim != 3 or p.shape[0] != T or p.shape[2] != 3 or p0.shape != (T, 3)
            or sigma.shape != (T,)):
        raise AnimateError(f"{npz}: inconsistent shapes t {t.shape}, p {p.shape}, "
                           f"p0 {p0.shape}, sigma {sigma.shape}")
    return log, summary


def frame_indices(n_samples: int, every: int | None = None,
                  frames: int = DEFAULT_FRAMES) -> np.ndarray:
    """Samples shown: every ``every``-th, or about ``frames`` evenly spaced; the last included."""
    if every is None:
        every = max(1, math.ceil((n_samples - 1) / max(frames - 1, 1)))
    idx = np.arange(0, n_samples, every)
    if idx[-1] != n_samples - 1:
        idx = np.append(idx, n_samples - 1)
    return idx


def _nan_segments(pairs: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """(M, 3) points of line segments separated by NaN rows, for one Line3D."""
    if not pairs:
        return np.full((1, 3), np.nan)
    gap = np.full(3, np.nan)
    return np.vstack([row for a, b in pairs for row in (a, b, gap)])


def _set(line, pts: np.ndarray) -> None:
    """Set a Line3D to the points ``pts`` (M, 3)."""
    pts = np.asarray(pts, dtype=float)
    line.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])


def topology_at(log: dict[str, np.ndarray], scenario: Scenario, j: int,
                centralized: bool = False) -> tuple[np.ndarray, np.ndarray, str]:
    """(A, b, name) of the links active at sample ``j``.

    Centralized methods: every leader link, no follower edge. Runs under a
    communication model: the graph of the last message round at or before t. Otherwise
    the scenario's graph ``sigma[j]``.
    """
    n = log["p"].shape[1]
    if centralized:
        return np.zeros((n, n)), np.ones(n), "centralized (B = I)"
    if "comms_t" in log and len(log["comms_t"]):
        r = int(np.searchsorted(log["comms_t"], log["t"][j], side="right")) - 1
        if r < 0:
            return np.zeros((n, n)), np.zeros(n), "comms: no message yet"
        return log["comms_A"][r], log["comms_b"][r], "comms: links in range"
    g = scenario.schedule.topologies[int(log["sigma"][j])]
    return g.A, g.b, f"graph {g.name}"


def build_animation(log: dict[str, np.ndarray], scenario: Scenario, idx: np.ndarray,
                    title: str = "", centralized: bool = False) -> tuple[Figure, callable]:
    """The figure and its ``update(k)`` drawing sample ``idx[k]``.

    Parameters
    ----------
    log : dict of ndarray
        ``t``, ``sigma``, ``p`` (T, N, 3), ``p0`` (T, 3).
    scenario : Scenario
        For the offsets d_i and the graphs of ``sigma``.
    idx : ndarray of int
        Samples to show, one per frame.
    title : str
        Prefix of the title, e.g. the scenario and method.
    centralized : bool
        Draw every leader link and no follower edge, whatever ``sigma`` says.
    """
    t, sigma, p, p0 = log["t"], log["sigma"], log["p"], log["p0"]
    n = p.shape[1]
    offsets = np.asarray(scenario.offsets, dtype=float)
    if offsets.shape != (n, 3):
        raise AnimateError(f"scenario {scenario.name} has {offsets.shape[0]} followers, "
                           f"the run {n}")
    graphs = scenario.schedule.topologies
    if "comms_t" not in log and (sigma.min() < 0 or sigma.max() >= len(graphs)):
        raise AnimateError(f"run's graph index {int(sigma.max())} is not a graph of "
                           f"scenario {scenario.name} ({len(graphs)} graphs)")
    colors = follower_colors(n)
    desired = p0[:, None, :] + offsets[None]           # (T, N, 3)
    order = _outline_order(offsets)
    closed = np.append(order, order[0])
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    trail = max(1, int(round(TRAIL_S / dt)))
    radius = float(np.max(np.linalg.norm(offsets, axis=1))) if n else 1.0

    fig = Figure(figsize=(8.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.0, right=0.8, bottom=0.04, top=0.93)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=22, azim=-60)

    des_outline, = ax.plot([], [], [], color="0.5", ls="--", lw=0.9, label="Desired formation")
    f_links, = ax.plot([], [], [], color="tab:gray", lw=1.6, alpha=0.8,
                       label="Follower link (A)")
    l_links, = ax.plot([], [], [], color="k", lw=1.6, ls=(0, (4, 2)),
                       label="Leader link (b)")
    leader_trail, = ax.plot([], [], [], color="k", lw=1.0, alpha=0.6)
    leader_pt, = ax.plot([], [], [], color="k", marker="o", ms=8, ls="", label="Leader")
    trails, points, targets, gaps = [], [], [], []
    for i, c in enumerate(colors):
        trails.append(ax.plot([], [], [], color=c, lw=0.9, alpha=0.6)[0])
        points.append(ax.plot([], [], [], color=c, marker="o", ms=7, ls="",
                              label=f"F{i + 1}")[0])
        targets.append(ax.plot([], [], [], color=c, marker="o", ms=9, ls="", mfc="none",
                               mew=1.4)[0])
        gaps.append(ax.plot([], [], [], color=c, lw=0.8, ls=":")[0])
    desired_pt = ax.plot([], [], [], color="0.3", marker="o", ms=8, ls="", mfc="none",
                         label="Desired place")[0]
    handles = [leader_pt, *points, desired_pt, des_outline, f_links, l_links]
    fig.legend(handles=handles, loc="center right", fontsize=8, frameon=False)
    text = fig.suptitle("")

    def update(k: int) -> None:
        j = int(idx[k])
        c0 = p0[j]
        lo = max(0, j - trail)
        leader_pt.set_data_3d([c0[0]], [c0[1]], [c0[2]])
        _set(leader_trail, p0[lo:j + 1])
        for i in range(n):
            pi, di = p[j, i], desired[j, i]
            points[i].set_data_3d([pi[0]], [pi[1]], [pi[2]])
            targets[i].set_data_3d([di[0]], [di[1]], [di[2]])
            _set(trails[i], p[lo:j + 1, i])
            _set(gaps[i], np.vstack([pi, di]))
        _set(des_outline, np.vstack([c0, desired[j]])[closed])
        A, b, name = topology_at(log, scenario, j, centralized)
        edges = [(p[j, a], p[j, c]) for a in range(n) for c in range(a + 1, n) if A[a, c]]
        heard = [i for i in range(n) if b[i]]
        _set(f_links, _nan_segments(edges))
        _set(l_links, _nan_segments([(c0, p[j, i]) for i in heard]))
        # A cube about the leader holding every vehicle and desired place of the frame.
        spread = np.abs(np.vstack([p[j], desired[j]]) - c0)
        half = 1.15 * max(radius, float(np.nanmax(spread)) if spread.size else radius)
        ax.set_xlim(c0[0] - half, c0[0] + half)
        ax.set_ylim(c0[1] - half, c0[1] + half)
        # Eq. (35): z points down; deeper is lower on the plot.
        ax.set_zlim(c0[2] + half, c0[2] - half)
        text.set_text(f"{title}t = {t[j]:6.2f} s   {name}")

    return fig, update


def output_path(run_dir: str | os.PathLike, out: str | os.PathLike | None) -> Path:
    """The file to write: ``out``, or ``RUN_DIR/animation.gif``; .gif, or .mp4 with ffmpeg."""
    path = Path(run_dir) / "animation.gif" if out is None else Path(out)
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise AnimateError(f"{path}: MP4 needs ffmpeg, which is not on the PATH; "
                               "write a .gif instead")
    elif suffix != ".gif":
        raise AnimateError(f"{path}: the output must end in .gif (or .mp4 with ffmpeg)")
    if not path.parent.is_dir():
        raise AnimateError(f"{path.parent}: no such directory")
    return path


def animate(run_dir: str | os.PathLike, out: str | os.PathLike | None = None,
            fps: float = DEFAULT_FPS, every: int | None = None,
            scenario: Scenario | None = None, frames: int = DEFAULT_FRAMES) -> Path:
    """Write the animation of a run directory; return its path.

    Parameters
    ----------
    run_dir : str or path
        Directory with ``timeseries.npz`` and ``summary.json`` (``auvswarm run``, or a
        method's folder of ``auvswarm compare``).
    out : str or path, optional
        ``.gif`` (default ``RUN_DIR/animation.gif``) or ``.mp4`` (needs ffmpeg).
    fps : float
        Frames per second.
    every : int, optional
        Show every ``every``-th logged sample; default: about ``frames`` frames.
    scenario : Scenario, optional
        The scenario run; default: the built-in or file named in ``summary.json``.

    Raises
    ------
    AnimateError
        Missing or corrupt run, bad output name, scenario not matching the run.
    ScenarioError
        If the scenario named by the run cannot be loaded.
    """
    from auvswarm.sim.scenario import load_scenario

    log, summary = load_run(run_dir)
    path = output_path(run_dir, out)
    if scenario is None:
        scenario = load_scenario(summary["scenario"])
    idx = frame_indices(log["t"].shape[0], every, frames)
    method = summary.get("method")
    title = f"{summary['scenario']} {method or ''}:  "
    fig, update = build_animation(log, scenario, idx, title,
                                  centralized=method in CENTRALIZED)
    if path.suffix.lower() == ".mp4":
        writer = animation.FFMpegWriter(fps=fps)
    else:
        writer = animation.PillowWriter(fps=fps)
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=f".{path.name}.") as tmp:
        tmp_file = Path(tmp) / f"frames{path.suffix}"
        with writer.saving(fig, str(tmp_file), dpi=90):
            for k in range(len(idx)):
                update(k)
                writer.grab_frame()
        atomic_write_bytes(path, tmp_file.read_bytes())
    return path


# --- Command line: ``auvswarm animate``. ---

def _cmd_animate(args) -> int:
    from auvswarm.sim.cliargs import UsageError
    from auvswarm.sim.scenario import load_scenario

    try:
        scenario = None if args.scenario is None else load_scenario(args.scenario)
        path = animate(args.run_dir, args.out, fps=args.fps, every=args.every,
                       scenario=scenario)
    except AnimateError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {path}")
    return 0


def add_animate(sub) -> None:
    """The ``animate`` subcommand (sim/cli.py lists it in ``COMMANDS``)."""
    from auvswarm.sim.cliargs import positive_float, positive_int

    p = sub.add_parser("animate", help="animated GIF (or MP4) of a run directory")
    p.add_argument("run_dir", metavar="RUN_DIR", help="directory written by auvswarm run")
    p.add_argument("--out", metavar="FILE",
                   help="output .gif, or .mp4 with ffmpeg (default: RUN_DIR/animation.gif)")
    p.add_argument("--fps", type=positive_float, default=DEFAULT_FPS,
                   help=f"frames per second (default: {DEFAULT_FPS})")
    p.add_argument("--every", type=positive_int, metavar="K",
                   help=f"every K-th logged sample (default: about {DEFAULT_FRAMES} frames)")
    p.add_argument("--scenario", help="scenario of the run, if not the one named in "
                   "summary.json (e.g. a YAML file run from another directory)")
    p.set_defaults(func=_cmd_animate)
