"""What a campaign runs (``Campaign``) and its row files ``rows/run-NNNNN.json``.

A row holds one run's settings, status and flattened metrics. Rows are written by the
client as results arrive, so a killed worker loses only the run it held; a rerun skips
every run whose row exists with the same settings and status ``ok`` (failed runs are
retried).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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
            "scenario": self.scenario.name, "scenario_digest": _digest(self.scenario.raw),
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
                "scenario_digest": _digest(self.scenario.raw), "runs": self.runs,
                "method": self.method, "backend": self.backend, "t_final": self.t_final,
                "base_seed": self.scenario.seed, "campaign_seed": self.seed,
                "vary": {v.key: {"kind": v.kind, "values": list(v.values)} for v in self.varies},
                **({"grid": True, "per_cell": self.per_cell} if self.grid else {})}


def row_path(out: Path, run: int) -> Path:
    """The row file of run ``run`` in the campaign directory ``out``."""
    return out / "rows" / f"run-{run:05d}.json"


def read_row(out: Path, run: int) -> dict | None:
    """Run ``run``'s row, or None if it is absent or unreadable (the run is then redone)."""
    try:
        return json.loads(row_path(out, run).read_text())
    except (OSError, ValueError):
        return None


def write_row(out: Path, row: dict) -> None:
    """Write ``row`` atomically to its row file in ``out``."""
    # allow_nan=False: a NaN in a row is a bug in flatten, not a value to keep.
    atomic_write_bytes(row_path(out, row["run"]),
                       (json.dumps(row, allow_nan=False, sort_keys=False) + "\n").encode())


def _jsonable(x: Any) -> Any:
    """``x`` as it reads back from a row file (tuples as lists)."""
    return json.loads(json.dumps(x))


def is_current(campaign: Campaign, run: int, row: dict | None) -> bool:
    """Whether ``row`` is a row of run ``run`` under the campaign's present settings."""
    return bool(row) and row.get("settings") == _jsonable(campaign.settings(run))


def pending_runs(campaign: Campaign, out: Path) -> list[int]:
    """Runs without an ``ok`` row of the same settings in ``out/rows``."""
    todo = []
    for r in range(campaign.runs):
        row = read_row(out, r)
        if not (is_current(campaign, r, row) and row.get("status") == "ok"):
            todo.append(r)
    return todo
