"""The ``solve`` command: output contract, snapping notes, pictures, errors and exit codes."""

import json

import pytest

from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.search import solve

ROOM = """\
.......
.##..#.
.......
...#...
"""


@pytest.fixture()
def room(tmp_path):
    path = tmp_path / "room.txt"
    path.write_text(ROOM)
    return str(path)


def test_json_output_matches_the_library(room, run_cli):
    code, out, err = run_cli("solve", room, "--agent", "0.6,0.4", "--guard", "6.5,3.5",
                          "-T", "3", "-P", "5", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("value", "agent_path", "guard_path", "detections", "area", "nodes", "seconds",
                "optimal", "method", "snapped"):
        assert key in data
    assert data["optimal"] is True and data["method"] == "minimax"
    assert len(data["agent_path"]) == 4 and data["agent_path"][0] == [0.5, 0.5]
    assert data["snapped"]["agent"]["node"] == data["agent_nodes"][0]
    assert "snapped to node" in err
    game = grid_game(ROOM, (0.6, 0.4), (6.5, 3.5), 3, 5.0)
    assert data["value"] == pytest.approx(solve(game, "bruteforce").value, rel=1e-9)


@pytest.mark.parametrize("method", ["bruteforce", "alphabeta"])
def test_methods_agree(room, run_cli, method):
    args = ["solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5", "-T", "2", "-P", "3",
            "--json"]
    _, out, _ = run_cli(*args)
    _, out2, _ = run_cli(*args, "--method", method, "--order", "random", "--seed", "4")
    assert json.loads(out)["value"] == pytest.approx(json.loads(out2)["value"], rel=1e-9)


def test_budget_marks_answer_not_optimal(room, run_cli):
    code, out, err = run_cli("solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5",
                          "-T", "3", "-P", "3", "--json", "--max-nodes", "3")
    assert code == 0 and json.loads(out)["optimal"] is False
    assert "not proven optimal" in err


def test_text_output_and_picture(room, run_cli, tmp_path):
    png = tmp_path / "sol.png"
    code, out, _ = run_cli("solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5",
                        "-T", "2", "-P", "3", "-o", str(png), "--prune", "alphabeta,tt")
    assert code == 0 and "value" in out and "(optimal)" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--agent", "1.5,2.5"], "outside the free space"),
        (["-T", "0"], "at least 1"),
        (["--method", "magic"], "unknown method"),
        (["--prune", "alphabeta,psychic"], "unknown pruning rule"),
        (["--snap-tolerance", "0.01", "--agent", "0.7,0.7"], "snap tolerance"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(room, run_cli, extra, message):
    args = {"--agent": "0.5,0.5", "--guard": "6.5,3.5", "-T": "2", "-P": "1"}
    it = iter(extra)
    for flag in it:
        args[flag] = next(it)
    argv = ["solve", room] + [x for kv in args.items() for x in kv]
    code, _, err = run_cli(*argv)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("penalty", ["-1", "nan", "inf"])
def test_bad_penalty_is_one_line_exit_2(room, run_cli, penalty):
    code, _, err = run_cli("solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5",
                        "-T", "2", "-P", penalty)
    assert code == 2 and "penalty P" in err and len(err.strip().splitlines()) == 1


def test_disconnected_start_is_exit_2(tmp_path, run_cli):
    path = tmp_path / "split.txt"
    path.write_text("..#..\n..#..\n")
    code, _, err = run_cli("solve", str(path), "--agent", "0.5,0.5", "--guard", "4.5,0.5",
                        "-T", "2", "-P", "1")
    assert code == 2 and "different connected components" in err


def test_large_tree_without_budget_gets_a_note(room, run_cli, monkeypatch):
    monkeypatch.setattr("roadmap_stealth.search.limits.LARGE_TREE", 10)
    code, _, err = run_cli("solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5",
                        "-T", "2", "-P", "1")
    assert code == 0 and "full game tree has" in err
    _, _, err = run_cli("solve", room, "--agent", "0.5,0.5", "--guard", "6.5,3.5",
                     "-T", "2", "-P", "1", "--max-seconds", "5")
    assert "full game tree has" not in err


def test_goal_without_the_goal_reward_is_noted(run_cli):
    from roadmap_stealth.loaders import bundled_map

    grid = str(bundled_map("grid_10x10.txt"))
    base = ("solve", grid, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "2", "-P", "3",
            "--goal", "5.5,5.5")
    code, _, err = run_cli(*base)
    assert code == 0 and "is ignored: only the goal reward uses it" in err
    code, _, err = run_cli(*base, "--reward", "goal")
    assert code == 0 and "is ignored" not in err
