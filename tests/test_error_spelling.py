"""Library errors name the library's parameters; the command line says them as its options.

From Python an error says ``samples`` (the keyword the caller passed); on the command line the
same error says ``--samples``, ``--graph-seed`` or ``-T``: the option the user typed, found
from the parser's own options, never from a list kept by hand.
"""

from __future__ import annotations

import argparse
import ast
import re
from pathlib import Path

import pytest

from roadmap_stealth.cli import build_parser, option_spellings, spelled_as_typed
from roadmap_stealth.cli.common import parameters_named
from roadmap_stealth.errors import GraphError, InputError, SolverError
from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve

ROOT = Path(__file__).resolve().parents[1]
GRID = str(bundled_map("grid_10x10"))
SELF_INTERSECTING = str(ROOT / "tests" / "hostile" / "self_intersecting.geojson")
GRID_TEXT = "\n".join(["....."] * 5)
#: An option as a user types it: ``--samples``, ``--graph-seed`` (not ``a--b`` or ``---``).
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z-]*")


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_python_callers_get_parameter_names():
    plan = load_plan(GRID)
    errors = []
    for call, kind in [(lambda: build_roadmap(plan, "prm", samples=0), GraphError),
                       (lambda: build_roadmap(plan, "prm", seed=-1), GraphError),
                       (lambda: build_roadmap(plan, "prm", radius=2.0), GraphError),
                       (lambda: load_plan(SELF_INTERSECTING), InputError),
                       (lambda: solve(grid_game(GRID_TEXT, (0.5, 0.5), (4.5, 4.5), 15, 1.0),
                                      "bruteforce"), SolverError)]:
        with pytest.raises(kind) as info:
            call()
        errors.append(info.value)
    samples, seed, radius, repair, budget = errors
    assert samples.source == "samples" and str(samples).startswith("samples: prm: must be ")
    assert seed.source == "seed"
    assert "needs `connect='radius'`" in str(radius)
    assert "pass `repair=True` to fix it" in str(repair)
    assert "(`max_seconds`)" in str(budget) and "(`max_nodes`)" in str(budget)
    for exc in errors:
        assert not OPTION.search(str(exc)), str(exc)


@pytest.mark.parametrize("argv, expected", [
    (["graph", GRID, "--method", "prm", "--samples", "0"], "--samples: prm: must be a positive"),
    (["graph", GRID, "--method", "prm", "--graph-seed", "-1"], "--graph-seed: prm: must be"),
    (["graph", GRID, "--method", "prm", "--radius", "2"], "a radius needs --connect radius"),
    (["solve", GRID, "--graph", "prm", "--graph-seed", "-1", "--agent", "0.5,0.5",
      "--guard", "9.5,9.5", "-T", "2", "-P", "1"], "--graph-seed: prm: must be"),
    (["plot", SELF_INTERSECTING, "-o", "x.png"], "pass --repair to fix it"),
    (["solve", GRID, "--method", "bruteforce", "--agent", "0.5,0.5", "--guard", "9.5,9.5",
      "-T", "12", "-P", "1"], "(--max-seconds) or a node budget"),
    (["solve", GRID, "--method", "bruteforce", "--agent", "0.5,0.5", "--guard", "9.5,9.5",
      "-T", "12", "-P", "1"], "(--max-nodes) to run it anyway"),
    (["reproduce", "table1", "--size", "smoke", "-o", "out", "--workers", "0"],
     "--workers: must be at least 1"),
    (["reproduce", "table1", "--size", "smoke", "-o", "out", "--ray-address", "x:1"],
     "--ray-address: only applies to the Ray executor (--executor ray)"),
])
def test_the_command_line_names_the_options_typed(argv, expected, run_cli, tmp_path,
                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(*argv)
    assert code == 2 and out == ""
    assert expected in err, err
    assert "`" not in err  # no parameter left in the library's marks


def test_every_option_of_every_command_is_spelled_from_the_parser():
    for name, parser in subparsers().items():
        spellings = option_spellings(parser, [])
        for action in parser._actions:
            if action.option_strings and action.dest != "help":
                option, takes_value = spellings[action.dest]
                sharing = [a for a in parser._actions if a.dest == action.dest]  # --quick, --size
                owner = next(a for a in sharing if option in a.option_strings)
                assert takes_value == (owner.nargs != 0), (name, action.dest)
    typed = option_spellings(subparsers()["reproduce"], ["reproduce", "all", "--size", "smoke"])
    assert typed["size"] == ("--size", True)


def test_the_spelling_typed_wins_and_parameters_without_options_keep_their_name():
    parser = subparsers()["solve"]
    exc = SolverError("raise `horizon` or give `max_seconds`; `beam_width` is not an option",
                      "horizon")
    typed = spelled_as_typed(exc, parser, ["solve", "m.txt", "-T", "3"])
    assert str(typed) == "-T: raise -T or give --max-seconds; beam_width is not an option"
    long = spelled_as_typed(exc, parser, ["solve", "m.txt", "--horizon=3"])
    assert str(long).startswith("--horizon: raise --horizon or")
    assert type(typed) is SolverError and str(exc).startswith("horizon: raise `horizon`")


def test_parameters_named_says_which_option_fills_a_parameter():
    parser = subparsers()["graph"]
    with pytest.raises(GraphError) as info:
        with parameters_named(seed="graph_seed"):
            raise GraphError("prm: `seed` must be >= 0, or leave `samples` as it is", "seed")
    assert info.value.source == "graph_seed"
    spelled = spelled_as_typed(info.value, parser, [])
    assert str(spelled) == ("--graph-seed: prm: --graph-seed must be >= 0, or leave --samples "
                            "as it is")


def _error_texts(path: Path):
    """(line, text) of the string parts of every ``raise X(...)`` in a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
            for arg in node.exc.args:
                for part in ast.walk(arg):
                    if isinstance(part, ast.Constant) and isinstance(part.value, str):
                        yield node.lineno, part.value


def test_no_library_error_names_a_command_line_option():
    found = []
    for path in sorted((ROOT / "roadmap_stealth").rglob("*.py")):
        if "cli" in path.relative_to(ROOT / "roadmap_stealth").parts:
            continue
        found += [f"{path.relative_to(ROOT)}:{line}: {text}" for line, text in _error_texts(path)
                  if OPTION.search(text)]
    assert not found, "\n".join(found)


def test_the_option_check_sees_an_option_in_a_message(tmp_path):
    module = tmp_path / "m.py"
    module.write_text('def f(x):\n    raise ValueError(f"raise --samples, got {x}", "samples")\n')
    assert [line for line, text in _error_texts(module) if OPTION.search(text)] == [2]
