"""Properties of visibility polygons, ``sees`` and ``visibility_matrix``.

The grid tests compare against ``grid_sees``, an exact rational cell-walking reference that shares
no code with the library, on the most degenerate inputs there are: cell centres, cell corners and
wall points, where sight lines run exactly through vertices and along walls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from shapely.geometry import MultiPolygon, Point, box

from roadmap_stealth.errors import FloorPlanError, InputError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.testing import (
    cell_centres,
    grid_plan,
    grid_sees,
    random_grid,
    random_holes_plan,
    sample_free,
)
from roadmap_stealth.visibility import (
    sees,
    visibility_area,
    visibility_matrix,
    visibility_polygon,
    visibility_polygons,
)
from roadmap_stealth.visibility.exact import classify, star
from roadmap_stealth.visibility.pinch import blocked_at, blocked_at_many
from roadmap_stealth.visibility.planindex import plan_index

SETTINGS = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
grids = arrays(
    bool, st.tuples(st.integers(1, 6), st.integers(1, 6)), elements=st.booleans()
).filter(lambda g: g.any())
# lattice offsets inside a cell: 0 and 1 are walls/corners, 0.5 the centre
offsets = st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0]) | st.floats(0.0, 1.0)


@st.composite
def grid_points(draw, cells: np.ndarray, n: int):
    h, _ = cells.shape
    r, c = np.nonzero(cells)
    out = []
    for _ in range(n):
        k = draw(st.integers(0, len(r) - 1))
        out.append((c[k] + draw(offsets), h - r[k] - 1 + draw(offsets)))
    return out


@st.composite
def grid_case(draw, n: int):
    cells = draw(grids)
    return cells, draw(grid_points(cells, n))


@SETTINGS
@given(grid_case(2))
def test_sees_matches_grid_reference(case) -> None:
    cells, (p, q) = case
    plan = grid_plan(cells)
    assert sees(plan, p, q) == grid_sees(cells, p, q), (p, q)
    assert sees(plan, q, p) == sees(plan, p, q)


@SETTINGS
@given(grids, st.randoms(use_true_random=False))
def test_matrix_matches_reference_on_cell_centres_and_corners(cells, rnd) -> None:
    plan = grid_plan(cells)
    h, w = cells.shape
    corners = [(x, y) for x in range(w + 1) for y in range(h + 1) if plan.contains(x, y)]
    pts = [tuple(c) for c in cell_centres(cells)] + rnd.sample(corners, min(8, len(corners)))
    mat = visibility_matrix(plan, pts)
    ref = np.array([[grid_sees(cells, p, q) for q in pts] for p in pts])
    assert np.array_equal(mat, ref)
    assert np.array_equal(mat, mat.T)


@SETTINGS
@given(grid_case(1), st.integers(0, 2**32 - 1))
def test_polygon_properties_on_grids(case, seed) -> None:
    cells, (p,) = case
    plan = grid_plan(cells)
    check_polygon(plan, p, np.random.default_rng(seed))


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_polygon_properties_random_polygons(seed) -> None:
    rng = np.random.default_rng(seed)
    plan = random_holes_plan(rng, n_holes=int(rng.integers(0, 8)))
    (p,) = sample_free(plan, 1, rng)
    check_polygon(plan, tuple(p), rng)


def check_polygon(plan: FloorPlan, p, rng: np.random.Generator) -> None:
    """Contains p, lies in the free space, star-shaped from p, and agrees with ``sees``."""
    poly = visibility_polygon(plan, p)
    tol = 1e-9 * max(1.0, *np.abs(plan.bounds))
    assert poly.is_valid
    (batch,) = visibility_polygons(plan, [p])  # the batch sweep gives the same polygon
    assert shapely.symmetric_difference(batch, poly).area <= 1e-12 * max(1.0, poly.area)
    assert poly.buffer(tol).covers(Point(p))
    assert plan.free.buffer(tol).covers(poly)
    assert math.isclose(poly.area, visibility_area(plan, p), rel_tol=1e-12)
    fat = poly.buffer(tol)
    for v in shapely.get_coordinates(poly):
        assert fat.covers(shapely.LineString([p, v])), "not star-shaped from p"
    # sees agrees with the polygon away from its boundary
    x0, y0, x1, y1 = plan.bounds
    qs = rng.uniform((x0, y0), (x1, y1), (60, 2))
    qs = qs[shapely.covers(plan.free, shapely.points(qs))]
    boundary = poly.boundary
    for q in qs:
        if boundary.distance(Point(q)) < 1e-7:
            continue
        assert sees(plan, p, tuple(q)) == poly.contains(Point(q)), (p, tuple(q))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.floats(0.3, 8.0))
def test_range_limits_sight_and_area(seed, r) -> None:
    rng = np.random.default_rng(seed)
    plan = random_holes_plan(rng, n_holes=4)
    p, *qs = map(tuple, sample_free(plan, 25, rng))
    full = visibility_polygon(plan, p)
    clipped = visibility_polygon(plan, p, range=r)
    exact = visibility_area(plan, p, range=r)
    disc_exact = shapely.intersection(full, Point(p).buffer(r, quad_segs=4096)).area
    assert math.isclose(exact, disc_exact, rel_tol=2e-6)
    assert math.isclose(clipped.area, exact, rel_tol=1e-9)
    assert clipped.buffer(1e-9).covers(Point(p))
    for q in qs:
        d = math.dist(p, q)
        assert sees(plan, p, q, range=r) == (sees(plan, p, q) and d <= r)
    mat = visibility_matrix(plan, [p, *qs], range=r)
    assert [bool(v) for v in mat[0, 1:]] == [sees(plan, p, q, range=r) for q in qs]


def test_range_is_exact_at_the_boundary() -> None:
    plan = FloorPlan(box(0, 0, 10, 1))
    assert sees(plan, (0.5, 0.5), (3.5, 0.5), range=3.0)
    assert not sees(plan, (0.5, 0.5), (3.5, 0.5), range=2.9999999999999996)
    mat = visibility_matrix(plan, [(0.5, 0.5), (3.5, 0.5)], range=3.0)
    assert mat[0, 1] and mat[1, 0]


@SETTINGS
@given(grids, st.integers(0, 2**32 - 1))
def test_each_viewpoint_decides_pairs_like_the_reference(cells, seed) -> None:
    """Every pair one viewpoint decides on its own (no help from the other end) is right."""
    plan = grid_plan(cells)
    h, w = cells.shape
    rng = np.random.default_rng(seed)
    corners = [(x, y) for x in range(w + 1) for y in range(h + 1) if plan.contains(x, y)]
    pts = np.array([tuple(c) for c in cell_centres(cells)] + corners, dtype=float)
    index = plan_index(plan)
    for i in rng.permutation(len(pts))[:6]:
        votes = classify(star(index, pts[i]), pts)
        for j in np.nonzero(votes >= 0)[0]:
            assert bool(votes[j]) == grid_sees(cells, tuple(pts[i]), tuple(pts[j])), (i, j)


def test_matrix_agrees_with_sees_on_random_polygons() -> None:
    rng = np.random.default_rng(5)
    plan = random_holes_plan(rng, n_holes=10)
    pts = sample_free(plan, 60, rng)
    assert_matrix_matches(plan, pts, lambda p, q: sees(plan, p, q))


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.one_of(st.none(), st.floats(0.5, 6.0)),
       st.integers(1, 9))
def test_matrix_resolved_in_row_blocks_agrees_with_sees(seed, r, rows) -> None:
    """Any block size gives every pair's ``sees`` (with the range), both ways round."""
    import roadmap_stealth.visibility.sight as sight

    rng = np.random.default_rng(seed)
    plan = random_holes_plan(rng, n_holes=4)
    pts = sample_free(plan, 23, rng)
    saved = sight._ROWS
    try:
        sight._ROWS = rows
        mat = visibility_matrix(plan, pts, range=r)
    finally:
        sight._ROWS = saved
    ref = np.array([[sees(plan, tuple(p), tuple(q), range=r) for q in pts] for p in pts])
    assert np.array_equal(mat, ref)


def assert_matrix_matches(plan: FloorPlan, pts, reference) -> None:
    """visibility_matrix(plan, pts) equals reference(p, q) on every pair."""
    mat = visibility_matrix(plan, pts)
    ref = np.array([[reference(tuple(p), tuple(q)) for q in pts] for p in pts], dtype=bool)
    assert np.array_equal(mat, ref.reshape(len(pts), len(pts)))


def test_matrix_agrees_with_sees_on_a_scaled_grid() -> None:
    """Non-dyadic coordinates (cells of 0.1 m): the float fast paths hand over to exact ones."""
    rng = np.random.default_rng(21)
    cells = random_grid(rng, 5, 7, 0.3)
    plan = grid_plan(cells)
    scaled = FloorPlan(shapely.affinity.affine_transform(plan.free, [0.1, 0, 0, 0.1, 0.3, 0.7]))
    h, w = cells.shape
    raw = [tuple(c) for c in cell_centres(cells)]
    raw += [(x, y) for x in range(w + 1) for y in range(h + 1) if plan.contains(x, y)]
    pts = np.array([(0.1 * x + 0.3, 0.1 * y + 0.7) for x, y in raw])
    pts = pts[shapely.covers(scaled.free, shapely.points(pts))]
    assert_matrix_matches(scaled, pts, lambda p, q: sees(scaled, p, q))


@settings(max_examples=15, deadline=None, database=None)
@given(grids, st.sampled_from([30.0, 45.0, 90.0, 1e-7]), st.integers(0, 2**32 - 1))
def test_rotated_grids_valid_polygons_and_exact_matrix(cells, angle, seed) -> None:
    """Rotation breaks the grid's exact collinearities by rounding: polygons must stay valid
    (no ulp-sized spikes or back-steps) and the matrix must still equal ``sees``."""
    plan = grid_plan(cells)

    def turn(g):
        return shapely.affinity.rotate(shapely.affinity.scale(g, 0.3, 0.3, origin=(0, 0)), angle)

    rotated = FloorPlan(turn(plan.free))
    h, w = cells.shape
    raw = [tuple(c) for c in cell_centres(cells)] + [
        (x, y) for x in range(w + 1) for y in range(h + 1)
    ]
    pts = shapely.get_coordinates(turn(shapely.MultiPoint(raw)))
    pts = pts[shapely.covers(rotated.free, shapely.points(pts))][:30]
    for p, poly in zip(pts, visibility_polygons(rotated, pts), strict=True):
        assert poly.is_valid, (angle, tuple(p))
        assert poly.buffer(1e-9).covers(Point(p))
    assert_matrix_matches(rotated, pts, lambda p, q: sees(rotated, p, q))


def test_rotated_grid_regression_wall_continues_across_a_sliver() -> None:
    """Found by fuzzing: two rays a rounding error apart both hit one wall; the ring stepped
    back along the wall by one ulp and the polygon self-intersected."""
    cells = np.array(
        [[1, 1, 1, 1, 1, 1, 1], [1, 0, 0, 1, 1, 1, 0], [1, 0, 1, 0, 1, 1, 1],
         [1, 1, 1, 0, 1, 1, 1], [0, 1, 1, 1, 1, 0, 0], [1, 1, 1, 1, 1, 0, 1]], dtype=bool
    )  # fmt: skip

    def turn(g):
        return shapely.affinity.rotate(
            shapely.affinity.scale(g, 0.3, 0.3, origin=(0, 0)), 90.0, origin=(0.1, 0.2)
        )

    plan = FloorPlan(turn(grid_plan(cells).free))
    pts = shapely.get_coordinates(turn(shapely.MultiPoint([tuple(c) for c in cell_centres(cells)])))
    for p, poly in zip(pts, visibility_polygons(plan, pts), strict=True):
        assert poly.is_valid, tuple(p)
        assert poly.area == pytest.approx(visibility_area(plan, tuple(p)), rel=1e-9)


def test_matrix_on_larger_grid_matches_reference() -> None:
    rng = np.random.default_rng(9)
    cells = random_grid(rng, 10, 14, 0.3)
    plan = grid_plan(cells)
    assert_matrix_matches(plan, cell_centres(cells), lambda p, q: grid_sees(cells, p, q))


@SETTINGS
@given(grids, st.integers(0, 2**32 - 1), st.sampled_from([1.0, 0.1, 0.7]))
def test_vectorised_pinch_rule_matches_rational_reference(cells, seed, scale) -> None:
    plan = grid_plan(cells)
    plan = FloorPlan(shapely.affinity.scale(plan.free, scale, scale, origin=(0, 0)))
    pinches = plan_index(plan).pinches
    if len(pinches.points) == 0:
        return
    rng = np.random.default_rng(seed)
    h, w = cells.shape
    lattice = [(x * scale / 2, y * scale / 2) for x in range(2 * w + 1) for y in range(2 * h + 1)]
    views = np.concatenate([sample_free(plan, 10, rng), np.array(lattice)])
    views = views[shapely.covers(plan.free, shapely.points(views))]
    for k, x in enumerate(pinches.points):
        for p in views:
            if (p == x).all():
                continue
            fast = blocked_at_many(pinches, np.array([k]), (float(p[0]), float(p[1])))[0]
            assert fast == blocked_at(pinches, k, p, x), (k, tuple(p))


def test_pinch_points_block_sight() -> None:
    two_holes = box(0, 0, 4, 4).difference(box(1, 1, 2, 2)).difference(box(2, 2, 3, 3))
    plan = FloorPlan(two_holes)
    assert not sees(plan, (1.5, 2.5), (2.5, 1.5))  # through the shared corner (2, 2)
    assert sees(plan, (1.5, 2.5), (2, 2))  # up to the corner is fine
    assert sees(plan, (0.5, 0.5), (1.5, 0.5))
    touching_parts = FloorPlan(MultiPolygon([box(0, 0, 1, 1), box(1, 1, 2, 2)]))
    assert not sees(touching_parts, (0.5, 0.5), (1.5, 1.5))
    assert visibility_area(touching_parts, (0.5, 0.5)) == pytest.approx(1.0, rel=1e-12)


def test_viewpoint_at_a_pinch_point_sees_both_sectors() -> None:
    """Brute force: a pinch viewpoint's polygon equals the sampled set of points it sees."""
    plan = FloorPlan(box(0, 0, 4, 4).difference(box(1, 1, 2, 2)).difference(box(2, 2, 3, 3)))
    p = (2.0, 2.0)
    poly = visibility_polygon(plan, p)
    n = 60
    ticks = (np.arange(n) + 0.5) * 4 / n
    seen = 0
    for q in np.stack(np.meshgrid(ticks, ticks), -1).reshape(-1, 2):
        if not plan.contains(*q):
            continue
        seen += sees(plan, p, tuple(q))
        if poly.boundary.distance(Point(q)) > 1e-9:
            assert sees(plan, p, tuple(q)) == poly.contains(Point(q)), tuple(q)
    assert poly.area == pytest.approx(seen * (4 / n) ** 2, rel=0.05)
    # CGAL locates p in ONE face and reports one sector only: it cannot represent this case
    assert visibility_area(plan, p, backend="cgal") < poly.area


def test_batch_equals_single_and_backends_named() -> None:
    rng = np.random.default_rng(1)
    cells = random_grid(rng, 6, 6, 0.3)
    plan = grid_plan(cells)
    pts = cell_centres(cells)
    batch = visibility_polygons(plan, pts)
    for p, poly in zip(pts, batch, strict=True):
        assert poly.equals(visibility_polygon(plan, tuple(p)))
    with pytest.raises(InputError, match="backend"):
        visibility_polygon(plan, tuple(pts[0]), backend="visilibity")


def test_bad_input_raises_library_errors() -> None:
    plan = FloorPlan(box(0, 0, 4, 4).difference(box(1, 1, 2, 2)))
    with pytest.raises(FloorPlanError, match="outside the free space"):
        visibility_polygon(plan, (1.5, 1.5))
    with pytest.raises(FloorPlanError):
        sees(plan, (0.5, 0.5), (9, 9))
    with pytest.raises(FloorPlanError, match="points\\[1\\]"):
        visibility_matrix(plan, [(0.5, 0.5), (1.5, 1.5)])
    with pytest.raises(InputError, match="range"):
        visibility_polygon(plan, (0.5, 0.5), range=-1)
    with pytest.raises(InputError, match="points"):
        visibility_polygons(plan, [1, 2, 3])


@pytest.mark.parametrize("seed", range(4))
def test_shared_stars_give_the_same_matrix_and_polygons_with_one_sweep_per_point(seed,
                                                                                 monkeypatch):
    """Inside ``sharing_stars`` the matrix and the polygons are those computed apart, and each
    viewpoint is swept once (repeated points too); nothing is kept after the block."""
    from roadmap_stealth import visibility
    from roadmap_stealth.visibility import exact, starmemo

    rng = np.random.default_rng(seed)
    if seed % 2:
        plan = random_holes_plan(rng, n_holes=5)
        pts = sample_free(plan, 12, rng)
    else:
        cells = random_grid(rng, 9, 7, 0.3)
        plan, pts = grid_plan(cells), cell_centres(cells)[:30]
    pts = np.concatenate([pts, pts[:3]])  # repeated viewpoints
    matrix = visibility_matrix(plan, pts, range=3.0)
    polygons = visibility_polygons(plan, pts[::2], range=2.5)
    unlimited = visibility_polygons(plan, pts[1::2])
    swept: list[int] = []
    sweep = exact._swept
    monkeypatch.setattr(exact, "_swept",
                        lambda index, p, full: swept.append(len(p)) or sweep(index, p, full))
    with visibility.sharing_stars(plan):
        shared_polygons = visibility_polygons(plan, pts[::2], range=2.5)
        shared_matrix = visibility_matrix(plan, pts, range=3.0)
        again = visibility_polygons(plan, pts[1::2])
    assert (shared_matrix == matrix).all()
    assert [shapely.to_wkb(p) for p in shared_polygons] == [shapely.to_wkb(p) for p in polygons]
    assert [shapely.to_wkb(p) for p in again] == [shapely.to_wkb(p) for p in unlimited]
    assert sum(swept) == len({tuple(p) for p in pts.tolist()})
    assert not starmemo._MEMOS


def _star_bytes(st) -> tuple:
    """Every field of a Star, arrays as their bytes (two stars equal bit for bit); the plan's
    pinch index by identity."""
    import dataclasses

    return tuple((f.name, id(st.pinches)) if f.name == "pinches" else
                 (f.name, np.asarray(getattr(st, f.name)).tobytes(),
                  np.asarray(getattr(st, f.name)).shape) for f in dataclasses.fields(st))


@pytest.mark.parametrize("where", ["ros/nav2_depot/depot.yaml", "movingai/den312d.map",
                                   "ros/aws_small_warehouse/map.yaml"])
def test_block_sweeps_give_the_one_viewpoint_stars_on_lattice_maps(where) -> None:
    """On a pixel map the node centres and wall vertices share one lattice, so atan2 misorders
    vertices of one direction around almost every viewpoint; the block sweep repairs them as
    :func:`star` does, and every star it returns is :func:`star`'s, bit for bit."""
    from pathlib import Path

    from roadmap_stealth import build_roadmap, load_plan
    from roadmap_stealth.visibility.exact import stars

    plan = load_plan(Path(__file__).parent / "data" / "real" / where)
    graph = build_roadmap(plan, "grid")
    pts = np.array([graph.nodes[v]["pos"] for v in sorted(graph.nodes)], dtype=float)
    pts = pts[np.random.default_rng(0).permutation(len(pts))[:120]]
    index = plan_index(plan)
    for p, batch in zip(pts, stars(index, pts), strict=True):
        assert _star_bytes(batch) == _star_bytes(star(index, p)), p


@SETTINGS
@given(grids)
def test_block_sweeps_give_the_one_viewpoint_stars_on_grids(cells) -> None:
    from roadmap_stealth.visibility.exact import stars

    plan = grid_plan(cells)
    h, w = cells.shape
    corners = [(x + 0.5 * (y % 2), y) for x in range(w + 1) for y in range(h + 1)
               if plan.contains(x + 0.5 * (y % 2), y)]
    pts = np.array([tuple(c) for c in cell_centres(cells)] + corners, dtype=float)
    index = plan_index(plan)
    for p, batch in zip(pts, stars(index, pts), strict=True):
        assert _star_bytes(batch) == _star_bytes(star(index, p)), p
