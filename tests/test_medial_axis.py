"""The medial-axis roadmap (roadmaps/medial_axis.py): clear of walls, down corridor centres,
into every room, bottlenecks at the doors, deterministic, bad options refused."""

from __future__ import annotations

import warnings

import networkx as nx
import numpy as np
import pytest
import shapely
import shapely.affinity
from conftest import (
    OFFICE_DOORS,
    OFFICE_ROOMS,
    THREE_ROOMS,
    bundled_plans,
    json_bytes,
    office,
    reference_valid,
    room_with_boxes,
    three_rooms,
    two_islands,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth.errors import GraphError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.roadmaps import checks, medial_axis, prm


def test_medial_axis_keeps_clear_of_walls_and_reaches_every_room():
    plan = three_rooms()
    graph = medial_axis.medial_axis_graph(plan)
    clearance = checks.edge_clearances(plan, graph)
    assert np.median(clearance) >= 0.3 * checks.largest_clearance(plan)
    pts = shapely.points(checks.positions(graph))
    for room in THREE_ROOMS:
        core = room.buffer(-1.0)  # well inside the room, away from its doors
        assert shapely.contains(core, pts).any(), room


def test_medial_axis_runs_down_a_corridor_centre():
    plan = FloorPlan(free=box(0, 0, 40, 3))
    graph = medial_axis.medial_axis_graph(plan, step=1.0)
    pts = checks.positions(graph)
    np.testing.assert_allclose(pts[:, 1], 1.5, atol=1e-6)
    assert pts[:, 0].min() <= 1.6 and pts[:, 0].max() >= 38.4  # ends a half-width from the walls
    assert nx.is_connected(graph) and max(d for _, d in graph.degree) == 2
    lengths = [np.hypot(*(pts[u] - pts[v])) for u, v in graph.edges]
    assert np.allclose(lengths, np.mean(lengths)) and 0.7 <= np.mean(lengths) <= 1.4


def test_medial_axis_step_sets_edge_length():
    plan = three_rooms()
    for step in (0.5, 2.0):
        graph = medial_axis.medial_axis_graph(plan, step=step)
        pts = checks.positions(graph)
        lengths = np.array([np.hypot(*(pts[u] - pts[v])) for u, v in graph.edges])
        assert 0.5 * step <= np.median(lengths) <= 1.5 * step


def test_medial_axis_is_deterministic_and_sorted():
    plan = three_rooms()
    a, b = medial_axis.medial_axis_graph(plan), medial_axis.medial_axis_graph(plan)
    assert json_bytes(a) == json_bytes(b)
    pts = [a.nodes[i]["pos"] for i in a]
    assert pts == sorted(pts)


def test_medial_axis_without_pruning_keeps_the_corner_branches():
    plan = FloorPlan(free=box(0, 0, 12, 6))
    pruned = medial_axis.medial_axis_graph(plan, step=0.5)
    raw = medial_axis.medial_axis_graph(plan, step=0.5, prune=0)
    leaves = sum(1 for _, d in raw.degree if d == 1)
    assert leaves == 4 and sum(1 for _, d in pruned.degree if d == 1) == 2
    pts = checks.positions(pruned)
    np.testing.assert_allclose(pts[:, 1], 3.0, atol=1e-6)  # only the central segment y = 3


def test_bottlenecks_find_the_office_doors_and_no_corridor():
    plan = office()
    found = np.asarray(medial_axis.medial_axis_graph(plan).graph["bottlenecks"])
    for door in OFFICE_DOORS:
        assert np.hypot(*(found - door).T).min() <= 0.3, door
    assert checks.points_in_free_space(plan, found).all()
    corridor = FloorPlan(free=box(0, 0, 40, 3))
    assert medial_axis.medial_axis_graph(corridor).graph["bottlenecks"] == []


def test_medial_axis_of_a_square_room_is_its_centre():
    graph = medial_axis.medial_axis_graph(FloorPlan(free=box(0, 0, 10, 10)))
    assert graph.number_of_nodes() == 1 and graph.number_of_edges() == 0
    assert graph.nodes[0]["pos"] == pytest.approx((5.0, 5.0))
    square = prm.prm_graph(FloorPlan(free=box(0, 0, 10, 10)), samples=50, seed=0)
    pts = checks.positions(square)
    assert len(np.unique(pts, axis=0)) == len(pts) == 50  # no axis samples on a lone node


def test_medial_axis_of_a_split_plan_keeps_the_larger_part():
    with pytest.warns(checks.RoadmapWarning, match="dropped"):
        graph = medial_axis.medial_axis_graph(two_islands(), step=0.5)
    assert (checks.positions(graph)[:, 0] <= 10).all()


@pytest.mark.parametrize(
    "name, bad",
    [(name, bad) for name in ("step", "spacing") for bad in (0.0, -1.0, float("nan"), "wide")]
    + [("prune", bad) for bad in (-1.0, float("inf"), "wide")],  # prune=0 keeps every branch
)
def test_medial_axis_rejects_bad_options(name, bad):
    with pytest.raises(GraphError, match=name) as info:
        medial_axis.medial_axis_graph(three_rooms(), **{name: bad})
    assert info.value.source == name


@settings(max_examples=15, deadline=None)
@given(
    holes=st.lists(
        st.tuples(st.floats(2, 16), st.floats(2, 8), st.floats(0.5, 2.5), st.floats(0.5, 2.5)),
        max_size=4,
    ),
    step=st.floats(0.4, 2.0),
)
def test_medial_axis_property_valid_and_clear(holes, step):
    plan = room_with_boxes(holes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = medial_axis.medial_axis_graph(plan, step=step)
    reference_valid(plan, graph)
    # nodes sit on the skeleton: at least a sampling spacing away from every wall
    assert checks.node_clearances(plan, checks.positions(graph)).min() > 0


def test_medial_axis_reaches_every_office_room():
    plan = office()
    graph = medial_axis.medial_axis_graph(plan)
    pts = shapely.points(checks.positions(graph))
    for name, room in OFFICE_ROOMS.items():
        core = room.buffer(-0.5)  # inside the room, not just at its door
        assert shapely.contains(core, pts).any(), name


@pytest.mark.parametrize("plan", bundled_plans(), ids=lambda p: p.name)
def test_medial_axis_clearance_on_bundled_plans(plan):
    """Median edge clearance >= 0.3 x the largest inscribed radius; on grid mazes, whose free
    space is mostly one-cell corridors, no graph can beat half a cell, so that is the bar."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = medial_axis.medial_axis_graph(plan)
    median = float(np.median(checks.edge_clearances(plan, graph)))
    bar = 0.3 * checks.largest_clearance(plan)
    if plan.grid is not None:
        bar = min(bar, 0.49 * plan.cell_size)
    assert median >= bar
