"""Ctrl-C during long work: the answer so far is reported, marked incomplete, and no output file
is ever half written (real SIGINT to real processes, plus interrupts injected mid-write)."""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import time
from pathlib import Path

import networkx as nx
import pytest
from conftest import interrupt, leftovers, start, wait_for
from PIL import Image

from roadmap_stealth import graphio
from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10"))
#: A game no solver finishes in a test's lifetime: 10 x 10 grid, T = 12, brute force or MCTS.
LONG_SOLVE = ["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "12", "-P", "1"]


def test_sigint_during_solve_reports_the_best_so_far_and_writes_whole_files(tmp_path):
    # a budget far beyond the test: brute force on a tree this size is refused without one
    proc = start([*LONG_SOLVE, "--method", "bruteforce", "--max-seconds", "3600", "--json",
                  "-o", "out.png"], tmp_path)
    seen = wait_for(proc, "guard start")
    code, out, err = interrupt(proc, after=1.5, seen=seen)
    assert code == 130, err
    assert "Traceback" not in err
    result = json.loads(out)
    assert result["interrupted"] is True and result["optimal"] is False
    assert len(result["agent_path"]) == 13 and result["nodes"] > 0
    assert "incomplete" in err.splitlines()[-1]
    assert leftovers(tmp_path) == []
    with Image.open(tmp_path / "out.png") as image:  # written whole after the interrupt
        image.verify()



def test_sigint_during_an_unbudgeted_search_answers_at_once(tmp_path):
    """T = 18 on the paper's grid without a budget (minutes of minimax): once the search runs
    (the tree-size note comes just before it), Ctrl-C gets the best answer so far at once,
    then the picture written whole, exit 130 and no temporary file. Nothing after the interrupt
    grows with the tree: no teardown of the transposition table before the process ends."""
    proc = start(["solve", str(bundled_map("paper_25x15.txt")), "--agent", "10.5,6.5",
                  "--guard", "14.5,6.5", "-T", "18", "-P", "3", "--json", "-o", "out.png"],
                 tmp_path)
    seen = wait_for(proc, "estimate up front")
    time.sleep(0.5)
    assert proc.poll() is None, "finished before the interrupt: make the work longer"
    os.killpg(proc.pid, signal.SIGINT)
    signalled = time.monotonic()
    if not select.select([proc.stdout], [], [], 120)[0]:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("no answer 120 s after Ctrl-C")
    answer = proc.stdout.readline()
    answered = time.monotonic() - signalled
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    err = seen + err.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and out == b""
    result = json.loads(answer)
    assert result["interrupted"] is True and result["optimal"] is False
    assert len(result["agent_path"]) == 19
    assert "incomplete" in err.splitlines()[-1]
    # well under a second on an idle machine; the bound leaves room for a loaded one
    assert answered < 30, answered
    assert leftovers(tmp_path) == [] and sorted(os.listdir(tmp_path)) == ["out.png"]
    with Image.open(tmp_path / "out.png") as image:
        image.verify()

MCTS_RUN = f"""
import json, sys
from roadmap_stealth.game import build_game
from roadmap_stealth.loaders import load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
plan = load_plan({GRID!r})
game = build_game(plan, build_roadmap(plan, "grid"), agent=(0.5, 0.5), guard=(9.5, 9.5),
                  horizon=12, penalty=1.0)
print("searching", file=sys.stderr, flush=True)
result = solve(game, "mcts", iterations=10**9, seed=1)
print(json.dumps(result.to_json()))
"""


def test_sigint_during_mcts_returns_the_tree_so_far(tmp_path):
    proc = start([], tmp_path, python=MCTS_RUN)
    seen = wait_for(proc, "searching")
    code, out, err = interrupt(proc, after=2.0, seen=seen)
    assert code == 0, err  # the API returns (the CLI turns interrupted into exit code 130)
    result = json.loads(out)
    assert result["interrupted"] is True and result["optimal"] is False
    assert 0 < result["stats"]["iterations"] < 10**9 and len(result["agent_path"]) == 13


def test_sigint_during_simulate_writes_no_partial_animation(tmp_path):
    proc = start(["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "3000",
                  "--horizon", "3", "-P", "1", "--planner", "minimax", "-o", "m.gif"], tmp_path)
    seen = wait_for(proc, "step   2")
    code, out, err = interrupt(proc, after=0.5, seen=seen)
    assert code == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1] == "roadmap-stealth: interrupted"
    assert sorted(os.listdir(tmp_path)) == []


def test_sigint_during_reproduce_stops_and_writes_a_report_marked_incomplete(tmp_path):
    proc = start(["reproduce", "all", "--quick", "--workers", "1", "-o", "rep"], tmp_path)
    # the first experiment's progress bar ("... 0/N [00:00<?, ?trial/s]") is written as its
    # trials start: the signal then lands in the work, however slow the start-up was
    seen = wait_for(proc, "trial")
    code, _, err = interrupt(proc, after=0.5, timeout=60, seen=seen)
    assert code == 130 and "Traceback" not in err
    assert leftovers(tmp_path) == []
    assert "incomplete" in (tmp_path / "rep" / "REPORT.md").read_text().lower()


# ------------------------------------------------------------- interrupts injected mid-write


class Interrupted(KeyboardInterrupt):
    pass


def test_ctrl_c_while_the_picture_is_written_leaves_no_file(tmp_path, monkeypatch, capsys):
    """The PNG is half written when Ctrl-C arrives: neither it nor its temporary file remains."""
    from matplotlib.figure import Figure

    def half_then_interrupt(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG\r\n\x1a\n partial")
        raise Interrupted

    monkeypatch.setattr(Figure, "savefig", half_then_interrupt)
    out = tmp_path / "out.png"
    code = main(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "1", "-P", "1",
                 "-o", str(out)])
    assert code == 130
    assert "interrupted" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_a_graph_file_is_written_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "g.json"
    old = nx.path_graph(2)
    nx.set_node_attributes(old, {0: (0.0, 0.0), 1: (1.0, 0.0)}, "pos")
    graphio.write_graph(old, path)
    before = path.read_bytes()
    new = nx.path_graph(3)
    nx.set_node_attributes(new, {i: (float(i), 1.0) for i in range(3)}, "pos")

    real = graphio.atomic_write

    @contextlib.contextmanager
    def interrupted_after_first_write(target, *args, **kwargs):
        with real(target, *args, **kwargs) as handle:
            class Handle:
                def write(self, text):
                    handle.write(text)
                    handle.flush()
                    raise Interrupted  # the new text is half on disk, in the temporary file

            yield Handle()

    monkeypatch.setattr(graphio, "atomic_write", interrupted_after_first_write)
    with pytest.raises(KeyboardInterrupt):
        graphio.write_graph(new, path)
    assert path.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["g.json"]


def test_outputs_get_the_usual_permissions(tmp_path):
    from roadmap_stealth.atomic import atomic_write

    umask = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.txt") as handle:
            handle.write("x")
    finally:
        os.umask(umask)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
