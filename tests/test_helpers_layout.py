"""Tests and scripts share helpers through ``roadmap_stealth.testing`` (or, for fixtures and toy
models of the suite alone, ``tests/conftest.py``): no test module imports another test module,
and no script imports a module of ``tests/`` (which needs ``tests/`` on ``sys.path``), so each
helper has one copy."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_no_test_module_imports_another():
    offenders = {str(p.relative_to(ROOT)): sorted(n for n in imported_modules(p)
                                                  if n.startswith("test_"))
                 for p in sorted((ROOT / "tests").glob("*.py"))}
    assert not {k: v for k, v in offenders.items() if v}


def test_no_script_imports_from_the_tests():
    in_tests = {p.stem for p in (ROOT / "tests").glob("*.py")}
    importers = {str(p.relative_to(ROOT)): sorted(imported_modules(p) & in_tests)
                 for p in sorted((ROOT / "scripts").glob("*.py"))}
    assert not {k: v for k, v in importers.items() if v}
