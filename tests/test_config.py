"""The configuration module: one light place for names and defaults.

It imports nothing, so the command line's parser (and ``--help``) needs none of the heavy
modules; the registries implement exactly the built-in names the command line offers."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from roadmap_stealth import config
from roadmap_stealth.cli import build_parser
from roadmap_stealth.guards import GUARD_POLICIES
from roadmap_stealth.planners import PLANNERS


def test_the_config_module_imports_nothing():
    tree = ast.parse(Path(config.__file__).read_text(encoding="utf-8"))
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
    assert [getattr(n, "module", None) for n in imports] == ["__future__"]


def test_the_registries_hold_the_built_in_names():
    assert tuple(PLANNERS)[:len(config.PLANNER_NAMES)] == config.PLANNER_NAMES
    assert tuple(GUARD_POLICIES)[:len(config.GUARD_POLICY_NAMES)] == config.GUARD_POLICY_NAMES


def _choices(command: str, option: str) -> tuple:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return tuple(next(a for a in sub._actions if option in a.option_strings).choices)


def test_the_command_line_offers_the_configured_names():
    assert _choices("simulate", "--planner") == config.PLANNER_NAMES
    assert _choices("simulate", "--guard-policy") == config.GUARD_POLICY_NAMES
    assert _choices("solve", "--area-model") == config.AREA_MODELS
    assert _choices("solve", "--preset") == config.MCTS_PRESETS
    assert _choices("sweep", "--executor") == config.EXECUTORS


def test_help_loads_neither_the_geometry_nor_the_search():
    code = ("import sys\nfrom roadmap_stealth.cli import build_parser\nbuild_parser()\n"
            "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'shapely', 'networkx') or m.startswith('roadmap_stealth.search') "
            "or m.startswith('roadmap_stealth.game'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert not loaded


def test_a_solve_on_a_grid_loads_no_scipy(tmp_path):
    """SciPy's import costs a fifth of a second on every command: a solve on a grid plan
    (which imports the behaviour game's module too) leaves it unloaded."""
    plan = Path(__file__).resolve().parents[1] / "maps" / "paper_25x15.txt"
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "roadmap_stealth", "solve",
                           str(plan), "--agent", "12.5,8.5", "--guard", "3.5,3.5", "-T", "3",
                           "-P", "3"], capture_output=True, text=True, check=True, cwd=tmp_path)
    imported = [line.rsplit("|", 1)[-1].strip() for line in done.stderr.splitlines()
                if line.startswith("import time:")]
    assert "roadmap_stealth.game.behaviours" in imported
    assert not [name for name in imported if name.split(".")[0] == "scipy"]
