"""Exact orientation signs on float input.

Every geometric decision that must be exact (collinearity of a vertex with a viewpoint, which side
of a sight line a wall lies on) goes through :func:`orient_sign`. Floats are evaluated first; only
entries whose magnitude is below a forward error bound are recomputed in exact rational arithmetic,
so the common case stays vectorised and the result is exact on the input coordinates.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

# Shewchuk's ccwerrboundA: |det| above this times the permanent is certain to have the right sign.
_EPS = np.finfo(float).eps / 2
_ERRBOUND = (3.0 + 16.0 * _EPS) * _EPS


def orient_sign(ax, ay, bx, by, cx, cy, exact_floats: bool = False) -> np.ndarray:
    """Exact sign (+1 left turn, 0 collinear, -1 right turn) of the triangle a, b, c.

    Arguments broadcast like numpy arrays of float64. ``exact_floats`` promises that all inputs
    are on the 2**-10 lattice below 2**15 (see :func:`on_lattice`), which skips the filter.
    """
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    det = left - right
    sign = np.sign(det)
    if exact_floats:
        return sign
    unsure = np.abs(det) <= _ERRBOUND * (np.abs(left) + np.abs(right))
    if not unsure.any():
        return sign
    # two coinciding points (a vertex shared by two rings, q == p) make an exact zero
    coincide = ((ax == bx) & (ay == by)) | ((ax == cx) & (ay == cy)) | ((bx == cx) & (by == cy))
    if not (unsure & ~coincide).any():
        return np.where(coincide & unsure, 0.0, sign)
    args = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (ax, ay, bx, by, cx, cy)))
    shape = args[0].shape
    ax, ay, bx, by, cx, cy = (v.ravel() for v in args)
    sign = np.array(np.broadcast_to(sign, shape), dtype=float).ravel()
    unsure = np.broadcast_to(unsure, shape).ravel()
    # two coinciding points (a vertex shared by two rings) make an exact zero
    coincide = ((ax == bx) & (ay == by)) | ((ax == cx) & (ay == cy)) | ((bx == cx) & (by == cy))
    sign[unsure & coincide] = 0.0
    unsure = unsure & ~coincide
    if unsure.any():
        unsure &= ~_exact_in_floats(ax, ay, bx, by, cx, cy, mask=unsure)
    for i in np.nonzero(unsure)[0]:
        sign[i] = _orient_fraction(ax[i], ay[i], bx[i], by[i], cx[i], cy[i])
    return sign.reshape(shape)


def dot_sign(ux, uy, ox, oy, vx, vy, px, py) -> np.ndarray:
    """Exact sign of the dot product (u - o) . (v - p); arguments broadcast like arrays."""
    args = np.broadcast_arrays(
        *(np.asarray(t, dtype=float) for t in (ux, uy, ox, oy, vx, vy, px, py))
    )
    shape = args[0].shape
    args = [t.ravel() for t in args]
    ux, uy, ox, oy, vx, vy, px, py = args
    left = (ux - ox) * (vx - px)
    right = (uy - oy) * (vy - py)
    det = left + right
    bound = _ERRBOUND * (np.abs(left) + np.abs(right))
    sign = np.sign(det)
    unsure = np.abs(det) <= bound
    if unsure.any():
        unsure &= ~_exact_in_floats(*args, mask=unsure)
    if unsure.any():
        for i in zip(*np.nonzero(unsure), strict=True):
            f = [Fraction(float(t[i])) for t in args]
            d = (f[0] - f[2]) * (f[4] - f[6]) + (f[1] - f[3]) * (f[5] - f[7])
            sign[i] = float((d > 0) - (d < 0))
    return sign.reshape(shape)


def on_lattice(values) -> np.ndarray:
    """Elementwise: a multiple of 2**-10 below 2**15 in size, where float signs are exact.

    With |x| < 2**15 on a 2**-10 lattice, differences, products and the final difference of an
    orientation determinant all fit in 53 bits, so the float determinant (and its sign) has no
    rounding error. Grid plans and cell centres live in this regime, which spares the rational
    fallback for their many exact collinearities.
    """
    s = np.asarray(values, dtype=float) * 1024.0
    return (s == np.round(s)) & (np.abs(s) < 2.0**25)


def _exact_in_floats(*coords: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Entries of ``mask`` where every coordinate is :func:`on_lattice`."""
    ok = mask.copy()
    for v in coords:
        ok[ok] = on_lattice(v[ok])
    return ok


def _orient_fraction(ax, ay, bx, by, cx, cy) -> float:
    fa = (Fraction(float(ax)), Fraction(float(ay)))
    fb = (Fraction(float(bx)), Fraction(float(by)))
    fc = (Fraction(float(cx)), Fraction(float(cy)))
    det = (fa[0] - fc[0]) * (fb[1] - fc[1]) - (fa[1] - fc[1]) * (fb[0] - fc[0])
    return float((det > 0) - (det < 0))


def open_arc(cu, cw, c) -> np.ndarray:
    """Direction d strictly inside the ccw wedge u -> w, from the exact signs of cross(u, d),
    cross(d, w) and cross(u, w).

    The one open-arc test of the package (sweep, segment test, pinch points). ``c == 0`` is a
    straight corner, u and w opposite, so the wedge is the open half-plane left of u. The other
    zero-cross case, u and w in the same direction (a zero angle), cannot occur: the wedges come
    from the rings of valid polygons (no spikes) with repeated vertices dropped
    (:mod:`.planindex`), so no edge has length zero.
    """
    cu, cw, c = np.asarray(cu), np.asarray(cw), np.asarray(c)
    return np.where(c > 0, (cu > 0) & (cw > 0), np.where(c < 0, ~((cu <= 0) & (cw <= 0)), cu > 0))


def in_segment_box(a: np.ndarray, b: np.ndarray, x, y) -> np.ndarray:
    """Point (x, y) lies in the closed bounding box of each segment a[i] -> b[i].

    With an exact zero orientation sign this is the exact "point on the closed segment" test.
    """
    return (
        (np.minimum(a[:, 0], b[:, 0]) <= x)
        & (x <= np.maximum(a[:, 0], b[:, 0]))
        & (np.minimum(a[:, 1], b[:, 1]) <= y)
        & (y <= np.maximum(a[:, 1], b[:, 1]))
    )


def within_range(p, q, range: float | None) -> bool:
    """Exact |pq| <= range on the float inputs (rational arithmetic); no range: True."""
    if range is None:
        return True
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    r = Fraction(float(range))
    return dx * dx + dy * dy <= r * r
