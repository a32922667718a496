"""Scenario files: finding them, reading their YAML and merging them over their ``base``.

A file may name a ``base`` scenario (a built-in name or a path relative to the file): the
file is deep-merged over it (mappings merge recursively, lists and scalars replace). The
built-in scenarios are the YAML files of this package's data folder
``sim/scenario/builtin/``.

A file is read within the limits of sim/limits.py: its size, its nesting depth, its node
count with every alias expanded (a "billion laughs" file is refused while it is parsed,
before anything walks the shared nodes) and the length of its chain of bases.
"""

from __future__ import annotations

import copy
import re
from importlib import resources
from pathlib import Path

import yaml
from yaml.events import AliasEvent

from auvswarm.sim.limits import MAX_BASE_CHAIN, MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES
from auvswarm.sim.errors import ScenarioError, TooLarge
from auvswarm.sim.scenario.messages import invalid


#: YAML's tag of booleans.
_BOOL = "tag:yaml.org,2002:bool"


def _core_resolvers() -> dict[str | None, list]:
    """PyYAML's safe loader's implicit types with YAML 1.2's booleans, true and false
    alone: YAML 1.1 also reads yes, no, on and off as booleans, so that a setting whose
    allowed values are words (``recovery.dead_reckoning: off``) would read False."""
    out = {first: [(tag, rx) for tag, rx in resolvers if tag != _BOOL]
           for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    core = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
    for first in "tTfF":
        out.setdefault(first, []).insert(0, (_BOOL, core))
    return out


class BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with bounded nesting and alias expansion, and YAML 1.2's
    booleans (``_core_resolvers``).

    Composing is recursive (``RecursionError`` past ~300 levels) and an alias is a shared
    node that later walks expand, so both are counted as nodes are composed: the depth,
    and the nodes with each alias counting as the whole node it names.
    """

    yaml_implicit_resolvers = _core_resolvers()

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.depth = 0
        self.expanded = 0
        self.sizes: dict[str, int] = {}

    def _refuse(self, what: str) -> TooLarge:
        mark = self.peek_event().start_mark
        return TooLarge(f"{what} at line {mark.line + 1}, column {mark.column + 1}")

    def _count(self, nodes: int) -> None:
        self.expanded += nodes
        if self.expanded > MAX_NODES:
            raise self._refuse(f"more than {MAX_NODES} YAML nodes with aliases expanded")

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML's signature
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            if event.anchor in self.anchors and event.anchor not in self.sizes:
                raise self._refuse(f"alias *{event.anchor} refers to a node that contains it")
            self._count(self.sizes.get(event.anchor, 1))
            return super().compose_node(parent, index)
        if self.depth >= MAX_DEPTH:
            raise self._refuse(f"nested deeper than {MAX_DEPTH} levels")
        before = self.expanded
        self._count(1)
        self.depth += 1
        node = super().compose_node(parent, index)
        self.depth -= 1
        if event.anchor is not None:
            self.sizes[event.anchor] = self.expanded - before
        return node


def _text(path: Path) -> str:
    """The file as text: at most MAX_FILE_BYTES of UTF-8."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ScenarioError(str(path), f"is {size} bytes; a scenario file may have at most "
                            f"{MAX_FILE_BYTES} bytes")
    data = path.read_bytes()[:MAX_FILE_BYTES + 1]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(str(path), f"is not valid UTF-8: {err.reason} at byte {err.start}") from None


def parse(text: str) -> object:
    """``yaml.safe_load`` within the limits of BoundedLoader, with its booleans: a
    scenario file, and a setting's value given on the command line."""
    loader = BoundedLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def builtin_dir() -> Path:
    """The folder of the built-in scenarios, ``sim/scenario/builtin/``."""
    return Path(str(resources.files("auvswarm.sim.scenario").joinpath("builtin")))


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios (``sim/scenario/builtin/*.yaml``), sorted."""
    return sorted(path.stem for path in builtin_dir().glob("*.yaml"))


def locate(ref: str, relative_to: Path) -> Path | None:
    """A built-in name first, then a path (relative paths against ``relative_to``)."""
    if ref in list_scenarios():
        return builtin_dir() / f"{ref}.yaml"
    path = relative_to / ref
    try:
        return path if path.is_file() else None
    except (OSError, ValueError):   # a name too long for the file system, a NUL byte
        return None


def read(path: Path) -> dict:
    """The YAML mapping of one file (its ``base`` not resolved)."""
    text = _text(path)
    try:
        data = parse(text)
    except TooLarge as err:
        raise ScenarioError(str(path), str(err)) from None
    except yaml.reader.ReaderError as err:
        char = err.character if isinstance(err.character, int) else ord(str(err.character)[:1] or "?")
        raise ScenarioError(str(path), f"character U+{char:04X} at position {err.position} "
                            "is not allowed in YAML (control characters must be escaped)") from None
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
    if len(seen) >= MAX_BASE_CHAIN:
        raise ScenarioError("base", f"chain of base scenarios longer than {MAX_BASE_CHAIN} files "
                            f"(at {path})")
    if base.resolve() in seen:
        cycle = " -> ".join(str(p) for p in seen + (base.resolve(),))
        raise ScenarioError("base", f"cycle of base scenarios: {cycle}")
    return merge(resolve(base, seen), data)
