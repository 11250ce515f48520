"""The vectorised exact predicates against rational arithmetic.

``orient_sign`` and ``dot_sign`` decide their uncertain entries by float expansions (Dekker's
product, Shewchuk's Grow-Expansion); the references here compute every sign with
``fractions.Fraction`` on the same floats. Inputs are built to be hard: points of scaled lattices
whose scale is not a power of two (occupancy maps of 0.03 m cells), near-collinear triples from
rounding, repeated points, and values so large or small that the rational fallback must run.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.visibility.predicates import dot_sign, orient_sign, within_range


def _sign(x: Fraction) -> float:
    return float((x > 0) - (x < 0))


def orient_reference(ax, ay, bx, by, cx, cy) -> float:
    f = [Fraction(float(t)) for t in (ax, ay, bx, by, cx, cy)]
    return _sign((f[0] - f[4]) * (f[3] - f[5]) - (f[1] - f[5]) * (f[2] - f[4]))


def dot_reference(ux, uy, ox, oy, vx, vy, px, py) -> float:
    f = [Fraction(float(t)) for t in (ux, uy, ox, oy, vx, vy, px, py)]
    return _sign((f[0] - f[2]) * (f[4] - f[6]) + (f[1] - f[3]) * (f[5] - f[7]))


#: Coordinates where float determinants do not overflow (the predicates' documented domain).
plain = st.floats(min_value=-1e100, max_value=1e100, allow_nan=False, allow_infinity=False)
#: Lattice points origin + i * cell with a cell that is not a power of two.
lattice = st.builds(lambda o, i, c: o + i * c, st.sampled_from([-51.25, -12.7, 0.0, 3.1]),
                    st.integers(-2000, 2000), st.sampled_from([0.03, 0.05, 0.1, 1 / 3]))
#: Far from 1: the rational fallback's range (and subnormals).
extreme = st.sampled_from([1e-310, -3e-305, 5e-200, 2.0**-301, 1e95, -3e120, 2.0**301])
coords = st.one_of(plain, lattice, extreme, st.sampled_from([0.0, 1.0, -1.0, 0.1, 0.3]))


def _collinear_triple(a, b, t):
    """a, b and a point at parameter t along them, rounded: nearly (or exactly) collinear."""
    (ax, ay), (bx, by) = a, b
    return ax, ay, bx, by, ax + t * (bx - ax), ay + t * (by - ay)


points = st.tuples(st.one_of(plain, lattice), st.one_of(plain, lattice))
triples = st.one_of(
    st.tuples(coords, coords, coords, coords, coords, coords),
    st.builds(_collinear_triple, points, points, st.floats(-3, 3)),
    st.builds(lambda p, q: (*p, *q, *p), points, points),  # a repeated point
)


@settings(max_examples=800, deadline=None, database=None)
@given(st.lists(triples, min_size=1, max_size=8))
def test_orient_sign_matches_fractions(rows):
    args = np.array(rows, dtype=float).T
    got = orient_sign(*args)
    want = [orient_reference(*row) for row in rows]
    assert got.tolist() == want, rows
    # scalars and broadcasting give the same answers
    assert [float(orient_sign(*row)) for row in rows] == want


@settings(max_examples=500, deadline=None, database=None)
@given(st.lists(st.tuples(points, points, points, points), min_size=1, max_size=8))
def test_dot_sign_matches_fractions(rows):
    flat = [tuple(c for p in row for c in p) for row in rows]
    got = dot_sign(*np.array(flat, dtype=float).T)
    assert got.tolist() == [dot_reference(*row) for row in flat], flat


@settings(max_examples=500, deadline=None, database=None)
@given(st.lists(st.tuples(lattice, lattice, lattice, lattice), min_size=1, max_size=8),
       st.integers(-3000, 3000))
def test_dot_sign_on_lattice_perpendiculars(rows, k):
    """Dot products that are zero on the ideal lattice (perpendicular lattice vectors) but
    not necessarily on its rounded floats."""
    flat = []
    for ux, uy, ox, oy in rows:
        vx, vy = ox - (uy - oy) * k, oy + (ux - ox) * k
        flat.append((ux, uy, ox, oy, vx, vy, ox, oy))
    got = dot_sign(*np.array(flat, dtype=float).T)
    assert got.tolist() == [dot_reference(*row) for row in flat]


def test_lattice_collinearities_of_an_occupancy_map_are_exact():
    """Node centres and wall corners of a 0.03 m map: thousands of exact and near ties, each
    decided as rational arithmetic decides it."""
    rng = np.random.default_rng(7)
    ij = rng.integers(0, 1500, size=(20_000, 3, 2))
    ij[:, 2] = ij[:, 0] + (ij[:, 1] - ij[:, 0]) * rng.integers(-2, 3, size=(20_000, 1))
    xy = -51.225 + (ij + 0.5) * 0.03
    args = [xy[:, 0, 0], xy[:, 0, 1], xy[:, 1, 0], xy[:, 1, 1], xy[:, 2, 0], xy[:, 2, 1]]
    got = orient_sign(*args)
    want = [orient_reference(*row) for row in zip(*args, strict=True)]
    assert got.tolist() == want
    assert (got == 0).sum() > 100 and (got != 0).sum() > 100  # both kinds of answer occur


@settings(max_examples=500, deadline=None, database=None)
@given(points, points, st.one_of(plain.filter(lambda r: r > 0), lattice.filter(lambda r: r > 0)))
def test_within_range_matches_fractions(p, q, r):
    f = [Fraction(v) for v in (*p, *q, r)]
    want = (f[2] - f[0]) ** 2 + (f[3] - f[1]) ** 2 <= f[4] ** 2
    assert within_range(p, q, r) == want
