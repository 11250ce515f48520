"""Start points snap to the nearest graph node in sight, never through a wall."""

import networkx as nx
import pytest
from shapely.geometry import box

from roadmap_stealth import FloorPlan, GameError
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap


def two_rooms() -> FloorPlan:
    """Two 4 x 4 rooms side by side, a 0.2-thick wall between them, a door at the top."""
    free = box(0, 0, 8.2, 4).difference(box(4, 0, 4.2, 3))
    return FloorPlan(free=free)


def graph_with(points) -> nx.Graph:
    g = nx.Graph()
    for i, p in enumerate(points):
        g.add_node(i, pos=p)
    g.add_edges_from((i, i + 1) for i in range(len(points) - 1))
    return g


def test_snap_skips_a_nearer_node_behind_a_wall():
    plan = two_rooms()
    # node 0 deep in the left room, node 1 just behind the wall, node 2 at the door
    graph = graph_with([(1.0, 1.0), (4.5, 1.0), (4.1, 3.5)])
    game = build_game(plan, graph, agent=(3.9, 1.0), guard=(4.1, 3.5), horizon=1, penalty=1)
    assert game.build_info.snaps["agent"].node == 0  # node 1 is 0.6 away but behind the wall
    assert game.build_info.snaps["agent"].distance == pytest.approx(2.9)


def test_no_node_in_sight_is_a_game_error():
    plan = two_rooms()
    graph = graph_with([(6.0, 1.0), (7.0, 1.0)])
    with pytest.raises(GameError, match="no graph node in sight"):
        build_game(plan, graph, agent=(1.0, 1.0), guard=(6.0, 1.0), horizon=1, penalty=1)


def test_room_corners_snap_onto_the_medial_axis():
    """A corner of an office room is farther from the skeleton than its longest edge, but
    within the plan's largest clearance: the default tolerance accepts it."""
    plan = load_plan(bundled_map("office.geojson"))
    graph = build_roadmap(plan, "medial-axis")
    game = build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=1, penalty=1)
    assert set(game.build_info.snaps) == {"agent", "guard"}
    with pytest.raises(GameError, match="snap tolerance"):
        build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=1, penalty=1,
                   options=GameOptions(snap_tolerance=0.1))
