"""The grid outline tracer against GEOS: the union of one square per free cell (an independent
computation), on random grids, pinch patterns and rotated frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders.vectorise import (
    cell_corner_count,
    cells_free_space,
    label_components,
)


def squares_union(free: np.ndarray, cell: float = 1.0, origin=(0.0, 0.0)):
    """Reference: GEOS's union of one box per free cell."""
    rows = free.shape[0]
    rr, cc = np.nonzero(free)
    boxes = shapely.box(origin[0] + cc * cell, origin[1] + (rows - rr - 1) * cell,
                        origin[0] + (cc + 1) * cell, origin[1] + (rows - rr) * cell)
    return shapely.union_all(boxes)


def check_same(free, cell=1.0, origin=(0.0, 0.0)):
    traced = cells_free_space(free, cell, origin)
    ref = squares_union(free, cell, origin)
    assert traced.is_valid, shapely.is_valid_reason(traced)
    assert traced.equals(ref)
    assert math.isclose(traced.area, free.sum() * cell * cell, rel_tol=1e-12)
    vertices = shapely.get_num_coordinates(traced)
    rings = sum(1 + len(p.interiors) for p in getattr(traced, "geoms", [traced]))
    assert vertices - rings == cell_corner_count(free)  # one vertex per corner, none straight
    return traced


@settings(max_examples=300, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 10), st.integers(1, 10))))
def test_traced_outline_is_the_union_of_the_free_cells(free):
    if not free.any():
        with pytest.raises(FloorPlanError):
            cells_free_space(free)
        return
    check_same(free)


PINCHES = {
    "two components meet at a corner": [".#", "#."],
    "two obstacles meet at a corner inside one room": ["....", ".#..", "..#.", "...."],
    "a C-shaped room closing on itself at a corner": ["#...", ".#.#", "...#"],
    "a hole touching the outer wall at a corner": ["#...", ".#..", "...."],
    "a chain of diagonal pinches": [".#.#", "#.#.", ".#.#"],
}


@pytest.mark.parametrize("rows", PINCHES.values(), ids=PINCHES.keys())
def test_pinch_patterns_stay_valid(rows):
    free = np.array([[ch == "." for ch in row] for row in rows])
    check_same(free, 0.05, (-10.0, 3.5))


def test_two_cells_touching_at_a_corner_are_two_polygons():
    traced = check_same(np.array([[True, False], [False, True]]))
    assert traced.geom_type == "MultiPolygon" and len(traced.geoms) == 2


@settings(max_examples=60, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 8), st.integers(1, 8))),
       st.floats(-math.pi, math.pi), st.sampled_from([0.05, 0.1, 1.0]))
def test_yaw_rotates_about_the_lower_left_corner(free, yaw, cell):
    if not free.any():
        return
    origin = (2.0, -3.0)
    turned = cells_free_space(free, cell, origin, yaw)
    ref = shapely.affinity.rotate(squares_union(free, cell, origin), yaw, origin=origin,
                                  use_radians=True)
    assert turned.is_valid
    assert math.isclose(turned.area, free.sum() * cell * cell, rel_tol=1e-9)
    assert turned.symmetric_difference(ref).area < 1e-9 * max(1.0, turned.area)


def test_a_large_noisy_raster_matches_the_cell_union():
    rng = np.random.default_rng(7)
    free = rng.random((120, 90)) < 0.7
    check_same(free, 0.03, (-15.1, -25.0))


@settings(max_examples=300, deadline=None)
@given(arrays(bool, st.tuples(st.integers(1, 24), st.integers(1, 24))))
def test_component_labels_are_scipys(free):
    """The own 4-connected labelling numbers components exactly as scipy.ndimage does (the
    reference), in the raster order of their first cell."""
    from scipy import ndimage

    expected, _ = ndimage.label(free)
    assert (label_components(free) == expected).all()


def test_component_labels_on_snakes_and_combs():
    """Shapes whose runs join only far from where they start (the union-find's long chains)."""
    from scipy import ndimage

    snake = np.zeros((41, 40), dtype=bool)
    snake[::2, 1:-1] = True
    snake[1::4, -2] = True
    snake[3::4, 1] = True
    comb = np.zeros((30, 61), dtype=bool)
    comb[-1] = True
    comb[:, ::2] = True
    for free in (snake, comb, snake.T, comb[::-1], ~comb):
        expected, _ = ndimage.label(free)
        assert (label_components(free) == expected).all()
