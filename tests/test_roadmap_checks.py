"""The exact roadmap checks (roadmaps/checks.py): segments in the closed free space against
``sees`` and shapely, the named problems of ``check_roadmap``, clearances."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely
import shapely.affinity
from conftest import (
    bundled_plans,
    pinch_plan,
    three_rooms,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, box

from roadmap_stealth.errors import GraphError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.roadmaps import checks, prm
from roadmap_stealth.visibility import sees


def random_segments(plan: FloorPlan, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    pts = prm.sample_free_points(plan, 2 * n, seed)
    return pts[:n], pts[n:]


@pytest.mark.parametrize("plan", [three_rooms(), pinch_plan()], ids=lambda p: p.name)
def test_segment_check_matches_sees_one_by_one(plan):
    a, b = random_segments(plan, 300, seed=7)
    # segments through the pinch point, a hair beside it, along walls and a hair inside them:
    # float geometry cannot decide these, the exact predicate must
    eps = 1e-12
    a = np.vstack([a, [[2.5, 2.5], [2.5, 2.5 + eps], [2.5 + eps, 2.5], [0.0, 0.0], [0.5, 4.0],
                       [1.5, 3.5], [1.5, 3.5 - eps], [1.5, 3.5 + eps]]])
    b = np.vstack([b, [[3.5, 3.5], [3.5, 3.5 + eps], [3.5 + eps, 3.5], [0.0, 6.0], [5.5, 4.0],
                       [2.5, 4.5], [2.5, 4.5 - eps], [2.5, 4.5 + eps]]])
    got = checks.segments_in_free_space(plan, a, b)
    want = np.array([sees(plan, tuple(p), tuple(q)) for p, q in zip(a, b, strict=True)])
    np.testing.assert_array_equal(got, want)
    assert want.any() and not want.all()


@pytest.mark.parametrize("plan", bundled_plans(), ids=lambda p: p.name)
def test_segment_check_matches_sees_on_bundled_plans(plan):
    a, b = random_segments(plan, 150, seed=3)
    b = a + (b - a) * np.random.default_rng(4).uniform(0.05, 1.0, size=(len(a), 1))
    free = checks.points_in_free_space(plan, b)
    a, b = a[free], b[free]
    # and segments between wall vertices: along walls, through corners, across doors
    corners = np.unique(shapely.get_coordinates(plan.free.boundary), axis=0)
    pick = np.random.default_rng(5).integers(0, len(corners), size=(150, 2))
    a = np.vstack([a, corners[pick[:, 0]]])
    b = np.vstack([b, corners[pick[:, 1]]])
    got = checks.segments_in_free_space(plan, a, b)
    want = [sees(plan, tuple(p), tuple(q)) for p, q in zip(a, b, strict=True)]
    np.testing.assert_array_equal(got, want)
    assert any(want[-150:]) and not all(want[-150:])


def test_segment_check_rejects_the_pinch_and_accepts_grazing():
    plan = pinch_plan()
    starts = [[2.5, 2.5], [0.5, 4.0], [0.0, 0.0], [2.5, 2.5]]
    ends = [[3.5, 3.5], [5.5, 4.0], [6.0, 0.0], [3.5, 1.5]]
    ok = checks.segments_in_free_space(plan, starts, ends)
    # through the pinch: blocked; along a blocked edge, the outer wall, or via a corner: free
    assert ok.tolist() == [False, True, True, True]
    into_wall = checks.segments_in_free_space(plan, [[2.5, 2.5]], [[3.5, 2.5]])  # end in a wall
    assert not into_wall[0]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_segment_check_matches_shapely_where_there_are_no_pinches(seed):
    plan = three_rooms()
    a, b = random_segments(plan, 20, seed)
    want = [plan.free.covers(LineString([p, q])) for p, q in zip(a, b, strict=True)]
    np.testing.assert_array_equal(checks.segments_in_free_space(plan, a, b), want)


def test_check_roadmap_names_each_problem():
    plan = three_rooms()
    good = nx.Graph()
    good.add_node(0, pos=(1.0, 1.0))
    good.add_node(1, pos=(9.0, 1.0))
    good.add_edge(0, 1)
    checks.check_roadmap(plan, good)
    through_wall = good.copy()
    through_wall.add_node(2, pos=(15.0, 1.0))
    through_wall.add_edge(1, 2)
    with pytest.raises(GraphError, match="leave the closed free space"):
        checks.check_roadmap(plan, through_wall)
    outside = good.copy()
    outside.nodes[1]["pos"] = (10.5, 1.0)
    with pytest.raises(GraphError, match="outside the free space"):
        checks.check_roadmap(plan, outside)
    apart = good.copy()
    apart.add_node(2, pos=(15.0, 15.0))
    with pytest.raises(GraphError, match="not connected"):
        checks.check_roadmap(plan, apart)
    looped = good.copy()
    looped.add_edge(0, 0)
    with pytest.raises(GraphError, match="self-loops"):
        checks.check_roadmap(plan, looped)


def test_clearances_against_hand_computed_values():
    plan = FloorPlan(free=box(0, 0, 10, 4))
    graph = nx.Graph()
    graph.add_node(0, pos=(2.0, 2.0))
    graph.add_node(1, pos=(8.0, 1.0))
    graph.add_edge(0, 1)
    assert checks.edge_clearances(plan, graph) == pytest.approx([1.0])
    assert checks.node_clearances(plan, [(2.0, 2.0), (9.5, 3.0)]) == pytest.approx([2.0, 0.5])
    assert checks.largest_clearance(plan) == pytest.approx(2.0, rel=1e-2)
