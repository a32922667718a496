"""Monte Carlo campaigns: ``auvswarm sweep``.

A campaign runs R seeded variations of one scenario. Run r uses the disturbance seed
``base + r`` (the scenario's seed plus the run index) and draws each ``--vary`` setting
from its own generator seeded by (campaign seed, r, the key), so a run's settings do not
depend on R, on the order of the ``--vary`` options or on which worker runs it.

Layout of the campaign directory::

    campaign.json       what was asked (scenario, runs, varied keys, ...)
    rows/run-00042.json one per finished run: settings, status, flattened metrics
    runs.csv            the table (one row per run), assembled from rows/
    summary.json        distribution of every aggregate metric over the successful runs
    hist-<metric>.png   histograms of the key metrics

Every file is written atomically (sim/results.py). Rows are written by the client as
results arrive, so a killed worker loses only the run it held; a rerun skips every run
whose row exists with the same settings and status ``ok`` (failed runs are retried).
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import hashlib
import json
import multiprocessing as mp
import re
import sys
import time
import traceback
import zlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auvswarm.sim.results import atomic_savefig, atomic_write_bytes, atomic_write_json
from auvswarm.sim.scenario import Scenario, ScenarioError, build_scenario, check_setting_path, load_scenario

PROG = "auvswarm sweep"
#: Metrics plotted as histograms (those present in the table) and listed first in the
#: summary; a column ending in ``assumption2_broken_s`` (comms scenarios) joins them.
KEY_METRICS = ("EP_steady_max.max", "convergence_time.max", "min_distance.min")
#: Columns of a row before the varied settings and the metrics.
HEAD = ("run", "status", "seed", "error")
#: Summary keys that describe the run rather than measure it (already in the head).
_NOT_METRICS = ("seed", "scenario", "method")


class SweepError(ValueError):
    """A bad sweep argument (exit status 2)."""


# --- Varied settings. ---

@dataclass(frozen=True)
class Vary:
    """One ``--vary KEY=RANGE``: a uniform range ``lo:hi`` (integers when both ends are
    integers and the setting is one) or a choice list ``a,b,c`` (YAML scalars)."""

    key: str
    kind: str                 # "uniform", "integers" or "choice"
    values: tuple

    def sample(self, campaign_seed: int, run: int) -> Any:
        """The value for run ``run``; a function of (campaign seed, run, key) only."""
        # crc32, not hash(): str hashes are salted per process.
        rng = np.random.default_rng([campaign_seed, run, zlib.crc32(self.key.encode())])
        if self.kind == "uniform":
            return float(rng.uniform(*self.values))
        if self.kind == "integers":
            return int(rng.integers(self.values[0], self.values[1] + 1))
        return self.values[int(rng.integers(len(self.values)))]

    def candidates(self) -> tuple:
        """Values that bound what ``sample`` can return (for validation)."""
        return self.values


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*:\s*({_NUMBER})\s*$")


def parse_vary(text: str) -> Vary:
    """Parse ``KEY=lo:hi`` or ``KEY=a,b,c`` (syntax only; see ``check_varies``).

    Raises
    ------
    SweepError
        On a missing ``=``, an empty key or value, or a range with lo > hi.
    """
    key, sep, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not sep or not key or not spec:
        raise SweepError(f"--vary {text!r}: expected KEY=RANGE, e.g. gains.kinematic.b_x=0.1:0.3 "
                         "(uniform) or positioning=global,relative (choice)")
    match = _RANGE.match(spec)
    if match:
        lo_text, hi_text = match.groups()
        lo, hi = float(lo_text), float(hi_text)
        if not lo <= hi:
            raise SweepError(f"--vary {key}: range {spec!r} has low > high")
        ints = all(re.fullmatch(r"[-+]?\d+", s) for s in (lo_text, hi_text))
        return Vary(key, "integers" if ints else "uniform", (int(lo) if ints else lo, int(hi) if ints else hi))
    if ":" in spec and "," not in spec:
        raise SweepError(f"--vary {key}: {spec!r} is not a range lo:hi of two numbers")
    items = [s.strip() for s in spec.split(",")]
    if any(not s for s in items):
        raise SweepError(f"--vary {key}: empty item in the choice list {spec!r}")
    try:
        values = tuple(yaml.safe_load(s) for s in items)
    except yaml.YAMLError:
        raise SweepError(f"--vary {key}: cannot read the choice list {spec!r}") from None
    return Vary(key, "choice", values)


def check_varies(scenario: Scenario, varies: Sequence[Vary]) -> None:
    """Check each key names a setting of ``scenario`` and its values give valid scenarios.

    Raises
    ------
    SweepError
        Naming the key and, for an unknown key, the nearest valid ones.
    """
    known = scenario.settings()
    seen = set()
    for vary in varies:
        if vary.key in seen:
            raise SweepError(f"--vary {vary.key}: given twice")
        seen.add(vary.key)
        if vary.key == "seed":
            raise SweepError("--vary seed: run r already uses the scenario's seed + r")
        try:
            check_setting_path(vary.key, known)
        except ScenarioError as err:
            raise SweepError(f"--vary {err}") from None
        current = known[vary.key]
        if isinstance(current, list) and vary.kind != "choice":
            raise SweepError(f"--vary {vary.key}: the setting is a list; vary one item, "
                             f"e.g. {vary.key}[0]")
        for value in vary.candidates():
            try:
                scenario.with_settings({vary.key: value})
            except ScenarioError as err:
                raise SweepError(f"--vary {vary.key}: value {value!r} gives an invalid scenario: {err}") from None


def _typed(scenario: Scenario, varies: Sequence[Vary]) -> tuple[Vary, ...]:
    """Integer ranges stay integer only for integer settings (``b_x=1:2`` is a float)."""
    known = scenario.settings()
    out = []
    for v in varies:
        current = known.get(v.key)
        if v.kind == "integers" and (not isinstance(current, int) or isinstance(current, bool)):
            v = Vary(v.key, "uniform", tuple(float(x) for x in v.values))
        out.append(v)
    return tuple(out)


# --- One run (executed on a worker). ---

def run_one(task: dict) -> dict:
    """Run one campaign task and return its row; never raises on a failed run.

    Parameters
    ----------
    task : dict
        ``raw``, ``source`` (the scenario), ``run``, ``settings`` (see ``Campaign.task``).

    Returns
    -------
    dict
        ``{"run", "status": "ok" | "failed", "settings", "metrics", "error"}``.
    """
    from auvswarm.sim.metrics import summarize
    from auvswarm.sim.runner import simulate

    s = task["settings"]
    try:
        sc = build_scenario(task["raw"], task["source"]).with_settings(s["vary"])
        sc = sc.with_overrides(t_final=s["t_final"], seed=s["seed"])
        result = simulate(sc, method=s["method"], backend=s["backend"], progress=False)
        summary = summarize(result, sc)
        for key, value in (result.meta.get("comms") or {}).items():
            # Link statistics of the comms model (Assumption 2 broken, ...) live in meta.
            summary.setdefault(f"comms.{key}", value)
        metrics = flatten(summary)
    except Exception as exc:  # one bad run must not end the campaign
        return {"run": task["run"], "status": "failed", "settings": s, "metrics": {},
                "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
    return {"run": task["run"], "status": "ok", "settings": s, "metrics": metrics, "error": None}


def flatten(summary: dict) -> dict[str, Any]:
    """A summary.json as flat columns.

    Per-follower lists become ``key.F1`` ... ``key.FN`` plus ``key.max``, ``key.min``
    and ``key.mean`` (null if any follower's value is null, e.g. a follower that never
    converged); other lists become ``key[0]`` ...; mappings nest with dots;
    ``diverged`` is a flag with ``diverged.t`` etc. when set.
    """
    n = summary.get("n_followers")
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, list):
            if len(value) == n and prefix != "steady_window":
                for i, v in enumerate(value):
                    out[f"{prefix}.F{i + 1}"] = v
                nums = [v for v in value if v is not None]
                full = len(nums) == len(value) and all(isinstance(v, (int, float)) for v in nums)
                out[f"{prefix}.max"] = max(nums) if full and nums else None
                out[f"{prefix}.min"] = min(nums) if full and nums else None
                out[f"{prefix}.mean"] = float(np.mean(nums)) if full and nums else None
            else:
                for i, v in enumerate(value):
                    walk(f"{prefix}[{i}]", v)
        else:
            out[prefix] = value

    for key, value in summary.items():
        if key == "diverged":
            out["diverged"] = value is not None
            if value is not None:
                walk("diverged", value)
        elif key not in _NOT_METRICS:
            walk(key, value)
    return out


# --- The campaign. ---

def _digest(raw: dict) -> str:
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Campaign:
    """What a campaign runs; ``task(r)`` is the self-contained work of run r."""

    scenario: Scenario
    runs: int
    varies: tuple[Vary, ...] = ()
    method: str = "M1"
    backend: str = "c"
    t_final: float | None = None
    campaign_seed: int | None = None

    @property
    def seed(self) -> int:
        """The seed of the varied settings (default: the scenario's seed)."""
        return self.scenario.seed if self.campaign_seed is None else self.campaign_seed

    def settings(self, run: int) -> dict:
        """Everything that determines run ``run``'s result (compared on resume)."""
        return {
            "scenario": self.scenario.name, "scenario_digest": _digest(self.scenario.raw),
            "method": self.method, "backend": self.backend, "t_final": self.t_final,
            "seed": self.scenario.seed + run,
            "vary": {v.key: v.sample(self.seed, run) for v in self.varies},
        }

    def task(self, run: int) -> dict:
        # raw, not a path: a worker on another machine need not see the scenario file.
        return {"run": run, "raw": self.scenario.raw, "source": self.scenario.source,
                "settings": self.settings(run)}

    def describe(self) -> dict:
        return {"scenario": self.scenario.name, "source": self.scenario.source,
                "scenario_digest": _digest(self.scenario.raw), "runs": self.runs,
                "method": self.method, "backend": self.backend, "t_final": self.t_final,
                "base_seed": self.scenario.seed, "campaign_seed": self.seed,
                "vary": {v.key: {"kind": v.kind, "values": list(v.values)} for v in self.varies}}


def _row_path(out: Path, run: int) -> Path:
    return out / "rows" / f"run-{run:05d}.json"


def _read_row(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None   # absent, or not a row: the run is redone


def _write_row(out: Path, row: dict) -> None:
    # allow_nan=False: a NaN in a row is a bug in flatten, not a value to keep.
    atomic_write_bytes(_row_path(out, row["run"]),
                       (json.dumps(row, allow_nan=False, sort_keys=False) + "\n").encode())


def pending_runs(campaign: Campaign, out: Path) -> list[int]:
    """Runs without an ``ok`` row of the same settings in ``out/rows``."""
    todo = []
    for r in range(campaign.runs):
        row = _read_row(_row_path(out, r))
        if not (row and row.get("status") == "ok" and row.get("settings") == _jsonable(campaign.settings(r))):
            todo.append(r)
    return todo


def _jsonable(x: Any) -> Any:
    """As the value reads back from a row file (tuples as lists)."""
    return json.loads(json.dumps(x))


# --- Executors: each yields rows as the runs finish. ---

def _local(tasks: list[dict], workers: int, fn: Callable[[dict], dict] = run_one) -> Iterator[dict]:
    """A process pool. When a worker dies the pool breaks and every run in flight is
    lost: those runs are redone one at a time in fresh pools, so only the run that
    kills its worker is recorded as failed."""
    queue, suspects = list(tasks), []
    while queue or suspects:
        isolated = bool(suspects)
        batch = [suspects.pop(0)] if isolated else queue
        if not isolated:
            queue = []
        # forkserver: a fork of the (threaded) parent could inherit a held lock.
        pool = cf.ProcessPoolExecutor(max_workers=1 if isolated else workers,
                                      mp_context=mp.get_context("forkserver"))
        try:
            futures = {pool.submit(fn, t): t for t in batch}
            for fut in cf.as_completed(futures):
                task = futures[fut]
                try:
                    row = fut.result()
                except cf.process.BrokenProcessPool:
                    if not isolated:
                        suspects.append(task)
                        continue
                    row = {"run": task["run"], "status": "failed", "settings": task["settings"],
                           "metrics": {}, "error": "worker process died during the run"}
                yield row
        finally:
            # Also on Ctrl-C or an abandoned iteration: drop the runs not yet started.
            pool.shutdown(wait=True, cancel_futures=True)


def _dask(tasks: list[dict], address: str) -> Iterator[dict]:
    """A Dask distributed cluster; Dask itself reschedules the runs of a lost worker."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise SweepError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as err:
        raise SweepError(f"--scheduler {address}: cannot connect: {err}") from None
    try:
        # pure=False: two runs with equal tasks are still two runs.
        futures = {client.submit(run_one, t, pure=False): t for t in tasks}
        for fut in as_completed(list(futures)):
            task = futures[fut]
            try:
                yield fut.result()
            except Exception as exc:   # e.g. KilledWorker after Dask's own retries
                yield {"run": task["run"], "status": "failed", "settings": task["settings"],
                       "metrics": {}, "error": f"{type(exc).__name__}: {exc}"}
    finally:
        client.close()


# --- Table and summary. ---

@dataclass
class CampaignResult:
    """What ``run_campaign`` did: runs computed now, skipped, failed; the table rows."""

    out: Path
    computed: list[int]
    skipped: list[int]
    failed: list[int]
    rows: list[dict]
    summary: dict
    wall_time_s: float


def table_rows(campaign: Campaign, out: Path) -> list[dict]:
    """The table: one flat dict per run of this campaign that has a row (in run order)."""
    rows = []
    for r in range(campaign.runs):
        row = _read_row(_row_path(out, r))
        if not row or row.get("settings") != _jsonable(campaign.settings(r)):
            continue
        s = row["settings"]
        rows.append({"run": r, "status": row["status"], "seed": s["seed"], "error": row.get("error"),
                     **s["vary"], **row.get("metrics", {})})
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    """CSV with the union of the columns, first-seen order; null as an empty cell."""
    import csv
    import io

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


def plot_histograms(rows: list[dict], summary: dict, out: Path) -> list[Path]:
    """One histogram PNG per key metric present."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    ok = [row for row in rows if row["status"] == "ok"]
    for col, stats in summary["key_metrics"].items():
        vals = [row[col] for row in ok if row.get(col) is not None]
        if not vals:
            continue
        fig, ax = plt.subplots(figsize=(5.0, 3.2))
        nbins = min(30, max(5, len(vals) // 3))
        lo, hi = min(vals), max(vals)
        if lo > 0 and hi > 100 * stats["median"]:
            # A few lost runs orders of magnitude off: log bins keep the bulk visible.
            ax.hist(vals, bins=np.geomspace(lo, hi, nbins + 1), color="0.55", edgecolor="0.2")
            ax.set_xscale("log")
        else:
            ax.hist(vals, bins=nbins, color="0.55", edgecolor="0.2")
        for name, style in (("median", "-"), ("p95", "--"), ("worst", ":")):
            ax.axvline(stats[name], color="C3", linestyle=style, label=f"{name} {stats[name]:.3g}")
        ax.set_xlabel(col)
        ax.set_ylabel("runs")
        ax.set_title(f"{summary['campaign']['scenario']}: {len(vals)} runs", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / f"hist-{re.sub(r'[^A-Za-z0-9_.-]+', '_', col)}.png"
        atomic_savefig(fig, path)
        plt.close(fig)
        paths.append(path)
    return paths


def run_campaign(campaign: Campaign, out: str | Path, workers: int = 2, scheduler: str | None = None,
                 progress: bool = True) -> CampaignResult:
    """Run the pending runs of ``campaign`` into ``out`` and assemble its table and summary.

    Parameters
    ----------
    campaign : Campaign
        What to run.
    out : str or path
        Campaign directory; rows already there with the same settings are kept.
    workers : int
        Local process pool size (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.5:8786``.
    progress : bool
        Show a progress bar over finished runs.

    Returns
    -------
    CampaignResult
    """
    from tqdm import tqdm

    t0 = time.perf_counter()
    out = Path(out)
    (out / "rows").mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "campaign.json", campaign.describe())
    todo = pending_runs(campaign, out)
    skipped = sorted(set(range(campaign.runs)) - set(todo))
    tasks = [campaign.task(r) for r in todo]
    computed, failed = [], []
    if tasks:
        rows = _dask(tasks, scheduler) if scheduler else _local(tasks, workers)
        with tqdm(total=campaign.runs, initial=len(skipped), disable=not progress, unit="run",
                  desc=f"sweep {campaign.scenario.name}") as bar:
            for row in rows:
                _write_row(out, row)
                (computed if row["status"] == "ok" else failed).append(row["run"])
                bar.update(1)
    table = table_rows(campaign, out)
    write_table(table, out / "runs.csv")
    summary = summarize_campaign(campaign, table)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["computed_now"] = len(computed) + len(failed)
    atomic_write_json(out / "summary.json", summary)
    plot_histograms(table, summary, out)
    return CampaignResult(out, sorted(computed), skipped, sorted(failed), table, summary,
                          summary["wall_time_s"])


# --- Command line. ---

def make_campaign(scenario: str, runs: int, vary: Iterable[str] = (), method: str = "M1",
                  backend: str = "c", t_final: float | None = None,
                  seed: int | None = None) -> Campaign:
    """A validated campaign from command-line values.

    Raises
    ------
    SweepError, ScenarioError
        On a bad ``--vary``, an unknown method or backend, or a bad scenario.
    """
    from auvswarm.sim.runner import BACKENDS, METHODS

    if method not in METHODS:
        raise SweepError(f"--method: unknown {method!r}, allowed: {', '.join(METHODS)}")
    if backend not in BACKENDS:
        raise SweepError(f"--backend: unknown {backend!r}, allowed: {', '.join(BACKENDS)}")
    sc = load_scenario(scenario)
    if t_final is not None:
        sc.with_overrides(t_final=t_final)   # validates the horizon before any run
    varies = _typed(sc, [parse_vary(v) for v in vary])
    check_varies(sc, varies)
    return Campaign(sc, runs, varies, method, backend, t_final, seed)


def _cmd_sweep(args: argparse.Namespace) -> int:
    try:
        campaign = make_campaign(args.scenario, args.runs, args.vary, args.method, args.backend,
                                 args.t_final, args.seed)
        out = Path(args.out or f"runs/sweep-{campaign.scenario.name}-{campaign.method}")
        res = run_campaign(campaign, out, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.no_progress)
    except (SweepError, ScenarioError) as err:
        print(f"auvswarm: error: {err}", file=sys.stderr)
        return 2
    s = res.summary
    print(f"{campaign.scenario.name} {campaign.method}: {s['ok']}/{s['runs']} runs ok, "
          f"{len(res.computed) + len(res.failed)} computed now, {len(res.skipped)} skipped, "
          f"{res.wall_time_s:.1f} s")
    for col, d in s["key_metrics"].items():
        if d["n"]:
            print(f"  {col:32} median {d['median']:.4g}  p95 {d['p95']:.4g}  worst {d['worst']:.4g}"
                  + (f"  ({d['missing']} missing)" if d["missing"] else ""))
    if res.failed:
        print(f"{PROG}: {len(res.failed)} runs failed: {res.failed[:10]} (see {out}/rows)", file=sys.stderr)
    print(f"wrote {out}")
    return 1 if res.failed else 0


def add_sweep(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand (listed in ``auvswarm.sim.cli.COMMANDS``)."""
    from auvswarm.sim.cliargs import positive_float, positive_int
    p = sub.add_parser("sweep", help="Monte Carlo campaign: R seeded variations of a scenario")
    p.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    p.add_argument("--runs", type=positive_int, required=True, metavar="R", help="number of runs")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=RANGE",
                   help="vary a setting per run: KEY=lo:hi (uniform) or KEY=a,b,c (choice); "
                        "KEY is a dotted scenario path, e.g. gains.kinematic.b_x (repeatable)")
    p.add_argument("--out", metavar="DIR", help="campaign directory (default: runs/sweep-<scenario>-<method>)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask distributed scheduler address")
    p.add_argument("--workers", type=positive_int, default=2, metavar="W",
                   help="local process pool size (default: 2)")
    p.add_argument("--t-final", type=positive_float, metavar="T", help="horizon override (s)")
    p.add_argument("--method", default="M1", help="control method (default: M1)")
    p.add_argument("--backend", default="c", help="dynamics backend (default: c)")
    p.add_argument("--seed", type=int, metavar="S",
                   help="seed of the varied settings (default: the scenario's seed)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_sweep)
