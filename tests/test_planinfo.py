"""``plan_info`` and ``roadmap-stealth info``: what was loaded, checked against numbers computed
independently from the files (cell counts from the text, areas from hand-built shapes)."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map, load_plan, plan_from_array
from roadmap_stealth.planinfo import format_info, plan_info

REQUIRED = ("format", "units", "free_area", "bounds", "components", "holes", "crs", "notes")


def run_info_json(capsys, path) -> dict:
    assert main(["info", str(path), "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    return json.loads(out)


@pytest.mark.parametrize("name", ["paper_25x15.txt", "grid_10x10.txt"])
def test_info_of_ascii_grids_counts_cells_from_the_text(capsys, name):
    path = bundled_map(name)
    rows = path.read_text().splitlines()
    free = sum(ch not in "#X" for row in rows for ch in row)
    doc = run_info_json(capsys, path)
    assert all(key in doc for key in REQUIRED)
    assert doc["format"] == "ascii" and doc["crs"] is None
    assert doc["free_area"] == free
    assert doc["bounds"] == [0, 0, len(rows[0]), len(rows)]
    assert doc["grid"]["rows"] == len(rows) and doc["grid"]["cols"] == len(rows[0])
    assert doc["grid"]["free_cells"] == free


@pytest.mark.parametrize("name,fmt", [("office.geojson", "geojson"), ("office.svg", "svg")])
def test_info_of_vector_plans(capsys, name, fmt):
    doc = run_info_json(capsys, bundled_map(name))
    assert doc["format"] == fmt
    assert doc["bounds"] == [0, 0, 30, 20]
    assert doc["components"] == 1
    assert "grid" not in doc


def test_components_and_holes_of_a_hand_built_grid():
    grid = [
        [1, 1, 1, 0, 1],
        [1, 0, 1, 0, 1],
        [1, 1, 1, 0, 1],
    ]
    info = plan_info(plan_from_array(grid))
    assert info["components"] == 2 and info["holes"] == 1
    assert info["free_area"] == 11 and info["format"] == "memory"


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=6, max_size=6), min_size=5, max_size=5))
def test_free_area_is_the_free_cell_count(cells):
    if not any(map(any, cells)):
        return
    info = plan_info(plan_from_array(cells, cell_size=0.5, origin=(-3.0, 2.0)))
    assert info["free_area"] == pytest.approx(0.25 * sum(map(sum, cells)), rel=1e-12)
    minx, miny, maxx, maxy = info["bounds"]
    assert -3.0 <= minx <= maxx <= 0.0 and 2.0 <= miny <= maxy <= 4.5


def test_plain_text_names_what_was_read(capsys):
    assert main(["info", str(bundled_map("paper_25x15"))]) == 0
    out = capsys.readouterr().out
    assert "ascii" in out and "258" in out and "15 rows x 25 columns" in out
    info = plan_info(load_plan(bundled_map("office.geojson")))
    assert "CRS none" in format_info(info)


def test_info_of_a_missing_file_is_one_line_exit_2(capsys, tmp_path):
    assert main(["info", str(tmp_path / "nope.geojson")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "nope.geojson" in captured.err
