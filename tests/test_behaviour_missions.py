"""Missions against guards with behaviours (docs/semantics.md "Guards with behaviours"): the
true guards follow their behaviours, seeded; the agent plans against them (exact expectimax)
or against the worst case; the old ``--guard-policy`` spellings are unchanged."""

from __future__ import annotations

import functools
import json

import pytest

from roadmap_stealth.game import build_game
from roadmap_stealth.game.behaviours import Patrol, RandomWalk, with_behaviours
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.testing import expectimax_value, without_times

GRID = str(bundled_map("grid_10x10.txt"))


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


def test_same_seed_same_mission_against_behaving_guards():
    plan, graph = small()
    spec = MissionSpec((0.5, 0.5), [(9.5, 9.5), (0.5, 9.5)], 6, 2, 5.0, planner="minimax",
                       behaviours=[RandomWalk(alert=True), Patrol(((5.5, 5.5), (9.5, 0.5)))],
                       seed=11)
    runs = [without_times(simulate(plan, graph, spec).to_json()) for _ in range(2)]
    assert runs[0] == runs[1]
    assert runs[0]["plan_against"] == "behaviour"
    assert runs[0]["guard_policies"] == ["random (alert)", "patrol"]
    assert len(runs[0]["detected_by"]) == 6


def test_a_random_guard_moves_by_the_mission_stream_and_legally():
    """Different seeds give different walks somewhere; every move is a legal one."""
    plan, graph = small()
    paths = set()
    for seed in range(4):
        mission = simulate(plan, graph, MissionSpec(
            (0.5, 0.5), (9.5, 9.5), 5, 2, 5.0, planner="greedy", behaviours=RandomWalk(),
            seed=seed))
        path = mission.guard_path
        assert all(a == b or graph.has_edge(a, b) for a, b in zip(path, path[1:], strict=False))
        paths.add(tuple(path))
    assert len(paths) > 1


@pytest.mark.parametrize("behaviour", [RandomWalk(), RandomWalk(alert=True)])
def test_the_plan_against_the_behaviour_is_exact_expectimax(behaviour):
    """Each step's planned value is the brute-force expected value of the horizon-H game
    rebuilt from scratch at the true positions (what was seen counts as seen; a random walker
    that has not detected the agent yet carries no memory that matters)."""
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (1.5, 6.5), (4.5, 7.5), 4, 2, 3.0, planner="minimax", behaviours=behaviour, seed=2))
    for t, step in enumerate(mission.steps):
        if behaviour.alert and any(s.detected for s in mission.steps[:t]):
            break  # the guard's chase is memory the rebuilt game would not have
        game = with_behaviours(build_game(
            plan, graph, mission.agent_path[t], mission.guard_path[t], 2, 3.0,
            visited=mission.agent_path[:t]), behaviour)
        assert step.planned_value == pytest.approx(expectimax_value(game), abs=1e-9)
        assert step.planner_optimal


def test_planning_against_the_adversary_plays_the_minimax_plan():
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (1.5, 6.5), (4.5, 7.5), 3, 2, 3.0, planner="minimax", behaviours=RandomWalk(),
        plan_against="adversary", seed=2))
    for t, step in enumerate(mission.steps):
        game = build_game(plan, graph, mission.agent_path[t], mission.guard_path[t], 2, 3.0,
                          visited=mission.agent_path[:t])
        assert step.planned_value == pytest.approx(solve(game, "minimax").value, abs=1e-9)
    assert mission.to_json()["plan_against"] == "adversary"


#: main's answers before guard behaviours existed (agent nodes, guard nodes, detections over
#: time, area, the JSON keys), for ``simulate GRID --agent 0.5,0.5 --guard 9.5,9.5 --steps 5
#: -H 2 -P 5 --planner minimax --patrol "5.5,5.5;9.5,0.5" --seed 3 --guard-policy X``
KEYS = ["agent_nodes", "agent_path", "area", "area_model", "area_over_time", "detections",
        "detections_over_time", "guard_nodes", "guard_path", "guard_policy", "horizon",
        "initial_area", "notes", "patrol_route", "penalty", "planner", "planning_seconds",
        "planning_seconds_total", "seconds", "steps", "value", "written"]
OLD = {
    "random": ([79, 80, 81, 82, 83, 84], [9, 19, 19, 19, 19, 19], [0, 0, 0, 0, 0, 0], 62.197436),
    "patrol": ([79, 80, 81, 82, 83, 73], [9, 8, 7, 6, 5, 15], [0, 0, 0, 0, 0, 0], 46.019658),
    "chase": ([79, 80, 81, 82, 83, 73], [9, 8, 7, 6, 5, 15], [0, 0, 0, 0, 0, 0], 46.019658),
    "minimax": ([79, 80, 81, 82, 83, 73], [9, 9, 9, 8, 7, 7], [0, 0, 0, 0, 1, 1], 46.019658),
}


@pytest.mark.parametrize("policy", sorted(OLD))
def test_old_guard_policy_spellings_are_unchanged(policy, run_cli):
    argv = ["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "5",
            "-H", "2", "-P", "5", "--planner", "minimax", "--patrol", "5.5,5.5;9.5,0.5",
            "--seed", "3", "--guard-policy", policy]
    code, out, _ = run_cli(*argv, "--json")
    assert code == 0
    data = json.loads(out)
    agent, guard, detections, area = OLD[policy]
    assert sorted(data) == KEYS
    assert (data["agent_nodes"], data["guard_nodes"], data["detections_over_time"]) == (
        agent, guard, detections)
    assert data["area"] == pytest.approx(area, abs=1e-6)
    code, text, _ = run_cli(*argv)
    assert text.startswith(f"mission of 5 steps (minimax planner, horizon 2, {policy} guard): "
                           f"area seen {area:.3f}, detections {detections[-1]}, value "
                           f"{area - 5 * detections[-1]:.3f}, planning ")


def test_the_text_names_the_plan_and_the_detecting_guard(run_cli):
    code, text, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                              "--guard", "0.5,9.5", "--steps", "4", "-H", "2", "-P", "5",
                              "--planner", "minimax", "--guard-behaviour", "random",
                              "--guard-behaviour", "patrol", "--patrol", "5.5,5.5;9.5,0.5",
                              "--alert", "--plan-against", "adversary", "--seed", "3")
    assert code == 0
    assert "2 guards: random (alert), patrol (alert), planned against the adversary" in text
    assert all("by guard" in line for line in err.splitlines() if "DETECTED" in line)


BASE = ["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "3", "-H",
        "2", "-P", "5"]


@pytest.mark.parametrize("extra, names", [
    (["--guard-behaviour", "random", "--guard-policy", "random"], "--guard-behaviour"),
    (["--alert"], "--alert"),
    (["--plan-against", "adversary"], "--plan-against"),
    (["--guard-policy", "patrol", "--patrol", "1.5,1.5", "--patrol", "2.5,2.5"], "--patrol"),
    (["--guard-behaviour", "random", "--reuse"], "--reuse"),  # no reuse through chance
    (["--guard-behaviour", "patrol"], "--patrol"),  # a patrol without its route
    (["--guard-behaviour", "random", "--guard-behaviour", "random"], "--guard-behaviour"),
])
def test_bad_combinations_are_one_line_errors(extra, names, run_cli):
    code, out, err = run_cli(*BASE, *extra)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and "Traceback" not in err


def test_pictures_draw_each_patrolling_guards_route(tmp_path):
    import matplotlib.pyplot as plt

    from roadmap_stealth.plotting.missions import draw_mission_frame, plot_mission

    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), [(9.5, 9.5), (0.5, 9.5)], 3, 2, 5.0, planner="minimax",
        behaviours=[RandomWalk(), Patrol(((5.5, 5.5), (9.5, 0.5)), alert=True)], seed=1))
    fig, ax = plt.subplots()
    draw_mission_frame(ax, plan, mission, 3)
    dotted = [line for line in ax.get_lines() if line.get_linestyle() == ":"]
    plt.close(fig)
    assert len(dotted) == 1  # the patroller's; the random walker has no route
    route = [graph.nodes[v]["pos"] for v in mission.patrol_route[1]]
    assert [tuple(p) for p in dotted[0].get_xydata()[:-1]] == [tuple(p) for p in route]
    assert plot_mission(plan, mission, tmp_path / "m.png")
