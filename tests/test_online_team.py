"""Online missions against a team of guards: every guard follows its own policy from its own
node with its own sight, a step counts at most one detection (any guard's), the log agrees with
geometry recomputed from scratch, the minimax guards reply optimally together, and the planner
searches the game against the whole team."""

from __future__ import annotations

import functools
import json

import networkx as nx
import pytest
import shapely

from roadmap_stealth import online
from roadmap_stealth.errors import InputError, SolverError
from roadmap_stealth.game import build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import SOLVERS
from roadmap_stealth.search.bruteforce import BruteForceSolver
from roadmap_stealth.testing import exact_values, joint_minimax_value
from roadmap_stealth.visibility import sees, visibility_polygons

CORNERS = [(9.5, 9.5), (0.5, 9.5), (9.5, 0.5)]


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


def team_mission(policies, guards=None, steps=6, planner="cautious", horizon=2,
                 penalty=5.0, seed=3, **kwargs):
    plan, graph = small()
    guards = CORNERS[:len(policies)] if guards is None else guards
    return simulate(plan, graph, MissionSpec((0.5, 0.5), guards, steps, horizon,
                                             penalty, planner=planner, guard_policy=policies,
                                             seed=seed, **kwargs))


def check_team_log(mission, penalty=5.0):
    """Every total from the log, every log entry from the geometry, every move legal."""
    plan, graph = small()
    steps, paths = mission.steps, mission.guard_paths
    k = mission.team_size
    assert len(paths) == k and all(len(p) == len(steps) + 1 for p in paths)
    assert mission.guard_path == paths and len(mission.guard_positions) == k
    assert mission.detections == sum(s.detected for s in steps)
    assert mission.value == pytest.approx(mission.area - penalty * mission.detections)
    pos = [graph.nodes[v]["pos"] for v in sorted(graph.nodes)]
    polys = visibility_polygons(plan, [pos[v] for v in mission.agent_path])
    for i, s in enumerate(steps, start=1):
        assert s.area == pytest.approx(shapely.union_all(polys[: i + 1]).area, rel=1e-9)
        a = mission.agent_path[i]
        guards = tuple(p[i] for p in paths)
        assert (s.agent, s.guard) == (a, guards)
        by = tuple(j for j, g in enumerate(guards) if g == a or sees(plan, pos[g], pos[a]))
        assert s.detected_by == by and s.detected == bool(by)  # one detection, whoever saw
        for path in (mission.agent_path, *paths):
            assert path[i] == path[i - 1] or graph.has_edge(path[i - 1], path[i])
        for j, g in enumerate(guards):
            assert mission.guard_regions[j][i].equals(visibility_polygons(plan, [pos[g]])[0])


def test_team_mission_log_adds_up_and_its_json_has_a_path_per_guard():
    mission = team_mission(["chase", "random", "patrol"])
    check_team_log(mission)
    assert mission.guard_policies == ["chase", "random", "patrol"]
    data = json.loads(json.dumps(mission.to_json()))
    assert "guard_path" not in data and "guard_policy" not in data
    assert data["guard_nodes"] == mission.guard_paths
    assert [len(p) for p in data["guard_paths"]] == [7, 7, 7]
    assert data["guard_policies"] == ["chase", "random", "patrol"]
    assert data["patrol_routes"][0] and not data["patrol_routes"][1]
    for step, s in zip(data["steps"], mission.steps, strict=True):
        assert step["guards"] == list(s.guard) and "guard" not in step
        assert step["detected_by"] == [j + 1 for j in s.detected_by]


def test_every_guard_follows_its_own_policy():
    """Two patrols with their own routes from their own starts, a chase with its own sight."""
    _, graph = small()
    mission = team_mission(["patrol", "patrol"], steps=10)
    for route, path in zip(mission.patrol_route, mission.guard_paths, strict=True):
        assert route[0] == path[0] and len(route) == 4
        leg = 0
        for g, g2 in zip(path, path[1:], strict=False):
            if g == route[leg % 4]:
                leg += 1
            target = route[leg % 4]
            assert nx.shortest_path_length(graph, g2, target) == \
                nx.shortest_path_length(graph, g, target) - 1
    plan, _ = small()
    pos = [graph.nodes[v]["pos"] for v in sorted(graph.nodes)]
    chase = team_mission(["patrol", "chase"], guards=[(9.5, 9.5), (6.5, 2.5)], steps=6,
                         planner="greedy")
    sightings = 0
    path = chase.guard_paths[1]
    for t in range(6):
        g, a_next = path[t], chase.agent_path[t + 1]
        if g != a_next and sees(plan, pos[g], pos[a_next]):
            sightings += 1
            assert nx.shortest_path_length(graph, path[t + 1], a_next) == \
                nx.shortest_path_length(graph, g, a_next) - 1
    assert sightings > 0


def test_random_guards_are_seeded_and_one_policy_serves_every_guard():
    runs = [team_mission(["random"], guards=CORNERS[:2], seed=s, steps=5) for s in (4, 4, 5)]
    assert runs[0].guard_policies == ["random", "random"]
    assert runs[0].guard_paths == runs[1].guard_paths != runs[2].guard_paths
    plan, graph = small()
    spec = MissionSpec((0.5, 0.5), CORNERS[:2], 5, 2, 5.0, planner="cautious",
                       guard_policy="random", seed=4)
    assert simulate(plan, graph, spec).guard_paths == runs[0].guard_paths


def test_cautious_planner_avoids_every_guards_replies():
    plan, graph = small()
    mission = team_mission(["random", "random"], guards=[(4.5, 6.5), (6.5, 4.5)], steps=5)
    game = build_game(plan, graph, 0, [(4.5, 6.5), (6.5, 4.5)], 1, 5.0)
    for t in range(5):
        a = mission.agent_path[t]
        guards = [p[t] for p in mission.guard_paths]
        safe = [b for b in game.moves[a] if not any(
            game.guard_detect[j][h][b] for j, g in enumerate(guards) for h in game.moves[g])]
        if safe:
            assert mission.agent_path[t + 1] in safe


@pytest.mark.parametrize("policies, guards, message", [
    (["chase", "random", "patrol"], CORNERS[:2], "3 guard policies for 2 guards"),
    (["ambush"], CORNERS[:2], "unknown guard policy"),
])
def test_bad_team_policies_are_refused_when_the_spec_is_made(policies, guards, message):
    with pytest.raises(InputError, match=message):
        MissionSpec((0.5, 0.5), guards, 3, 1, 1.0, guard_policy=policies)


def test_minimax_planner_replans_against_the_team():
    """Each step's planned value is the joint brute-force value of the team game built from
    scratch at the true positions, with the path so far as already visited."""
    plan, graph = small()
    mission = team_mission(["random", "patrol"], guards=[(1.5, 6.5), (6.5, 4.5)], steps=3,
                           planner="minimax", penalty=3.0)
    check_team_log(mission, 3.0)
    for t, step in enumerate(mission.steps):
        game = build_game(plan, graph, mission.agent_path[t],
                          [graph.nodes[p[t]]["pos"] for p in mission.guard_paths], 2, 3.0,
                          visited=mission.agent_path[:t])
        assert step.planned_value == pytest.approx(joint_minimax_value(game), abs=1e-9)
        assert step.planner_optimal


@pytest.mark.parametrize("policies", [["minimax", "minimax"], ["patrol", "minimax"]])
def test_minimax_guards_reply_optimally_together(policies):
    """The minimax guards' joint reply (the other guards' moves as they were) is a lowest-value
    one among all their replies to the agent's move."""
    plan, graph = small()
    starts = [(4.5, 6.5), (6.5, 4.5)]
    mission = team_mission(policies, guards=starts, steps=1, planner="minimax", penalty=10.0)
    game = build_game(plan, graph, mission.agent_path[0], starts, 2, 10.0)
    value = exact_values(game)
    after = game.apply(game.initial_state(), mission.agent_path[1])
    played = [p[1] for p in mission.guard_paths]

    def joint(moves):
        state = after
        for move in moves:
            state = game.apply(state, move)
        return value(state)

    free = [j for j, p in enumerate(policies) if p == "minimax"]
    replies = []
    for h in game.legal_moves(after):
        for h2 in game.legal_moves(game.apply(after, h)):
            if all((h, h2)[j] == played[j] for j in range(2) if j not in free):
                replies.append(joint((h, h2)))
    assert joint(played) == pytest.approx(min(replies), abs=1e-9)


class OneGuardOnly(BruteForceSolver):
    """A solver that plays one guard only, as a new method might."""

    name = "minimax"
    supports_teams = False


@pytest.mark.parametrize("planner, policy", [("minimax", "random"), ("cautious", "minimax")])
def test_a_search_that_cannot_play_a_team_is_refused_before_step_1(monkeypatch, planner,
                                                                     policy):
    """The planner's and the minimax guard's searches, with a minimax solver for one guard."""
    monkeypatch.setitem(SOLVERS, "minimax", OneGuardOnly)
    started = []
    step = online._Mission.step
    monkeypatch.setattr(online._Mission, "step",
                        lambda *args: started.append(1) or step(*args))
    plan, graph = small()
    with pytest.raises(SolverError, match="minimax does not solve games against a team"):
        simulate(plan, graph, MissionSpec((0.5, 0.5), CORNERS[:2], 2, 1, 1.0, planner=planner,
                                          guard_policy=policy))
    assert not started  # refused up front, not at the first search


# ----- the command --------------------------------------------------------------------------
GRID = str(bundled_map("grid_10x10.txt"))
TEAM = ["--agent", "0.5,0.5", "--guard", "9.5,9.5", "--guard", "0.5,9.5", "-H", "2", "-P", "5"]


def test_command_runs_a_team_mission_with_a_policy_per_guard(run_cli, tmp_path):
    code, out, err = run_cli("simulate", GRID, *TEAM, "--steps", "3", "--guard-policy", "chase",
                             "--guard-policy", "patrol", "--iterations", "200", "--seed", "2",
                             "--json", "-o", str(tmp_path / "m.gif"),
                             "--geojson", str(tmp_path / "m.geojson"))
    assert code == 0, err
    data = json.loads(out)
    assert data["guard_policies"] == ["chase", "patrol"] and data["planner"] == "mcts"
    assert [len(p) for p in data["guard_nodes"]] == [4, 4] and len(data["guard_paths"]) == 2
    assert data["detections"] == sum(s["detected"] for s in data["steps"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.geojson", "m.gif", "m.png"]
    doc = json.loads((tmp_path / "m.geojson").read_text())
    assert sorted({f["properties"].get("guard") for f in doc["features"]} - {None}) == [1, 2]


def test_command_team_summary_names_every_policy(run_cli):
    code, out, err = run_cli("simulate", GRID, *TEAM, "--steps", "2", "--planner", "cautious",
                             "--guard-policy", "random")
    assert code == 0, err
    assert "(cautious planner, horizon 2, 2 guards: random, random)" in out


@pytest.mark.parametrize("extra, message", [
    (["--guard-policy", "chase", "--guard-policy", "patrol", "--guard-policy", "random"],
     "--guard-policy: given 3 times for 2 guards"),
    (["--guard-range", "1", "--guard-range", "2", "--guard-range", "3"],
     "--guard-range: given 3 times for 2 guards"),
])
def test_command_team_counts_are_checked_before_the_work(run_cli, tmp_path, extra, message):
    code, out, err = run_cli("simulate", GRID, *TEAM, "--steps", "2", *extra,
                             "-o", str(tmp_path / "m.gif"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert not list(tmp_path.iterdir())
