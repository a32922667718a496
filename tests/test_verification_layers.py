"""The verification package's layering (model/verification/): it imports the model, the
model never imports it, every import is at module top level and its modules import each
other without a cycle. Read from the source with ast, so imports inside functions count.
"""
from __future__ import annotations

import ast
from pathlib import Path

import auvswarm.model
from test_imports import find_cycle

MODEL = Path(auvswarm.model.__file__).parent
PACKAGE = MODEL / "verification"


def _imports(tree: ast.Module) -> list[ast.ImportFrom | ast.Import]:
    """Every import statement of a module, at any depth."""
    return [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _sibling_imports(path: Path, siblings: set[str]) -> set[str]:
    """The package modules that ``path`` (a module of the package) imports."""
    out = set()
    for node in _imports(_tree(path)):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            names = [node.module] if node.module else [a.name for a in node.names]
            out |= {n.split(".")[0] for n in names} & siblings
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "auvswarm.model.verification."):
            out.add(node.module.split(".")[3])
    return out


def test_no_cycle_among_the_package_modules():
    files = {p.stem: p for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    edges = {m: _sibling_imports(p, set(files)) for m, p in files.items()}
    assert "lyapunov_terms" in edges["lyapunov_forms"]      # the walk sees the imports
    assert find_cycle(edges) is None


def test_the_model_never_imports_the_verification():
    offenders = []
    for path in MODEL.rglob("*.py"):
        if PACKAGE in path.parents:
            continue
        for node in _imports(_tree(path)):
            names = [a.name for a in node.names]
            mod = getattr(node, "module", None) or ""
            if "verification" in mod or "verification" in names:
                offenders.append(f"{path.relative_to(MODEL)}:{node.lineno}")
    assert offenders == []


def test_every_import_is_at_module_top_level():
    nested = []
    for path in PACKAGE.glob("*.py"):
        tree = _tree(path)
        top = {id(n) for n in tree.body}
        nested += [f"{path.name}:{n.lineno}" for n in _imports(tree) if id(n) not in top]
    assert nested == []
