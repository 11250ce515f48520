"""Plans and an independent sight reference shared by the visibility tests.

``grid_sees`` decides visibility on a unit grid in exact rational arithmetic by walking the
segment cell by cell; it shares no code with the library (no shapely, no ray casting), so it is
a true differential reference for the closed-space and pinch-point rules.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from roadmap_stealth.floorplan import FloorPlan


def grid_plan(free_cells: np.ndarray) -> FloorPlan:
    """Plan whose free space is the union of the free unit cells (row 0 = north)."""
    h, w = free_cells.shape
    cells = [
        box(c, h - r - 1, c + 1, h - r) for r in range(h) for c in range(w) if free_cells[r, c]
    ]
    return FloorPlan(shapely.union_all(cells), name="test grid")


def random_grid(rng: np.random.Generator, h: int, w: int, blocked: float) -> np.ndarray:
    cells = rng.random((h, w)) >= blocked
    if not cells.any():
        cells[0, 0] = True
    return cells


def cell_centres(free_cells: np.ndarray) -> np.ndarray:
    h, _ = free_cells.shape
    r, c = np.nonzero(free_cells)
    return np.column_stack([c + 0.5, h - r - 0.5])


def random_holes_plan(rng: np.random.Generator, n_holes: int = 6) -> FloorPlan:
    """A random star-shaped room with random non-overlapping convex obstacles (general position)."""
    k = int(rng.integers(5, 12))
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    rad = rng.uniform(4.0, 10.0, k)
    outer = Polygon(np.column_stack([rad * np.cos(ang), rad * np.sin(ang)]))
    if not outer.is_valid or outer.area < 1:
        outer = box(-5, -5, 5, 5)
    holes: list[Polygon] = []
    inner = outer.buffer(-0.3)
    for _ in range(n_holes * 5):
        if len(holes) == n_holes:
            break
        c = rng.uniform(-8, 8, 2)
        pts = c + rng.normal(0, 0.9, (int(rng.integers(3, 6)), 2))
        hole = shapely.convex_hull(shapely.multipoints(pts))
        if hole.geom_type != "Polygon" or hole.area < 0.05 or not inner.contains(hole):
            continue
        if all(hole.distance(other) > 0.05 for other in holes):
            holes.append(hole)
    free = Polygon(outer.exterior.coords, [h.exterior.coords for h in holes])
    return FloorPlan(free, name="random holes")


def sample_free(plan: FloorPlan, n: int, rng: np.random.Generator) -> np.ndarray:
    """n uniform random points of the free space (rejection sampling)."""
    x0, y0, x1, y1 = plan.bounds
    out: list[np.ndarray] = []
    got = 0
    while got < n:
        pts = rng.uniform((x0, y0), (x1, y1), (2 * n, 2))
        pts = pts[shapely.contains_xy(plan.free, pts[:, 0], pts[:, 1])]
        out.append(pts)
        got += len(pts)
    return np.concatenate(out)[:n]


# ----------------------------------------------------------------------------- grid reference


def _free(cells: np.ndarray, col: int, row_from_south: int) -> bool:
    h, w = cells.shape
    if not (0 <= col < w and 0 <= row_from_south < h):
        return False
    return bool(cells[h - 1 - row_from_south, col])


def _point_closed_free(cells: np.ndarray, x: Fraction, y: Fraction) -> bool:
    """(x, y) lies in a closed free cell."""
    cols = [math.floor(x)] + ([math.floor(x) - 1] if x == math.floor(x) else [])
    rows = [math.floor(y)] + ([math.floor(y) - 1] if y == math.floor(y) else [])
    return any(_free(cells, c, r) for c in cols for r in rows)


def grid_sees(cells: np.ndarray, p, q) -> bool:
    """Exact reference: does p see q in the grid ``cells`` (closed free space, pinch rule)?"""
    px, py, qx, qy = (Fraction(float(v)) for v in (*p, *q))
    if not (_point_closed_free(cells, px, py) and _point_closed_free(cells, qx, qy)):
        raise ValueError("endpoint outside the free space")
    if (px, py) == (qx, qy):
        return True
    dx, dy = qx - px, qy - py
    # parameters where the segment meets a grid line
    ts = {Fraction(0), Fraction(1)}
    for a, d in ((px, dx), (py, dy)):
        if d != 0:
            lo, hi = sorted((a, a + d))
            for k in range(math.ceil(lo), math.floor(hi) + 1):
                ts.add((k - a) / d)
    ts = sorted(t for t in ts if 0 <= t <= 1)
    # every open piece between grid crossings must lie in the closed free space: test its middle
    for t0, t1 in zip(ts, ts[1:], strict=False):
        tm = (t0 + t1) / 2
        if not _point_closed_free(cells, px + tm * dx, py + tm * dy):
            return False
    # at lattice points strictly inside the segment: blocked cells on both sides -> pinch blocks
    for t in ts[1:-1]:
        x, y = px + t * dx, py + t * dy
        if x != math.floor(x) or y != math.floor(y):
            continue
        left = right = False
        for cx, cy in ((0, 0), (-1, 0), (-1, -1), (0, -1)):  # quadrants around (x, y)
            if _free(cells, int(x) + cx, int(y) + cy):
                continue
            sx, sy = 2 * cx + 1, 2 * cy + 1  # quadrant's bounding directions: (sx, 0), (0, sy)
            for bx, by in ((sx, 0), (0, sy)):
                side = dx * by - dy * bx
                left |= side > 0
                right |= side < 0
        if left and right:
            return False
    return True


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
