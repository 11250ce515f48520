"""Online missions: totals agree with the per-step log and with geometry recomputed from scratch,
moves are legal, each guard policy does what it says, and the pictures are written."""

import functools

import networkx as nx
import pytest
import shapely
from PIL import Image

from roadmap_stealth.errors import InputError
from roadmap_stealth.game import build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import GUARD_POLICIES, MissionSpec, simulate
from roadmap_stealth.plotting.missions import animate_mission, plot_mission
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.testing import exact_values
from roadmap_stealth.visibility import sees, visibility_polygons


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


def check_log(plan, graph, mission, penalty):
    """Every total from the log, and every log entry from the geometry."""
    steps = mission.steps
    assert len(mission.agent_path) == len(mission.guard_path) == len(steps) + 1
    assert mission.detections == sum(s.detected for s in steps)
    assert [s.detections for s in steps] == [
        sum(x.detected for x in steps[: i + 1]) for i in range(len(steps))]
    assert mission.area == pytest.approx(steps[-1].area)
    assert mission.value == pytest.approx(mission.area - penalty * mission.detections)
    assert mission.planning_seconds == pytest.approx(sum(s.planning_seconds for s in steps))
    pos = [graph.nodes[v]["pos"] for v in sorted(graph.nodes)]
    polys = visibility_polygons(plan, [pos[v] for v in mission.agent_path])
    previous = mission.initial_area
    assert previous == pytest.approx(polys[0].area, rel=1e-9)
    for i, s in enumerate(steps, start=1):
        union = shapely.union_all(polys[: i + 1]).area
        assert s.area == pytest.approx(union, rel=1e-9, abs=1e-9)
        assert s.new_area == pytest.approx(s.area - previous, abs=1e-9)
        previous = s.area
        a, g = mission.agent_path[i], mission.guard_path[i]
        assert (s.agent, s.guard) == (a, g)
        assert s.detected == (a == g or sees(plan, pos[g], pos[a]))
        for path in (mission.agent_path, mission.guard_path):
            assert path[i] == path[i - 1] or graph.has_edge(path[i - 1], path[i])


@pytest.mark.parametrize("policy", GUARD_POLICIES)
def test_each_guard_policy_runs_and_the_log_adds_up(policy):
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), (9.5, 9.5), 6, 2, 5.0, planner="mcts", planner_options={"iterations": 300},
        guard_policy=policy, seed=3))
    check_log(plan, graph, mission, 5.0)
    data = mission.to_json()
    assert data["area_over_time"][-1] == pytest.approx(mission.area)
    assert data["detections_over_time"][-1] == mission.detections
    assert len(data["planning_seconds"]) == 6


def test_minimax_planner_replans_from_the_true_state_with_what_it_saw():
    """Each step's planned value is the exact value of the horizon-H game built from scratch
    at the true positions with the path so far as already visited."""
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (1.5, 6.5), (0.5, 7.5), 4, 2, 3.0, planner="minimax", guard_policy="random", seed=0))
    check_log(plan, graph, mission, 3.0)
    for t, step in enumerate(mission.steps):
        game = build_game(plan, graph, mission.agent_path[t], mission.guard_path[t], 2, 3.0,
                          visited=mission.agent_path[:t])
        assert step.planned_value == pytest.approx(solve(game, "minimax").value, abs=1e-9)
        assert step.planner_optimal


def test_minimax_guard_plays_an_optimal_reply():
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (4.5, 5.5), (6.5, 4.5), 1, 2, 10.0, planner="minimax", guard_policy="minimax"))
    game = build_game(plan, graph, mission.agent_path[0], mission.guard_path[0], 2, 10.0)

    v = exact_values(game)
    after_agent = game.apply(game.initial_state(), mission.agent_path[1])
    replies = {h: v(game.apply(after_agent, h)) for h in game.legal_moves(after_agent)}
    assert replies[mission.guard_path[1]] == pytest.approx(min(replies.values()), abs=1e-9)


def test_patrol_walks_shortest_paths_between_its_waypoints():
    plan, graph = small()
    route = [(9.5, 9.5), (0.5, 9.5), (9.5, 0.5)]
    mission = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), (9.5, 9.5), 12, 1, 1.0, planner="minimax", guard_policy="patrol", patrol=route))
    stops = mission.patrol_route
    assert len(stops) == 3
    leg = 0
    for g, g2 in zip(mission.guard_path, mission.guard_path[1:], strict=False):
        if g == stops[leg % 3]:
            leg += 1
        target = stops[leg % 3]
        d = nx.shortest_path_length(graph, g2, target)
        assert d == nx.shortest_path_length(graph, g, target) - 1


def test_chase_heads_for_the_last_sighting():
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (4.5, 4.5), (6.5, 4.5), 6, 1, 50.0, planner="minimax", guard_policy="chase"))
    pos = [graph.nodes[v]["pos"] for v in sorted(graph.nodes)]
    sightings = 0
    for t in range(6):
        g, a_next, g_next = mission.guard_path[t], mission.agent_path[t + 1], \
            mission.guard_path[t + 1]
        if g != a_next and sees(plan, pos[g], pos[a_next]):
            sightings += 1
            d = nx.shortest_path_length(graph, g, a_next)
            assert nx.shortest_path_length(graph, g_next, a_next) == d - 1
    assert sightings > 0


def test_random_guard_is_seeded():
    plan, graph = small()
    runs = [simulate(plan, graph, MissionSpec(
        (0.5, 0.5), (9.5, 9.5), 5, 1, 1.0, planner="minimax", guard_policy="random",
        seed=s)).guard_path for s in (4, 4, 5)]
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


@pytest.mark.parametrize("guard, policy, planner", [
    ((9.5, 9.5), "chase", "mcts"),
    ([(9.5, 9.5), (0.5, 9.5)], ["chase", "patrol"], "cautious"),  # every guard of a team
])
def test_gif_has_a_frame_per_step_and_png_is_written(tmp_path, guard, policy, planner):
    plan, graph = small()
    mission = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), guard, 3, 2, 5.0, planner=planner, planner_options={"iterations": 200},
        guard_policy=policy, seed=1))
    gif = animate_mission(plan, mission, tmp_path / "m.gif")
    png = plot_mission(plan, mission, tmp_path / "m.png")
    with Image.open(gif) as im:
        assert im.n_frames == 4
    with Image.open(png) as im:
        assert im.size[0] > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gif", "m.png"]  # no temp files


@pytest.mark.parametrize("kwargs", [{"steps": 0}, {"guard_policy": "ambush"},
                                    {"planner": "oracle"}])
def test_bad_mission_input_raises(kwargs):
    plan, graph = small()
    args = {"steps": 2, "guard_policy": "random", "planner": "minimax"} | kwargs
    with pytest.raises(InputError):
        simulate(plan, graph, MissionSpec(
            (0.5, 0.5), (9.5, 9.5), args["steps"], 1, 1.0, planner=args["planner"],
            guard_policy=args["guard_policy"]))


@pytest.mark.slow
@pytest.mark.parametrize("policy", GUARD_POLICIES)
def test_office_30_step_mission(policy, tmp_path):
    plan = load_plan(bundled_map("office.geojson"))
    graph = build_roadmap(plan, "grid")
    nodes = sorted(graph.nodes)
    a, g = graph.nodes[nodes[0]]["pos"], graph.nodes[nodes[-1]]["pos"]
    mission = simulate(plan, graph, MissionSpec(
        a, g, 30, 3, 5.0, planner="mcts", planner_options={"iterations": 2000}, guard_policy=policy,
        seed=0))
    check_log(plan, graph, mission, 5.0)
    animate_mission(plan, mission, tmp_path / "office.gif")
    with Image.open(tmp_path / "office.gif") as im:
        assert im.n_frames == 31
