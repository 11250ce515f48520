"""Requests whose work would not finish or not fit: refused up front with an estimate and a
stated limit, never a memory blow-up or an endless search (run in a subprocess, under a memory
cap and a time limit, so a failure costs seconds, not the machine)."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import pytest

from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10"))
MEMORY_CAP = 3 * 1024**3


def _capped() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def run_capped(args: list[str], cwd: Path, seconds: float) -> subprocess.CompletedProcess:
    """The CLI under a 3 GB address-space cap; a run past ``seconds`` counts as a hang."""
    try:
        return subprocess.run([sys.executable, "-m", "roadmap_stealth", *args], cwd=cwd,
                              capture_output=True, text=True, timeout=seconds,
                              preexec_fn=_capped)
    except subprocess.TimeoutExpired:
        pytest.fail(f"still running after {seconds} s: {' '.join(args)}")


def test_horizon_above_the_limit_is_refused_at_once(tmp_path):
    proc = run_capped(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                       "-T", "5000", "-P", "1"], tmp_path, seconds=30)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines()[-1].endswith(
        "is above the limit of 2000 steps")
    assert "Traceback" not in proc.stderr


def test_a_budget_bounds_a_search_that_would_not_finish(tmp_path):
    """With a budget the answer comes back in time, marked not optimal."""
    proc = run_capped(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "30",
                       "-P", "1", "--method", "alphabeta", "--max-nodes", "20000", "--json"],
                      tmp_path, seconds=60)
    assert proc.returncode == 0, proc.stderr
    assert '"optimal":false' in proc.stdout and "not proven optimal" in proc.stderr


def test_a_search_that_would_not_finish_is_estimated_up_front(tmp_path):
    """Refused with the estimate before the search starts (a search of this tree would never
    end, so the generous limit only catches a hang; no answer, no partial output)."""
    proc = run_capped(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "40",
                       "-P", "1", "--method", "alphabeta"], tmp_path, seconds=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stdout == ""
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("roadmap-stealth: error: --method: estimate: the full tree has more "
                           "than 1.31e+41 nodes") and "it would not finish" in last


def test_a_graph_too_big_for_the_game_is_refused_before_allocating(tmp_path):
    plan = tmp_path / "open300.txt"
    plan.write_text(("." * 300 + "\n") * 300)
    # the plan's own grid asked for explicitly (--cell 1): 90,000 nodes, refused
    proc = run_capped(["solve", str(plan), "--agent", "0.5,0.5", "--guard", "299.5,299.5",
                       "-T", "1", "-P", "1", "--cell", "1"], tmp_path, seconds=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) <= 3 and "nodes" in proc.stderr


def test_a_grid_too_big_for_the_game_gets_a_coarser_default_graph(tmp_path):
    plan = tmp_path / "open300.txt"
    plan.write_text(("." * 300 + "\n") * 300)
    proc = run_capped(["solve", str(plan), "--agent", "0.5,0.5", "--guard", "299.5,299.5",
                       "-T", "1", "-P", "1", "--json"], tmp_path, seconds=120)
    assert proc.returncode == 0, proc.stderr
    assert "grid cells of 8 x 8 plan cells (8 m) used instead" in proc.stderr


def test_absurd_sample_counts_are_refused_before_allocating(tmp_path):
    proc = run_capped(["graph", str(bundled_map("office")), "--method", "prm", "--samples",
                       str(10**12)], tmp_path, seconds=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "--samples" in proc.stderr


def test_solve_refuses_an_unknown_picture_format_before_solving(tmp_path):
    proc = run_capped(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "1",
                       "-P", "1", "-o", "x.dwg"], tmp_path, seconds=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "-o" in proc.stderr


def test_an_output_in_a_missing_folder_is_named(tmp_path):
    target = tmp_path / "missing" / "x.png"
    proc = run_capped(["plot", GRID, "-o", str(target)], tmp_path, seconds=60)
    assert proc.returncode == 2 and str(target) in proc.stderr
