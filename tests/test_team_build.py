"""Building a game against a team of guards on a floor plan: every guard snapped and checked like
the one guard, one sight range for all or one per guard, the detection tables against the plan's
own sight test, and the bounded build's tables over every player's reach."""

import functools
import pickle

import networkx as nx
import numpy as np
import pytest
import shapely
from shapely.geometry import box

from roadmap_stealth.errors import GameError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.game import GameOptions, StealthGame, build_game
from roadmap_stealth.game.build import guard_start_list
from roadmap_stealth.game.team import TeamGame
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.testing import exact_values, joint_minimax_value
from roadmap_stealth.visibility import sees


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


@functools.cache
def paper():
    plan = load_plan(bundled_map("paper_25x15.txt"))
    return plan, build_roadmap(plan, "grid")


def test_guard_starts_read_a_pair_of_numbers_as_one_point():
    assert guard_start_list((3, 5)) == [(3, 5)]
    assert guard_start_list(7) == [7]
    assert guard_start_list(np.array([1.5, 2.5]))[0].tolist() == [1.5, 2.5]
    assert guard_start_list([(1, 2), (3, 4)]) == [(1, 2), (3, 4)]
    assert guard_start_list([(1, 2), 4, 9]) == [(1, 2), 4, 9]
    with pytest.raises(GameError, match="at least one guard"):
        guard_start_list([])


def test_one_guard_in_a_list_is_the_one_guard_game():
    plan, graph = small()
    alone = build_game(plan, graph, (0.5, 0.5), (9.5, 9.5), 3, 5.0, GameOptions(guard_range=4.0))
    listed = build_game(plan, graph, (0.5, 0.5), [(9.5, 9.5)], 3, 5.0,
                        GameOptions(guard_range=[4.0]))
    assert type(listed) is StealthGame and set(listed.build_info.snaps) == {"agent", "guard"}
    assert listed.guard_start == alone.guard_start
    assert np.array_equal(listed.detect_matrix, alone.detect_matrix)
    value = exact_values(listed)(listed.initial_state())
    assert value == exact_values(alone)(alone.initial_state())


def test_a_team_snaps_every_guard_and_sees_with_each_guards_range():
    plan, graph = small()
    starts = [(9.5, 9.5), (0.5, 9.4), (9.5, 0.5)]
    options = GameOptions(guard_range=[3.0, 6.0, 3.0])
    team = build_game(plan, graph, (4.5, 4.5), starts, 2, 2.0, options)
    assert isinstance(team, TeamGame) and team.team_size == 3
    info = team.build_info
    assert list(info.snaps) == ["agent", "guard 1", "guard 2", "guard 3"]
    for i, where in enumerate(starts):
        alone = build_game(plan, graph, (4.5, 4.5), where, 2, 2.0)
        assert info.snaps[f"guard {i + 1}"] == alone.build_info.snaps["guard"]
        assert team.guard_starts[i] == alone.guard_start
    # equal ranges: one kind, one table object; guard 2's range is its own
    assert team.guard_kinds == (0, 1, 0)
    assert team.guard_detect[0] is team.guard_detect[2]
    full = team.full_detections() if team.sighted is not None else None
    if full is not None:
        assert full[0] is full[2] and full[0] is not full[1]
    # each table against the plan's own sight test, on pairs of sighted nodes
    rng = np.random.default_rng(3)
    nodes = sorted(team.sighted) if team.sighted is not None else list(range(team.n))
    pos = team.positions
    for g, a in rng.choice(nodes, size=(60, 2)):
        for i, reach in enumerate((3.0, 6.0, 3.0)):
            expected = g == a or sees(plan, pos[g], pos[a], range=reach)
            assert bool(team.guard_detect[i][g][a]) == expected, (i, g, a)
    assert info.estimate.sizes["detection_tables"] == 2


def test_the_bounded_build_covers_the_agent_and_every_guard():
    plan, graph = paper()
    team = build_game(plan, graph, (2, 2), [(25, 15), (13, 2)], 2, 3.0)
    assert team.sighted is not None
    reach = set()
    for start in (team.agent_start, *team.guard_starts):
        reach |= set(nx.single_source_shortest_path_length(team.graph, start, cutoff=2))
    assert team.sighted == frozenset(reach)
    # a game from starts beyond that reach computes every guard's whole table, once
    far = team.with_starts(agent=team.guard_starts[0], guard=[team.agent_start, 100])
    assert far.sighted is None and far.guard_detect[0] is far.guard_detect[1]
    whole = team.full_detections()
    eye = np.eye(team.n, dtype=bool)
    assert np.array_equal(far.kind_detect_matrix[0], np.asarray(whole[0]) | eye)
    # the team game pickles whole (sweep workers), tables and all
    again = pickle.loads(pickle.dumps(team))
    assert again.guard_starts == team.guard_starts and again.guard_kinds == team.guard_kinds


def test_a_built_team_game_has_the_joint_minimax_value():
    plan, graph = small()
    team = build_game(plan, graph, (4.5, 4.5), [(9.5, 9.5), (0.5, 9.4)], 2, 2.0,
                      GameOptions(guard_range=[3.0, 5.0]))
    assert exact_values(team)(team.initial_state()) == pytest.approx(joint_minimax_value(team))


def test_guard_range_count_and_values_are_checked():
    plan, graph = small()
    with pytest.raises(GameError, match="3 guard ranges for 2 guards") as caught:
        build_game(plan, graph, (0.5, 0.5), [(9.5, 9.5), (0.5, 9.4)], 2, 1.0,
                   GameOptions(guard_range=(1.0, 2.0, 3.0)))
    assert caught.value.source == "guard_range"
    with pytest.raises(GameError, match="2 guard ranges for 1 guard:"):
        build_game(plan, graph, (0.5, 0.5), (9.5, 9.5), 2, 1.0,
                   GameOptions(guard_range=(1.0, 2.0)))
    with pytest.raises(GameError, match="guard_range must be a positive"):
        GameOptions(guard_range=[2.0, -1.0])
    with pytest.raises(GameError, match="guard_range must be a range"):
        GameOptions(guard_range=[])
    assert GameOptions(guard_range=[2, 3]).guard_range == (2, 3)  # frozen, hashable
    hash(GameOptions(guard_range=[2, 3]))


def test_every_guard_must_reach_the_agent():
    room = FloorPlan(box(0, 0, 10, 4))
    graph = nx.Graph()
    graph.add_nodes_from([(0, {"pos": (1.0, 2.0)}), (1, {"pos": (2.0, 2.0)}),
                          (2, {"pos": (8.0, 2.0)}), (3, {"pos": (9.0, 2.0)})])
    graph.add_edges_from([(0, 1), (2, 3)])
    with pytest.raises(GameError, match="agent and guard 2 start in one connected piece"):
        build_game(room, graph, (1.0, 2.0), [(2.0, 2.0), (9.0, 2.0)], 2, 1.0)
    apart = FloorPlan(shapely.union_all([box(0, 0, 4, 4), box(6, 0, 10, 4)]))
    with pytest.raises(GameError, match="agent and guard 2 start in different connected"):
        build_game(apart, graph, (1.0, 2.0), [(2.0, 2.0), (9.0, 2.0)], 2, 1.0,
                   options=GameOptions(snap_tolerance=5.0))
    team = build_game(room, graph, (1.0, 2.0), [(2.0, 2.0), (9.0, 2.0)], 2, 1.0,
                      options=GameOptions(allow_disconnected=True))
    assert team.guard_starts == (1, 3)


def test_bad_guard_starts_name_the_guard():
    plan, graph = small()
    with pytest.raises(GameError, match="guard 2 start .* is outside the free space"):
        build_game(plan, graph, (0.5, 0.5), [(9.5, 9.5), (2.5, 2.5)], 2, 1.0)
    with pytest.raises(GameError, match="guard 1 start node 999 is not in the graph"):
        build_game(plan, graph, (0.5, 0.5), [999, (9.5, 9.5)], 2, 1.0)
