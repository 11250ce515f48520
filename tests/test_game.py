"""The game: exact seen areas from the arrangement, semantics, bounds, rewards, input errors."""

import math

import networkx as nx
import numpy as np
import pytest
import shapely
from conftest import VisitedNodesReward
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from roadmap_stealth import solve
from roadmap_stealth.errors import GameError, RoadmapStealthError
from roadmap_stealth.game import (
    GameOptions,
    PolygonCover,
    StealthGame,
    build_arrangement,
    build_game,
)
from roadmap_stealth.game.instances import grid_game, random_graph_game
from roadmap_stealth.game.rewards import GoalReward
from roadmap_stealth.loaders import plan_from_ascii
from roadmap_stealth.roadmaps import grid_graph
from roadmap_stealth.testing import exact_values

ROOM = """\
......
.##...
......
...#..
"""


def _random_polygon(rng) -> Polygon:
    """A random star-shaped polygon (possibly unioned with a box), like a visibility polygon."""
    cx, cy = rng.uniform(2, 8, 2)
    k = int(rng.integers(3, 9))
    angles = np.sort(rng.uniform(0, 2 * math.pi, k))
    radii = rng.uniform(0.5, 4, k)
    poly = Polygon(np.c_[cx + radii * np.cos(angles), cy + radii * np.sin(angles)])
    poly = shapely.make_valid(poly)
    if rng.random() < 0.5:
        x0, y0 = rng.uniform(0, 8, 2)
        poly = shapely.union(poly, box(x0, y0, x0 + rng.uniform(0.2, 3), y0 + 2))
    return shapely.union_all([g for g in shapely.get_parts(poly) if g.area > 0])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 12))
def test_arrangement_area_matches_shapely_union(seed, count):
    rng = np.random.default_rng(seed)
    polys = [_random_polygon(rng) for _ in range(count)]
    arr = build_arrangement(polys)
    for _ in range(5):
        subset = [i for i in range(count) if rng.random() < 0.5] or [0]
        exact = shapely.union_all([polys[i] for i in subset]).area
        got = arr.area(arr.union_bits(subset))
        assert got == pytest.approx(exact, rel=1e-9, abs=1e-12)
        assert arr.area_upper(arr.union_bits(subset)) >= got


def test_arrangement_on_real_visibility_polygons():
    game = grid_game(ROOM, (0.5, 0.5), (5.5, 3.5), 2, 1.0)
    rng = np.random.default_rng(3)
    reach = game.agent_reachable
    for _ in range(10):
        subset = [v for v in reach if rng.random() < 0.5] or [reach[0]]
        exact = shapely.union_all([game.polygons[v] for v in subset]).area
        assert game.seen_area(subset) == pytest.approx(exact, rel=1e-9)


def test_missing_polygons_and_empty_input():
    arr = build_arrangement([None, box(0, 0, 1, 1), None])
    assert arr.node_bits[0] == 0 and arr.area(arr.node_bits[1]) == pytest.approx(1.0)
    assert build_arrangement([]).n_regions == 0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3), st.booleans(), st.booleans())
def test_bounds_are_admissible(seed, horizon, tight, evasion):
    """bounds(state) brackets the true minimax value at every state along random plays."""
    game = random_graph_game(seed, n=6, horizon=horizon)
    rng = np.random.default_rng(seed)
    exact = exact_values(game)
    state = game.initial_state()
    while not game.is_terminal(state):
        lo, hi = game.bounds(state, tight=tight, evasion=evasion)
        true = exact(state)
        assert lo <= true + 1e-9 and true <= hi + 1e-9
        moves = game.legal_moves(state)
        state = game.apply(state, moves[int(rng.integers(len(moves)))])


def test_forced_detections_match_brute_force_hide_and_seek():
    game = random_graph_game(5, n=6, horizon=3, detect_density=0.4)

    def hide(k, a, g):  # agent to move, minimises detections; guard maximises
        if k == 0:
            return 0
        return min(max(game.detect[g2][a2] + hide(k - 1, a2, g2) for g2 in game.moves[g])
                   for a2 in game.moves[a])

    for k in range(4):
        for a in range(game.n):
            for g in range(game.n):
                assert game.forced_detections(k, a, g, 0) == hide(k, a, g)


def test_step_semantics_detection_after_guard_move():
    graph = nx.path_graph(3)
    det = np.zeros((3, 3), bool)  # only same-node detection
    cells = [box(i, 0, i + 1, 1) for i in range(3)]
    game = StealthGame(graph, det, 0, 2, 2, 10.0, visibility=PolygonCover(cells))
    # agent 0 -> 1, guard 2 -> 1: detected at step 1; then agent stays 1, guard 1: detected again
    value, dets = game.play_value([0, 1, 1], [2, 1, 1])
    assert dets == 2 and value == pytest.approx(2.0 - 20.0)
    # at t = 0 the guard may share the start node: not counted
    game2 = StealthGame(graph, det, 1, 1, 1, 10.0, visibility=PolygonCover(cells))
    assert game2.play_value([1, 0], [1, 2]) == (pytest.approx(2.0), 0)


def test_no_stay_option_removes_self_moves():
    game = random_graph_game(1, n=5, allow_stay=False)
    assert all(v not in game.moves[v] for v in range(game.n))
    game = random_graph_game(1, n=5)
    assert all(game.moves[v][0] == v for v in range(game.n))


def test_building_on_a_plan_snaps_and_reports():
    game = grid_game(ROOM, (0.6, 0.4), (5.4, 3.6), 2, 3.0)
    assert game.build_info.snaps["agent"].distance == pytest.approx(math.hypot(0.1, 0.1))
    assert game.positions[game.agent_start] == (0.5, 0.5)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"agent": (1.5, 2.5)}, "outside the free space"),
        ({"horizon": 0}, "at least 1"),
        ({"penalty": -1}, ">= 0"),
        ({"penalty": math.nan}, "finite"),
        ({"agent": (0.5, 0.5), "snap_tolerance": 0.01, "guard": (5.2, 3.2)}, "snap tolerance"),
        ({"agent_range": -2.0}, "positive"),
    ],
)
def test_building_on_a_plan_rejects_bad_input(kwargs, message):
    args = {"agent": (0.5, 0.5), "guard": (5.5, 3.5), "horizon": 2, "penalty": 1.0}
    args.update(kwargs)
    with pytest.raises(GameError, match=message):
        grid_game(ROOM, args.pop("agent"), args.pop("guard"), args.pop("horizon"),
                  args.pop("penalty"), **args)


def test_disconnected_starts_are_refused():
    from roadmap_stealth.loaders.grid_text import plan_from_ascii
    from roadmap_stealth.roadmaps import grid_graph

    plan = plan_from_ascii("..#..\n..#..\n")
    graph = grid_graph(plan)
    with pytest.raises(GameError, match="different connected components"):
        build_game(plan, graph, (0.5, 0.5), (4.5, 0.5), 2, 1.0)
    game = build_game(plan, graph, (0.5, 0.5), (4.5, 0.5), 2, 1.0,
                      GameOptions(allow_disconnected=True))
    assert game.n == 8


def test_goal_reward_grows_towards_goal_and_bounds_hold():
    graph = nx.path_graph(5)
    for v in graph:
        graph.nodes[v]["pos"] = (float(v), 0.0)
    reward = GoalReward([4.0, 3.0, 2.0, 1.0, 0.0], weight=10.0)
    game = StealthGame(graph, np.zeros((5, 5), bool), 0, 4, 3, 0.0, reward=reward)
    assert reward.value(reward.initial(0)) == 0.0
    assert reward.value(reward.advance(reward.initial(0), 4)) == 10.0
    state = game.initial_state()
    lo, hi = game.bounds(state)
    assert lo <= exact_values(game)(state) <= hi
    assert exact_values(game)(state) == pytest.approx(7.5)  # 3 steps reach node 3 (d = 1)


def test_user_reward_model_is_accepted_and_bad_one_refused():
    graph = nx.cycle_graph(4)
    reward = VisitedNodesReward()  # the number of distinct nodes visited
    game = StealthGame(graph, np.zeros((4, 4), bool), 0, 2, 2, 5.0, reward=reward)
    # the guard waits opposite: moving towards it is caught, so the agent stays (1 node)
    assert exact_values(game)(game.initial_state()) == pytest.approx(1.0)
    with pytest.raises(GameError, match="no initial"):
        StealthGame(graph, np.zeros((4, 4), bool), 0, 2, 2, 5.0, reward=object())


def test_visited_nodes_count_as_already_seen():
    game = random_graph_game(8, n=6, horizon=2)
    other = next(v for v in range(game.n) if v != game.agent_start)
    fresh = StealthGame(game.graph, game.detect_matrix, game.agent_start, game.guard_start, 2,
                        game.penalty, visibility=PolygonCover(game.polygons), visited=[other])
    state = fresh.initial_state()
    assert fresh.returns(state) == pytest.approx(
        shapely.union_all([game.polygons[game.agent_start], game.polygons[other]]).area
    )
    with pytest.raises(GameError, match="visited node"):
        StealthGame(game.graph, game.detect_matrix, 0, 1, 2, 1.0,
                    visibility=PolygonCover(game.polygons), visited=[99])


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6))
def test_fast_wall_arrangement_matches_shapely_on_random_grids(seed):
    """The window-edge path (walls given) agrees with the plain overlay and with shapely."""
    from roadmap_stealth import visibility
    from roadmap_stealth.loaders.grid_text import plan_from_array

    rng = np.random.default_rng(seed)
    cells = rng.random((5, 7)) > 0.25
    cells[0, 0] = True
    try:
        plan = plan_from_array(cells)
    except RoadmapStealthError:  # a random grid may be unusable: nothing to compare
        plan = None
    assume(plan is not None)
    part = plan.polygons[0]
    pts = [(c + 0.5, 5 - r - 0.5) for r in range(5) for c in range(7)
           if cells[r, c] and part.covers(shapely.Point(c + 0.5, 5 - r - 0.5))]
    polys = visibility.visibility_polygons(plan, pts)
    fast = build_arrangement(polys, walls=plan.free.boundary)
    plain = build_arrangement(polys)
    for _ in range(4):
        subset = [i for i in range(len(polys)) if rng.random() < 0.4] or [0]
        exact = shapely.union_all([polys[i] for i in subset]).area
        assert fast.area(fast.union_bits(subset)) == pytest.approx(exact, rel=1e-9)
        assert plain.area(plain.union_bits(subset)) == pytest.approx(exact, rel=1e-9)


def test_isolated_nodes_only_matter_for_a_start_without_staying():
    graph = nx.path_graph(3)
    graph.add_node(3)
    polys = [box(i, 0, i + 1, 1) for i in range(4)]
    det = np.zeros((4, 4), bool)
    game = StealthGame(graph, det, 0, 2, 2, 1.0, visibility=PolygonCover(polys), allow_stay=False)
    assert game.moves[3] == ()
    with pytest.raises(GameError, match="no legal move"):
        StealthGame(graph, det, 3, 2, 2, 1.0, visibility=PolygonCover(polys), allow_stay=False)


def test_building_on_a_plan_rejects_graphs_without_usable_positions():
    from roadmap_stealth.errors import GraphError
    from roadmap_stealth.loaders.grid_text import plan_from_ascii

    plan = plan_from_ascii(ROOM)
    graph = nx.path_graph(3)
    with pytest.raises(GraphError, match="no 'pos'"):
        build_game(plan, graph, 0, 2, 2, 1.0)
    for v in graph:
        graph.nodes[v]["pos"] = (float(v) + 0.5, math.nan)
    with pytest.raises(GraphError, match="finite"):
        build_game(plan, graph, 0, 2, 2, 1.0)


ROOMS = "....#...\n....#...\n........\n....#...\n"


def test_labels_added_in_reverse_order_give_the_same_game():
    plan = plan_from_ascii(ROOMS)
    graph = grid_graph(plan)
    reverse = nx.Graph()
    for v in reversed(list(graph.nodes)):
        reverse.add_node(v, **graph.nodes[v])
    reverse.add_edges_from(graph.edges)
    args = {"agent": (0.5, 0.5), "guard": (7.5, 3.5), "horizon": 3, "penalty": 2.0}
    a = solve(build_game(plan, graph, **args))
    b = solve(build_game(plan, reverse, **args))
    assert b.value == pytest.approx(a.value, rel=1e-12)
    assert b.agent_path == a.agent_path
