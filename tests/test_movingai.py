"""MovingAI benchmark maps: header, passable/blocked characters, geometry like ASCII grids, and
one-line errors naming the line for headers that lie."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import load_plan, plan_from_ascii, plan_from_movingai


def movingai_text(rows: list[str], kind: str = "octile") -> str:
    return f"type {kind}\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows) + "\n"


@settings(max_examples=40, deadline=None)
@given(st.lists(st.text(alphabet=".GS@OTW", min_size=5, max_size=5), min_size=1, max_size=6))
def test_passable_and_blocked_characters(rows):
    passable = np.array([[ch in ".GS" for ch in row] for row in rows])
    if not passable.any():
        with pytest.raises(FloorPlanError, match="no passable"):
            plan_from_movingai(movingai_text(rows))
        return
    plan = plan_from_movingai(movingai_text(rows))
    assert np.array_equal(plan.grid, passable)
    assert plan.area == passable.sum() and plan.format == "movingai" and plan.units == "cell"
    # the same cells as an ASCII grid ('#' blocked): the same free space
    ascii_rows = ["".join("." if ok else "#" for ok in row) for row in passable]
    assert plan.free.equals(plan_from_ascii("\n".join(ascii_rows)).free)


def test_water_and_trees_block(tmp_path):
    path = tmp_path / "lake.map"
    path.write_text(movingai_text(["....", ".WT.", "...."]))
    plan = load_plan(path)
    assert plan.area == 10 and not plan.contains(1.5, 1.5) and not plan.contains(2.5, 1.5)
    assert plan.contains(0.5, 2.5)  # row 0 is the top: cell (0, 0) is [0, 1] x [2, 3]


def test_headerless_map_files_stay_ascii_grids(tmp_path):
    path = tmp_path / "plain.map"
    path.write_text("..#\n...\n")
    plan = load_plan(path)
    assert plan.format == "ascii" and plan.area == 5


def test_windows_line_ends(tmp_path):
    path = tmp_path / "crlf.map"
    path.write_bytes(movingai_text(["..@", "..."]).replace("\n", "\r\n").encode())
    assert load_plan(path).area == 5


@pytest.mark.parametrize("text,expect", [
    ("type octile\nheight 2\nwidth 3\nmap\n...\n", "height 2 but the map has 1 rows"),
    ("type octile\nheight 1\nwidth 3\nmap\n...\n...\n", "height 1 but the map has 2 rows"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n....\n", "line 6 has 4 cells"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n.X.\n", "line 6, column 2: unknown"),
    ("type octile\nheight two\nwidth 3\nmap\n...\n", "line 2: height 'two'"),
    ("type octile\nwidth 3\nheight 1\nmap\n...\n", "line 2 should be 'height N'"),
    ("type octile\nheight 1\nwidth 3\nmaps\n...\n", "line 4 should be 'map'"),
    ("type octile\nheight 1\n", "incomplete"),
    ("type octile\nheight 0\nwidth 3\nmap\n", "height must be >= 1"),
    ("type octile\nheight 9000\nwidth 9000\nmap\n", "exceeds the limit"),
])
def test_lying_or_broken_headers_name_the_line(tmp_path, text, expect):
    path = tmp_path / "bad.map"
    path.write_text(text)
    with pytest.raises(FloorPlanError, match=expect) as info:
        load_plan(path)
    assert str(info.value).startswith(str(path))
