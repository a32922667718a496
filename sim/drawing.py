"""Drawing primitives shared by the figures (sim/plots.py), the animation (sim/animate.py)
and the campaign histograms (sim/sweep_report.py).

Figures are built on ``matplotlib.figure.Figure`` with an Agg canvas, never through
``pyplot``, so no global figure registry grows, nothing needs closing and no backend is
chosen for the whole process. Follower i has the same colour, ``follower_colors(n)[i - 1]``,
everywhere; the leader is black.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

if TYPE_CHECKING:
    from auvswarm.sim.scenario.schema import Limits

#: Axis label of every time axis.
TIME_LABEL = "Time (s)"
#: Line styles of the physical and designed bounds (Fig. 5).
LIMIT_STYLES = {"physical": dict(color="k", ls="--", lw=1.0),
                "designed": dict(color="0.55", ls="--", lw=1.0)}


def follower_colors(n: int) -> list[tuple[float, float, float, float]]:
    """Distinct RGBA colours for followers F1..Fn (black is kept for the leader).

    Parameters
    ----------
    n : int
        Number of followers.

    Returns
    -------
    list of tuple
        ``n`` RGBA colours: tab10 up to ten followers, else evenly spaced on turbo.
    """
    if n <= 10:
        return [colormaps["tab10"](i) for i in range(n)]
    return [colormaps["turbo"](x) for x in np.linspace(0.05, 0.95, n)]


def new_figure(width: float, height: float, layout: str | None = "constrained") -> Figure:
    """A figure of ``width`` x ``height`` inches on its own Agg canvas.

    Parameters
    ----------
    width, height : float
        Size in inches.
    layout : str or None
        Matplotlib layout engine (``"constrained"``, ``"tight"``, or None for none).

    Returns
    -------
    Figure
        Ready to draw on and save; it belongs to no pyplot registry.
    """
    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def legend_below(fig: Figure, handles: Sequence) -> None:
    """Legend under the axes: one row, or two when a row would not fit the width."""
    ncol = len(handles) if len(handles) <= 7 else math.ceil(len(handles) / 2)
    fig.legend(handles=handles, loc="outside lower center", ncol=ncol)


def follower_legend(fig: Figure, n: int, extra: Sequence = ()) -> None:
    """Legend naming F1..Fn by colour, after any ``extra`` handles."""
    handles = [Line2D([], [], color=c, label=f"F{i + 1}") for i, c in enumerate(follower_colors(n))]
    legend_below(fig, [*extra, *handles])


def plot_followers(ax: Axes, t: np.ndarray, Y: np.ndarray, lw: float = 1.0) -> None:
    """One line per follower (column of ``Y``, shape (T, N)) in the follower's colour."""
    for i, c in enumerate(follower_colors(Y.shape[1])):
        ax.plot(t, Y[:, i], color=c, lw=lw)


def zoom_inset(ax: Axes, t: np.ndarray, Y: np.ndarray, window: Sequence[float]) -> None:
    """Zoom-in inset of the followers' non-negative ``Y`` on the samples in ``window``.

    No inset is drawn when fewer than two samples fall in the window.
    """
    m = (t >= window[0]) & (t <= window[1])
    if m.sum() < 2:
        return
    ins = ax.inset_axes([0.45, 0.42, 0.52, 0.52])
    plot_followers(ins, t[m], Y[m], lw=0.8)
    ins.set_xlim(t[m][0], t[m][-1])
    ins.set_ylim(bottom=0.0)
    ins.tick_params(labelsize=7)


def outline_order(offsets: np.ndarray) -> np.ndarray:
    """Order of [leader, F1..FN] around the desired formation's outline.

    The points are sorted by angle about their centroid in the formation's principal
    plane, so that joining them draws the polygon rather than a zigzag.

    Parameters
    ----------
    offsets : ndarray, shape (N, 3)
        Desired offsets d_i of the followers from the leader.

    Returns
    -------
    ndarray of int, shape (N + 1,)
        Indices into [leader, F1..FN] (0 is the leader).
    """
    pts = np.vstack([np.zeros(3), np.asarray(offsets, dtype=float)])
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred)
    xy = centred @ vt[:2].T
    return np.argsort(np.arctan2(xy[:, 1], xy[:, 0]))


def draw_limits(ax: Axes, limits: Limits, key: str) -> None:
    """Dashed horizontal lines at +- the physical and designed bounds ``key`` of a
    scenario's ``limits``."""
    for kind, style in LIMIT_STYLES.items():
        for sign in (-1.0, 1.0):
            ax.axhline(sign * getattr(getattr(limits, kind), key), **style)


def limit_handles() -> list[Line2D]:
    """Legend entries for the lines of ``draw_limits``."""
    return [Line2D([], [], label=f"{kind} limit", **style) for kind, style in LIMIT_STYLES.items()]
