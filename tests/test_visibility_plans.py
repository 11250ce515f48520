"""The shared grid sight reference (``roadmap_stealth.testing.grid_sees``) on hand-made cases,
and the random plan generators the visibility tests draw on."""

from __future__ import annotations

import math

import numpy as np
import shapely

from roadmap_stealth.testing import (
    grid_plan,
    grid_sees,
    random_grid,
    random_holes_plan,
    sample_free,
)


def test_grid_reference_on_hand_cases() -> None:
    # 2x2 with the two diagonal cells blocked: a pinch at (1, 1)
    cells = np.array([[True, False], [False, True]])
    assert not grid_sees(cells, (0.5, 1.5), (1.5, 0.5))
    assert grid_sees(cells, (0.5, 1.5), (1, 1))
    # only one corner cell blocked: the diagonal grazes its corner and is clear
    cells = np.array([[True, False], [True, True]])
    assert grid_sees(cells, (0.5, 1.5), (1.5, 0.5))
    # a blocked centre cell hides the opposite corners of a 3x3 room, not its edge midpoints
    cells = np.array([[True, True, True], [True, False, True], [True, True, True]])
    assert not grid_sees(cells, (0.5, 0.5), (2.5, 2.5))
    assert grid_sees(cells, (0.5, 0.5), (2.5, 0.5))
    assert grid_sees(cells, (1.5, 0.5), (0.5, 1.5))  # grazes the blocked cell's corner

    # walking along a wall between a free and a blocked row is allowed
    cells = np.array([[False, False, False], [True, True, True]])
    assert grid_sees(cells, (0, 1), (3, 1))
    assert grid_sees(cells, (0, 0.5), (3, 1))  # ends on the wall, cuts no blocked cell
    assert not grid_sees(
        np.array([[True, False, True], [True, True, True]]), (0.5, 1.5), (2.5, 1.5)
    )


def test_generators_make_valid_plans() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        plan = random_holes_plan(rng)
        assert plan.free.is_valid
        pts = sample_free(plan, 20, rng)
        assert shapely.covers(plan.free, shapely.points(pts)).all()
        cells = random_grid(rng, 5, 7, 0.3)
        grid = grid_plan(cells)
        assert math.isclose(grid.area, cells.sum())
