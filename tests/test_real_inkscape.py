"""A held-out real SVG from a general drawing tool: the floor plan of a three-storey house drawn
in Inkscape 0.91 (Webian Home), nothing marked: walls are stroked paths (outer 8.5, inner 5.7
user units), windows thin rectangles in the wall gaps, doors a leaf line (2.8) and a thin swing
(0.6), stairs thin outlines. Measured against a reading with svgelements and shapely alone.

The reference: walls are the strokes at least 5 units wide, as thick as their stroke (butt caps,
mitre joins, as the file styles them); each storey's footprint is what all the line work
encloses (its strokes with their holes filled, gaps under one unit closed: the window frames
stop about half a unit short of the wall ends); the motion space is the footprint minus the
walls and the window rectangles (thin rectangles no wider than two wall strokes, set in the wall
line); doors and the stairs' rectangles are passable, so each storey is one piece.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString

from roadmap_stealth import load_plan
from roadmap_stealth.testing.real_plans import WALL_STROKE, house_reference, svg_shapes

HOUSE = Path(__file__).parent / "data" / "real" / "inkscape" / "webian-home-floorplan.svg"


@pytest.fixture(scope="module")
def reference():
    return house_reference(HOUSE)


@pytest.fixture(scope="module")
def house():
    return load_plan(HOUSE)


def test_reference_is_three_storeys(reference):
    storeys = sorted(getattr(reference["footprint"], "geoms", [reference["footprint"]]),
                     key=lambda g: g.bounds[0])
    assert len(storeys) == 3


def test_free_area_within_half_a_percent(house, reference):
    assert house.area == pytest.approx(reference["motion"].area, rel=5e-3)


def test_each_storey_is_one_piece_through_its_doors(house):
    pieces = list(getattr(house.free, "geoms", [house.free]))
    assert len([p for p in pieces if p.area > 100]) == 3


def test_walls_stop_sight(house):
    """Points 4 units either side of the middle of every wall stroke longer than 40 units (the
    drawing's straight wall paths) do not see each other."""
    from roadmap_stealth.visibility import sees

    checked = 0
    for _, width, lines in svg_shapes(HOUSE):
        for pts in lines:
            a, b = pts[0], pts[-1]
            length = float(np.hypot(*(b - a)))
            if width < WALL_STROKE or length < 40 or LineString(pts).length > 1.01 * length:
                continue
            normal = np.array([a[1] - b[1], b[0] - a[0]]) / length
            mid = (a + b) / 2
            p, q = tuple(mid + (width / 2 + 4) * normal), tuple(mid - (width / 2 + 4) * normal)
            if house.contains(*p) and house.contains(*q):
                checked += 1
                assert not sees(house, p, q), (p, q)
    assert checked >= 15
