"""The raster area model: cell-centre estimates against shapely.union_all within the stated
error bound, exact on cell-aligned rectangles, and games using it never claim optimality."""

import functools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Polygon, box

import roadmap_stealth.game.regions as regions
from roadmap_stealth.game import GameOptions, PolygonCover, build_game
from roadmap_stealth.game.raster import Grid, raster_error_bound
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


def test_cell_aligned_rectangles_are_exact():
    grid = Grid((0.0, 0.0, 10.0, 10.0), cell=0.5)
    arr = grid.arrangement([box(1.0, 1.0, 4.0, 3.0), box(2.0, 2.0, 6.0, 5.0), None])
    assert arr.area_model == "raster" and arr.cell == 0.5
    assert arr.area(arr.node_bits[0]) == pytest.approx(6.0, abs=1e-12)
    assert arr.area(arr.node_bits[0] | arr.node_bits[1]) == pytest.approx(
        shapely.union_all([box(1, 1, 4, 3), box(2, 2, 6, 5)]).area, abs=1e-12)
    assert arr.node_bits[2] == 0


polygons = st.builds(
    lambda x, y, w, h, angle, hole: (
        affinity.rotate(box(x, y, x + w, y + h), angle, origin="center")
        .difference(box(x + w / 3, y + h / 3, x + w / 2, y + h / 2) if hole else Polygon())),
    st.floats(0, 6), st.floats(0, 6), st.floats(0.2, 4), st.floats(0.2, 4), st.floats(0, 90),
    st.booleans())


@settings(max_examples=60, deadline=None)
@given(st.lists(polygons, min_size=1, max_size=6), st.sampled_from([0.05, 0.1, 0.37]),
       st.data())
def test_raster_area_of_any_union_is_within_the_stated_bound(polys, cell, data):
    grid = Grid((-3.0, -3.0, 13.0, 13.0), cell=cell)
    arr = grid.arrangement(polys)
    chosen = data.draw(st.lists(st.integers(0, len(polys) - 1), min_size=1, unique=True))
    exact = shapely.union_all([polys[i] for i in chosen])
    estimate = arr.area(arr.union_bits(chosen))
    assert abs(estimate - exact.area) <= raster_error_bound(exact, cell) + 1e-9


def test_games_with_raster_areas_report_the_model_and_never_claim_optimality():
    plan, graph = small()
    exact = build_game(plan, graph, (1.5, 6.5), (0.5, 7.5), 2, 3.0)
    raster = build_game(plan, graph, (1.5, 6.5), (0.5, 7.5), 2, 3.0,
                        GameOptions(area_model="raster", raster_cell=0.02))
    assert (exact.area_model, raster.area_model) == ("exact", "raster")
    a, b = solve(exact, "minimax"), solve(raster, "minimax")
    assert a.optimal and a.stats["area_model"] == "exact"
    assert a.stats["area_error_bound"] < 1e-9
    assert not b.optimal and b.stats["area_model"] == "raster"
    path = b.agent_path
    seen = shapely.union_all([raster.polygons[v] for v in path])
    assert abs(raster.seen_area(path) - seen.area) <= b.stats["area_error_bound"]
    # the raster game's value is the exact game's within the bound of the paths involved
    assert abs(b.value - a.value) <= max(b.stats["area_error_bound"],
                                         raster.area_error_bound(a.agent_path)) + 1e-9


def test_auto_switches_to_the_raster_beyond_the_polygon_limit(monkeypatch):
    polys = [box(i, 0, i + 2, 1) for i in range(5)]
    assert PolygonCover(polys).arrangement(range(5)).area_model == "exact"
    monkeypatch.setattr(regions, "EXACT_POLYGON_LIMIT", 4)
    auto = PolygonCover(polys).arrangement(range(5))
    assert auto.area_model == "raster"
    assert auto.area(auto.all_bits) == pytest.approx(6.0, rel=0.02)
    assert PolygonCover(polys, area_model="exact").arrangement(range(5)).area_model == "exact"


def test_bad_area_models_are_refused():
    from roadmap_stealth.errors import GameError

    with pytest.raises(GameError, match="unknown area model"):
        PolygonCover([box(0, 0, 1, 1)], area_model="pixels")
    with pytest.raises(GameError, match="raster cell"):
        PolygonCover([box(0, 0, 1, 1)], cell=-1.0)
    assert np.isfinite(raster_error_bound(box(0, 0, 1, 1), 0.1))


def test_the_command_line_chooses_the_area_model(run_cli):
    """``--area-model``/``--raster-cell`` reach the game: a raster solve reports its model and
    bound and claims no optimality, and its value is within the bound of the exact one's on the
    same principal variation (the exact game's seen area along the raster game's path)."""
    import json

    grid = str(bundled_map("grid_10x10.txt"))
    argv = ["solve", grid, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "3", "-P", "3",
            "--json"]
    exact = json.loads(run_cli(*argv)[1])
    raster = json.loads(run_cli(*argv, "--area-model", "raster", "--raster-cell", "0.05")[1])
    assert exact["stats"]["area_model"] == "exact" and exact["optimal"]
    assert raster["stats"]["area_model"] == "raster" and not raster["optimal"]
    plan, graph = small()
    game = build_game(plan, graph, (0.5, 0.5), (9.5, 9.5), 3, 3.0,
                      GameOptions(area_model="exact"))
    seen_exact = game.seen_area(raster["agent_nodes"])
    assert raster["value"] == pytest.approx(raster["area"] - 3.0 * raster["detections"])
    assert abs(raster["area"] - seen_exact) <= raster["stats"]["area_error_bound"]
    assert raster["area"] != seen_exact  # a raster estimate, not the exact area again
