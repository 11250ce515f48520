"""Differential tests: our visibility polygons against CGAL's (pyvispoly), area to 1e-9 relative.

CGAL represents every pinch configuration shapely allows (holes touching holes or the shell at a
point, MultiPolygon parts touching at a point), so no case is excluded here; viewpoints that are
themselves pinch points are compared against the brute-force reference in test_visibility.py.
"""

from __future__ import annotations

import glob
import importlib
import os

import numpy as np
import pytest
import shapely

from roadmap_stealth.testing import (
    cell_centres,
    grid_plan,
    random_grid,
    random_holes_plan,
    sample_free,
)
from roadmap_stealth.visibility import visibility_polygon, visibility_polygons, visibility_ring

pytest.importorskip("pyvispoly")

REL = 1e-9
MAPS = os.path.join(os.path.dirname(__file__), "..", "roadmap_stealth", "maps")


def assert_same_as_cgal(plan, points, range=None) -> None:
    """Exact areas (single-viewpoint path) and batch polygon areas both match CGAL's."""
    bad = []
    batch = visibility_polygons(plan, points, range=range)
    for p, poly in zip(points, batch, strict=True):
        p = (float(p[0]), float(p[1]))
        _, ours = visibility_ring(plan, p, range, "exact")
        _, ref = visibility_ring(plan, p, range, "cgal")
        tol = REL * max(abs(ref), 1e-300)
        if abs(ours - ref) > tol or abs(poly.area - ref) > max(tol, 1e-12 * ref):
            bad.append((p, ours, poly.area, ref))
    assert not bad, f"{len(bad)} of {len(points)} viewpoints differ from CGAL, e.g. {bad[:3]}"


def assert_same_shape(plan, points) -> None:
    """The polygons themselves agree (not just their areas)."""
    for p in points:
        ours = visibility_polygon(plan, tuple(p), backend="exact")
        ref = visibility_polygon(plan, tuple(p), backend="cgal")
        diff = shapely.symmetric_difference(ours, ref).area
        assert diff <= REL * ref.area, (tuple(p), diff)


@pytest.mark.parametrize("seed", range(4))
def test_random_grids_every_cell_centre(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 12, 18, 0.3)
    plan = grid_plan(cells)
    pts = np.concatenate([cell_centres(cells), sample_free(plan, 100, rng)])
    assert_same_as_cgal(plan, pts)
    assert_same_shape(plan, pts[::7])


@pytest.mark.parametrize("seed", range(4))
def test_random_polygons_with_holes(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    plan = random_holes_plan(rng, n_holes=8)
    pts = sample_free(plan, 250, rng)
    assert_same_as_cgal(plan, pts)
    assert_same_shape(plan, pts[::10])


def test_viewpoints_on_walls_and_corners() -> None:
    rng = np.random.default_rng(7)
    cells = random_grid(rng, 8, 8, 0.3)
    plan = grid_plan(cells)
    coords = shapely.get_coordinates(plan.free)
    pinch = {
        tuple(x)
        for x in __import__("roadmap_stealth.visibility.planindex", fromlist=["plan_index"])
        .plan_index(plan)
        .pinches.points
    }
    corners = [c for c in np.unique(coords, axis=0) if tuple(c) not in pinch]
    # midpoints of walls
    boundary = plan.free.boundary
    mids = shapely.get_coordinates(
        shapely.line_interpolate_point(boundary, np.linspace(0, 1, 40), normalized=True)
    )
    mids = [m for m in mids if tuple(m) not in pinch]
    assert_same_as_cgal(plan, np.array(corners + mids))


def test_range_areas_match_cgal_clipped() -> None:
    """Clipping CGAL's polygon and ours to the same disc gives the same exact area."""
    rng = np.random.default_rng(11)
    plan = random_holes_plan(rng)
    pts = sample_free(plan, 60, rng)
    for r in (0.7, 3.0, 50.0):
        assert_same_as_cgal(plan, pts, range=r)


def _bundled_plans():
    try:
        loaders = importlib.import_module("roadmap_stealth.loaders")
        load_plan = loaders.load_plan
    except (ImportError, AttributeError):
        return []
    out = []
    for path in sorted(glob.glob(os.path.join(MAPS, "*"))):
        out.append(pytest.param(path, load_plan, id=os.path.basename(path)))
    return out


@pytest.mark.parametrize("path,load_plan", _bundled_plans())
def test_bundled_maps(path: str, load_plan) -> None:
    try:
        plan = load_plan(path)
    except ImportError as exc:  # a loader for this format is not available
        pytest.skip(str(exc))
    rng = np.random.default_rng(2024)
    pts = sample_free(plan, 1000, rng)
    if plan.grid is not None:
        free = np.asarray(plan.grid, dtype=bool)
        h = free.shape[0]
        r, c = np.nonzero(free)
        x0, y0 = plan.origin
        s = plan.cell_size
        centres = np.column_stack([x0 + (c + 0.5) * s, y0 + (h - r - 0.5) * s])
        pts = np.concatenate([pts, centres])
    assert_same_as_cgal(plan, pts)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(40))
def test_big_sweep(seed: int) -> None:
    rng = np.random.default_rng(10_000 + seed)
    cells = random_grid(rng, 20, 30, float(rng.uniform(0.1, 0.5)))
    plan = grid_plan(cells)
    assert_same_as_cgal(plan, np.concatenate([cell_centres(cells), sample_free(plan, 500, rng)]))
    plan = random_holes_plan(rng, n_holes=int(rng.integers(1, 20)))
    assert_same_as_cgal(plan, sample_free(plan, 1000, rng))
