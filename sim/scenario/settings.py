"""Settings by dotted path (``auvswarm sweep --vary``): listing, checking and assigning.

A setting is a leaf of a validated scenario, e.g. ``"gains.kinematic.b_x"``; a list of
numbers is a setting and so is each of its items (``"gains.eso.kq"``, ``"gains.eso.kq[0]"``,
``"followers[2].initial[3]"``).
"""

from __future__ import annotations

import copy
import difflib
import re
from collections.abc import Mapping
from typing import Any

from auvswarm.sim.errors import ScenarioError
from auvswarm.sim.scenario.messages import join

_TOKEN = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def tokens(path: str) -> list[str | int]:
    """``"a.b[2].c"`` -> ``["a", "b", 2, "c"]``."""
    return [int(index) if index else key for index, key in _TOKEN.findall(path)]


def leaves(prefix: str, value: Any) -> list[tuple[str, Any]]:
    """(path, value) of every leaf of plain data; a list of scalars is a leaf and so is
    each item."""
    if isinstance(value, dict):
        return [leaf for key, item in value.items() for leaf in leaves(join(prefix, key), item)]
    if isinstance(value, (list, tuple)):
        items = [leaf for k, item in enumerate(value) for leaf in leaves(f"{prefix}[{k}]", item)]
        scalars = all(not isinstance(item, (dict, list, tuple)) for item in value)
        return ([(prefix, plain(value))] if scalars else []) + items
    return [(prefix, value)]


def plain(value: Any) -> Any:
    """Validated values back to YAML's types: tuples as lists, mappings as dicts."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def check_setting_path(path: str, known: Mapping[str, Any]) -> None:
    """Raise ScenarioError naming ``path`` and the nearest of ``known`` if it is not one.

    Parameters
    ----------
    path : str
        A dotted path, e.g. ``"gains.kinematic.b_x"``.
    known : mapping
        The valid paths, e.g. ``Scenario.settings()``.
    """
    if path in known:
        return
    near = difflib.get_close_matches(path, list(known), n=5, cutoff=0.6)
    if not near:
        # Nothing spelled alike: offer the settings under the longest valid prefix.
        parts = path.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            stem = ".".join(parts[:cut]) + "."
            near = [key for key in known if key.startswith(stem) and "[" not in key[len(stem):]]
            if near:
                break
    top = sorted({key.split(".")[0].split("[")[0] for key in known})
    hint = f"nearby: {', '.join(near[:8])}" if near else f"top-level keys: {', '.join(top)}"
    raise ScenarioError(path, f"not a setting of this scenario; {hint}")


def assign(raw: dict, path: str, value: Any, known: Mapping[str, Any]) -> None:
    """Set the setting ``path`` of ``raw`` to ``value``, filling a missing parent from its
    default in ``known``."""
    node: Any = raw
    where = ""
    *parents, last = tokens(path)
    for token in parents:
        where = f"{where}[{token}]" if isinstance(token, int) else join(where, token)
        if isinstance(node, dict) and token not in node:
            # A section left to its defaults (e.g. ``safety``): write it out in full.
            node[token] = plain(known[where]) if where in known else {}
        node = node[token]
    node[last] = copy.deepcopy(value)
