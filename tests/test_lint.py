"""The code base stays ruff-clean: the linter runs as part of the suite."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (it is in the 'test' extra)")
    proc = subprocess.run(
        [ruff, "check", "roadmap_stealth", "tests", "scripts"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


MAX_FUNCTION_LINES = 120


def long_functions(paths, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """``file:line name (N lines)`` of every function spanning more than ``limit`` lines, its
    nested functions included (a factory of long closures is itself long)."""
    import ast

    found = []
    for path in paths:
        for node in ast.walk(ast.parse(Path(path).read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    found.append(f"{path}:{node.lineno} {node.name} ({lines} lines)")
    return found


def test_no_library_function_is_longer_than_120_lines():
    paths = sorted((ROOT / "roadmap_stealth").rglob("*.py"))
    assert len(paths) > 50
    too_long = long_functions(paths)
    assert not too_long, "longer than 120 lines:\n" + "\n".join(too_long)


def test_the_length_check_counts_nested_functions_and_methods(tmp_path):
    body = "\n".join(f"            x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "m.py").write_text(
        f"class A:\n    def outer(self):\n        def inner():\n{body}\n        return inner\n"
        "\n\ndef short():\n    return 1\n")
    found = long_functions([tmp_path / "m.py"])
    assert [f.split()[1] for f in found] == ["outer", "inner"]
    assert long_functions([tmp_path / "m.py"], limit=MAX_FUNCTION_LINES + 3) == []
