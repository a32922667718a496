"""What a campaign runs (``Campaign``) and its row files ``rows/run-NNNNN.json``.

A row holds one run's settings, status, flattened metrics and a checksum of all that.
Rows are written by the client as results arrive, so a killed worker loses only the run
it held; a rerun skips every run whose row is intact (its checksum), of the same run and
settings (scenario digest, method, backend, horizon, seed, varied values) and ``ok``.
Failed runs are retried; a stored row that does not match is computed again, and the
campaign says so in one warning line (``stale_warning``).
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvswarm.sim.errors import SweepError, bounded
from auvswarm.sim.output.atomic import atomic_write_bytes
from auvswarm.sim.scenario import Scenario
from auvswarm.sim.studies.sweep.vary import Vary, grid_cell


def _digest(raw: dict) -> str:
    """Short content hash of a scenario's raw mapping (a changed file is another campaign)."""
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Campaign:
    """What a campaign runs; ``task(r)`` is the self-contained work of run r.

    With ``grid`` the varied settings are not drawn: run r is repetition ``r % per_cell``
    of cell ``r // per_cell`` (sim/studies/sweep/vary.py ``grid_cells``), with the seed base + ``r % per_cell``, so
    every cell sees the same ``per_cell`` seeds (common random numbers: a difference
    between cells is the settings', not the draws') and ``runs`` is cells x per_cell.
    """

    scenario: Scenario
    runs: int
    varies: tuple[Vary, ...] = ()
    method: str = "M1"
    backend: str = "c"
    t_final: float | None = None
    campaign_seed: int | None = None
    #: The GiB one run may take (None: what the worker's machine has available).
    max_memory: float | None = None
    grid: bool = False
    #: Runs per cell of a grid (``runs`` is then a multiple of it).
    per_cell: int = 1

    @functools.cached_property
    def digest(self) -> str:
        """The scenario's content hash (``_digest``), once: every run's settings name it."""
        return _digest(self.scenario.raw)

    @property
    def seed(self) -> int:
        """The seed of the varied settings (default: the scenario's seed)."""
        return self.scenario.seed if self.campaign_seed is None else self.campaign_seed

    def settings(self, run: int) -> dict:
        """Everything that determines run ``run``'s result (compared on resume)."""
        if self.grid:
            seed, vary = self.scenario.seed + run % self.per_cell, self.cell(run)
        else:
            seed, vary = self.scenario.seed + run, {v.key: v.sample(self.seed, run) for v in self.varies}
        return {
            "scenario": self.scenario.name, "scenario_digest": self.digest,
            "method": self.method, "backend": self.backend, "t_final": self.t_final,
            "seed": seed, "vary": vary,
        }

    def cell(self, run: int) -> dict:
        """The grid cell of run ``run`` (its settings by key)."""
        return grid_cell(self.varies, run // self.per_cell)

    def task(self, run: int) -> dict:
        """The work of run ``run`` for a worker: ``run``, ``raw``, ``source``, ``settings``."""
        # raw, not a path: a worker on another machine need not see the scenario file.
        return {"run": run, "raw": self.scenario.raw, "source": self.scenario.source,
                "settings": self.settings(run), "max_memory": self.max_memory}

    def describe(self) -> dict:
        """What was asked, as written to ``campaign.json``."""
        return {"scenario": self.scenario.name, "source": self.scenario.source,
                "scenario_digest": self.digest, "runs": self.runs,
                "method": self.method, "backend": self.backend, "t_final": self.t_final,
                "base_seed": self.scenario.seed, "campaign_seed": self.seed,
                "vary": {v.key: {"kind": v.kind, "values": list(v.values)} for v in self.varies},
                **({"grid": True, "per_cell": self.per_cell} if self.grid else {})}


#: The columns of a table row before the varied settings and the metrics; a metric of
#: one of these names (or of a varied setting's) is renamed ``metric.<name>``
#: (``own_metrics``), so that it can never overwrite a run's own columns.
RUN_COLUMNS = ("run", "status", "seed", "error")
#: The metrics that are text: every other metric is a number, true/false or null.
TEXT_METRICS = ("diverged.quantity",)


def own_metrics(metrics: dict[str, Any], vary_keys: Iterable[str]) -> dict[str, Any]:
    """``metrics`` with every name of a run column or a varied setting prefixed ``metric.``
    (repeatedly, until the name is free)."""
    taken = set(RUN_COLUMNS) | set(vary_keys)
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        while key in taken:
            key = f"metric.{key}"
        taken.add(key)
        out[key] = value
    return out


def check_metrics(row: dict) -> None:
    """Refuse a row with a metric that is not a finite number (an integer of 64 bits),
    true/false or null (or text, for ``TEXT_METRICS``): the table holds each metric as a
    column of numbers, and a row file holds no NaN.

    Raises
    ------
    SweepError
        Naming the run, the metric and its value.
    """
    for key, value in (row.get("metrics") or {}).items():
        if value is None or isinstance(value, bool) or (
                isinstance(value, float) and math.isfinite(value)) or (
                isinstance(value, int) and -2**63 <= value < 2**63) or (
                key in TEXT_METRICS and isinstance(value, str)):
            continue
        raise SweepError(f"metric {bounded(str(key), 120)} of run {row['run']}: must be a "
                         f"finite number, true/false or null, got {bounded(repr(value), 80)} "
                         f"({type(value).__name__})")


def _kind(value: Any) -> str | None:
    """What a table cell holds, as ``check_columns`` names it (None for an empty cell)."""
    if value is None:
        return None
    if isinstance(value, bool):
        return "true/false"
    return "text" if isinstance(value, str) else "a number"


def check_columns(table: list[dict]) -> None:
    """Refuse a table whose column holds values of two kinds (numbers, true/false, text)
    in two runs: ``runs.parquet`` types each column.

    Raises
    ------
    SweepError
        Naming the column and the first two runs that differ.
    """
    first: dict[str, tuple[str, Any]] = {}
    for row in table:
        for key, value in row.items():
            kind = _kind(value)
            if kind is None:
                continue
            seen, run = first.setdefault(key, (kind, row["run"]))
            if seen != kind:
                raise SweepError(f"column {bounded(str(key), 120)}: run {run} gives {seen}, run "
                                 f"{row['run']} {kind}; a column holds one kind in every run")


def row_path(out: Path, run: int) -> Path:
    """The row file of run ``run`` in the campaign directory ``out``."""
    return out / "rows" / f"run-{run:05d}.json"


def read_row(out: Path, run: int) -> dict | None:
    """Run ``run``'s row, or None if it is absent or unreadable (the run is then redone)."""
    try:
        row = json.loads(row_path(out, run).read_text())
    except (OSError, ValueError):
        return None
    return row if isinstance(row, dict) else None


def _checksum(row: dict) -> str:
    """The sha256 of ``row``'s content without its ``checksum`` (canonical JSON)."""
    body = {k: v for k, v in row.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def write_row(out: Path, row: dict) -> None:
    """Write ``row`` atomically to its row file in ``out``: its metrics named apart from
    the run's columns (``own_metrics``), with its ``checksum``."""
    # Here and not in the worker: no row on disk that passes its checksum can then carry
    # a metric that overwrites a run column in the table.
    vary = (row.get("settings") or {}).get("vary") or {}
    row = {**row, "metrics": own_metrics(row.get("metrics") or {}, vary)}
    row["checksum"] = _checksum(row)
    # allow_nan=False: a NaN in a row is a bug in flatten, not a value to keep.
    atomic_write_bytes(row_path(out, row["run"]),
                       (json.dumps(row, allow_nan=False, sort_keys=False) + "\n").encode())


def _jsonable(x: Any) -> Any:
    """``x`` as it reads back from a row file (tuples as lists)."""
    return json.loads(json.dumps(x))


def mismatch(campaign: Campaign, run: int, row: dict | None) -> str | None:
    """Why ``row`` is not a row of run ``run`` under the campaign's present settings
    (``"unreadable"``, ``"no checksum"``, ``"edited"``, ``"another run"``, ``"other
    settings"``), or None."""
    if row is None:
        return "unreadable"
    if "checksum" not in row:             # a row of an older auvswarm: not verifiable
        return "no checksum"
    try:
        intact = row.get("checksum") == _checksum(row)
    except (TypeError, ValueError):       # a hand-written NaN, a key that is no string
        intact = False
    if not intact:
        return "edited"
    if row.get("run") != run:
        return "another run"
    if row.get("settings") != _jsonable(campaign.settings(run)):
        return "other settings"
    return None


def is_current(campaign: Campaign, run: int, row: dict | None) -> bool:
    """Whether ``row`` is an intact row of run ``run`` under the campaign's present
    settings (``mismatch``)."""
    return mismatch(campaign, run, row) is None


def pending_runs(campaign: Campaign, out: Path) -> tuple[list[int], dict[int, str]]:
    """The runs without an intact ``ok`` row of the same settings in ``out/rows``, and of
    those, the ones whose stored row is there but does not match: run -> why
    (``mismatch``; a failed run is retried without a reason)."""
    todo, stale = [], {}
    for r in range(campaign.runs):
        if not row_path(out, r).exists():
            todo.append(r)
            continue
        row = read_row(out, r)
        why = mismatch(campaign, r, row)
        if why is not None:
            stale[r] = why
        if why is not None or row.get("status") != "ok":
            todo.append(r)
    return todo, stale


def stale_warning(stale: dict[int, str], limit: int = 8) -> str:
    """The one line that says which stored rows are computed again, and why."""
    listed = ", ".join(f"{r} ({why})" for r, why in list(stale.items())[:limit])
    more = f" and {len(stale) - limit} more" if len(stale) > limit else ""
    plural = "" if len(stale) == 1 else "s"
    return (f"sweep: {len(stale)} stored row{plural} not of this campaign, computed again: "
            f"run {listed}{more}")
