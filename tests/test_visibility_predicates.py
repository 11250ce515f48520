"""The one open-arc test, the bounding-box and lattice tests, and the zero-angle case.

``predicates.open_arc`` is checked against an exact angular reference that shares no code with
it. Its zero-cross case (``c == 0``) means a straight corner (u, w opposite: a half-plane); the
other zero-cross case, u and w in one direction, arose only from a repeated vertex (a zero-length
edge), where an earlier float copy blocked every ray and a viewpoint there saw nothing. The index
now drops repeated vertices, and the plans below -- grids whose rings carry repeated vertices and
redundant straight corners everywhere -- are compared against CGAL (pyvispoly) and against the
exact rational grid reference ``grid_sees``.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.testing import cell_centres, grid_plan, grid_sees, random_grid
from roadmap_stealth.visibility import sees, visibility_matrix, visibility_ring
from roadmap_stealth.visibility.planindex import plan_index
from roadmap_stealth.visibility.predicates import in_segment_box, on_lattice, open_arc

vectors = st.tuples(st.integers(-4, 4), st.integers(-4, 4)).filter(lambda v: v != (0, 0))


def _turn(v) -> tuple[int, Fraction]:
    """An exact monotone key of the direction of integer vector v, counter-clockwise from +x:
    (half, slope key), half 0 for angles in [0, pi), 1 for [pi, 2 pi)."""
    x, y = v
    half = 0 if (y > 0 or (y == 0 and x > 0)) else 1
    if half:
        x, y = -x, -y
    # within a half turn the angle grows as x / (|x| + |y|) falls
    return half, -Fraction(x, abs(x) + abs(y))


def _ccw_from(u, v) -> tuple[int, Fraction]:
    """Exact key of direction v unwrapped to lie in [u, u + 2 pi), counter-clockwise."""
    tu, tv = _turn(u), _turn(v)
    return tv if tv >= tu else (tv[0] + 2, tv[1])


def _sign(x: int) -> int:
    return (x > 0) - (x < 0)


@settings(max_examples=400, deadline=None, database=None)
@given(vectors, vectors, vectors)
def test_open_arc_matches_an_exact_angle_reference(u, w, d):
    cross = lambda p, q: p[0] * q[1] - p[1] * q[0]  # noqa: E731
    same_direction = cross(u, w) == 0 and u[0] * w[0] + u[1] * w[1] > 0
    if same_direction:
        return  # a zero angle: cannot occur in the index (see the next tests)
    want = _turn(u) < _ccw_from(u, d) < _ccw_from(u, w)
    got = bool(open_arc(_sign(cross(u, d)), _sign(cross(d, w)), _sign(cross(u, w))))
    assert got == want, (u, w, d)


def _with_repeats_and_straight_corners(plan: FloorPlan) -> FloorPlan:
    """The same free space, each ring vertex doubled and each edge split at its midpoint."""

    def ring(coords):
        c = np.asarray(coords)[:-1]
        out = []
        for p, q in zip(c, np.roll(c, -1, axis=0), strict=True):
            out += [tuple(p), tuple(p), tuple((p + q) / 2)]
        return out

    polys = [Polygon(ring(p.exterior.coords), [ring(h.coords) for h in p.interiors])
             for p in plan.polygons]
    free = polys[0] if len(polys) == 1 else shapely.MultiPolygon(polys)
    return FloorPlan(free, name="repeated and straight corners")


def _index_wedges_are_never_zero_angle(plan: FloorPlan) -> None:
    index = plan_index(plan)
    a, b, prv = index.all_a, index.all_b, index.all_prv
    assert ((a != b).any(axis=1)).all()  # no zero-length edge
    u, w = a[prv] - a, b - a
    cross = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    dot = u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1]
    assert not ((cross == 0) & (dot > 0)).any()  # no spike: u and w never share a direction


@pytest.mark.parametrize("seed", range(3))
def test_repeated_vertices_and_straight_corners_change_nothing(seed):
    pytest.importorskip("pyvispoly")
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 5, 6, 0.3)
    plain = grid_plan(cells)
    plan = _with_repeats_and_straight_corners(plain)
    _index_wedges_are_never_zero_angle(plan)
    pinch = {tuple(x) for x in plan_index(plan).pinches.points}
    corners = np.unique(shapely.get_coordinates(plan.free), axis=0)  # incl. straight corners
    views = np.concatenate([corners, cell_centres(cells)])
    # areas against CGAL on the plain plan (same free space; CGAL cannot sit on a pinch point)
    for p in views:
        p = (float(p[0]), float(p[1]))
        if p in pinch:
            continue
        ours = visibility_ring(plan, p, None, "exact")[1]
        ref = visibility_ring(plain, p, None, "cgal")[1]
        assert ours == pytest.approx(ref, rel=1e-9, abs=1e-12), p
    # sight against the rational grid reference, from and to every corner (pinches included)
    got = visibility_matrix(plan, views)
    for i, p in enumerate(views):
        for j in range(i + 1, len(views)):
            want = grid_sees(cells, tuple(p), tuple(views[j]))
            assert got[i, j] == want, (tuple(p), tuple(views[j]))
    for p, q in zip(views[::3], views[1::3], strict=False):
        assert sees(plan, tuple(p), tuple(q)) == grid_sees(cells, tuple(p), tuple(q))


def test_a_viewpoint_at_a_repeated_vertex_sees_the_room():
    """The regression: a doubled vertex on the wall made its viewpoint see nothing."""
    plan = FloorPlan(Polygon([(0, 0), (5, 0), (5, 0), (10, 0), (10, 10), (0, 10)]))
    assert visibility_ring(plan, (5.0, 0.0), None, "exact")[1] == pytest.approx(100.0)
    assert sees(plan, (5.0, 0.0), (5.0, 10.0)) and sees(plan, (5.0, 0.0), (0.0, 0.0))


def test_bounding_box_and_lattice_tests():
    a = np.array([[0.0, 0.0], [2.0, 2.0]])
    b = np.array([[2.0, 0.0], [2.0, 4.0]])
    assert in_segment_box(a, b, 1.0, 0.0).tolist() == [True, False]
    assert in_segment_box(a, b, 2.0, 2.0).tolist() == [False, True]  # an end point is inside
    assert in_segment_box(a, b, 2.0, 0.0).tolist() == [True, False]
    values = [0.0, 0.5, 2.0**-10, 3 * 2.0**-11, 0.1, 2.0**15 - 1, 2.0**15, -7.25]
    assert on_lattice(values).tolist() == [True, True, True, False, False, True, False, True]
