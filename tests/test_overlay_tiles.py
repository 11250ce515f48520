"""The fast overlay cut into tiles gives the regions of the overlay in one piece.

Large overlays are noded, polygonised and assigned tile by tile (``regions._tiled_faces``).
The references: the same overlay in one piece (regions, bit sets, areas up to the snap rounding
of the tile cuts) and shapely's own union areas of the polygons.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_roadmap, load_plan, visibility
from roadmap_stealth.game import regions
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.testing import cell_centres, grid_plan, random_grid

REAL = Path(__file__).parent / "data" / "real"


def _node_polygons(plan, count: int):
    graph = build_roadmap(plan, "grid")
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)]
    step = max(1, len(points) // count)
    return visibility.visibility_polygons(plan, points[::step][:count])


def _same_regions(polys, walls, tiles: int, rng: np.random.Generator) -> None:
    one = regions.build_arrangement(polys, walls=walls, tiles=1)
    cut = regions.build_arrangement(polys, walls=walls, tiles=tiles)
    assert one.method == cut.method == "walls"
    # the same regions in the same order: every polygon's bit set is the same int
    assert cut.node_bits == one.node_bits
    assert cut.region_areas == pytest.approx(one.region_areas, rel=1e-6, abs=1e-9)
    live = [k for k, p in enumerate(polys) if p is not None and not p.is_empty]
    for _ in range(20):
        chosen = rng.choice(live, size=min(len(live), int(rng.integers(1, 6))), replace=False)
        want = shapely.union_all([polys[k] for k in chosen]).area
        assert cut.area(cut.union_bits(chosen)) == pytest.approx(want, rel=1e-10, abs=1e-10)
        assert cut.area(cut.union_bits(chosen)) == pytest.approx(
            one.area(one.union_bits(chosen)), rel=1e-12, abs=1e-10)


@pytest.mark.parametrize("where, tiles", [("ros/nav2_depot/depot.yaml", 3),
                                          ("wrld/westport-house-floor-1.geojson", 4),
                                          ("movingai/den312d.map", 2)])
def test_tiles_give_the_one_overlay_regions_on_real_plans(where, tiles):
    plan = load_plan(REAL / where)
    polys = _node_polygons(plan, 16)
    _same_regions(polys, plan.sight_space.boundary, tiles, np.random.default_rng(0))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), tiles=st.integers(2, 5), count=st.integers(2, 8))
def test_tiles_give_the_one_overlay_regions_on_random_grids(seed, tiles, count):
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 9, 12, 0.25)
    plan = grid_plan(cells)
    centres = cell_centres(cells)
    points = [tuple(centres[i]) for i in rng.choice(len(centres), size=count, replace=False)]
    polys = visibility.visibility_polygons(plan, points)
    _same_regions(polys, plan.sight_space.boundary, tiles, rng)


def test_only_large_overlays_are_tiled():
    assert regions.overlay_tiles(0, 500) == regions.overlay_tiles(2000, 500) == 1
    assert regions.overlay_tiles(2250, 10) == 2
    assert regions.overlay_tiles(7107, 70) == 4
    assert regions.overlay_tiles(21_195, 180) == 9
    # a bundled map's default game overlays in one piece, exactly as without tiles
    plan = load_plan(bundled_map("office.geojson"))
    polys = _node_polygons(plan, 30)
    edges, _ = regions.window_edges(polys, plan.sight_space.boundary)
    assert regions.overlay_tiles(len(edges), len(polys)) == 1
    default = regions.build_arrangement(polys, walls=plan.sight_space.boundary)
    one = regions.build_arrangement(polys, walls=plan.sight_space.boundary, tiles=1)
    assert (default.region_areas, default.node_bits) == (one.region_areas, one.node_bits)
