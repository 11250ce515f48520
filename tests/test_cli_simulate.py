"""The ``simulate`` command: JSON contract consistent with itself, pictures, errors, exit codes."""

import json

import pytest
from PIL import Image

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10.txt"))


def test_json_mission_is_consistent(run_cli):
    code, out, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                          "--steps", "4", "-H", "2", "-P", "5", "--guard-policy", "chase",
                          "--iterations", "300", "--seed", "1", "--json")
    assert code == 0
    data = json.loads(out)
    assert len(data["agent_path"]) == len(data["guard_path"]) == 5
    assert len(data["steps"]) == len(data["planning_seconds"]) == 4
    assert data["detections"] == sum(s["detected"] for s in data["steps"])
    assert data["detections_over_time"][-1] == data["detections"]
    assert data["area_over_time"][-1] == pytest.approx(data["area"])
    assert data["value"] == pytest.approx(data["area"] - 5 * data["detections"])
    assert data["area_over_time"] == sorted(data["area_over_time"])
    assert data["planner"] == "mcts" and data["guard_policy"] == "chase"


def test_same_seed_same_mission(run_cli):
    argv = ["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "3", "-H",
            "2", "-P", "1", "--guard-policy", "random", "--seed", "9", "--json"]
    first = json.loads(run_cli(*argv)[1])
    second = json.loads(run_cli(*argv)[1])
    assert first["agent_nodes"] == second["agent_nodes"]
    assert first["guard_nodes"] == second["guard_nodes"]


def test_gif_output_writes_animation_and_final_png(tmp_path, run_cli):
    out = tmp_path / "mission.gif"
    code, text, _ = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                         "--steps", "2", "-H", "1", "-P", "3", "--planner", "minimax",
                         "--guard-policy", "patrol", "--patrol", "9.5,9.5;0.5,9.5", "-o",
                         str(out))
    assert code == 0 and "wrote" in text
    with Image.open(out) as im:
        assert im.n_frames == 3
    assert (tmp_path / "mission.png").stat().st_size > 0


@pytest.mark.parametrize("extra", [
    ["--guard-policy", "ambush"],
    ["--steps", "0"],
    ["--planner", "minimax", "--iterations", "10"],
    ["-o", "mission.mp4"],
    ["--patrol", "1,2;x,y", "--guard-policy", "patrol"],
])
def test_bad_input_exits_2(extra, capsys, tmp_path):
    argv = ["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "2",
            "-H", "1", "-P", "1", *extra]
    if "-o" in extra:
        argv[argv.index("mission.mp4")] = str(tmp_path / "mission.mp4")
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2


def test_start_outside_free_space_is_one_line_error(run_cli):
    code, _, err = run_cli("simulate", GRID, "--agent", "2.5,7.5", "--guard", "9.5,9.5",
                        "--steps", "2", "-H", "1", "-P", "1")
    assert code == 2
    assert err.count("\n") == 1 and "agent" in err


@pytest.mark.parametrize("policy, noted", [("random", True), ("minimax", True),
                                           ("patrol", False), ("chase", False)])
def test_patrol_route_is_noted_when_the_guard_ignores_it(run_cli, policy, noted):
    code, _, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                           "--steps", "1", "-H", "1", "-P", "5", "--planner", "greedy",
                           "--guard-policy", policy, "--patrol", "1.5,1.5;8.5,8.5", "--json")
    assert code == 0
    assert ("--patrol is ignored" in err) is noted


def test_a_build_beyond_the_step_budget_is_announced_before_step_1(run_cli):
    """The mission's one game is built once, not held to the per-step budget: its estimate is
    a note before the first step, and the mission runs."""
    code, _, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                           "--steps", "2", "-H", "2", "-P", "5", "--max-seconds", "1e-6")
    assert code == 0
    lines = err.splitlines()
    first_note = next(i for i, line in enumerate(lines) if "building the game is estimated" in line)
    assert "once, before step 1" in lines[first_note] and "1e-06 s" in lines[first_note]
    assert first_note < next(i for i, line in enumerate(lines) if line.startswith("step   1"))
