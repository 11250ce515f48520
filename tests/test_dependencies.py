"""Every third-party module the package imports is a declared run-time dependency (the test
extra installs more, so a missing declaration would pass the suite and break a plain install)."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Imported only behind the optional extras (cgal, ray, openspiel, compare), inside functions
#: that say which extra to install.
OPTIONAL = {"pyvispoly", "ray", "pyspiel", "open_spiel", "trimesh"}


def _imported_modules() -> set[str]:
    names: set[str] = set()
    for path in (ROOT / "roadmap_stealth").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"roadmap_stealth"} - OPTIONAL


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_imported_module_is_a_declared_dependency():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    declared = {_normalise(re.split(r"[<>=!~\[; ]", spec, maxsplit=1)[0])
                for spec in project["dependencies"]}
    distributions = packages_distributions()
    missing = {module: distributions.get(module) for module in _imported_modules()
               if not {_normalise(d) for d in distributions.get(module, [module])} & declared}
    assert not missing, f"imported but not declared in [project] dependencies: {missing}"
