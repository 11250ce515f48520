"""The overlay's face assignment by star-shaped polygons answers as GEOS's ``contains_xy``.

:class:`~roadmap_stealth.game.membership.StarPolygon` decides "strictly inside" by the ring's
edge around the centre and exact orientation signs. The reference is GEOS's point-in-polygon
test, point for point, on visibility polygons of random grids, random holes and a real map, at
points where a float answer would be fragile: the vertices, their neighbouring floats, edge
midpoints, points on the rays through the vertices and the centre itself; and on polygons that
are not stars of their centre (spikes back, the centre outside, holes, several parts). On real
maps the arrangement built with the centres is the one built without them, bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_roadmap, load_plan, visibility
from roadmap_stealth.game import membership, regions
from roadmap_stealth.testing import cell_centres, grid_plan, random_grid, random_holes_plan

REAL = Path(__file__).parent / "data" / "real"


@pytest.fixture(autouse=True)
def _stars_at_once(monkeypatch):
    """Every polygon's star is built at its first test (not after many points)."""
    monkeypatch.setattr(membership, "STAR_POINTS_PER_VERTEX", 0)


def fragile_points(polygon, centre, rng: np.random.Generator) -> np.ndarray:
    """Points near the polygon's boundary and rays, where rounding would decide a float test."""
    ring = shapely.get_coordinates(polygon)
    c = np.asarray(centre, dtype=float)
    up = np.nextafter(ring, np.inf)
    down = np.nextafter(ring, -np.inf)
    mixed = np.stack([up[:, 0], down[:, 1]], axis=1)
    mids = (ring[:-1] + ring[1:]) / 2 if len(ring) > 1 else ring
    t = np.array([0.5, 1 - 1e-12, 1 + 1e-12, 1.5])[:, None, None]
    rays = (c + t * (ring - c)).reshape(-1, 2)
    x0, y0, x1, y1 = polygon.bounds
    box = rng.uniform((x0, y0), (x1, y1), size=(200, 2))
    return np.concatenate([ring, up, down, mixed, mids, rays, box, c[None]])


def assert_as_geos(polygon, centre, points: np.ndarray) -> None:
    star = membership.StarPolygon(polygon, centre)
    got = star.contains_xy(points[:, 0], points[:, 1])
    shapely.prepare(polygon)
    want = shapely.contains_xy(polygon, points[:, 0], points[:, 1])
    assert np.array_equal(got, want), np.nonzero(got != want)[0][:10]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), count=st.integers(1, 6))
def test_grid_visibility_polygons_answer_as_geos(seed, count):
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 8, 11, 0.3)
    centres = cell_centres(cells)
    points = [tuple(centres[i]) for i in rng.choice(len(centres), size=min(count, len(centres)),
                                                   replace=False)]
    plan = grid_plan(cells)
    for poly, centre in zip(visibility.visibility_polygons(plan, points), points, strict=True):
        assert_as_geos(poly, centre, fragile_points(poly, centre, rng))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_holes_visibility_polygons_answer_as_geos(seed):
    rng = np.random.default_rng(seed)
    plan = random_holes_plan(rng)
    free = plan.free
    points = []
    x0, y0, x1, y1 = free.bounds
    while len(points) < 4:
        p = rng.uniform((x0, y0), (x1, y1))
        if free.contains(shapely.Point(p)):
            points.append((float(p[0]), float(p[1])))
    polys = visibility.visibility_polygons(plan, points)
    for poly, centre in zip(polys, points, strict=True):
        star = membership.StarPolygon(poly, centre)
        star.contains_xy(np.zeros(0), np.zeros(0))
        assert star.star or poly.geom_type != "Polygon" or len(poly.interiors)
        assert_as_geos(poly, centre, fragile_points(poly, centre, rng))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), vertices=st.integers(3, 40),
       backs=st.floats(0.0, 0.5), offset=st.sampled_from([0.0, 0.3, 2.0]))
def test_rings_with_back_steps_or_the_centre_outside_answer_as_geos(seed, vertices, backs,
                                                                     offset):
    """Radial rings whose angle steps back now and then (not stars of the centre), and the
    centre moved off (``offset``: inside, near the boundary, or outside)."""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.05, 1.0, vertices) * np.where(rng.random(vertices) < backs, -0.5, 1.0)
    angles = np.cumsum(steps) * (2 * np.pi / steps.sum())
    radii = rng.uniform(0.5, 2.0, vertices)
    ring = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    polygon = shapely.make_valid(shapely.Polygon(ring))
    centre = (offset * 0.9, 0.0)
    for part in [polygon, *getattr(polygon, "geoms", [])]:
        if part.geom_type in ("Polygon", "MultiPolygon") and not part.is_empty:
            assert_as_geos(part, centre, fragile_points(part, centre, rng))


def test_polygons_with_holes_or_parts_go_to_geos():
    outer = shapely.box(0, 0, 4, 4)
    holed = outer.difference(shapely.box(1, 1, 2, 2))
    parts = shapely.union(shapely.box(0, 0, 1, 1), shapely.box(2, 2, 3, 3))
    rng = np.random.default_rng(0)
    for poly in (holed, parts):
        star = membership.StarPolygon(poly, (0.5, 0.5))
        assert_as_geos(poly, (0.5, 0.5), fragile_points(poly, (0.5, 0.5), rng))
        assert not star.star
    on_edge = membership.StarPolygon(outer, (2.0, 0.0))  # the centre on the boundary
    on_edge.contains_xy(np.zeros(1), np.zeros(1))
    assert not on_edge.star


def test_star_waits_for_enough_points(monkeypatch):
    monkeypatch.setattr(membership, "STAR_POINTS_PER_VERTEX", 2)
    square = shapely.box(0, 0, 1, 1)  # 5 coordinates: built from the 10th point on
    star = membership.StarPolygon(square, (0.5, 0.5))
    star.contains_xy(np.full(9, 0.5), np.full(9, 0.5))
    assert not star.star
    star.contains_xy(np.full(1, 0.5), np.full(1, 0.5))
    assert star.star


@pytest.mark.parametrize("where, count", [("ros/nav2_depot/depot.yaml", 24),
                                          ("ros/nav2_tb3_sandbox/tb3_sandbox.yaml", 16),
                                          ("movingai/den312d.map", 16)])
def test_real_arrangements_are_the_same_bit_for_bit(where, count):
    plan = load_plan(REAL / where)
    graph = build_roadmap(plan, "grid")
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)]
    step = max(1, len(points) // count)
    points = points[::step][:count]
    polys = visibility.visibility_polygons(plan, points)
    walls = plan.sight_space.boundary
    for tiles in (1, 3):
        plain = regions.build_arrangement(polys, walls=walls, tiles=tiles)
        starred = regions.build_arrangement(polys, walls=walls, tiles=tiles, centres=points)
        assert starred.node_bits == plain.node_bits
        assert np.array_equal(np.asarray(starred.region_areas), np.asarray(plain.region_areas))
    rng = np.random.default_rng(1)
    for poly, centre in zip(polys, points, strict=True):
        assert_as_geos(poly, centre, fragile_points(poly, centre, rng))


def assert_cells_as_geos(polygons, points: np.ndarray, side: float) -> None:
    """Every point a cell decides (inside or outside) is answered so by GEOS too."""
    cells = membership.PointCells(points[:, 0], points[:, 1], side)
    xs, ys = points[cells.order, 0], points[cells.order, 1]
    for polygon in polygons:
        lo, hi = cells.span(polygon)
        x0, y0, x1, y1 = polygon.bounds
        in_box = (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
        assert np.all((np.arange(len(xs)) >= lo) & (np.arange(len(xs)) < hi) | ~in_box)
        state = cells.point_states(polygon, lo, hi)
        shapely.prepare(polygon)
        want = shapely.contains_xy(polygon, xs[lo:hi], ys[lo:hi])
        decided = state != membership.NEAR
        assert np.array_equal(state[decided] == membership.INSIDE, want[decided])
        assert np.all(cells._scratch.states == membership.OUTSIDE)  # the grid left clean


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), side=st.sampled_from([0.05, 0.13, 0.4, 2.0]))
def test_cells_decide_points_as_geos(seed, side):
    """Visibility polygons of a random grid, a polygon with a hole, a bow tie and holes that
    overlap; points at random, on and next to the boundaries and on the cell lines."""
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 8, 11, 0.3)
    centres = cell_centres(cells)
    points = [tuple(centres[i]) for i in rng.choice(len(centres), size=min(3, len(centres)),
                                                   replace=False)]
    polygons = list(visibility.visibility_polygons(grid_plan(cells), points))
    outer = shapely.box(0, 0, 4, 4)
    ring = shapely.get_coordinates
    polygons += [outer.difference(shapely.box(1, 1, 2, 2)),
                 # not valid: a bow tie, holes that overlap
                 shapely.Polygon([(0, 0), (3, 3), (3, 0), (0, 3)]),
                 shapely.Polygon(ring(outer), [ring(shapely.box(1, 1, 3, 3)),
                                               ring(shapely.box(2, 2, 3.5, 3.5))])]
    probes = [fragile_points(p, (0.5, 0.5), rng) for p in polygons]
    x0, y0, x1, y1 = shapely.total_bounds(polygons)
    grid = np.stack(np.meshgrid(np.arange(x0 - 1, x1 + 1, side), np.arange(y0 - 1, y1 + 1,
                                                                             side)), -1)
    probes += [rng.uniform((x0 - 1, y0 - 1), (x1 + 1, y1 + 1), size=(2000, 2)),
               grid.reshape(-1, 2)]
    assert_cells_as_geos(polygons, np.concatenate(probes), side)


@pytest.mark.parametrize("where, count", [("ros/nav2_depot/depot.yaml", 24),
                                          ("movingai/den312d.map", 16)])
def test_arrangements_with_cells_are_the_same_bit_for_bit(where, count, monkeypatch):
    """The overlay deciding whole cells (on every overlay, with every polygon) is the one that
    tests every point."""
    plan = load_plan(REAL / where)
    graph = build_roadmap(plan, "grid")
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)]
    points = points[::max(1, len(points) // count)][:count]
    polys = visibility.visibility_polygons(plan, points)
    walls = plan.sight_space.boundary
    built = {}
    for label, min_faces, per_cell in (("points", 10**12, 0.0), ("cells", 0, 0.0),
                                       ("coarse cells", 0, 0.05)):
        monkeypatch.setattr(regions, "CELL_MIN_FACES", min_faces)
        monkeypatch.setattr(regions, "CELL_POINTS", per_cell)
        if per_cell:
            monkeypatch.setattr(regions, "POINTS_PER_CELL", 20.0)
        built[label] = regions.build_arrangement(polys, walls=walls, tiles=2, centres=points)
    for other in ("cells", "coarse cells"):
        assert built[other].node_bits == built["points"].node_bits
        assert np.array_equal(np.asarray(built[other].region_areas),
                              np.asarray(built["points"].region_areas))


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.sampled_from([1e-300, 1e-3, 1.0, 1e200]))
def test_direction_orders_as_the_angle(seed, scale):
    """:func:`~roadmap_stealth.game.membership.direction` sorts directions as ``arctan2`` does,
    axes and signed zeros included, and stays within its error bound of the exact value."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2000, 2)) * scale
    v[:8] = [[1, 0], [0, 1], [-1, 0], [0, -1], [-1, -0.0], [1, 1], [-1, -1], [0, 0]]
    angle, got = np.arctan2(v[:, 1], v[:, 0]), membership.direction(v[:, 0], v[:, 1])
    order = np.argsort(angle, kind="stable")
    assert np.all(np.diff(got[order]) >= 0)
    assert got[7] == 0.0 and got[2] == 2.0 and got[4] == -2.0
    exact = [float(d) for d in _exact_directions(v)]
    assert np.all(np.abs(got - exact) <= membership._ANGLE_ERROR)


def _exact_directions(v: np.ndarray):
    from fractions import Fraction

    for dx, dy in v:
        fx, fy = Fraction(dx), Fraction(dy)
        size = abs(fx) + abs(fy)
        ratio = fy / size if size else Fraction(0)
        yield (2 if math.copysign(1.0, dy) > 0 else -2) - ratio if dx < 0 else ratio
