"""Loaders: ASCII grids, GeoJSON, SVG, and the shared error handling of load_plan."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from shapely.geometry import box

from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import (
    MAX_GRID_CELLS,
    bundled_map,
    bundled_maps,
    load_plan,
    plan_from_array,
    plan_from_ascii,
)
from roadmap_stealth.loaders.vectorise import cell_corner_count as grid_corner_count


def cell_union_reference(free: np.ndarray, cell: float = 1.0, origin=(0.0, 0.0)):
    """Independent reference: one box per free cell, unioned by shapely."""
    rows = free.shape[0]
    boxes = [
        box(origin[0] + c * cell, origin[1] + (rows - r - 1) * cell,
            origin[0] + (c + 1) * cell, origin[1] + (rows - r) * cell)
        for r, c in zip(*np.nonzero(free), strict=True)
    ]
    return shapely.union_all(boxes)


# ----------------------------------------------------------------------------- ASCII grids


def test_ascii_cell_geometry_follows_the_fixed_convention():
    plan = plan_from_ascii("#..\n...\n")  # H = 2: row 0 is y in [1, 2]
    assert plan.grid.tolist() == [[False, True, True], [True, True, True]]
    assert plan.area == 5
    assert not plan.contains(0.5, 1.5)  # cell (0, 0) is blocked: top-left
    assert plan.contains(0.5, 0.5) and plan.contains(2.5, 1.5)
    assert plan.bounds == (0.0, 0.0, 3.0, 2.0)


def test_ascii_blocked_characters_and_others_free():
    plan = plan_from_ascii("#X x.\n")
    assert plan.grid.tolist() == [[False, False, True, True, True]]


def test_ascii_trailing_newline_crlf_and_bom_are_fine():
    a = plan_from_ascii("..#\n#..\n")
    b = plan_from_ascii("\ufeff..#\r\n#..\r\n")
    c = plan_from_ascii("..#\n#..")
    assert a.grid.tolist() == b.grid.tolist() == c.grid.tolist()


@pytest.mark.parametrize(
    "text, fragment",
    [("", "empty"), ("\n", "empty"), ("...\n..\n...\n", "line 2"), ("...\n\n...", "line 2"),
     ("###\n###\n", "no free cell")],
)
def test_ascii_errors(text, fragment):
    with pytest.raises(FloorPlanError, match=fragment):
        plan_from_ascii(text, source="x.txt")


def test_ascii_size_limit_is_checked_before_allocation():
    width = MAX_GRID_CELLS // 10 + 1
    with pytest.raises(FloorPlanError, match="limit"):
        plan_from_ascii(("." * width + "\n") * 10)


@settings(max_examples=60, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 9), st.integers(1, 9))),
       st.sampled_from([1.0, 0.5, 2.5]), st.tuples(st.integers(-5, 5), st.integers(-5, 5)))
def test_grid_free_space_equals_union_of_cells(free, cell, origin):
    if not free.any():
        with pytest.raises(FloorPlanError):
            plan_from_array(free, cell, origin)
        return
    plan = plan_from_array(free, cell, origin)
    ref = cell_union_reference(free, cell, origin)
    assert plan.free.is_valid
    assert math.isclose(plan.area, free.sum() * cell * cell)
    assert plan.free.symmetric_difference(ref).area < 1e-9
    text = "\n".join("".join("." if v else "#" for v in row) for row in free)
    assert np.array_equal(plan_from_ascii(text).grid, free)
    # no vertex in the middle of a straight wall: one vertex per wall corner, counted apart
    rings = [r for poly in plan.polygons for r in (poly.exterior, *poly.interiors)]
    assert sum(len(r.coords) - 1 for r in rings) == grid_corner_count(free)


def test_too_intricate_grid_is_refused_before_its_outline_is_built():
    checkerboard = (np.add.outer(np.arange(500), np.arange(500)) % 2).astype(bool)
    with pytest.raises(FloorPlanError, match="corners"):
        plan_from_array(checkerboard)


def test_grid_array_is_read_only_copy():
    free = np.ones((2, 2), bool)
    plan = plan_from_array(free)
    free[0, 0] = False
    assert plan.grid.all()
    with pytest.raises(ValueError):
        plan.grid[0, 0] = False


def test_plan_from_array_rejects_bad_arrays():
    with pytest.raises(FloorPlanError, match="2-D"):
        plan_from_array(np.ones(4, bool))
    with pytest.raises(FloorPlanError, match="boolean"):
        plan_from_array(np.full((2, 2), 3))
    with pytest.raises(FloorPlanError, match="cell_size"):
        plan_from_array(np.ones((2, 2), bool), cell_size=0)


# ----------------------------------------------------------------------------- GeoJSON


def write(tmp_path, name, content):
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


SQUARE = [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]]
HOLE = [[2, 2], [4, 2], [4, 4], [2, 4], [2, 2]]


def feature(coords, role=None, kind="Polygon"):
    props = {} if role is None else {"role": role}
    return {"type": "Feature", "properties": props,
            "geometry": {"type": kind, "coordinates": coords}}


def test_geojson_obstacles_and_holes_are_subtracted(tmp_path):
    doc = {"type": "FeatureCollection", "units": "ft", "features": [
        feature([SQUARE[0], HOLE]),
        feature([[[6, 6], [8, 6], [8, 8], [6, 8], [6, 6]]], role="wall"),
        feature([[[[10, 0], [12, 0], [12, 2], [10, 2], [10, 0]]]], role="floor",
                kind="MultiPolygon"),
    ]}
    plan = load_plan(write(tmp_path, "p.geojson", doc))
    assert plan.units == "ft"
    assert math.isclose(plan.area, 100 - 4 - 4 + 4)
    assert not plan.contains(3, 3) and not plan.contains(7, 7) and plan.contains(11, 1)


def test_geojson_features_without_geometry_are_skipped_with_a_note(tmp_path):
    doc = {"type": "FeatureCollection", "features": [
        feature(SQUARE), {"type": "Feature", "properties": {"name": "legend"}, "geometry": None}]}
    plan = load_plan(write(tmp_path, "p.geojson", doc))
    assert plan.area == 100
    assert plan.notes == ("features[1] (legend): skipped a feature without geometry",)


def test_geojson_bare_geometry_and_json_extension(tmp_path):
    plan = load_plan(write(tmp_path, "p.json", {"type": "Polygon", "coordinates": SQUARE}))
    assert plan.area == 100 and plan.units == "m"


BOWTIE = [[[0, 0], [2, 2], [2, 0], [0, 2], [0, 0]]]


@pytest.mark.parametrize(
    "doc, fragment",
    [
        ({"type": "Point", "coordinates": [0, 0]}, "not supported"),
        ({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1]]]}, "at least 4"),
        ({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 2]]]}, "at least 4"),
        ({"type": "Polygon", "coordinates": [[[0, 0], ["a", 0], [1, 1], [0, 0]]]}, "numbers"),
        ({"type": "Polygon", "coordinates": [[[0, 0], [True, 0], [1, 1], [0, 0]]]}, "numbers"),
        ({"type": "Polygon", "coordinates": "nope"}, "list"),
        ({"type": "Polygon", "coordinates": BOWTIE}, "invalid polygon"),
        ({"type": "FeatureCollection", "features": [feature(SQUARE, role="lava")]}, "lava"),
        ({"type": "FeatureCollection", "features": [feature(SQUARE, role="wall")]}, "no free"),
        ({"type": "FeatureCollection", "features": [7]}, "not a Feature"),
        ({"features": []}, "not GeoJSON"),
        ([1, 2], "not GeoJSON"),
    ],
)
def test_geojson_errors_name_the_file(tmp_path, doc, fragment):
    path = write(tmp_path, "bad.geojson", doc)
    with pytest.raises(FloorPlanError, match=fragment) as info:
        load_plan(path)
    assert str(path) in str(info.value)


def test_geojson_rejects_nan_and_bad_json(tmp_path):
    text = '{"type": "Polygon", "coordinates": [[[0, 0], [NaN, 0], [1, 1], [0, 0]]]}'
    with pytest.raises(FloorPlanError, match="non-finite"):
        load_plan(write(tmp_path, "nan.geojson", text))
    with pytest.raises(FloorPlanError, match="line 1"):
        load_plan(write(tmp_path, "broken.geojson", '{"type": '))


def test_geojson_repair_fixes_a_bowtie_and_says_so(tmp_path):
    path = write(tmp_path, "bow.geojson", {"type": "Polygon", "coordinates": BOWTIE})
    plan = load_plan(path, repair=True)
    assert plan.free.is_valid and math.isclose(plan.area, 2.0)
    assert plan.notes and "repaired" in plan.notes[0]


# ----------------------------------------------------------------------------- load_plan


def test_load_plan_file_errors(tmp_path):
    with pytest.raises(FloorPlanError, match="no such floor plan file"):
        load_plan(tmp_path / "missing.txt")
    with pytest.raises(FloorPlanError, match="unknown floor plan format"):
        load_plan(write(tmp_path, "plan.dwg", "x"))
    bad = tmp_path / "latin.txt"
    bad.write_bytes(b"..\xff\n...\n")
    with pytest.raises(FloorPlanError, match="UTF-8") as info:
        load_plan(bad)
    assert "latin.txt" in str(info.value)
    with pytest.raises(FloorPlanError, match="SVG plans only"):
        load_plan(bundled_map("grid_10x10"), scale=2.0)
    (tmp_path / "sub.txt").mkdir()
    with pytest.raises(FloorPlanError, match="directory"):
        load_plan(tmp_path / "sub.txt")


def test_bundled_maps_load_and_have_the_promised_shape():
    assert {"paper_25x15.txt", "grid_10x10.txt", "office.geojson", "office.svg",
            "slanted.geojson"} <= set(bundled_maps())
    paper = load_plan(bundled_map("paper_25x15"))
    assert paper.grid.shape == (15, 25) and 250 <= paper.grid.sum() <= 300
    small = load_plan(bundled_map("grid_10x10"))
    assert small.grid.shape == (10, 10) and 0 < (~small.grid).sum() < 25
    office = load_plan(bundled_map("office.geojson"))
    minx, miny, maxx, maxy = office.bounds
    assert (maxx - minx, maxy - miny) == (30, 20)
    slanted = load_plan(bundled_map("slanted.geojson"))
    edges = np.diff(shapely.get_coordinates(slanted.free.boundary), axis=0)
    assert (np.abs(edges).min(axis=1) > 1e-6).any()  # some wall is neither horizontal nor vertical
    with pytest.raises(FloorPlanError, match="no bundled map"):
        bundled_map("atlantis")


@settings(max_examples=30, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 7), st.integers(1, 7))).filter(lambda a: a.any()))
def test_grid_drawn_as_geojson_obstacles_loads_to_the_same_free_space(free):
    from roadmap_stealth.loaders import plan_from_geojson

    rows, cols = free.shape
    blocked = [
        {"type": "Feature", "properties": {"role": "obstacle"},
         "geometry": shapely.geometry.mapping(box(c, rows - r - 1, c + 1, rows - r))}
        for r, c in zip(*np.nonzero(~free), strict=True)
    ]
    floor = {"type": "Feature", "properties": {"role": "floor"},
             "geometry": shapely.geometry.mapping(box(0, 0, cols, rows))}
    doc = json.loads(json.dumps({"type": "FeatureCollection", "features": [floor, *blocked]}))
    from_geojson = plan_from_geojson(doc)
    from_grid = plan_from_array(free)
    assert from_geojson.free.symmetric_difference(from_grid.free).area == 0
