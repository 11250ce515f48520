"""With a sensing range, the game's seen areas are still exact to 1e-9 relative."""

import math

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth import FloorPlan
from roadmap_stealth.game import GameOptions, build_game


def two_disc_union(r: float, d: float) -> float:
    """Closed-form area of the union of two discs of radius r whose centres are d apart."""
    if d >= 2 * r:
        return 2 * math.pi * r * r
    lens = 2 * r * r * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r * r - d * d)
    return 2 * math.pi * r * r - lens


@settings(max_examples=25, deadline=None)
@given(r=st.floats(0.5, 10.0), frac=st.floats(0.05, 2.5), angle=st.floats(0, math.pi))
def test_union_of_two_range_discs_is_exact(r, frac, angle):
    plan = FloorPlan(free=box(0, 0, 100, 100))  # open room: each polygon is the range disc
    d = frac * r
    a = (50.0, 50.0)
    b = (50.0 + d * math.cos(angle), 50.0 + d * math.sin(angle))
    graph = nx.Graph()
    graph.add_node(0, pos=a)
    graph.add_node(1, pos=b)
    graph.add_edge(0, 1)
    game = build_game(plan, graph, agent=0, guard=1, horizon=1, penalty=0,
                      options=GameOptions(agent_range=r))
    exact = two_disc_union(r, d)
    assert abs(game.seen_area([0, 1]) - exact) <= 1e-9 * exact
    assert abs(game.seen_area([0]) - math.pi * r * r) <= 1e-9 * math.pi * r * r
