"""The frames of a run's animation (sim/output/animation.py writes them to a file).

Each frame shows the leader (black), the followers (their colours of sim/output/figures/drawing.py) with
a short trail, the desired formation p0 + d_i (hollow markers joined by a dashed
outline; d_i is inertial in Eq. (2), so no rotation), a dotted line from each follower
to its desired place, and the links of the topology active at that instant (edge lists,
sim/comms/edges.py): follower edges of A in grey, leader links (b_i = 1) in black. The title
gives t and the graph's name, so the switching can be seen.

The view is a cube centred on the leader, large enough for every follower and desired
place of the frame.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from auvswarm.sim.errors import AnimateError
from auvswarm.sim.output.figures.drawing import follower_colors, new_figure, outline_order
from auvswarm.sim.comms import edges

if TYPE_CHECKING:
    from matplotlib.text import Text
    from mpl_toolkits.mplot3d.art3d import Line3D

    from auvswarm.sim.scenario import Scenario

TRAIL_S = 10.0           # seconds of path drawn behind each vehicle


def _nan_segments(pairs: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """(M, 3) points of line segments separated by NaN rows, for one Line3D."""
    if not pairs:
        return np.full((1, 3), np.nan)
    gap = np.full(3, np.nan)
    return np.vstack([row for a, b in pairs for row in (a, b, gap)])


def _set(line: Line3D, pts: np.ndarray) -> None:
    """Set a Line3D to the points ``pts`` (M, 3)."""
    pts = np.asarray(pts, dtype=float)
    line.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])


def topology_at(log: dict[str, np.ndarray], scenario: Scenario, j: int,
                centralized: bool = False) -> tuple[edges.Edges, str]:
    """(links, name) of the links active at sample ``j``, as edge lists.

    Centralized methods: every leader link, no follower edge. Runs under a
    communication model: the links of the last message round at or before t. Otherwise
    the scenario's graph ``sigma[j]``.
    """
    n = log["p"].shape[1]
    if centralized:
        return edges.Edges(edges.NONE.src, edges.NONE.dst, np.arange(n)), "centralized (B = I)"
    if "comms_t" in log and len(log["comms_t"]):
        r = edges.last_round(log["comms_t"], log["t"][j])
        if r < 0:
            return edges.NONE, "comms: no message yet"
        return edges.of_round(log, r), "comms: links in range"
    g = scenario.schedule.topologies[int(log["sigma"][j])]
    return edges.of_topology(g), f"graph {g.name}"


@dataclass(frozen=True)
class _Artists:
    """The lines and title that each frame of the animation updates."""

    leader_pt: Line3D
    leader_trail: Line3D
    desired_outline: Line3D
    follower_links: Line3D
    leader_links: Line3D
    points: list[Line3D]
    trails: list[Line3D]
    targets: list[Line3D]
    gaps: list[Line3D]
    title: Text


def _new_axes() -> tuple[Figure, Axes]:
    """The animation's figure and its 3D axes, with room on the right for the legend."""
    fig = new_figure(8.0, 6.0, layout=None)
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.0, right=0.8, bottom=0.04, top=0.93)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=22, azim=-60)
    return fig, ax


def _add_artists(fig: Figure, ax: Axes, n: int) -> _Artists:
    """Empty lines for the leader, the ``n`` followers, their places and links; the legend."""
    des_outline, = ax.plot([], [], [], color="0.5", ls="--", lw=0.9, label="Desired formation")
    f_links, = ax.plot([], [], [], color="tab:gray", lw=1.6, alpha=0.8,
                       label="Follower link (A)")
    l_links, = ax.plot([], [], [], color="k", lw=1.6, ls=(0, (4, 2)),
                       label="Leader link (b)")
    leader_trail, = ax.plot([], [], [], color="k", lw=1.0, alpha=0.6)
    leader_pt, = ax.plot([], [], [], color="k", marker="o", ms=8, ls="", label="Leader")
    trails, points, targets, gaps = [], [], [], []
    for i, c in enumerate(follower_colors(n)):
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
    return _Artists(leader_pt, leader_trail, des_outline, f_links, l_links, points, trails,
                    targets, gaps, fig.suptitle(""))


@dataclass(frozen=True)
class _Scene:
    """What a frame needs besides its sample index: the run, the view and the artists."""

    log: dict[str, np.ndarray]
    scenario: Scenario
    centralized: bool
    title: str
    desired: np.ndarray        # (T, N, 3): p0 + d_i
    closed: np.ndarray         # outline order of [leader, F1..FN], first index repeated
    trail: int                 # samples of path drawn behind each vehicle
    radius: float              # largest |d_i|: the smallest half-width of the view
    ax: Axes
    art: _Artists

    def draw(self, j: int) -> None:
        """Set every artist and the view to sample ``j``."""
        t, p, p0, art = self.log["t"], self.log["p"], self.log["p0"], self.art
        n, c0, lo = p.shape[1], p0[j], max(0, j - self.trail)
        art.leader_pt.set_data_3d([c0[0]], [c0[1]], [c0[2]])
        _set(art.leader_trail, p0[lo:j + 1])
        for i in range(n):
            pi, di = p[j, i], self.desired[j, i]
            art.points[i].set_data_3d([pi[0]], [pi[1]], [pi[2]])
            art.targets[i].set_data_3d([di[0]], [di[1]], [di[2]])
            _set(art.trails[i], p[lo:j + 1, i])
            _set(art.gaps[i], np.vstack([pi, di]))
        _set(art.desired_outline, np.vstack([c0, self.desired[j]])[self.closed])
        links, name = topology_at(self.log, self.scenario, j, self.centralized)
        _set(art.follower_links, _nan_segments([(p[j, a], p[j, c]) for a, c in links.pairs()]))
        _set(art.leader_links, _nan_segments([(c0, p[j, i]) for i in links.leader]))
        # A cube about the leader holding every vehicle and desired place of the frame.
        spread = np.abs(np.vstack([p[j], self.desired[j]]) - c0)
        half = 1.15 * max(self.radius, float(np.nanmax(spread)) if spread.size else self.radius)
        self.ax.set_xlim(c0[0] - half, c0[0] + half)
        self.ax.set_ylim(c0[1] - half, c0[1] + half)
        # Eq. (35): z points down; deeper is lower on the plot.
        self.ax.set_zlim(c0[2] + half, c0[2] - half)
        art.title.set_text(f"{self.title}t = {t[j]:6.2f} s   {name}")


def _checked_offsets(log: dict[str, np.ndarray], scenario: Scenario) -> np.ndarray:
    """The scenario's offsets d_i, after checking the run matches its followers and graphs.

    Raises
    ------
    AnimateError
        If the follower counts differ or a logged graph index is not a scenario graph.
    """
    sigma, n = log["sigma"], log["p"].shape[1]
    offsets = np.asarray(scenario.offsets, dtype=float)
    if offsets.shape != (n, 3):
        raise AnimateError(f"scenario {scenario.name} has {offsets.shape[0]} followers, "
                           f"the run {n}")
    graphs = scenario.schedule.topologies
    if "comms_t" not in log and (sigma.min() < 0 or sigma.max() >= len(graphs)):
        raise AnimateError(f"run's graph index {int(sigma.max())} is not a graph of "
                           f"scenario {scenario.name} ({len(graphs)} graphs)")
    return offsets


def build_animation(log: dict[str, np.ndarray], scenario: Scenario, idx: np.ndarray,
                    title: str = "", centralized: bool = False
                    ) -> tuple[Figure, Callable[[int], None]]:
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

    Raises
    ------
    AnimateError
        If the scenario does not match the run (see ``_checked_offsets``).
    """
    offsets = _checked_offsets(log, scenario)
    t, n = log["t"], log["p"].shape[1]
    order = outline_order(offsets)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    fig, ax = _new_axes()
    scene = _Scene(log, scenario, centralized, title,
                   desired=log["p0"][:, None, :] + offsets[None],
                   closed=np.append(order, order[0]),
                   trail=max(1, int(round(TRAIL_S / dt))),
                   radius=float(np.max(np.linalg.norm(offsets, axis=1))) if n else 1.0,
                   ax=ax, art=_add_artists(fig, ax, n))
    return fig, lambda k: scene.draw(int(idx[k]))
