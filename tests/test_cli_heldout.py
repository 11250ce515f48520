"""The held-out hostile command lines (tests/hostile/cli_heldout.toml).

Each line runs in its own interpreter, as a user would run it, in a fresh working folder holding
the small broken inputs of the file's [files] table. A line passes when the command answers
(exit 0), refuses with one line naming the problem (exit 2) or reports an interrupt (exit 130),
never prints a traceback, leaves no temporary file behind and ends within a minute.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

HERE = Path(__file__).parent
CASES_FILE = HERE / "hostile" / "cli_heldout.toml"
MAPS = HERE.parent / "roadmap_stealth" / "maps"
REAL = HERE / "data" / "real"
TIMEOUT_SECONDS = 60
#: the last stderr line of a refusal: the program (and sub-command), "error:", then the problem
ERROR_LINE = re.compile(r"^roadmap-stealth( [a-z-]+)?: error: \S")

_TABLE = tomllib.loads(CASES_FILE.read_text(encoding="utf-8"))


def _long_patrol(count: int) -> str:
    """A patrol list of `count` waypoints cycling over free cells of the 10 x 10 grid."""
    cells = [(x + 0.5, y + 0.5) for x in range(10) for y in (0, 1, 4, 8)]
    return ";".join(f"{x},{y}" for x, y in (cells[i % len(cells)] for i in range(count)))


def _expand(arg: str, tmp: Path) -> str:
    arg = arg.replace("@PATROL5000@", _long_patrol(5000))
    return arg.replace("{maps}", str(MAPS)).replace("{real}", str(REAL)).replace("{tmp}", str(tmp))


def _params() -> list:
    params = []
    for case in _TABLE["case"]:
        marks = [pytest.mark.slow] if case.get("slow", False) else []
        params.append(pytest.param(case, id=case["id"], marks=marks))
    return params


def _leftovers(folder: Path) -> list[str]:
    """Hidden temporary files an atomic write would leave beside its target."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*"))


@pytest.mark.parametrize("case", _params())
def test_heldout_command_line(case: dict, tmp_path: Path) -> None:
    for name, text in _TABLE["files"].items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    argv = [_expand(arg, tmp_path) for arg in case["args"]]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    try:
        done = subprocess.run(
            [sys.executable, "-m", "roadmap_stealth", *argv],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT_SECONDS,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{case['id']}: no answer within {TIMEOUT_SECONDS} s")
    stderr_lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode in (0, 2, 130), f"exit {done.returncode}: {done.stderr[-2000:]}"
    assert "Traceback" not in done.stderr, done.stderr[-2000:]
    if done.returncode == 2:
        assert stderr_lines, "exit 2 with nothing on stderr"
        assert ERROR_LINE.match(stderr_lines[-1]), f"last stderr line: {stderr_lines[-1]!r}"
    assert not _leftovers(tmp_path), _leftovers(tmp_path)
