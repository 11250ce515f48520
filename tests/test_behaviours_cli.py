"""``solve --guard-behaviour / --patrol / --alert``: the expected value on a floor plan, what
the user reads, and one clear line for options that do not fit together."""

from __future__ import annotations

import json

import pytest

from roadmap_stealth.game.behaviours import Adversary, Patrol, RandomWalk, with_behaviours
from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.search import solve
from roadmap_stealth.testing import expectimax_value

ROOM = """\
.......
.##..#.
.......
...#...
"""
START = ("--agent", "0.6,0.4", "--guard", "6.5,3.5", "-T", "3", "-P", "5")


@pytest.fixture()
def room(tmp_path):
    path = tmp_path / "room.txt"
    path.write_text(ROOM)
    return str(path)


def test_random_guard_gives_the_library_expected_value(room, run_cli):
    code, out, err = run_cli("solve", room, *START, "--guard-behaviour", "random", "--json")
    assert code == 0, err
    data = json.loads(out)
    game = with_behaviours(grid_game(ROOM, (0.6, 0.4), (6.5, 3.5), 3, 5.0), RandomWalk())
    assert data["value"] == pytest.approx(expectimax_value(game), abs=1e-9)
    assert data["optimal"] is True and data["method"] == "expectimax"
    assert data["guard_behaviours"] == ["random"]
    for key in ("expected_area", "expected_detections", "detection_probability"):
        assert key in data["stats"]


def test_alert_patrol_reads_its_route_and_prints_the_expectations(room, run_cli):
    code, out, err = run_cli("solve", room, *START, "--guard-behaviour", "patrol",
                             "--patrol", "6.5,3.5;0.5,3.5", "--alert")
    assert code == 0, err
    assert "expected value" in out and "probability of at least one detection" in out
    assert "most likely line" in out
    base = grid_game(ROOM, (0.6, 0.4), (6.5, 3.5), 3, 5.0)
    route = (base.guard_start, _node_at(base, (0.5, 3.5)))
    game = with_behaviours(base, Patrol(route, alert=True))
    value = solve(game, "minimax").value
    assert f"value {value:.6f} (optimal)" in out


@pytest.mark.parametrize(("extra", "message"), [
    (("--guard-behaviour", "patrol"), "--patrol: give one route per patrolling guard (1), got 0"),
    (("--guard-behaviour", "random", "--patrol", "1,1"),
     "--patrol: give one route per patrolling guard (0), got 1"),
    (("--guard-behaviour", "random", "--guard-behaviour", "patrol"),
     "--guard-behaviour: give one behaviour for every guard or one per guard (1), got 2"),
    (("--alert",), "--alert: only a guard with a behaviour"),
    (("--guard-behaviour", "random", "--method", "alphabeta"),
     "--method: method alphabeta does not solve games with guard behaviours"),
    (("--guard-behaviour", "patrol", "--patrol", "0.5,0.5;40,40"), "outside the free space"),
])
def test_options_that_do_not_fit_are_one_line_and_exit_2(room, run_cli, extra, message):
    code, out, err = run_cli("solve", room, *START, *extra)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_one_behaviour_per_guard_in_guard_order(room, run_cli):
    code, out, err = run_cli("solve", "--json", room, "--agent", "0.6,0.4", "--guard", "6.5,3.5",
                             "--guard", "0.5,3.5", "-T", "2", "-P", "5",
                             "--guard-behaviour", "adversary", "--guard-behaviour", "patrol",
                             "--patrol", "0.5,3.5;3.5,3.5")
    assert code == 0, err
    data = json.loads(out)
    assert data["guard_behaviours"] == ["adversary", "patrol"]
    assert len(data["guard_paths"]) == 2 and len(data["patrol_routes"]) == 1
    base = grid_game(ROOM, (0.6, 0.4), [(6.5, 3.5), (0.5, 3.5)], 2, 5.0)
    route = [_node_at(base, (0.5, 3.5)), _node_at(base, (3.5, 3.5))]
    game = with_behaviours(base, [Adversary(), Patrol(route)])
    assert data["value"] == pytest.approx(expectimax_value(game), abs=1e-9)


def _node_at(game, point):
    return min(range(game.n), key=lambda v: (game.positions[v][0] - point[0]) ** 2
               + (game.positions[v][1] - point[1]) ** 2)
