"""Searches that cannot finish are refused up front with an estimate, unless given a budget."""

import json

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10.txt"))
LONG = ["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "12", "-P", "1"]


def test_bruteforce_beyond_reach_is_refused_with_its_exact_size(capsys):
    assert main([*LONG, "--method", "bruteforce"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3  # two snapping notes, then the one-line error
    assert "estimate" in err[-1] and "--method" in err[-1] and "nodes" in err[-1]


def test_a_budget_lets_a_long_bruteforce_run_and_marks_it_not_optimal(capsys):
    assert main([*LONG, "--method", "bruteforce", "--max-nodes", "2000", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["optimal"] is False and result["nodes"] <= 2000 + 100
