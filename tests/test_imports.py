"""The package's layering, read from its source: every import, at any level (inside functions
too), forms a graph of modules. No pipeline stage imports the experiments, the plotting layer or
the command line, and no chain of imports leads back to where it started."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

import roadmap_stealth

PACKAGE = Path(roadmap_stealth.__file__).parent
ROOT = "roadmap_stealth"
#: The layers above the pipeline: they may import any stage, no stage may import them.
UPPER = ("experiments", "plotting", "cli")
#: Modules that are neither stages nor upper layers: the entry points.
ENTRY = {ROOT, f"{ROOT}.__main__"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING"
            or isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement that runs (at module level or inside a function), not those
    under ``if TYPE_CHECKING:``."""
    found = []
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        stack.extend(ast.iter_child_nodes(node))
    return found


def imported_modules(name: str, source: str) -> set[str]:
    """The package's modules that module ``name`` imports (``from a import b`` counts a.b when
    b is a module)."""
    package = name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in _imports(ast.parse(source)):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # ``from pkg import sub`` runs pkg's __init__ only as every submodule import does
            # (first, before the importing module): an edge to sub; other names come from pkg
            subs = [f"{base}.{alias.name}" for alias in node.names
                    if f"{base}.{alias.name}" in MODULES]
            targets = subs + ([base] if len(subs) < len(node.names) else [])
        out.update(t for t in targets if t in MODULES and t != name)
    return out


def import_graph() -> nx.DiGraph:
    graph = nx.DiGraph()
    for name, path in MODULES.items():
        graph.add_node(name)
        for target in imported_modules(name, path.read_text(encoding="utf-8")):
            graph.add_edge(name, target)
    return graph


def _layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in UPPER else None


def test_no_pipeline_stage_imports_the_experiments_plotting_or_the_command_line():
    graph = import_graph()
    bad = sorted((a, b) for a, b in graph.edges
                 if a not in ENTRY and _layer(a) is None and _layer(b) is not None)
    assert not bad, f"stages importing an upper layer: {bad}"


def test_no_import_cycle_inside_the_package():
    cycles = [sorted(c) for c in nx.strongly_connected_components(import_graph()) if len(c) > 1]
    assert not cycles, f"import cycles: {cycles}"


@pytest.mark.parametrize(("source", "expected"), [
    ("from .experiments import anytime", {"roadmap_stealth.experiments.anytime"}),
    ("def f():\n    from .plotting import sweeps", {"roadmap_stealth.plotting.sweeps"}),
    ("from .plotting import sweeps, new_figure", {"roadmap_stealth.plotting",
                                                  "roadmap_stealth.plotting.sweeps"}),
    ("import roadmap_stealth.cli.common", {"roadmap_stealth.cli.common"}),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .game import core", set()),
])
def test_the_scan_sees_imports_at_every_level(source, expected):
    assert imported_modules("roadmap_stealth.sweeps", source) == expected
