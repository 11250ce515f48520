"""The floor cells that a paving's loose lines close with the walls are found in a window
around those lines (``dxf._faces_meeting``); the reference closes all the line work at once
(``dxf._faces``) and keeps the faces that meet the place. Both must give the same polygons in
the same order, coordinate for coordinate.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.loaders import dxf as dxf_loader

#: Half-metre grid points (shared ends and crossings close faces) and arbitrary floats.
grid = st.integers(0, 40).map(lambda k: k * 0.5)
anywhere = st.floats(0, 20, allow_nan=False, width=64)
coordinate = st.one_of(grid, grid, grid, anywhere)
polyline = st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=5)


def _reference(lines, place, largest) -> list[bytes]:
    faces, _ = dxf_loader._faces(lines, loose=False)
    return [f.wkb for f in faces if shapely.intersects(f, place) and f.area <= largest]


def _windowed(lines, place, largest, margin) -> list[bytes]:
    return [f.wkb for f in dxf_loader._faces_meeting(lines, place, margin)
            if f.area <= largest]


@settings(max_examples=150, deadline=None)
@given(drawn=st.lists(polyline, min_size=1, max_size=40), loose=st.lists(polyline, min_size=1,
       max_size=3), largest=st.sampled_from([0.3, 2.0, 10.0, 50.0, 1e9]),
       margin=st.sampled_from([0.1, 0.5, 2.0]))
def test_windowed_faces_are_those_of_all_the_line_work(drawn, loose, largest, margin):
    lines = [np.array(p, dtype=float) for p in drawn + loose]
    place = shapely.buffer(shapely.multilinestrings([shapely.linestrings(p) for p in loose]),
                           dxf_loader.SNAP_TOLERANCE)
    assert _windowed(lines, place, largest, margin) == _reference(lines, place, largest)


@pytest.mark.parametrize("margin", [0.25, 1.0, 4.0])
def test_windowed_faces_of_a_paving_drawn_up_to_walls(margin):
    """A 1 m paving grid over part of a walled floor of rooms, furniture in the rooms: the
    paving's edge cells close only with the walls and furniture, far from most of the lines."""
    rng = np.random.default_rng(7)
    walls = [np.array([[0, y], [60, y]], float) for y in (0, 10, 20, 30)]
    walls += [np.array([[x, 0], [x, 30]], float) for x in range(0, 61, 6)]
    furniture = [np.array([[x, y], [x + 1.3, y], [x + 1.3, y + 0.7], [x, y + 0.7], [x, y]])
                 for x, y in rng.uniform([0.5, 0.5], [58, 28], size=(120, 2))]
    paving = [np.array([[x, 10.5], [x, 19.5]], float) for x in np.arange(12.5, 24, 1.0)]
    paving += [np.array([[12.5, y], [23.5, y]], float) for y in np.arange(10.5, 20, 1.0)]
    loose = [np.array([[12.5, 19.5], [12.5, 20.0]]), np.array([[23.5, 10.5], [24.0, 10.5]])]
    lines = walls + furniture + paving + loose
    place = shapely.buffer(shapely.multilinestrings([shapely.linestrings(p) for p in loose]),
                           dxf_loader.SNAP_TOLERANCE)
    expected = _reference(lines, place, 60.0)
    assert expected and _windowed(lines, place, 60.0, margin) == expected
