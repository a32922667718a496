"""The interactive viewer: a run as one self-contained HTML page (plotly, inline).

A 3D scene with the leader's path, the vehicles, the desired formation around the
leader (p0 + d_i) and the active links (follower-follower and leader-follower) at each
of up to ``MAX_FRAMES`` instants, with a time slider and a play button. Everything the
page needs (plotly.js included) is in the file: it opens offline, from a file://
address, and reads only the run's ``timeseries.nc`` (sim/output/dataset.py).

``auvswarm view RUN_DIR [--out FILE]`` (sim/cli/view.py) writes ``RUN_DIR/viewer.html``
(``view_run``).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from auvswarm.sim.errors import RunError
from auvswarm.sim.output.atomic import atomic_write_bytes
from auvswarm.sim.output.dataset import FOLLOWER_ENTRIES, run_file, scenario_raw
from auvswarm.sim.comms.edges import (COMMS_KEYS, GRAPH_KEYS, NONE, Edges, last_round, of_graph,
    of_round)

if TYPE_CHECKING:
    import plotly.graph_objects as go
    import xarray as xr

#: Most instants on the slider.
MAX_FRAMES = 100
#: Most link segments drawn per instant, summed over the frames: the page stays a few MB.
MAX_SEGMENTS = 200_000
#: Shortest axis of the scene as a fraction of the longest.
MIN_ASPECT = 0.25
#: Trace order of the scene (the test reads the vehicles' trace by this index).
TRACES = ("leader path", "links", "desired formation", "leader", "followers")


def frame_indices(n_samples: int, n_links: int) -> np.ndarray:
    """Samples on the slider: evenly spaced, the last included, at most ``MAX_FRAMES``
    and fewer when the links would exceed ``MAX_SEGMENTS`` in all."""
    frames = max(2, min(MAX_FRAMES, MAX_SEGMENTS // max(n_links, 1), n_samples))
    return np.unique(np.linspace(0, n_samples - 1, frames).round().astype(int))


def _graph_at(ds: xr.Dataset, k: int) -> Edges:
    """The links active at sample k (0-based followers): the prescribed graph of sigma,
    or the last message round's under the comms model, from the dataset's edge lists
    (sim/output/dataset.py: followers numbered 1..N there)."""
    if "comms_round" in ds:
        r = last_round(ds["round"].values, float(ds["time"].values[k]))
        return of_round(_zero_based(ds, COMMS_KEYS), r) if r >= 0 else NONE
    if "graph_link_graph" not in ds:    # a centralized method: no follower graph
        return NONE
    return of_graph(_zero_based(ds, GRAPH_KEYS), int(ds["sigma"].values[k]))


def _zero_based(ds: xr.Dataset, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The edge-list variables ``keys`` with 0-based followers."""
    return {k: ds[k].values - (k in FOLLOWER_ENTRIES) for k in keys}


def _segments(p: np.ndarray, p0: np.ndarray, e: Edges) -> np.ndarray:
    """Link segments as one polyline with NaN breaks: i-j for each linked pair (i < j),
    then leader-i for each follower hearing the leader; (3 * links, 3)."""
    pairs = e.pairs()
    starts = np.vstack([p[pairs[:, 0]], np.repeat(p0[None], e.leader.size, axis=0)])
    ends = np.vstack([p[pairs[:, 1]], p[e.leader]])
    gaps = np.full_like(starts, np.nan)
    return np.stack([starts, ends, gaps], axis=1).reshape(-1, 3)


def _scatter(name: str, xyz: np.ndarray, **style) -> go.Scatter3d:
    import plotly.graph_objects as go

    xyz = np.asarray(xyz, dtype=np.float32)
    return go.Scatter3d(x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], name=name, **style)


def _frame_traces(ds: xr.Dataset, k: int, offsets: np.ndarray | None) -> list:
    """The moving traces (links, desired formation, leader, followers) at sample k."""
    p = ds["p"].values[k]
    p0 = ds["p0"].values[k]
    links = _graph_at(ds, k)
    small = p.shape[0] <= 60
    desired = p0 + offsets if offsets is not None else np.empty((0, 3))
    return [
        _scatter("links", _segments(p, p0, links), mode="lines",
                 line=dict(color="rgba(90,90,90,0.5)", width=2 if small else 1)),
        _scatter("desired formation", desired, mode="markers",
                 marker=dict(symbol="circle-open", size=5 if small else 2, color="#1f77b4")),
        _scatter("leader", p0[None], mode="markers", marker=dict(size=7, color="black")),
        _scatter("followers", p, mode="markers",
                 marker=dict(size=5 if small else 2, color=np.arange(p.shape[0]),
                             colorscale="Turbo")),
    ]


def _slider(times: np.ndarray) -> dict:
    steps = [dict(method="animate", label=f"{t:.6g}",
                  args=[[str(n)], dict(mode="immediate", frame=dict(duration=0, redraw=True),
                                       transition=dict(duration=0))])
             for n, t in enumerate(times)]
    return dict(active=0, steps=steps, currentvalue=dict(prefix="t = ", suffix=" s"),
                pad=dict(t=30))


def _scene(ds: xr.Dataset, offsets: np.ndarray | None) -> dict:
    """Axes fixed over the whole run (an animation does not rescale them), each at least
    ``MIN_ASPECT`` of the longest so that a long, flat swarm stays visible; z down."""
    p0 = ds["p0"].values
    points = [ds["p"].values.reshape(-1, 3), p0]
    if offsets is not None:
        points.append((p0[:, None, :] + offsets[None]).reshape(-1, 3))
    xyz = np.concatenate(points)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    lo, hi = xyz.min(axis=0) - 1.0, xyz.max(axis=0) + 1.0
    ratio = np.maximum((hi - lo) / (hi - lo).max(), MIN_ASPECT)
    axes = {f"{c}axis": dict(title=f"{c} (m)", range=[float(a), float(b)])
            for c, a, b in zip("xyz", lo, hi)}
    axes["zaxis"].update(title="z (m, down)", range=[float(hi[2]), float(lo[2])])
    return dict(**axes, aspectmode="manual",
                aspectratio=dict(zip("xyz", (float(r) for r in ratio))))


def viewer_figure(ds: xr.Dataset, offsets: np.ndarray | None = None) -> go.Figure:
    """The viewer's plotly figure of a run's dataset.

    Parameters
    ----------
    ds : xarray.Dataset
        A run's labelled log (``Run.data``, or ``xarray.open_dataset`` of a run's
        ``timeseries.nc``).
    offsets : ndarray, shape (N, 3), optional
        The desired offsets d_i (inertial frame): the formation drawn around the leader.

    Returns
    -------
    plotly.graph_objects.Figure
        Traces in ``TRACES`` order, one frame per slider step.
    """
    import plotly.graph_objects as go

    first = _graph_at(ds, 0)
    idx = frame_indices(ds.sizes["time"], len(first.pairs()) + first.leader.size)
    times = ds["time"].values[idx]
    frames = [go.Frame(name=str(n), data=_frame_traces(ds, k, offsets), traces=[1, 2, 3, 4])
              for n, k in enumerate(idx)]
    path = _scatter("leader path", ds["p0"].values, mode="lines",
                    line=dict(color="black", width=2))
    fig = go.Figure(data=[path, *frames[0].data], frames=frames)
    fig.update_layout(
        title=f"{ds.attrs.get('scenario', 'run')}, {ds.attrs.get('method', '')}: "
              f"{ds.sizes['follower']} followers",
        scene=_scene(ds, offsets),
        sliders=[_slider(times)],
        updatemenus=[dict(type="buttons", showactive=False, x=0.0, y=0.0, buttons=[
            dict(label="play", method="animate",
                 args=[None, dict(frame=dict(duration=100, redraw=True), fromcurrent=True)])])],
        margin=dict(l=0, r=0, t=40, b=0))
    return fig


def write_viewer(ds: xr.Dataset, path: str | os.PathLike,
                 offsets: np.ndarray | None = None) -> Path:
    """Write ``viewer_figure`` as a self-contained HTML file (plotly.js inline), atomically;
    returns the path."""
    html = viewer_figure(ds, offsets).to_html(include_plotlyjs=True, full_html=True,
                                              auto_play=False, div_id="viewer")
    atomic_write_bytes(path, html.encode())
    return Path(path)


def view_run(run_dir: str | os.PathLike, out: str | os.PathLike | None = None) -> Path:
    """Write the viewer of a run directory from its ``timeseries.nc`` alone (the formation
    drawn from the scenario it records, if any); returns the page's path.

    Parameters
    ----------
    run_dir : str or path
        A directory written by ``auvswarm run`` (or one method's of ``compare``).
    out : str or path, optional
        The HTML file; default ``RUN_DIR/viewer.html``.

    Raises
    ------
    RunError
        A run directory that cannot be read: no ``timeseries.nc``, or one that is not
        netCDF.
    ScenarioError
        A recorded scenario that no longer validates.
    """
    import xarray as xr

    from auvswarm.sim.scenario import build_scenario

    path = run_file(run_dir)
    page = Path(out) if out else Path(run_dir) / "viewer.html"
    try:
        ds = xr.open_dataset(path, engine="netcdf4")
    except (OSError, ValueError) as exc:
        raise RunError(f"{path}: unreadable ({exc})") from None
    with ds:
        raw = scenario_raw(ds)
        return write_viewer(ds, page, None if raw is None else build_scenario(raw).offsets)
