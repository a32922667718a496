"""The architecture, read from the source with ast (imports inside functions count):
no import cycle between any two modules of the package; the folders import in one
direction only: sim/ -> codegen/ -> model/, with model/ at the bottom; within sim/, a
module imports only from its own layer or below (``LAYERS``); only sim/cli/ parses
arguments; and every import is absolute."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

import auvswarm.codegen
import auvswarm.model
import auvswarm.sim

FOLDERS = {"model": Path(auvswarm.model.__file__).parent,
           "codegen": Path(auvswarm.codegen.__file__).parent,
           "sim": Path(auvswarm.sim.__file__).parent}
#: Which folders each folder may import.
ALLOWED = {"model": {"model"}, "codegen": {"codegen", "model"},
           "sim": {"sim", "codegen", "model"}}
#: The layers of sim/, bottom first: the top-level module or package under sim/ -> its
#: layer. model/ and codegen/ are below all of them; sim/toplevel/ is the ``auvswarm``
#: package, the API's face (``import auvswarm as aw``).
LAYERS = {"errors": 0, "limits": 0, "comms": 1, "scenario": 2, "loop": 3, "output": 4,
          "studies": 5, "tools": 6, "api": 7, "toplevel": 7, "cli": 8}
#: The only package of sim/ that parses arguments.
CLI = "auvswarm.sim.cli"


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


def layer(module: str) -> int:
    """The layer of a module of the package (-1: model/ and codegen/, below sim/; 0: the
    sim package itself, which holds a docstring only). A module of sim/ outside the
    table raises KeyError: a new package takes its place in ``LAYERS`` first."""
    parts = module.split(".")
    if parts[1] != "sim":
        return -1
    return LAYERS[parts[2]] if len(parts) > 2 else 0


def upward_imports(edges: dict[str, set[str]]) -> list[tuple[str, str]]:
    """The imports of ``edges`` from a module into a layer above its own."""
    return sorted((a, b) for a, targets in edges.items() for b in targets if layer(b) > layer(a))


def parses_arguments(source: str) -> list[str]:
    """What in ``source`` parses arguments: an import of argparse (at any depth) or an
    ``if __name__ == "__main__"`` block."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "argparse"]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "argparse":
            found.append(node.module)
        elif isinstance(node, ast.Compare) and isinstance(node.left, ast.Name) \
                and node.left.id == "__name__" \
                and any(isinstance(c, ast.Constant) and c.value == "__main__"
                        for c in node.comparators):
            found.append("__main__")
    return found


def test_sim_imports_from_its_layer_or_below():
    assert upward_imports(graph()) == []


def test_only_the_command_line_parses_arguments():
    bad = {n: found for n, p in _modules().items() if not n.startswith(CLI)
           for found in [parses_arguments(p.read_text())] if found}
    assert bad == {}
    assert parses_arguments(_modules()["auvswarm.sim.cli.args"].read_text()) == ["argparse"]


def relative_imports(source: str) -> list[int]:
    """The lines of ``source``'s relative imports (``from . import x``): the package imports
    itself absolutely, one style everywhere."""
    return [n.lineno for n in ast.walk(ast.parse(source))
            if isinstance(n, ast.ImportFrom) and n.level]


def test_one_import_style():
    tests = Path(__file__).parent.glob("*.py")
    bad = {str(p): lines for p in [*_modules().values(), *tests]
           for lines in [relative_imports(p.read_text())] if lines}
    assert bad == {}


def test_the_checks_can_fail():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    g = graph()
    assert "auvswarm.model.swarm" in g["auvswarm.sim.loop.runner"]   # the walk sees imports
    # a domain module reaching up into the command line, the layer test's own case
    assert upward_imports({"auvswarm.sim.output.viewer": {"auvswarm.sim.cli.args",
                                                          "auvswarm.sim.comms.edges"},
                           "auvswarm.sim.cli.view": {"auvswarm.sim.output.viewer"},
                           "auvswarm.sim.loop.runner": {"auvswarm.model.swarm"}}) == [
        ("auvswarm.sim.output.viewer", "auvswarm.sim.cli.args")]
    assert layer("auvswarm.sim.studies.sweep.run") == 5 and layer("auvswarm.codegen.build") == -1
    with pytest.raises(KeyError):       # a package outside LAYERS has no layer
        layer("auvswarm.sim.newpackage.x")
    assert parses_arguments("import argparse.x") == ["argparse.x"]
    assert parses_arguments("def f():\n    from argparse import ArgumentParser") == ["argparse"]
    assert parses_arguments('if __name__ == "__main__":\n    pass') == ["__main__"]
    assert parses_arguments("import argparser\nname = '__main__'") == []
    assert relative_imports("from . import a\nfrom .b import c\nfrom d import e") == [1, 2]
