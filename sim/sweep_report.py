"""A campaign's results: the table ``runs.csv``, the distributions of ``summary.json`` and
the histograms ``hist-<metric>.png``, all assembled from the row files.
"""
from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from auvswarm.sim.drawing import new_figure
from auvswarm.sim.atomic import atomic_savefig, atomic_write_bytes
from auvswarm.sim.sweep_campaign import Campaign, is_current, read_row

#: Metrics plotted as histograms (those present in the table) and listed first in the
#: summary; a column ending in ``assumption2_broken_s`` (comms scenarios) joins them.
KEY_METRICS = ("EP_steady_max.max", "convergence_time.max", "min_distance.min")
#: Columns of a row before the varied settings and the metrics.
HEAD = ("run", "status", "seed", "error")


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


def write_table(rows: list[dict], path: Path) -> None:
    """CSV with the union of the columns, first-seen order; null as an empty cell."""
    columns: dict[str, None] = dict.fromkeys(HEAD)
    for row in rows:
        columns.update(dict.fromkeys(row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), restval="", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    atomic_write_bytes(path, buf.getvalue().encode())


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
    return {
        "campaign": campaign.describe(),
        "runs": campaign.runs, "finished": len(rows), "ok": len(ok),
        "failed": [row["run"] for row in rows if row["status"] != "ok"],
        "diverged": [row["run"] for row in ok if row.get("diverged")],
        "key_metrics": key,
        "metrics": dist,
    }


def histogram_figure(column: str, values: Sequence[float], stats: dict, title: str) -> Figure:
    """Histogram of one metric over the runs, with its median, p95 and worst marked.

    Parameters
    ----------
    column : str
        The metric's column, the x label.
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
    ax.set_xlabel(column)
    ax.set_ylabel("runs")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_histograms(rows: list[dict], summary: dict, out: Path) -> list[Path]:
    """One histogram PNG per key metric present; returns their paths."""
    paths = []
    ok = [row for row in rows if row["status"] == "ok"]
    for col, stats in summary["key_metrics"].items():
        vals = [row[col] for row in ok if row.get(col) is not None]
        if not vals:
            continue
        fig = histogram_figure(col, vals, stats, f"{summary['campaign']['scenario']}: {len(vals)} runs")
        path = out / f"hist-{re.sub(r'[^A-Za-z0-9_.-]+', '_', col)}.png"
        atomic_savefig(fig, path)
        paths.append(path)
    return paths
