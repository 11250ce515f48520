"""The overlay's wall-edge test: end-point distances decide what the thin band decided.

``regions.window_edges`` keeps the visibility-polygon edges that do not lie along a wall. It
used to test every edge against a thin band around the walls (``covered_by``); now the edges'
end-point distances to the wall segments decide nearly all of them and only the rest meet the
band, and straight runs of edges are tested as one segment first. The references here are the
band test on every edge, kept as it was, and the wall test (distances, then the band) on every
edge one by one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import threads_for_build
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_roadmap, load_plan, visibility
from roadmap_stealth.game import regions
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.testing import cell_centres, grid_plan, random_grid, random_holes_plan

REAL = Path(__file__).parent / "data" / "real"


def band_reference(polys, walls) -> tuple[np.ndarray, np.ndarray]:
    """Every edge tested against the band (the former window_edges)."""
    starts, ends, owners = regions.polygon_edges(polys)
    edges = shapely.linestrings(np.stack([starts, ends], axis=1))
    band = shapely.buffer(walls, 1e-11 * max(1.0, float(np.abs(starts).max())), quad_segs=1)
    window = ~shapely.covered_by(edges, band)
    return edges[window], owners[window]


def per_edge_reference(polys, walls) -> tuple[np.ndarray, np.ndarray]:
    """Every edge through the wall test one by one (no runs)."""
    starts, ends, owners = regions.polygon_edges(polys)
    test = regions.WallTest(walls, 1e-11 * max(1.0, float(np.abs(starts).max())))
    window = ~test.on_walls(starts, ends)[0]
    return shapely.linestrings(np.stack([starts[window], ends[window]], axis=1)), owners[window]


def _same(polys, walls, reference=band_reference) -> None:
    got_edges, got_owner = regions.window_edges(polys, walls)
    want_edges, want_owner = reference(polys, walls)
    assert got_owner.tolist() == want_owner.tolist()
    assert shapely.equals_exact(got_edges, want_edges, tolerance=0).all()


def _node_polygons(plan, graph, count: int, **kw):
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)]
    step = max(1, len(points) // count)
    return visibility.visibility_polygons(plan, points[::step][:count], **kw)


def _random_holes(rng):
    """A random plan with holes and up to 40 random points of its free space (hypothesis
    skips the draw when the plan comes out empty)."""
    plan = random_holes_plan(rng)
    assume(plan is not None)
    x0, y0, x1, y1 = plan.free.bounds
    points = rng.uniform((x0, y0), (x1, y1), size=(40, 2))
    return plan, points[shapely.contains_xy(plan.free, points[:, 0], points[:, 1])]


@pytest.mark.parametrize("where", ["office.geojson", "paper_25x15.txt", "building_100m.geojson",
                                   "slanted.geojson", "ros/nav2_tb3_sandbox/tb3_sandbox.yaml",
                                   "movingai/den312d.map"])
def test_window_edges_match_the_band_test(where):
    plan = load_plan(REAL / where if "/" in where else bundled_map(where))
    graph = build_roadmap(plan, "grid")
    for kw in ({}, {"range": 4.0}):
        polys = _node_polygons(plan, graph, 25, **kw)
        _same(polys, plan.sight_space.boundary)
        _same(polys, plan.sight_space.boundary, per_edge_reference)


@settings(max_examples=40, deadline=None, database=None)
@given(st.integers(0, 10**6), st.booleans())
def test_window_edges_match_the_band_test_on_random_plans(seed, grid):
    rng = np.random.default_rng(seed)
    if grid:
        cells = random_grid(rng, 7, 9, 0.3)
        plan, points = grid_plan(cells), cell_centres(cells)
    else:
        plan, points = _random_holes(rng)
    assume(len(points) > 0)
    polys = visibility.visibility_polygons(plan, points[:15])
    _same(polys, plan.sight_space.boundary)
    _same(polys, plan.sight_space.boundary, per_edge_reference)


@pytest.mark.parametrize("where", ["dxf/barcelona-pavilion-plan.dxf",
                                   "ros/nav2_depot/depot.yaml",
                                   "wrld/westport-house-floor-2.geojson"])
def test_runs_give_the_per_edge_result_on_real_plans(where):
    """Straight runs (axis-aligned on pixel maps, rounded hit points on vector plans) decide
    exactly what the per-edge test decides, whatever the band does there."""
    plan = load_plan(REAL / where)
    polys = _node_polygons(plan, build_roadmap(plan, "grid"), 20)
    _same(polys, plan.sight_space.boundary, per_edge_reference)


def test_where_the_band_comes_back_empty_the_walls_still_drop():
    """On the Barcelona pavilion (metres, coordinates far from the origin) the thin band of
    the walls is empty, so the band test kept every edge for the noding; the distance test
    drops the wall edges, and the overlay's regions still add up to every polygon's area."""
    plan = load_plan(REAL / "dxf" / "barcelona-pavilion-plan.dxf")
    polys = _node_polygons(plan, build_roadmap(plan, "grid"), 12)
    walls = plan.sight_space.boundary
    scale = max(1.0, float(np.abs(shapely.get_coordinates(polys)).max()))
    assert shapely.buffer(walls, 1e-11 * scale, quad_segs=1).is_empty
    edges, _ = regions.window_edges(polys, walls)
    assert len(edges) < sum(shapely.get_num_coordinates(polys) - 1) / 5
    fast = regions.build_arrangement(polys, walls=walls)
    plain = regions.build_arrangement(polys)
    assert fast.method == "walls"
    for k in range(len(polys)):
        assert fast.area(fast.node_bits[k]) == pytest.approx(polys[k].area, rel=1e-10)
        assert fast.area(fast.node_bits[k]) == pytest.approx(
            plain.area(plain.node_bits[k]), rel=1e-10)
    assert fast.n_regions == plain.n_regions


@settings(max_examples=30, deadline=None, database=None)
@given(st.integers(0, 10**6), st.sampled_from([1, 7, 60, 400]))
def test_pieces_on_threads_give_the_one_piece_result(seed, size):
    """The test cut into pieces of whole rings (on two threads) keeps what one piece keeps:
    every decision is one edge's or one ring's own."""
    with threads_for_build(2):
        plan, points = _random_holes(np.random.default_rng(seed))
        assume(len(points) > 0)
        polys = visibility.visibility_polygons(plan, points[:12])
        walls = plan.sight_space.boundary
        whole_edges, whole_owner = regions.window_edges(polys, walls)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(regions, "WALL_TEST_EDGES", size)
            got_edges, got_owner = regions.window_edges(polys, walls)
        assert got_owner.tolist() == whole_owner.tolist()
        assert shapely.equals_exact(got_edges, whole_edges, tolerance=0).all()
        _same(polys, walls, per_edge_reference)


@pytest.mark.parametrize("where", ["ros/nav2_depot/depot.yaml", "dxf/wrld-example-office.dxf"])
def test_pieces_on_threads_give_the_per_edge_result_on_real_plans(where, build_threads,
                                                                  monkeypatch):
    build_threads(2)
    plan = load_plan(REAL / where)
    polys = _node_polygons(plan, build_roadmap(plan, "grid"), 12)
    monkeypatch.setattr(regions, "WALL_TEST_EDGES", 2000)
    assert len(regions._ring_pieces(regions._ring_edges(polys)[3], 2000)) > 4
    _same(polys, plan.sight_space.boundary, per_edge_reference)


@settings(max_examples=200, deadline=None, database=None)
@given(st.lists(st.integers(1, 30), min_size=1, max_size=40), st.integers(1, 120))
def test_ring_pieces_cut_whole_rings_of_at_least_the_size(lengths, size):
    ring = np.repeat(np.arange(len(lengths)), lengths)
    pieces = regions._ring_pieces(ring, size)
    assert pieces[0].start == 0 and pieces[-1].stop == len(ring)
    for a, b in zip(pieces[:-1], pieces[1:], strict=True):
        assert a.stop == b.start
        assert ring[b.start - 1] != ring[b.start]  # a cut between two rings
    assert all(p.stop - p.start >= size for p in pieces[:-1])
    assert len(pieces) == 1 or pieces[-1].stop - pieces[-1].start >= size
    # no piece longer than it must be (a ring is at most 30 edges): a piece ends at the first
    # ring boundary past ``size`` edges, the last one holds fewer than ``2 * size + 30``
    assert all(p.stop - p.start < size + 30 for p in pieces[:-1])
    assert pieces[-1].stop - pieces[-1].start < 2 * size + 30
