"""A campaign's results: the table (``runs.parquet``, ``runs.csv``), the distributions of
``summary.json``, the histograms ``hist-<metric>.png`` and, over two varied settings,
the heat-map of the success rate ``success-<x>-<y>.png``, all assembled from the row
files.
"""
from __future__ import annotations

import importlib
import io
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from auvswarm.sim.output.atomic import atomic_savefig, atomic_write_bytes
from auvswarm.sim.studies.sweep.campaign import Campaign, is_current, read_row

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

#: Metrics plotted as histograms (those present in the table) and listed first in the
#: summary; a column ending in ``assumption2_broken_s`` (comms scenarios) joins them.
KEY_METRICS = ("EP_steady_max.max", "convergence_time.max", "min_distance.min")
#: Columns of a row before the varied settings and the metrics.
HEAD = ("run", "status", "seed", "error")
#: What the table and the figures import, each where it is used (``import_writers``):
#: pandas and pyarrow for the table, matplotlib's Agg canvas for the figures.
WRITERS = ("pandas", "pyarrow.parquet", "auvswarm.sim.output.figures.drawing")


def import_writers() -> None:
    """Import ``WRITERS`` now: a campaign does so while its runs start, when it has
    nothing else to do, rather than after its last row."""
    for name in WRITERS:
        importlib.import_module(name)


def table_rows(campaign: Campaign, out: Path) -> list[dict]:
    """The table: one flat dict per run of this campaign that has a row (in run order)."""
    rows = []
    for r in range(campaign.runs):
        row = read_row(out, r)
        if not is_current(campaign, r, row):
            continue
        s = row["settings"]
        rows.append({"run": r, "status": row["status"], "seed": s["seed"], "error": row.get("error"),
                     **s["vary"], **row.get("metrics", {})})
    return rows


def table_frame(rows: list[dict]) -> pd.DataFrame:
    """The table as a DataFrame: one row per run, ``HEAD`` first, then the union of the
    columns in first-seen order; a missing or null cell is NA."""
    import pandas as pd

    columns: dict[str, None] = dict.fromkeys(HEAD)
    for row in rows:
        columns.update(dict.fromkeys(row))
    return pd.DataFrame(rows, columns=list(columns))


def write_table(rows: list[dict], out: Path) -> None:
    """``runs.parquet`` (typed, for pandas) and ``runs.csv`` (null as an empty cell) in
    ``out``, each atomically."""
    frame = table_frame(rows)
    parquet = io.BytesIO()
    frame.to_parquet(parquet, index=False)
    atomic_write_bytes(out / "runs.parquet", parquet.getvalue())
    atomic_write_bytes(out / "runs.csv", frame.to_csv(index=False, na_rep="",
                                                      lineterminator="\n").encode())


#: Long name and unit of a metric column by the summary key it comes from
#: (sim/loop/metrics.py ``summarize``), and of the aggregate over followers after its dot.
METRIC_LABELS = {"EP_steady_max": ("steady tracking error E_P, max", "m"),
                 "EP_steady_rms": ("steady tracking error E_P, RMS", "m"),
                 "convergence_time": ("convergence time", "s"),
                 "min_distance": ("closest approach of two vehicles", "m"),
                 "assumption2_broken_s": ("time Assumption 2 is broken", "s")}
AGGREGATES = {"max": "largest over the followers", "min": "smallest over the followers",
              "mean": "mean over the followers"}


def column_label(column: str) -> str:
    """The axis label of a table column: its long name, the aggregate over followers and
    its unit, e.g. ``"convergence time, largest over the followers (s)"``; a column of no
    known metric (a varied setting) as it is named."""
    parts = column.split(".")
    key = next((p for p in parts if p in METRIC_LABELS), None)
    if key is None:
        return column
    name, unit = METRIC_LABELS[key]
    agg = AGGREGATES.get(parts[-1]) if parts[-1] != key else None
    return f"{name}{', ' + agg if agg else ''} ({unit})"


def _is_key(column: str) -> bool:
    """Whether ``column`` is a key metric (histogram, ``key_metrics`` of the summary)."""
    return column in KEY_METRICS or column.endswith("assumption2_broken_s")


def distribution(values: Sequence[float], worst: str = "max") -> dict:
    """median, 95th percentile, worst (max, or min for ``worst="min"``), mean, n."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return {"n": 0, "median": None, "p95": None, "worst": None, "mean": None}
    # The 95th percentile "in the bad direction": the 5th for a metric where low is bad.
    p = 95 if worst == "max" else 5
    return {"n": int(x.size), "median": float(np.median(x)), "p95": float(np.percentile(x, p)),
            "worst": float(x.max() if worst == "max" else x.min()), "mean": float(x.mean()),
            "min": float(x.min()), "max": float(x.max())}


def summarize_campaign(campaign: Campaign, rows: list[dict]) -> dict:
    """summary.json of the campaign: counts and the distribution of every aggregate
    metric (per-follower columns ``.F<i>`` left out) over the successful runs."""
    ok = [row for row in rows if row["status"] == "ok"]
    vary_keys = {v.key for v in campaign.varies}
    columns: dict[str, None] = {}
    for row in ok:
        columns.update(dict.fromkeys(row))
    dist = {}
    for col in columns:
        if col in HEAD or col in vary_keys or re.search(r"\.F\d+$", col):
            continue
        vals = [row.get(col) for row in ok]
        if not all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in vals):
            continue
        worst = "min" if col.startswith("min_distance") else "max"
        dist[col] = {**distribution(vals, worst), "missing": sum(v is None for v in vals)}
    key = {col: dist[col] for col in dist if _is_key(col)}
    cells = {"cells": cell_table(campaign, rows)} if campaign.grid else {}
    return {
        "campaign": campaign.describe(),
        "runs": campaign.runs, "finished": len(rows), "ok": len(ok),
        "failed": [row["run"] for row in rows if row["status"] != "ok"],
        "diverged": [row["run"] for row in ok if row.get("diverged")],
        "key_metrics": key,
        "metrics": dist,
        **cells,
    }


def cell_table(campaign: Campaign, rows: list[dict]) -> list[dict]:
    """Per grid cell: its settings, runs finished, runs that succeeded (``succeeded``),
    and the distributions of the key metrics over its ok runs."""
    frame = table_frame(rows)
    win = succeeded(frame) if len(frame) else frame.get("run")
    out = []
    for c in range(campaign.runs // campaign.per_cell):
        cell = campaign.cell(c * campaign.per_cell)
        mine = [k for k, row in enumerate(rows) if row["run"] // campaign.per_cell == c]
        ok = [rows[k] for k in mine if rows[k]["status"] == "ok"]
        out.append({"settings": cell, "runs": len(mine),
                    "succeeded": int(sum(bool(win.iloc[k]) for k in mine)),
                    **{col: distribution([r.get(col) for r in ok], "min" if col.startswith(
                        "min_distance") else "max") for col in KEY_METRICS}})
    return out


#: A histogram's margins (inches): the counts' tick labels and "runs" on the left, the
#: title above, the x tick labels and the metric's long label below.
HIST_MARGINS = {"left": 0.65, "right": 0.15, "top": 0.3, "bottom": 0.55}


def histogram_figure(column: str, values: Sequence[float], stats: dict, title: str) -> Figure:
    """Histogram of one metric over the runs, with its median, p95 and worst marked.

    Parameters
    ----------
    column : str
        The metric's column, labelled on the x axis by ``column_label``.
    values : sequence of float
        Its values over the successful runs (at least one).
    stats : dict
        ``distribution`` of the values (``median``, ``p95``, ``worst``).
    title : str
        Axes title.

    Returns
    -------
    Figure
    """
    from auvswarm.sim.output.figures.drawing import new_figure

    fig = new_figure(5.0, 3.2, layout=None)
    ax = fig.add_subplot()
    nbins = min(30, max(5, len(values) // 3))
    lo, hi = min(values), max(values)
    if lo > 0 and hi > 100 * stats["median"]:
        # A few lost runs orders of magnitude off: log bins keep the bulk visible.
        ax.hist(values, bins=np.geomspace(lo, hi, nbins + 1), color="0.55", edgecolor="0.2")
        ax.set_xscale("log")
    else:
        ax.hist(values, bins=nbins, color="0.55", edgecolor="0.2")
    for name, style in (("median", "-"), ("p95", "--"), ("worst", ":")):
        ax.axvline(stats[name], color="C3", linestyle=style, label=f"{name} {stats[name]:.3g}")
    ax.set_xlabel(column_label(column))
    ax.set_ylabel("runs")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    # fixed margins, not tight_layout: that measures every text, and then makes savefig
    # lay the figure out again before it draws it
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=HIST_MARGINS["left"] / w, right=1 - HIST_MARGINS["right"] / w,
                        top=1 - HIST_MARGINS["top"] / h, bottom=HIST_MARGINS["bottom"] / h)
    return fig


def succeeded(frame: pd.DataFrame) -> pd.Series:
    """Per run: ok, not diverged, and every follower converged (``convergence_time.max``
    set)."""
    ok = frame["status"] == "ok"
    if "diverged" in frame:
        ok &= ~frame["diverged"].fillna(True).astype(bool)
    if "convergence_time.max" in frame:
        ok &= frame["convergence_time.max"].notna()
    return ok.fillna(False).astype(bool)


def _bins(values: pd.Series, bins: int) -> tuple[np.ndarray, list[str]]:
    """Each run's bin along one setting and the bins' labels: the values themselves for
    a choice (or few values), else ``bins`` equal-width intervals."""
    distinct = list(values.dropna().unique())
    numeric = all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                  for v in distinct)
    distinct.sort(key=float if numeric else str)
    if len(distinct) <= bins or not numeric:
        index = {v: k for k, v in enumerate(distinct)}
        return values.map(index).to_numpy(dtype=int), [f"{v:.3g}" if numeric else str(v)
                                                       for v in distinct]
    edges = np.histogram_bin_edges(values.to_numpy(dtype=float), bins=bins)
    k = np.clip(np.searchsorted(edges, values.to_numpy(dtype=float), side="right") - 1,
                0, bins - 1)
    return k, [f"{lo:.3g}-{hi:.3g}" for lo, hi in zip(edges[:-1], edges[1:])]


def success_heatmap(frame: pd.DataFrame, x: str, y: str, bins: int = 6,
                    title: str | None = None) -> Figure:
    """Success rate (``succeeded``) over two varied settings, each cell labelled with its
    rate, its number of runs and the median steady E_P max of its runs.

    Parameters
    ----------
    frame : pandas.DataFrame
        The campaign's table (``table_frame``).
    x, y : str
        Two of its columns: varied settings.
    bins : int
        Most cells along a numeric setting (a grid passes its number of values, so that
        each value is a cell).
    title : str, optional
        Axes title (default: what success means and the number of runs).

    Returns
    -------
    Figure
    """
    from auvswarm.sim.output.figures.drawing import new_figure

    kx, lx = _bins(frame[x], bins)
    ky, ly = _bins(frame[y], bins)
    ok = succeeded(frame).to_numpy()
    runs = np.zeros((len(ly), len(lx)))
    wins = np.zeros_like(runs)
    np.add.at(runs, (ky, kx), 1)
    np.add.at(wins, (ky, kx), ok)
    rate = np.divide(wins, runs, out=np.full_like(runs, np.nan), where=runs > 0)
    ep = frame.get("EP_steady_max.max")
    fig = new_figure(6.0, 4.5)
    ax = fig.add_subplot()
    image = ax.imshow(rate, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    for (i, j), n in np.ndenumerate(runs):
        if n:
            text = f"{rate[i, j]:.0%}\n({n:.0f})"
            if ep is not None:
                cell = ep[(ky == i) & (kx == j)].dropna()
                text += f"\n{cell.median():.2g} m" if len(cell) else ""
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(lx)), lx, rotation=30, fontsize=7)
    ax.set_yticks(range(len(ly)), ly, fontsize=7)
    ax.set_xlabel(column_label(x))
    ax.set_ylabel(column_label(y))
    ax.set_title(title or f"success rate: ok, converged, not diverged ({len(frame)} runs)",
                 fontsize=9)
    fig.colorbar(image, ax=ax, label="success rate (cell: rate, (runs), median E_P max)")
    return fig


def grid_heatmaps(frame: pd.DataFrame, vary: dict, per_cell: int, scenario: str) -> dict[str, Figure]:
    """A grid's heat-maps over its first two settings by file name: one, or one per
    combination of the other settings' values (``-<key>=<value>`` in the name).

    Parameters
    ----------
    frame : pandas.DataFrame
        The campaign's table.
    vary : dict
        ``summary["campaign"]["vary"]``: the settings in ``--vary`` order.
    per_cell : int
        Runs per cell, stated in the title.
    scenario : str
        The scenario's name, in the title.

    Returns
    -------
    dict of str to Figure
    """
    x, y, *rest = list(vary)
    axes = {k: len(vary[k]["values"]) if vary[k]["kind"] == "choice"
            else vary[k]["values"][1] - vary[k]["values"][0] + 1 for k in (x, y)}
    groups = frame.groupby(rest, sort=True, dropna=False) if rest else [((), frame)]
    figures = {}
    for key, part in groups:
        key = key if isinstance(key, tuple) else (key,)
        fixed = "".join(f"-{_file_name(k)}={_file_name(str(v))}" for k, v in zip(rest, key))
        shown = ", ".join(f"{k} = {v}" for k, v in zip(rest, key))
        runs = f"{per_cell} run{'s' * (per_cell != 1)}"
        title = (f"{scenario}: success (converged, not diverged), {runs} per cell, "
                 f"{len(part)} in all" + (f"\n{shown}" if shown else ""))
        figures[f"success-{_file_name(x)}-{_file_name(y)}{fixed}.png"] = success_heatmap(
            part, x, y, bins=max(axes.values()), title=title)
    return figures


def _file_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def campaign_figures(rows: list[dict], summary: dict) -> dict[str, Figure]:
    """The campaign's figures by file name: a histogram per key metric present, and the
    success heat-map over the first two varied settings (``summary["campaign"]["vary"]``;
    for a grid, one per combination of the others' values, ``grid_heatmaps``)."""
    figures = {}
    ok = [row for row in rows if row["status"] == "ok"]
    for col, stats in summary["key_metrics"].items():
        vals = [row[col] for row in ok if row.get(col) is not None]
        if vals:
            figures[f"hist-{_file_name(col)}.png"] = histogram_figure(
                col, vals, stats, f"{summary['campaign']['scenario']}: {len(vals)} runs")
    asked = summary["campaign"]
    varied = list(asked.get("vary", {}))
    if asked.get("grid") and len(varied) >= 2 and rows:
        figures.update(grid_heatmaps(table_frame(rows), asked["vary"], asked["per_cell"],
                                     asked["scenario"]))
    elif len(varied) >= 2 and rows:
        x, y = varied[:2]
        figures[f"success-{_file_name(x)}-{_file_name(y)}.png"] = success_heatmap(
            table_frame(rows), x, y)
    return figures


def write_figures(rows: list[dict], summary: dict, out: Path) -> list[Path]:
    """Write ``campaign_figures`` into ``out``; returns their paths."""
    paths = []
    for name, fig in campaign_figures(rows, summary).items():
        atomic_savefig(fig, out / name)
        paths.append(out / name)
    return paths
