"""Sight through a pinch point, where two obstacles (or a shell and a hole) touch at a point.

The touching obstacles count as one solid obstacle: a sight line through the point x passes from
one free sector to another exactly when obstacle material touches x on BOTH sides of the line.
Each obstacle at x is a wedge (the open counter-clockwise arc from u - x to w - x, see
:class:`planindex.PinchIndex`). :func:`blocked_at_many` is what the library runs (vectorised,
exact orientation and dot-product signs); :func:`blocked_at` states the same rules one line at a
time in rational arithmetic and serves as its reference in the tests.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from .planindex import PinchIndex
from .predicates import dot_sign, open_arc, orient_sign


def crosses_between_sectors(pinches: PinchIndex, k: int, p: np.ndarray, q: np.ndarray) -> bool:
    """Obstacle material touches pinch k on both sides of the line pq."""
    x = pinches.points[k]
    fx, fy = Fraction(float(x[0])), Fraction(float(x[1]))
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    left = right = False
    for j in np.nonzero(pinches.wedge_of == k)[0]:
        u = _rel(pinches.wedge_u[j], fx, fy)
        w = _rel(pinches.wedge_w[j], fx, fy)
        left |= _material_on_side(u, w, dx, dy)
        right |= _material_on_side(u, w, -dx, -dy)
        if left and right:
            return True
    return False


def _rel(v: np.ndarray, fx: Fraction, fy: Fraction) -> tuple[Fraction, Fraction]:
    return Fraction(float(v[0])) - fx, Fraction(float(v[1])) - fy


def _material_on_side(u, w, dx, dy) -> bool:
    """The open ccw wedge from u to w meets the open half-plane left of direction (dx, dy)."""
    cross_u = dx * u[1] - dy * u[0]  # > 0: u strictly left of d
    cross_w = dx * w[1] - dy * w[0]
    if cross_u > 0 or cross_w > 0:
        return True
    # both bounding rays in the closed right half: the wedge reaches left only if it holds the
    # left normal n = (-dy, dx); cross(u, n) = u . d, cross(n, w) = -(w . d)
    return _in_wedge(u, w, u[0] * dx + u[1] * dy, -(w[0] * dx + w[1] * dy))


def _in_wedge(u, w, cross_u_d, cross_d_w) -> bool:
    """Exact :func:`predicates.open_arc` on rational vectors: d strictly inside wedge u -> w."""
    c = u[0] * w[1] - u[1] * w[0]
    return bool(open_arc(_sign(cross_u_d), _sign(cross_d_w), _sign(c)))


def _sign(x: Fraction) -> int:
    return (x > 0) - (x < 0)


def blocked_at(pinches: PinchIndex, k: int, p: np.ndarray, q: np.ndarray) -> bool:
    """The line p -> q, passing through pinch k, cannot continue through it.

    Either it crosses between sectors, or it runs into one of the obstacle wedges there (forward
    or backward).
    """
    if crosses_between_sectors(pinches, k, p, q):
        return True
    x = pinches.points[k]
    fx, fy = Fraction(float(x[0])), Fraction(float(x[1]))
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    for j in np.nonzero(pinches.wedge_of == k)[0]:
        u = _rel(pinches.wedge_u[j], fx, fy)
        w = _rel(pinches.wedge_w[j], fx, fy)
        cu, cw = u[0] * dy - u[1] * dx, dx * w[1] - dy * w[0]  # cross(u, d), cross(d, w)
        if _in_wedge(u, w, cu, cw) or _in_wedge(u, w, -cu, -cw):
            return True
    return False


def blocked_at_many(pinches: PinchIndex, k: np.ndarray, p: tuple[float, float]) -> np.ndarray:
    """Vectorised :func:`blocked_at` for lines from p through pinch points k (p not on them).

    The same rules with exact orientation and dot-product signs instead of rational loops.
    """
    px, py = p
    order = np.argsort(pinches.wedge_of, kind="stable")
    per_pinch = np.bincount(pinches.wedge_of, minlength=len(pinches.points))
    first = np.concatenate([[0], np.cumsum(per_pinch)])
    cnt = per_pinch[k]
    owner = np.repeat(np.arange(len(k)), cnt)
    j = order[np.repeat(first[k] - np.cumsum(cnt) + cnt, cnt) + np.arange(cnt.sum())]
    x = pinches.points[k][owner]
    u, w = pinches.wedge_u[j], pinches.wedge_w[j]
    su = orient_sign(px, py, x[:, 0], x[:, 1], u[:, 0], u[:, 1])  # > 0: u left of the line
    sw = orient_sign(px, py, x[:, 0], x[:, 1], w[:, 0], w[:, 1])
    c = orient_sign(x[:, 0], x[:, 1], u[:, 0], u[:, 1], w[:, 0], w[:, 1])
    un = dot_sign(u[:, 0], u[:, 1], x[:, 0], x[:, 1], x[:, 0], x[:, 1], px, py)  # (u-x).d
    wn = dot_sign(w[:, 0], w[:, 1], x[:, 0], x[:, 1], x[:, 0], x[:, 1], px, py)  # (w-x).d
    left = _side(su, sw, c, un, -wn)
    right = _side(-su, -sw, c, -un, wn)
    # direction d (or -d) strictly inside the wedge: cross(u - x, d) = -su, cross(d, w - x) = sw
    fwd = open_arc(-su, sw, c)
    bwd = open_arc(su, -sw, c)
    n = len(k)
    any_left = np.bincount(owner[left], minlength=n) > 0
    any_right = np.bincount(owner[right], minlength=n) > 0
    into = np.bincount(owner[fwd | bwd], minlength=n) > 0
    return (any_left & any_right) | into


def _side(su, sw, c, un, nw) -> np.ndarray:
    """Vectorised :func:`_material_on_side` from exact signs."""
    return (su > 0) | (sw > 0) | open_arc(un, nw, c)
