"""``solve`` against a team of guards: ``--guard`` repeated, ``--guard-range`` once or per guard,
one path per guard in the text, the JSON, the GeoJSON, the picture and the page, and the errors
(a range count that fits neither, a solver that cannot read teams) as one line and exit 2."""

import functools
import json

import pytest

from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.testing import joint_minimax_value
from roadmap_stealth.visibility import sees

GRID = str(bundled_map("paper_25x15.txt"))
TEAM = ["--agent", "2,2", "--guard", "25,15", "--guard", "6,4", "-T", "2", "-P", "3",
        "--method", "bruteforce", "--no-policy"]
RANGES = ["--guard-range", "5", "--guard-range", "8"]


@functools.cache
def reference_game():
    """The same team game built by the library, to hold the command's answers against."""
    plan = load_plan(GRID)
    return build_game(plan, build_roadmap(plan, "grid"), (2, 2), [(25, 15), (6, 4)], 2, 3.0,
                      GameOptions(guard_range=(5.0, 8.0)))


def test_team_json_has_one_path_per_guard_and_the_joint_value(run_cli):
    code, out, err = run_cli("solve", GRID, *TEAM, *RANGES, "--json")
    assert code == 0, err
    data = json.loads(out)
    game = reference_game()
    assert data["value"] == pytest.approx(joint_minimax_value(game), rel=1e-9)
    assert "guard_path" not in data
    assert len(data["guard_paths"]) == len(data["guard_nodes"]) == 2
    for path, nodes, start in zip(data["guard_paths"], data["guard_nodes"], game.guard_starts,
                                  strict=True):
        assert len(path) == len(nodes) == 3 and nodes[0] == start
        assert path == [list(game.positions[v]) for v in nodes]
        steps = zip(nodes[:-1], nodes[1:], strict=True)
        assert all(v == u or game.graph.has_edge(u, v) for u, v in steps)
    # the play's detections, counted from the plan's own sight test with each guard's range
    agent = data["agent_nodes"]
    pos = game.positions
    detected = sum(any(a == g[t] or sees(game.build_info.plan, pos[g[t]], pos[a], range=r)
                       for g, r in zip(data["guard_nodes"], (5.0, 8.0), strict=True))
                   for t, a in enumerate(agent) if t > 0)
    assert data["detections"] == detected
    assert list(data["snapped"]) == ["agent", "guard 1", "guard 2"]
    assert data["snapped"]["guard 2"]["node"] == game.guard_starts[1]
    assert data["snapped"]["guard 1"]["requested"] == [25.0, 15.0]
    assert "guard 1 start (25, 15) snapped to node" in err
    assert "guard 2 start (6, 4) snapped to node" in err


def test_team_text_names_every_guard(run_cli):
    code, out, _ = run_cli("solve", GRID, *TEAM, "--guard-range", "6")
    assert code == 0
    lines = out.splitlines()
    assert [ln.split(" path:")[0] for ln in lines if " path:" in ln] == [
        "agent", "guard 1", "guard 2"]
    assert "guard path:" not in out


def test_one_range_serves_every_guard(run_cli):
    _, once, _ = run_cli("solve", GRID, *TEAM, "--guard-range", "6", "--json")
    _, twice, _ = run_cli("solve", GRID, *TEAM, "--guard-range", "6", "--guard-range", "6",
                          "--json")
    keep = ("value", "agent_nodes", "guard_nodes", "detections")
    assert {k: json.loads(once)[k] for k in keep} == {k: json.loads(twice)[k] for k in keep}


@pytest.mark.parametrize("ranges, guards", [(3, 2), (2, 1)])
def test_a_range_count_that_fits_neither_is_one_line(run_cli, ranges, guards, tmp_path):
    starts = ["--guard", "25,15", "--guard", "6,4"][: 2 * guards]
    out = tmp_path / "never.png"
    code, stdout, err = run_cli("solve", GRID, "--agent", "2,2", *starts, "-T", "2", "-P", "3",
                                "--method", "bruteforce",
                                *[a for r in range(ranges) for a in ("--guard-range", str(r + 3))],
                                "-o", str(out))
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1 and "snapped" not in err  # refused before the map is read
    assert (f"--guard-range: given {ranges} times for {guards} guard" in err
            and "once per guard, in --guard order" in err), err
    assert not out.exists()


def test_a_solver_without_teams_refuses_in_one_line(run_cli, monkeypatch):
    from roadmap_stealth.search import solver_class

    solver = solver_class("alphabeta")
    monkeypatch.setattr(solver, "supports_teams", False)  # as a solver that reads one guard
    code, out, err = run_cli("solve", GRID, "--agent", "2,2", "--guard", "25,15", "--guard",
                             "6,4", "-T", "2", "-P", "3", "--method", "alphabeta")
    assert code == 2 and out == ""
    assert err == (f"roadmap-stealth: error: --method: {solver.name} does not solve games "
                   "against a team of guards\n")  # before the map is read: no snapping notes


def test_team_geojson_picture_and_page(run_cli, tmp_path):
    png, page, geo = tmp_path / "team.png", tmp_path / "team.html", tmp_path / "team.geojson"
    code, _, err = run_cli("solve", GRID, *TEAM, *RANGES, "-o", str(png), "--geojson", str(geo))
    assert code == 0, err
    assert png.stat().st_size > 10_000
    features = json.loads(geo.read_text())["features"]
    guard_paths = [f for f in features if f["properties"]["kind"] == "guard path"]
    assert [f["properties"]["guard"] for f in guard_paths] == [1, 2]
    starts = [f["geometry"]["coordinates"] for f in features
              if f["properties"]["kind"] == "guard start"]
    game = reference_game()
    assert starts == [list(game.positions[g]) for g in game.guard_starts]
    code, _, err = run_cli("solve", GRID, *TEAM, *RANGES, "-o", str(page))
    assert code == 0, err
    html = page.read_text()
    scene = json.loads(html.split('id="scene-data">')[1].split("</script>")[0])
    assert [g["name"] for g in scene["guards"]] == ["guard 1", "guard 2"]
    assert all(r >= 0 for g in scene["guards"] for r in g["regions"])


def test_one_guard_keeps_its_keys(run_cli):
    code, out, _ = run_cli("solve", GRID, "--agent", "2,2", "--guard", "25,15", "-T", "2",
                           "-P", "3", "--json")
    data = json.loads(out)
    assert code == 0 and "guard_paths" not in data and len(data["guard_path"]) == 3
    assert all(isinstance(v, int) for v in data["guard_nodes"])
    assert data["guard_nodes"][0] == data["snapped"]["guard"]["node"]
    assert list(data["snapped"]) == ["agent", "guard"]
