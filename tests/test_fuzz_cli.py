"""Property-based fuzzing of whole command lines: every command, every option.

The option lists come from the parser itself (``cli.build_parser()``), so an option added later is
fuzzed without touching this file. Each example starts from a command line that works and is
fast (:data:`BASES`, on a 4 x 4 grid) and applies one to four mutations: an option set to a
hostile value of its kind (zero, negative, 10^20, nan, inf, 1e-300, empty, malformed pairs and
lists, unknown choices, missing/folder/unwritable paths), a required option dropped, an unknown
option, an option repeated, the map replaced by a hostile path. Properties, run in-process
(``cli.main(argv)``) with a wall-clock alarm:

* the exit code is 0, or 2 with the last stderr line an error (``roadmap-stealth...: error:``);
* never a traceback, never an exception out of ``main``;
* an answer within :data:`LIMIT_SECONDS` (the alarm raises KeyboardInterrupt: a run that needs
  it fails the test as a hang);
* exit 2 leaves no output file and no temporary file beside it.

A few hundred examples run in CI; ``pytest -m slow tests/test_fuzz_cli.py`` runs thousands.
Inputs that once failed are kept in :data:`FOUND` and always tried first.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from roadmap_stealth.cli import build_parser, main

#: One command line must answer within this many seconds (the base lines take well under one).
LIMIT_SECONDS = 60.0
TINY_GRID = "....\n.#..\n....\n....\n"
GAME = ["--agent", "0.5,0.5", "--guard", "3.5,3.5"]
#: A fast, valid command line per command ({map}, {out}, {dir} filled in per example).
BASES: dict[str, list[str]] = {
    "demo": ["demo", "-o", "{out}.png"],
    "graph": ["graph", "{map}"],
    "info": ["info", "{map}"],
    "plot": ["plot", "{map}", "-o", "{out}.png"],
    "reproduce": ["reproduce", "qualitative", "--size", "smoke", "-o", "{dir}/rep",
                  "--no-progress"],
    "simulate": ["simulate", "{map}", *GAME, "--steps", "2", "-H", "2", "-P", "1",
                 "--iterations", "50"],
    "solve": ["solve", "{map}", *GAME, "-T", "2", "-P", "1"],
    "sweep": ["sweep", "{map}", "--guard", "3.5,3.5", "-T", "2", "-P", "1", "--candidates", "3",
              "--no-progress", "-o", "{dir}/sweep"],
    "visibility": ["visibility", "{map}", "--at", "1,1"],
}
#: Commands too slow for many examples in CI (fuzzed in the slow run, and by their options).
SLOW_COMMANDS = {"demo", "reproduce"}

INTEGERS = ["0", "-1", "1", "2", "3", "10", "100000000000000000000", "-100000000000000000000",
            "1e3", "2.5", "", "abc", "0x10", " 3", "nan", "inf", "1_000", "+7", "٣"]
NUMBERS = ["0", "-0", "-1", "0.5", "1", "3", "1e-300", "5e-324", "1e20", "1e308", "1e309",
           "-1e309", "nan", "-nan", "inf", "-inf", "", "abc", "1,2", "0x1p3", " 2 ", "1e"]
POINTS = ["0,0", "1,1", "0.5,0.5", "3.5,3.5", "1.5,2.5", "-1e20,5", "nan,1", "inf,inf", "1",
          "1,2,3", ",", "", "a,b", "1e308,1e308", "1e-300,1e-300", "1, 2", "1;2", "100,100",
          "-0.5,-0.5"]
ROUTES = ["1.5,0.5;3.5,3.5", ";", "", "1,1;a", "0.5,0.5", "1e20,1e20;0,0", "nan,nan",
          "0.5,0.5;0.5,0.5;0.5,0.5", "1,1;;2,2", "100,100;1,1", "1,2,3;4,5"]
WORDS = ["", "none", "x", "minimax", "mcts", "bruteforce", "alphabeta", "tt,tt", ",",
         "sibling,unknown", "alphabeta,,leaf", "NONE", "grid", "prm", "medial-axis", "all",
         "table1", "-", "--", "\x00", "é"]
PATH_KINDS = ["out.png", "out.gif", "out.json", "out.txt", "out", "missing_dir/x.png",
              "{folder}", "{file}/x.png", "", "{unwritable}/x.png", "{unwritable}/x.json",
              "{map}", "{missing}", "{folder}/", "{garbage}", "{graph}", "{points}",
              "{unwritable}/sub"]


def _kind(action: argparse.Action) -> str:
    """What kind of value an option takes, from its parser definition."""
    if action.nargs == 0:
        return "flag"
    if action.choices is not None:
        return "choice"
    name = getattr(action.type, "__name__", "")
    meta = f"{action.metavar or ''} {action.dest}".upper()
    if "ROUTE" in name.upper() or ";" in meta:
        return "route"
    if name in ("parse_point",):
        return "point"
    if "FILE" in meta or "DIR" in meta or action.dest in ("output", "map", "points", "graph"):
        return "path"
    if name in ("integer", "positive_int", "nonnegative_int", "int"):
        return "integer"
    if "float" in name:
        return "number"
    return "word"


def _commands() -> dict[str, list[argparse.Action]]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: [a for a in p._actions if a.option_strings and a.dest != "help"]
            for name, p in sub.choices.items()}


COMMANDS = _commands()
OPTIONS = {name: [(a.option_strings[-1], _kind(a), tuple(a.choices or ())) for a in actions]
           for name, actions in COMMANDS.items()}


def _value(draw, kind: str, choices: tuple) -> str:
    pools = {"integer": INTEGERS, "number": NUMBERS, "point": POINTS, "route": ROUTES,
             "path": PATH_KINDS, "word": WORDS}
    if kind == "choice":
        return draw(st.sampled_from([*map(str, choices), "", "NOPE", str(choices[0]).upper()]))
    return draw(st.sampled_from(pools[kind]))


@st.composite
def command_lines(draw, commands=tuple(c for c in BASES if c not in SLOW_COMMANDS)):
    """(command, argv template) with placeholders, from a base line and a few mutations."""
    command = draw(st.sampled_from(commands))
    argv = list(BASES[command])
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["set", "set", "set", "set", "drop", "unknown", "map",
                                   "repeat"]))
        if op == "set" or (op == "repeat" and not OPTIONS[command]):
            flag, kind, choices = draw(st.sampled_from(OPTIONS[command]))
            argv = _without(argv, flag, kind) if op == "set" else argv
            argv += [flag] if kind == "flag" else [flag, _value(draw, kind, choices)]
        elif op == "repeat":
            flag, kind, choices = draw(st.sampled_from(OPTIONS[command]))
            value = [] if kind == "flag" else [_value(draw, kind, choices)]
            argv += [flag, *value, flag, *value]
        elif op == "drop" and len(argv) > 2:
            i = draw(st.integers(1, len(argv) - 1))
            del argv[i]
        elif op == "unknown":
            argv.insert(draw(st.integers(1, len(argv))),
                        draw(st.sampled_from(["--nope", "-Z", "--agent=", "---", "-"])))
        elif op == "map" and "{map}" in argv:
            argv[argv.index("{map}")] = draw(st.sampled_from(
                ["{missing}", "{folder}", "{empty}", "{garbage}", "{graph}", "", "-",
                 "{unreadable}", "{bundled}"]))
    return command, argv


def _without(argv: list[str], flag: str, kind: str) -> list[str]:
    """argv with ``flag`` (and its value) removed, so that a set replaces the base's value."""
    out, skip = [], False
    for word in argv:
        if skip:
            skip = False
            continue
        if word == flag:
            skip = kind != "flag"
            continue
        out.append(word)
    return out


class Hang(Exception):
    pass


def _setup_folder(folder: Path) -> dict[str, str]:
    (folder / "tiny.txt").write_text(TINY_GRID)
    (folder / "empty.txt").write_text("")
    (folder / "garbage.geojson").write_bytes(b"\x00\xff{[" * 20)
    (folder / "graph.json").write_text('{"nodes": [{"id": 0, "pos": [0.5, 0.5]}], "links": []}')
    (folder / "points.csv").write_text("x,y\n1,1\n2.5,0.5\n")
    (folder / "a_folder").mkdir()
    (folder / "plain_file").write_text("x")
    locked = folder / "locked"
    locked.mkdir()
    unreadable = folder / "unreadable.txt"
    unreadable.write_text(TINY_GRID)
    os.chmod(unreadable, 0)
    os.chmod(locked, 0o500)
    # permissions do not stop root: a folder of the kernel's read-only /proc does
    unwritable = Path("/proc") if os.geteuid() == 0 else locked
    from roadmap_stealth.loaders import bundled_map

    return {"map": str(folder / "tiny.txt"), "missing": str(folder / "missing.txt"),
            "folder": str(folder / "a_folder"), "empty": str(folder / "empty.txt"),
            "garbage": str(folder / "garbage.geojson"), "graph": str(folder / "graph.json"),
            "points": str(folder / "points.csv"), "file": str(folder / "plain_file"),
            "unwritable": str(unwritable), "unreadable": str(unreadable),
            "bundled": str(bundled_map("grid_10x10.txt")), "out": str(folder / "out" / "o"),
            "dir": str(folder / "out")}


def _fill(word: str, places: dict[str, str]) -> str:
    for key, value in places.items():
        word = word.replace("{" + key + "}", value)
    return word


def run_command_line(template: list[str]) -> tuple[int, str, str, list[str], float]:
    """Run ``main`` on a filled-in template in a fresh folder, under the alarm:
    (exit code, stdout, stderr, files left in the output folder, seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        places = _setup_folder(folder)
        (folder / "out").mkdir()
        argv = [_fill(w, places) for w in template]
        out, err = io.StringIO(), io.StringIO()

        def alarm(signum, frame):
            raise Hang

        previous = signal.signal(signal.SIGALRM, alarm)
        signal.setitimer(signal.ITIMER_REAL, LIMIT_SECONDS)
        started = time.perf_counter()
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(argv)
                except SystemExit as exc:  # argparse: usage errors (2) and --help (0)
                    code = exc.code if isinstance(exc.code, int) else 2
        except Hang:
            raise AssertionError(f"no answer within {LIMIT_SECONDS} s: {argv}") from None
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
            os.chdir(cwd)
            os.chmod(folder / "locked", 0o700)
        seconds = time.perf_counter() - started
        left = sorted(str(p.relative_to(folder / "out")) for p in (folder / "out").rglob("*"))
        return code, out.getvalue(), err.getvalue(), left, seconds


def check_command_line(case) -> None:
    command, template = case
    code, out, err, left, _ = run_command_line(template)
    event(f"{command} exit {code}")
    assert "Traceback" not in err, err
    assert code in (0, 2), (code, err)
    if code == 2:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        assert last.startswith("roadmap-stealth") and ": error: " in last, err
        assert "\n" not in last and len(last) < 2000
        assert not [p for p in left if Path(p).name.startswith(".")], left  # no temp files
    else:
        assert not [p for p in left if Path(p).name.startswith(".")], left


#: Command lines that once failed (kept as regression cases, always tried first).
FOUND: list[tuple[str, list[str]]] = [
    # OverflowError: ceil of an infinite cell count in the grid rasteriser
    ("graph", ["graph", "{map}", "--cell", "5e-324"]),
    # OverflowError: a 1e308 sensing range squared in the visibility matrix's range test
    ("simulate", ["simulate", "{map}", "--agent", "0.5,0.5", "--guard", "3.5,3.5", "--steps",
                  "2", "-H", "2", "-P", "1", "--iterations", "50", "--guard-range", "1e308"]),
    ("solve", ["solve", "{map}", "--agent", "0.5,0.5", "--guard", "3.5,3.5", "-T", "2", "-P",
               "1", "--agent-range", "1e308", "--guard-range", "1e308"]),
]


def _fuzz(examples: int, commands=None, *, derandomize: bool = True):
    strategy = command_lines() if commands is None else command_lines(commands)

    def test(case):
        check_command_line(case)

    test = given(strategy)(test)
    for case in FOUND:
        test = example(case)(test)
    return settings(max_examples=examples, deadline=None, database=None, derandomize=derandomize,
                    suppress_health_check=list(HealthCheck))(test)


#: CI: the same 300 examples every run (a new random example never fails an unrelated change);
#: -m slow: fresh random examples, whose failures go into FOUND.
test_command_lines = _fuzz(300)
test_command_lines_long = pytest.mark.slow(_fuzz(3000, tuple(BASES), derandomize=False))


@pytest.mark.parametrize("command", sorted(BASES))
def test_every_base_line_works(command):
    """The starting points are valid and fast (else the fuzzer would test nothing)."""
    if command in SLOW_COMMANDS:
        pytest.skip("slow command: run under -m slow")
    code, _, err, _, seconds = run_command_line(BASES[command])
    assert code == 0, err
    assert seconds < LIMIT_SECONDS


def test_every_command_of_the_parser_has_a_base_line():
    assert set(COMMANDS) <= set(BASES), set(COMMANDS) - set(BASES)


@pytest.mark.parametrize("argv", [
    ["solve", "{map}", *GAME, "-T", "2", "-P", "nan"],
    ["simulate", "{map}", *GAME, "--steps", "0", "-H", "2", "-P", "1"],
    ["plot", "{map}", "-o", "{unwritable}/x.png"],
])
def test_in_a_real_process_the_same_lines_fail_cleanly(argv, tmp_path):
    places = _setup_folder(tmp_path)
    (tmp_path / "out").mkdir()
    proc = subprocess.run([sys.executable, "-m", "roadmap_stealth",
                           *[_fill(w, places) for w in argv]],
                          capture_output=True, text=True, timeout=120)
    os.chmod(tmp_path / "locked", 0o700)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("roadmap-stealth")


#: Long commands whose Ctrl-C is reliable: each prints a line per unit of work, and the signal is
#: sent once the first line is out (so it lands in the work, not in Python's start-up).
LONG_COMMANDS = {
    "simulate": ["simulate", "{map}", *GAME, "--steps", "100000", "-H", "2", "-P", "1",
                 "--planner", "greedy", "--guard-policy", "random", "-o", "{out}.gif",
                 "--geojson", "{out}.geojson"],
    "sweep": ["sweep", "{map}", "--guard", "3.5,3.5", "-T", "40", "-P", "1", "--max-seconds",
              "30", "--workers", "1", "-o", "{dir}/sweep"],
}


@pytest.mark.parametrize("command", sorted(LONG_COMMANDS))
def test_ctrl_c_in_a_real_process_exits_130_without_a_traceback(command, tmp_path):
    places = _setup_folder(tmp_path)
    (tmp_path / "out").mkdir()
    argv = [_fill(w, places) for w in LONG_COMMANDS[command]]
    proc = subprocess.Popen([sys.executable, "-m", "roadmap_stealth", *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    try:
        first = proc.stderr.readline()  # the starts' snapping, once the work has begun
        assert first, proc.stderr.read()
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    os.chmod(tmp_path / "locked", 0o700)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert err.strip().splitlines()[-1].startswith("roadmap-stealth: interrupted"), err
    left = [p for p in (tmp_path / "out").rglob("*") if p.name.startswith(".")]
    assert not left, left  # no temporary file of a half-written output
