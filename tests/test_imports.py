"""The architecture, read from the source with ast (imports inside functions count):
no import cycle between any two modules of the package, and the folders import in one
direction only: sim/ -> codegen/ -> model/, with model/ at the bottom."""
from __future__ import annotations

import ast
from pathlib import Path

import auvswarm.codegen
import auvswarm.model
import auvswarm.sim

FOLDERS = {"model": Path(auvswarm.model.__file__).parent,
           "codegen": Path(auvswarm.codegen.__file__).parent,
           "sim": Path(auvswarm.sim.__file__).parent}
#: Which folders each folder may import.
ALLOWED = {"model": {"model"}, "codegen": {"codegen", "model"},
           "sim": {"sim", "codegen", "model"}}


def _module_name(folder: str, path: Path) -> str:
    rel = path.relative_to(FOLDERS[folder]).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return ".".join(["auvswarm", folder, *parts])


def _modules() -> dict[str, Path]:
    return {_module_name(f, p): p for f, root in FOLDERS.items() for p in root.rglob("*.py")}


def _targets(name: str, path: Path, known: set[str]) -> set[str]:
    """The package's modules that module ``name`` imports, at any depth of its code."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            bases = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            subs = [f"{base}.{a.name}" for a in node.names]
            # ``from pkg import mod`` imports the module; the package is already loading
            bases = [b for b in subs if b in known]
            if len(bases) < len(subs):       # some names are the package's own objects
                bases.append(base)
        else:
            continue
        out |= {b for b in bases if b in known}
    return out - {name}


def graph() -> dict[str, set[str]]:
    mods = _modules()
    return {n: _targets(n, p, set(mods)) for n, p in mods.items()}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the directed graph as a list of nodes, or None."""
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt] if nxt in path else [node, nxt]
            if nxt not in state:
                found = visit(nxt, path + [nxt])
                if found:
                    return found
        state[node] = 2
        return None

    for start in sorted(edges):
        if start not in state:
            found = visit(start, [start])
            if found:
                return found
    return None


def test_no_import_cycle_anywhere():
    assert find_cycle(graph()) is None


def test_folders_import_downwards_only():
    bad = [(a, b) for a, targets in graph().items() for b in targets
           if b.split(".")[1] not in ALLOWED[a.split(".")[1]]]
    assert bad == []


def test_the_checks_can_fail():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    g = graph()
    assert "auvswarm.model.swarm" in g["auvswarm.sim.loop.runner"]   # the walk sees imports
