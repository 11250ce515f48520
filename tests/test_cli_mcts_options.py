"""``solve --method mcts`` takes the MCTS flags; they are refused for the exact methods."""

import json

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10.txt"))
BASE = ["solve", GRID, "--agent", "1.5,1.5", "--guard", "8.5,8.5", "-T", "3", "-P", "3"]


def test_mcts_flags_reach_the_solver_and_agree_with_minimax(capsys):
    assert main([*BASE, "--json", "--no-policy"]) == 0
    exact = json.loads(capsys.readouterr().out)
    assert main([*BASE, "--json", "--no-policy", "--method", "mcts", "--iterations", "50",
                 "--preset", "paper", "--c", "5", "--seed", "3"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["method"] == "mcts" and paper["stats"]["iterations"] <= 50
    assert paper["stats"]["c"] == 5
    assert main([*BASE, "--json", "--no-policy", "--method", "mcts", "--iterations", "5000"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert default["optimal"]  # the default MCTS proves small games within its budget
    assert abs(default["value"] - exact["value"]) <= 1e-9 * max(1.0, abs(exact["value"]))


def test_mcts_flags_without_mcts_are_one_line_errors(capsys):
    assert main([*BASE, "--iterations", "10", "--c", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--iterations" in err[0] and "--method mcts" in err[0]


def test_macro_flag_reaches_the_solver_and_is_refused_without_mcts(capsys):
    assert main([*BASE, "--json", "--no-policy", "--method", "mcts", "--iterations", "200",
                 "--macro"]) == 0
    options = json.loads(capsys.readouterr().out)["stats"]["options"]
    assert options["macro"] == 4 and options["macro_spacing"] == 2
    assert options["macro_choice"] == "reveal"
    assert main([*BASE, "--json", "--no-policy", "--method", "mcts", "--iterations", "200",
                 "--macro", "--macro-choice", "nearest"]) == 0
    assert json.loads(capsys.readouterr().out)["stats"]["options"]["macro_choice"] == "nearest"
    assert main([*BASE, "--json", "--no-policy", "--method", "mcts", "--iterations", "200",
                 "--macro", "2", "--preset", "paper"]) == 0
    options = json.loads(capsys.readouterr().out)["stats"]["options"]
    assert options["macro"] == 2 and options["transpositions"] is False
    assert main([*BASE, "--macro", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--macro" in err[0] and "--method mcts" in err[0]
    assert main([*BASE, "--macro-choice", "nearest"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--macro-choice" in err[0] and "--method mcts" in err[0]
    assert main([*BASE, "--method", "mcts", "--macro-choice", "nearest"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--macro-choice" in err[0] and "--macro" in err[0]


def test_an_unproven_mcts_answer_shows_its_proven_interval(capsys):
    exact_args = [*BASE, "--json", "--no-policy"]
    assert main(exact_args) == 0
    exact = json.loads(capsys.readouterr().out)["value"]
    mcts = [*BASE, "--no-policy", "--method", "mcts", "--iterations", "5", "--seed", "1"]
    assert main([*mcts, "--json"]) == 0
    answer = json.loads(capsys.readouterr().out)
    assert not answer["optimal"]
    lo, hi = answer["value_lower"], answer["value_upper"]
    assert lo - 1e-9 <= exact <= hi + 1e-9 and lo <= answer["value"] <= hi
    assert main(mcts) == 0
    lines = capsys.readouterr().out.splitlines()
    assert f"proven value interval [{lo:.6f}, {hi:.6f}]" in lines
