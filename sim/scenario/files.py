"""Scenario files: finding them, reading their YAML and merging them over their ``base``.

A file may name a ``base`` scenario (a built-in name or a path relative to the file): the
file is deep-merged over it (mappings merge recursively, lists and scalars replace). The
built-in scenarios are the YAML files of the data folder ``sim/scenarios/`` (beside this
package, ``sim/scenario/``).
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path

import yaml

from .errors import ScenarioError, invalid


def builtin_dir() -> Path:
    """The folder of the built-in scenarios, ``sim/scenarios/``."""
    return Path(str(resources.files("auvswarm.sim").joinpath("scenarios")))


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios (``sim/scenarios/*.yaml``), sorted."""
    return sorted(path.stem for path in builtin_dir().glob("*.yaml"))


def locate(ref: str, relative_to: Path) -> Path | None:
    """A built-in name first, then a path (relative paths against ``relative_to``)."""
    if ref in list_scenarios():
        return builtin_dir() / f"{ref}.yaml"
    path = relative_to / ref
    return path if path.is_file() else None


def read(path: Path) -> dict:
    """The YAML mapping of one file (its ``base`` not resolved)."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ScenarioError(str(path), f"YAML syntax error{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ScenarioError(str(path), f"must contain a YAML mapping, got {type(data).__name__}")
    return data


def merge(base: dict, over: dict) -> dict:
    """Deep merge: mappings merge recursively, everything else in ``over`` replaces."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve(path: Path, chain: tuple[Path, ...] = ()) -> dict:
    """The file's mapping merged over its base chain; ``chain`` holds the files above it."""
    data = read(path)
    if "base" not in data:
        return data
    ref = data.pop("base")
    if not isinstance(ref, str):
        raise invalid("base", "a built-in scenario name or a path relative to the file", ref)
    base = locate(ref, path.parent)
    if base is None:
        raise ScenarioError(
            "base", f"{ref!r} (in {path}) is neither a built-in scenario ({', '.join(list_scenarios())}) "
            f"nor a file next to it")
    seen = chain + (path.resolve(),)
    if base.resolve() in seen:
        cycle = " -> ".join(str(p) for p in seen + (base.resolve(),))
        raise ScenarioError("base", f"cycle of base scenarios: {cycle}")
    return merge(resolve(base, seen), data)
