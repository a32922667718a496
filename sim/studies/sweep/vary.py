"""The varied settings of a campaign: ``--vary KEY=RANGE`` parsed, typed and checked.

Run r draws each setting from its own generator seeded by (campaign seed, r, the key),
so a run's settings do not depend on the number of runs, on the order of the ``--vary``
options or on which worker runs it.

With ``--grid`` nothing is drawn: every combination of the listed values is a cell
(``grid_cells``, the first ``--vary`` varying slowest) and each cell gets the same R
runs, so a map over two settings has equal, stated runs per cell.
"""
from __future__ import annotations

import itertools
import math
import re
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from auvswarm.sim.errors import ScenarioError, SweepError
from auvswarm.sim.scenario import Scenario, check_setting_path, files


#: Most cells of a ``--grid`` (each is validated before any run).
MAX_GRID_CELLS = 10_000
#: Most values of an integer range spelled out in a ``--grid``.
MAX_GRID_VALUES = 1_000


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
        values = tuple(files.parse(s) for s in items)
    except yaml.YAMLError:
        raise SweepError(f"--vary {key}: cannot read the choice list {spec!r}") from None
    return Vary(key, "choice", values)


def check_varies(scenario: Scenario, varies: Sequence[Vary], values: bool = True) -> None:
    """Check each key names a setting of ``scenario`` and (``values``) that each of its
    values alone gives a valid scenario (a grid's values may be valid only together:
    ``check_cells``).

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
        for value in vary.candidates() if values else ():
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


def check_draws(scenario: Scenario, varies: Sequence[Vary], campaign_seed: int, runs: int) -> None:
    """Check every setting the campaign will draw, run by run, before any run.

    A range checked at its ends only would let a drawn value inside it (a dt that does
    not divide the log step) fail at run time.

    Raises
    ------
    SweepError
        Naming the run, its drawn values and the scenario's error.
    """
    if not varies:
        return
    seen = set()
    for run in range(runs):
        draw = {v.key: v.sample(campaign_seed, run) for v in varies}
        key = repr(sorted(draw.items()))
        if key in seen:                   # choices repeat: each combination checked once
            continue
        seen.add(key)
        try:
            scenario.with_settings(draw)
        except ScenarioError as err:
            shown = ", ".join(f"{k}={v!r}" for k, v in draw.items())
            raise SweepError(f"--vary: run {run} draws {shown}, an invalid scenario: {err}") from None


def read_varies(scenario: Scenario, texts: Iterable[str], grid: bool = False) -> tuple[Vary, ...]:
    """The ``--vary`` options ``texts`` parsed, typed by their settings and checked (for
    a ``grid``, the keys only: its cells are checked whole).

    Raises
    ------
    SweepError
        On bad syntax, an unknown or repeated key, or a value the scenario refuses.
    """
    varies = _typed(scenario, [parse_vary(v) for v in texts])
    check_varies(scenario, varies, values=not grid)
    return varies


def grid_values(vary: Vary) -> tuple:
    """The values a ``--grid`` takes along ``vary``: its list, or every integer of lo:hi.

    Raises
    ------
    SweepError
        For a continuous range, a repeated value or an integer range of more than
        ``MAX_GRID_VALUES`` values.
    """
    if vary.kind == "uniform":
        raise SweepError(f"--vary {vary.key}: --grid takes listed values a,b,c (or an integer "
                         f"range lo:hi), got the continuous range {vary.values[0]}:{vary.values[1]}")
    if vary.kind == "integers":
        lo, hi = vary.values
        if hi - lo + 1 > MAX_GRID_VALUES:
            raise SweepError(f"--vary {vary.key}: --grid takes at most {MAX_GRID_VALUES} values, "
                             f"got the range {lo}:{hi}")
        return tuple(range(lo, hi + 1))
    seen = []
    for v in vary.values:
        # == and not repr: 1 and 1.0 are one value to a float setting.
        if any(v == w for w in seen):
            raise SweepError(f"--vary {vary.key}: value {v!r} listed twice in a --grid")
        seen.append(v)
    return tuple(vary.values)


def grid_cells(varies: Sequence[Vary]) -> list[dict]:
    """Every combination of the ``grid_values`` of ``varies``, the first varying slowest.

    Raises
    ------
    SweepError
        On a bad axis (``grid_values``) or more than ``MAX_GRID_CELLS`` cells.
    """
    axes = [grid_values(v) for v in varies]
    count = math.prod(len(a) for a in axes)
    if count > MAX_GRID_CELLS:
        raise SweepError(f"--grid: at most {MAX_GRID_CELLS} cells, got {count} "
                         f"({' x '.join(str(len(a)) for a in axes)})")
    return [dict(zip((v.key for v in varies), combo)) for combo in itertools.product(*axes)]


def grid_cell(varies: Sequence[Vary], index: int) -> dict:
    """Cell ``index`` of ``grid_cells(varies)``, without listing the others."""
    cell = {}
    for vary in reversed(varies):          # the last setting varies fastest
        values = grid_values(vary)
        index, k = divmod(index, len(values))
        cell[vary.key] = values[k]
    return {v.key: cell[v.key] for v in varies}


def check_cells(scenario: Scenario, cells: Sequence[dict]) -> None:
    """Check every cell of a grid gives a valid scenario, before any run.

    Raises
    ------
    SweepError
        Naming the cell's values and the scenario's error.
    """
    for cell in cells:
        try:
            scenario.with_settings(cell)
        except ScenarioError as err:
            shown = ", ".join(f"{k}={v!r}" for k, v in cell.items())
            raise SweepError(f"--grid: the cell {shown} is an invalid scenario: {err}") from None
