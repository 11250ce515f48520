"""Default grids keep the free space's connectivity; a split roadmap is blamed, not the points.

For every real sample (tests/data/real) and bundled map, each connected part of the free space
holds the nodes of exactly one component of the default grid graph, and every edge the grid
gained passes the exact motion test. On the bundled maps, whose coarse grids already kept their
parts whole, the graph is the plain grid, node for node.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth import build_roadmap, load_plan
from roadmap_stealth.errors import GameError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders import bundled_map, bundled_maps, plan_from_ascii
from roadmap_stealth.roadmaps import grid, pieces
from roadmap_stealth.roadmaps.checks import edges_outside, positions
from roadmap_stealth.testing import plan_files

ROOT = Path(__file__).resolve().parent.parent
PLANS = plan_files(ROOT / "tests" / "data" / "real") + [bundled_map(n) for n in bundled_maps()]


def _default_grid(plan: FloorPlan) -> nx.Graph:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_roadmap(plan, "grid")


def _components_per_part(plan: FloorPlan, graph: nx.Graph) -> dict[int, int]:
    """Per part of the free space larger than a millionth of a cell (smaller ones are the
    drawings' rounding slivers): how many graph components its nodes belong to."""
    parts = shapely.get_parts(plan.free)
    cell = graph.graph["cell_size"]
    component = np.empty(graph.number_of_nodes(), dtype=np.int64)
    for k, nodes in enumerate(nx.connected_components(graph)):
        component[list(nodes)] = k
    pos = positions(graph)
    counts = {}
    for k, part in enumerate(parts):
        if part.area > 1e-6 * cell**2:
            inside = shapely.contains_xy(part, pos[:, 0], pos[:, 1])
            counts[k] = len(np.unique(component[inside]))
    return counts


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.name if p.parent.name == "maps"
                         else str(p.relative_to(ROOT / "tests" / "data" / "real")))
def test_each_part_of_the_free_space_is_one_component_of_the_default_grid(path):
    plan = load_plan(path)
    graph = _default_grid(plan)
    counts = _components_per_part(plan, graph)
    assert all(c <= 1 for c in counts.values()), {k: c for k, c in counts.items() if c > 1}
    # parts of at least a cell's area hold a node (smaller ones may fall between centres)
    cell = graph.graph["cell_size"]
    big = [k for k, part in enumerate(shapely.get_parts(plan.free)) if part.area >= cell**2]
    assert all(counts[k] == 1 for k in big)
    assert edges_outside(plan, graph) == []


@pytest.mark.parametrize("name", bundled_maps())
def test_bundled_maps_keep_their_plain_grid(name):
    plan = load_plan(bundled_map(name))
    graph = _default_grid(plan)
    if plan.grid is not None and np.count_nonzero(plan.grid) <= grid.DEFAULT_GRID_NODES:
        return  # the plan's own grid, untouched by the joining
    plain = grid._raster_graph(plan, graph.graph["cell_size"])
    assert sorted(graph.nodes(data="pos")) == sorted(plain.nodes(data="pos"))
    assert sorted(graph.edges) == sorted(plain.edges)


def _rooms_and_corridors() -> FloorPlan:
    """Four 60 x 60 rooms joined by corridors one map cell wide that miss the coarse grid's
    centres (more free cells than a default grid holds, so the grid is 3 x 3 map cells)."""
    cells = np.zeros((124, 124), dtype=bool)
    for r0 in (1, 63):
        for c0 in (1, 63):
            cells[r0:r0 + 60, c0:c0 + 60] = True
    cells[30, 61:63] = True  # east-west corridors, one cell wide
    cells[95, 61:63] = True
    cells[61:63, 100] = True  # north-south corridor
    text = "\n".join("".join("." if v else "#" for v in row) for row in cells)
    return plan_from_ascii(text, "rooms.txt")


def test_corridors_narrower_than_a_coarse_cell_are_kept():
    plan = _rooms_and_corridors()
    assert len(shapely.get_parts(plan.free)) == 1
    plain = grid._raster_graph(plan, _default_grid(plan).graph["cell_size"])
    assert nx.number_connected_components(plain) > 1  # the centres miss the corridors
    graph = _default_grid(plan)
    assert nx.number_connected_components(graph) == 1
    assert edges_outside(plan, graph) == []
    # a solve between two rooms is no longer refused
    game = build_game(plan, graph, (5.5, 118.5), (118.5, 5.5), 1, 1.0)
    assert game.n == graph.number_of_nodes()


def test_a_split_roadmap_is_blamed_not_the_points():
    room = FloorPlan(box(0, 0, 10, 4))
    graph = nx.Graph()
    graph.add_nodes_from([(0, {"pos": (1.0, 2.0)}), (1, {"pos": (2.0, 2.0)}),
                          (2, {"pos": (8.0, 2.0)}), (3, {"pos": (9.0, 2.0)})])
    graph.add_edges_from([(0, 1), (2, 3)])
    with pytest.raises(GameError, match="the roadmap is split"):
        build_game(room, graph, (1.0, 2.0), (9.0, 2.0), 2, 1.0)
    # two rooms that do not touch: the points themselves are apart
    apart = FloorPlan(shapely.union_all([box(0, 0, 4, 4), box(6, 0, 10, 4)]))
    with pytest.raises(GameError, match="different connected components") as caught:
        build_game(apart, graph, (1.0, 2.0), (9.0, 2.0), 2, 1.0,
                   options=GameOptions(snap_tolerance=5.0))
    assert "roadmap is split" not in str(caught.value)


@st.composite
def _furnished_floors(draw):
    """A floor (a rectangle, maybe with a bite out of it) with furniture holes, some drawn on
    the cell lines, on a precision grid or none, and the cells of a coarse grid laid over it."""
    cell = draw(st.sampled_from([1.0, 1.3, 2.5]))
    steps = st.integers(0, 40)
    floor = box(0, 0, 10, 8)
    if draw(st.booleans()):
        floor = floor.difference(box(draw(steps) / 4, draw(steps) / 5, 10, 8))
    holes = []
    for _ in range(draw(st.integers(0, 12))):
        x, y = draw(steps) / 4, draw(steps) / 5
        w, h = draw(st.integers(1, 8)) / 8, draw(st.integers(1, 8)) / 8
        holes.append(box(x, y, x + w, y + h) if draw(st.booleans()) else
                     shapely.Polygon([(x, y), (x + w, y + h / 3), (x + w / 2, y + h)]))
    free = floor.difference(shapely.union_all(holes)) if holes else floor
    grid_size = draw(st.sampled_from([0.0, 0.001, 0.001, 0.01, 0.1]))
    if grid_size:
        free = shapely.set_precision(free, grid_size)
    assume(not free.is_empty)
    x0, y1 = free.bounds[0] - draw(steps) / 97, free.bounds[3] + draw(steps) / 89
    cells = [box(x0 + c * cell, y1 - (r + 1) * cell, x0 + (c + 1) * cell, y1 - r * cell)
             for r in range(int(9 / cell) + 2) for c in range(int(11 / cell) + 2)]
    return free, cells, cell


@settings(max_examples=150, deadline=None)
@given(_furnished_floors())
def test_cells_are_cut_as_the_whole_part_cuts_them(floor):
    """The pieces of a part: GEOS's overlay of the part with every cell, polygon for polygon
    (vertices, order, precision grid), though each cell is cut from the part with only the
    holes near it."""
    free, cells, cell = floor
    budget = pieces.STAND_IN_COORDINATES
    try:
        for limit in (budget, 40):  # one batch; a batch per box or two
            pieces.STAND_IN_COORDINATES = limit
            for part in shapely.get_parts(free):
                met = [c for c in cells if part.intersects(c)]
                fast = pieces._cut_by_cells(part, met, cell)
                plain = shapely.intersection(part, met)
                assert shapely.to_wkb(fast).tolist() == shapely.to_wkb(plain).tolist()
                assert (shapely.get_precision(fast).tolist()
                        == shapely.get_precision(plain).tolist())
    finally:
        pieces.STAND_IN_COORDINATES = budget
