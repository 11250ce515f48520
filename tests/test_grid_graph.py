"""Grid roadmap: node and edge sets against brute-force references, order, options, errors."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from shapely.geometry import LineString, Point, box

from roadmap_stealth.errors import GraphError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders import bundled_map, load_plan, plan_from_array, plan_from_ascii
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.roadmaps.grid import _raster_graph, default_cell, grid_graph


def reference_grid_graph(free: np.ndarray):
    """Brute force over all pairs of free cells: adjacent when |dr| + |dc| == 1."""
    cells = [(r, c) for r in range(free.shape[0]) for c in range(free.shape[1]) if free[r, c]]
    edges = {
        (cells[i], cells[j])
        for i in range(len(cells)) for j in range(i + 1, len(cells))
        if abs(cells[i][0] - cells[j][0]) + abs(cells[i][1] - cells[j][1]) == 1
    }
    return cells, edges


def cell_edges(graph):
    return {tuple(sorted((graph.nodes[u]["cell"], graph.nodes[v]["cell"])))
            for u, v in graph.edges}


@settings(max_examples=50, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 8), st.integers(1, 8))).filter(lambda a: a.any()),
       st.sampled_from([1.0, 0.5, 3.0]))
def test_grid_plan_graph_matches_brute_force(free, cell_size):
    plan = plan_from_array(free, cell_size, origin=(2.0, -1.0))
    graph = grid_graph(plan)
    cells, edges = reference_grid_graph(free)
    assert list(graph.nodes) == list(range(len(cells)))
    assert [graph.nodes[i]["cell"] for i in graph.nodes] == cells  # row-major from the top
    assert cell_edges(graph) == {tuple(sorted(e)) for e in edges}
    rows = free.shape[0]
    for i, (r, c) in enumerate(cells):
        x, y = graph.nodes[i]["pos"]
        assert (x, y) == (2.0 + (c + 0.5) * cell_size, -1.0 + (rows - r - 0.5) * cell_size)
        assert plan.contains(x, y)
    assert graph.graph["method"] == "grid" and graph.graph["cell_size"] == cell_size


@settings(max_examples=30, deadline=None)
@given(arrays(bool, st.tuples(st.integers(2, 7), st.integers(2, 7))))
def test_rasterising_a_grid_plan_at_its_cell_gives_the_same_graph(free):
    free[0, :] = free[-1, :] = True  # the free space spans the whole array, so rasters align
    free[:, 0] = free[:, -1] = True
    plan = plan_from_array(free)
    own = grid_graph(plan)
    raster = _raster_graph(plan, 1.0)
    assert [own.nodes[i]["pos"] for i in own] == [raster.nodes[i]["pos"] for i in raster]
    assert set(own.edges) == set(raster.edges)


rect = st.tuples(st.floats(0, 9), st.floats(0, 5), st.floats(0.3, 4), st.floats(0.3, 4))


@settings(max_examples=30, deadline=None)
@given(st.lists(rect, max_size=5), st.floats(0.35, 2.0))
def test_raster_graph_matches_per_segment_covers(rects, cell):
    walls = shapely.union_all([box(x, y, x + w, y + h) for x, y, w, h in rects])
    free = box(0, 0, 10, 6).difference(walls)
    parts = [g for g in shapely.get_parts(free) if g.area > 1e-6]
    if not parts:
        return
    plan = FloorPlan(free=shapely.union_all(parts) if len(parts) > 1 else parts[0])
    try:
        graph = grid_graph(plan, cell=cell)
    except GraphError:
        return  # no centre in the free space
    pos = {i: graph.nodes[i]["pos"] for i in graph}
    by_cell = {graph.nodes[i]["cell"]: i for i in graph}
    minx, miny, maxx, maxy = plan.bounds
    rows, cols = int(np.ceil((maxy - miny) / cell)), int(np.ceil((maxx - minx) / cell))
    expected_cells = [
        (r, c) for r in range(rows) for c in range(cols)
        if plan.free.covers(Point(minx + (c + 0.5) * cell, maxy - (r + 0.5) * cell))
    ]
    assert list(by_cell) == expected_cells
    expected = set()
    for (r, c), i in by_cell.items():
        for nb in ((r, c + 1), (r + 1, c)):
            j = by_cell.get(nb)
            if j is not None and plan.free.covers(LineString([pos[i], pos[j]])):
                expected.add((i, j))
    assert {tuple(sorted(e)) for e in graph.edges} == expected


def test_pinch_points_block_raster_edges_that_covers_would_allow():
    # obstacles A and B touch only at the corner (2, 1.5); the raster row y = 1.5 runs along
    # A's top edge and B's bottom edge, through that corner
    walls = box(1, 1, 2, 1.5).union(box(2, 1.5, 3, 2))
    plan = FloorPlan(free=box(0, 0, 4, 4).difference(walls))
    graph = grid_graph(plan, cell=1.0)
    at = {graph.nodes[i]["pos"]: i for i in graph}
    a, b = at[(1.5, 1.5)], at[(2.5, 1.5)]  # both centres on a wall: in the closed free space
    assert plan.free.covers(LineString([(1.5, 1.5), (2.5, 1.5)]))  # covers alone would join them
    assert not graph.has_edge(a, b)
    assert graph.has_edge(at[(0.5, 1.5)], a)  # grazing along a wall is fine
    assert nx.is_connected(graph)


def test_default_cell_and_determinism():
    plan = load_plan(bundled_map("office.geojson"))
    assert default_cell(plan) == 30 / 40
    first, second = grid_graph(plan), build_roadmap(plan, "grid")
    assert first.graph["cell_size"] == 0.75
    assert list(first.nodes(data=True)) == list(second.nodes(data=True))
    assert list(first.edges) == list(second.edges)
    assert nx.is_connected(first)


def test_bundled_grid_maps_are_connected():
    for name in ("paper_25x15", "grid_10x10"):
        plan = load_plan(bundled_map(name))
        graph = grid_graph(plan)
        assert graph.number_of_nodes() == int(plan.grid.sum())
        assert nx.is_connected(graph)


def test_grid_plan_with_another_cell_is_rasterised():
    plan = plan_from_ascii("....\n.##.\n....\n....\n")
    coarse = grid_graph(plan, cell=2.0)
    assert [coarse.nodes[i]["pos"] for i in coarse] == [(1.0, 3.0), (3.0, 3.0), (1.0, 1.0),
                                                          (3.0, 1.0)]
    assert coarse.graph["cell_size"] == 2.0
    # (1, 3) - (3, 3) runs along the obstacle's top edge: in the closed free space
    assert coarse.has_edge(0, 1)


@pytest.mark.parametrize("cell, fragment", [(0, "positive"), (-1, "positive"),
                                            (float("nan"), "positive"), (1e-4, "limit"),
                                            (100, "no cell centre")])
def test_grid_graph_errors(cell, fragment):
    plan = FloorPlan(free=box(0, 0, 10, 10).difference(box(4, 4, 6, 6)))
    with pytest.raises(GraphError, match=fragment):
        grid_graph(plan, cell=cell)


def test_graph_command_accepts_a_disconnected_grid(tmp_path, capsys):
    from roadmap_stealth.cli import main

    plan = tmp_path / "two.txt"
    plan.write_text("..#..\n..#..\n")
    assert main(["graph", str(plan), "--method", "grid", "-o", str(tmp_path / "g.json")]) == 0
    assert (tmp_path / "g.json").exists()


def test_a_grid_plan_too_big_for_a_default_grid_gets_whole_multiples_of_its_cell():
    import warnings

    from roadmap_stealth.loaders import plan_from_array
    from roadmap_stealth.roadmaps.checks import RoadmapWarning
    from roadmap_stealth.roadmaps.grid import DEFAULT_GRID_NODES, grid_graph

    side = int(np.ceil(np.sqrt(DEFAULT_GRID_NODES))) + 40
    free = np.ones((side, side + 20), dtype=bool)
    free[30:60, 40:45] = False
    plan = plan_from_array(free, cell_size=0.05, origin=(-2.0, 1.0))
    assert free.sum() > DEFAULT_GRID_NODES
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RoadmapWarning)
        graph = grid_graph(plan)
    cell = graph.graph["cell_size"]
    factor = round(cell / 0.05)
    # a whole multiple of the plan's cell, at least about 1/40 of the longer side
    assert abs(cell - factor * 0.05) < 1e-12 and factor >= max(2, round((side + 20) / 40))
    assert graph.number_of_nodes() <= DEFAULT_GRID_NODES
    assert len(caught) == 1 and f"{factor} x {factor} plan cells" in str(caught[0].message)
    small = plan_from_array(free[:40, :40], cell_size=0.05)
    assert grid_graph(small).number_of_nodes() == int(free[:40, :40].sum())  # its own grid
    # asked for by its own cell size, the full grid comes back whatever its size
    assert grid_graph(plan, cell=0.05).number_of_nodes() == int(free.sum())
