"""PRM through OMPL (roadmaps/prm.py): candidates against brute-force nearest neighbours and
radii, bridging against a minimum spanning tree, seeded samples, extra points, bad options."""

from __future__ import annotations

import warnings

import networkx as nx
import numpy as np
import pytest
from conftest import (
    OFFICE_DOORS,
    corridor_with_rooms,
    json_bytes,
    office,
    pinch_plan,
    reference_valid,
    room_with_boxes,
    three_rooms,
    two_islands,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth.errors import FloorPlanError, GraphError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.roadmaps import checks, medial_axis, prm
from roadmap_stealth.visibility import sees


def brute_force_knn_candidates(points: np.ndarray, k: int) -> set[tuple[int, int]]:
    """Each milestone i joined to its k nearest among 0..i-1 (OMPL PRM's strategy)."""
    pairs = set()
    for i in range(1, len(points)):
        d = np.hypot(*(points[:i] - points[i]).T)
        for j in np.argsort(d, kind="stable")[:k]:
            pairs.add((int(j), i))
    return pairs


def test_ompl_knn_candidates_match_brute_force():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 200, seed=3)
    got = {tuple(e) for e in prm.grow_ompl_roadmap(plan, pts, 6).tolist()}
    assert got == brute_force_knn_candidates(pts, 6)


def test_checking_after_ompl_equals_an_exact_validator_inside_ompl():
    plan = pinch_plan()
    pts = prm.sample_free_points(plan, 150, seed=5)
    candidates = prm.grow_ompl_roadmap(plan, pts, 8)
    ok = checks.segments_in_free_space(plan, pts[candidates[:, 0]], pts[candidates[:, 1]])
    inside = prm.grow_ompl_roadmap(plan, pts, 8, motion_check=lambda p, q: sees(plan, p, q))
    assert {tuple(e) for e in candidates[ok].tolist()} == {tuple(e) for e in inside.tolist()}
    assert not ok.all()  # some candidates cross a wall or the pinch


def test_radius_connection_matches_brute_force():
    plan = three_rooms()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = prm.prm_graph(plan, samples=150, seed=2, connect="radius", radius=2.5, bridge=0,
                              axis=0.0)
    pts = checks.positions(graph)
    want = set()
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            if np.hypot(*(pts[i] - pts[j])) <= 2.5 and sees(plan, tuple(pts[i]), tuple(pts[j])):
                want.add((i, j))
    assert {tuple(sorted(e)) for e in graph.edges} == want
    assert graph.graph["radius"] == 2.5


def test_bridging_everything_gives_the_minimum_spanning_tree_of_the_visibility_graph():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 60, seed=9)
    edges = prm.bridge_components(plan, pts, np.zeros((0, 2), dtype=np.int64), tries=59)
    complete = nx.Graph()
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            if sees(plan, tuple(pts[i]), tuple(pts[j])):
                complete.add_edge(i, j, weight=float(np.hypot(*(pts[i] - pts[j]))))
    mst = nx.minimum_spanning_tree(complete)
    assert {tuple(e) for e in edges.tolist()} == {tuple(sorted(e)) for e in mst.edges}


def test_bridging_joins_rooms_a_sparse_roadmap_misses():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 120, seed=1)
    candidates = prm.grow_ompl_roadmap(plan, pts, 2)
    ok = checks.segments_in_free_space(plan, pts[candidates[:, 0]], pts[candidates[:, 1]])
    before = nx.Graph(candidates[ok].tolist())
    before.add_nodes_from(range(len(pts)))
    bridged = prm.bridge_components(plan, pts, candidates[ok], tries=30)
    after = nx.Graph(bridged.tolist())
    after.add_nodes_from(range(len(pts)))
    assert set(before.edges) <= set(after.edges)
    added = after.number_of_edges() - before.number_of_edges()
    joined = nx.number_connected_components(before) - nx.number_connected_components(after)
    assert added == joined > 0
    assert checks.segments_in_free_space(plan, pts[bridged[:, 0]], pts[bridged[:, 1]]).all()


def test_axis_samples_lie_on_the_medial_axis():
    plan = FloorPlan(free=box(0, 0, 20, 2))  # the axis is y = 1 between x = 1 and x = 19
    pts = prm.sample_axis_points(plan, 50, seed=3)
    np.testing.assert_allclose(pts[:, 1], 1.0, atol=1e-9)
    assert pts[:, 0].min() >= 1.0 - 1e-9 and pts[:, 0].max() <= 19.0 + 1e-9
    assert np.array_equal(pts, prm.sample_axis_points(plan, 50, seed=3))


def test_samples_are_uniform_in_free_space_and_seeded():
    plan = three_rooms()
    a = prm.sample_free_points(plan, 2000, seed=11)
    assert np.array_equal(a, prm.sample_free_points(plan, 2000, seed=11))
    assert not np.array_equal(a, prm.sample_free_points(plan, 2000, seed=12))
    assert checks.points_in_free_space(plan, a).all()
    west = np.mean(a[:, 0] < 10)  # the west room is 10x20 minus a 2x2 pillar
    expected = (200 - 4) / plan.area
    assert abs(west - expected) < 4 * np.sqrt(expected * (1 - expected) / len(a))


def test_prm_is_deterministic_twice_in_one_process():
    plan = three_rooms()
    first = prm.prm_graph(plan, samples=200, seed=4, extra_points=[(1, 1)])
    second = prm.prm_graph(plan, samples=200, seed=4, extra_points=[(1, 1)])
    assert json_bytes(first) == json_bytes(second)
    other = prm.prm_graph(plan, samples=200, seed=5, extra_points=[(1, 1)])
    assert json_bytes(first) != json_bytes(other)


def test_extra_points_become_the_first_nodes_and_are_connected():
    plan = three_rooms()
    extras = [(1.0, 1.0), (29.0, 19.0), (15.0, 10.0), (1.0, 1.0)]
    graph = prm.prm_graph(plan, samples=300, seed=0, extra_points=extras)
    assert [graph.nodes[i]["pos"] for i in range(3)] == extras[:3]  # duplicate dropped
    reference_valid(plan, graph)


def test_an_extra_point_on_an_axis_sample_is_one_node():
    plan = office()
    door = tuple(medial_axis.medial_axis_graph(plan).graph["bottlenecks"][0])  # an axis sample
    graph = prm.prm_graph(plan, samples=100, seed=1, extra_points=[door])
    pts = checks.positions(graph)
    assert len(np.unique(pts, axis=0)) == len(pts) == 100
    assert graph.nodes[0]["pos"] == door
    reference_valid(plan, graph)


def test_extra_point_in_a_wall_is_refused():
    with pytest.raises(FloorPlanError, match="extra point 1"):
        prm.prm_graph(three_rooms(), samples=20, extra_points=[(1, 1), (10.5, 1.0)])


def test_extra_points_that_cannot_be_joined_raise():
    with pytest.raises(GraphError, match="does not connect"):
        prm.prm_graph(two_islands(), samples=100, extra_points=[(1, 1), (21, 1)])


def test_largest_component_is_kept_with_a_warning():
    plan = two_islands()
    with pytest.warns(checks.RoadmapWarning, match="dropped"):
        graph = prm.prm_graph(plan, samples=200, seed=1)
    pts = checks.positions(graph)
    assert (pts[:, 0] <= 10).all()  # the big island
    assert graph.graph["dropped"] == 200 - graph.number_of_nodes()
    assert graph.graph["dropped"] > 0


def test_extra_points_choose_the_kept_component():
    with pytest.warns(checks.RoadmapWarning):
        graph = prm.prm_graph(two_islands(), samples=200, seed=1, extra_points=[(21, 1)])
    assert (checks.positions(graph)[:, 0] >= 20).all()


@pytest.mark.parametrize(
    "options, option",
    [
        ({"samples": 0}, "samples"),
        ({"k": 0}, "k"),
        ({"connect": "nearest"}, "connect"),
        ({"radius": -1.0, "connect": "radius"}, "radius"),
        ({"seed": -3}, "seed"),
        ({"axis": 1.5}, "axis"),
        ({"bridge": -1}, "bridge"),
        ({"radius": 2.0}, "radius"),  # a radius with connect="knn" would be ignored
        ({"radius": "3", "connect": "radius"}, "radius"),
        ({"samples": True}, "samples"),
        ({"axis": float("nan")}, "axis"),
    ],
)
def test_prm_rejects_bad_options(options, option):
    """Each bad option raises a GraphError naming the parameter (the CLI says its option)."""
    with pytest.raises(GraphError) as info:
        prm.prm_graph(three_rooms(), **options)
    assert info.value.source == option


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    k=st.integers(1, 8),
    connect=st.sampled_from(["knn", "radius"]),
    holes=st.lists(
        st.tuples(st.floats(1, 17), st.floats(1, 9), st.floats(0.3, 3), st.floats(0.3, 3)),
        max_size=4,
    ),
)
def test_prm_property_valid_on_random_plans(seed, k, connect, holes):
    plan = room_with_boxes(holes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = prm.prm_graph(plan, samples=60, seed=seed, k=k, connect=connect)
    reference_valid(plan, graph)


def test_prm_puts_milestones_in_the_office_doors():
    plan = office()
    graph = prm.prm_graph(plan, samples=100, seed=1)  # 30 on the axis, bottlenecks first
    pts = checks.positions(graph)
    near = [np.hypot(*(pts - door).T).min() for door in OFFICE_DOORS]
    assert max(near) <= 0.3
    assert graph.graph["dropped"] == 0
    for seed in range(3):  # with axis samples every room joins even at 100 samples...
        assert prm.prm_graph(plan, samples=100, seed=seed).graph["dropped"] == 0
    with pytest.warns(checks.RoadmapWarning, match="dropped"):  # ...which uniform ones miss
        prm.prm_graph(plan, samples=100, seed=1, axis=0.0)


def test_skeleton_neighbours_are_the_next_points_along_it():
    corridor = FloorPlan(free=box(0, 0, 40, 3))
    skeleton = medial_axis.medial_axis_graph(corridor, step=1.0)
    points = np.array([[2.0, 1.5], [10.0, 1.5], [30.0, 1.5], [38.0, 1.5]])
    pairs = prm.skeleton_neighbour_pairs(skeleton, points)
    assert pairs.tolist() == [[0, 1], [1, 2], [2, 3]]
    through = prm.skeleton_neighbour_pairs(skeleton, points, stops=[True, False, True, True])
    assert through.tolist() == [[0, 1], [0, 2], [1, 2], [2, 3]]  # walks pass point 1


def test_prm_joins_every_room_along_a_long_corridor():
    plan = corridor_with_rooms()
    for seed in range(3):
        assert prm.prm_graph(plan, samples=500, seed=seed).graph["dropped"] == 0
    with pytest.warns(checks.RoadmapWarning, match="dropped"):  # uniform samples alone do not
        prm.prm_graph(plan, samples=500, seed=0, axis=0.0)
