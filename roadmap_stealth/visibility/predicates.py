"""Exact orientation signs on float input.

Every geometric decision that must be exact (collinearity of a vertex with a viewpoint, which side
of a sight line a wall lies on) goes through :func:`orient_sign`. Floats are evaluated first; only
entries whose magnitude is below a forward error bound are recomputed exactly, still vectorised:
the determinant is expanded into products of the input coordinates, each product split into two
floats without error (Dekker's product) and the terms summed into a nonoverlapping expansion
(Shewchuk's Grow-Expansion), whose largest nonzero component has the sign of the exact sum. A few
entries at a time (and coordinates so large or so small that a product could overflow or
underflow) are decided in integer arithmetic on the floats' exact binary values instead, which
costs less than the arrays' set-up.
"""

from __future__ import annotations

import numpy as np

# Shewchuk's ccwerrboundA: |det| above this times the permanent is certain to have the right sign.
_EPS = np.finfo(float).eps / 2
_ERRBOUND = (3.0 + 16.0 * _EPS) * _EPS
#: Dekker's splitter for float64: 2**27 + 1 splits a 53-bit significand into two 26-bit halves.
_SPLITTER = 2.0**27 + 1.0
#: Coordinates (besides 0) within [2**-300, 2**300] in magnitude keep every product's two halves
#: and every sum of the expansions representable (no overflow, no underflow): those are exact.
_SAFE_LOW, _SAFE_HIGH = 2.0**-300, 2.0**300


def orient_sign(ax, ay, bx, by, cx, cy, exact_floats: bool = False) -> np.ndarray:
    """Exact sign (+1 left turn, 0 collinear, -1 right turn) of the triangle a, b, c.

    Arguments broadcast like numpy arrays of float64. ``exact_floats`` promises that all inputs
    are on the 2**-10 lattice below 2**15 (see :func:`on_lattice`), which skips the filter.
    """
    sign, unsure = _float_orient(ax, ay, bx, by, cx, cy)
    if exact_floats:
        return sign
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
    coincide = np.broadcast_to(coincide, shape).ravel()
    sign[unsure & coincide] = 0.0
    unsure = unsure & ~coincide
    if unsure.any():  # on the 2**-10 lattice (grids, cell centres) the float sign is exact
        unsure &= ~_exact_in_floats(ax, ay, bx, by, cx, cy, mask=unsure)
    rows = np.nonzero(unsure)[0]
    if len(rows):
        sign[rows] = _orient_exact(*(v[rows] for v in (ax, ay, bx, by, cx, cy)))
    return sign.reshape(shape)


def certain_orient_sign(ax, ay, bx, by, cx, cy) -> np.ndarray:
    """:func:`orient_sign` where the floats alone certify it (Shewchuk's error bound), 0 where
    they do not; arguments broadcast like numpy arrays of float64. Valid while no product of
    coordinate differences underflows (every coordinate 0 or at least 2**-400 in magnitude)."""
    sign, unsure = _float_orient(ax, ay, bx, by, cx, cy)
    return np.where(unsure, 0.0, sign)


def _float_orient(ax, ay, bx, by, cx, cy) -> tuple[np.ndarray, np.ndarray]:
    """The float determinant's sign and where its error bound does not certify it."""
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    det = left - right
    return np.sign(det), np.abs(det) <= _ERRBOUND * (np.abs(left) + np.abs(right))


#: Fewer uncertain entries than this are decided one by one in integers (cheaper than the
#: expansion's array operations, whose cost hardly depends on the number of entries).
_FEW = 64


def _orient_exact(ax, ay, bx, by, cx, cy) -> np.ndarray:
    """Exact orientation signs of 1-d float arrays (the determinant as six products)."""
    coords = (ax, ay, bx, by, cx, cy)
    if len(ax) < _FEW:
        rows = zip(*(v.tolist() for v in coords), strict=True)
        return np.array([orient_sign_of(*row) for row in rows])
    # (ax - cx)(by - cy) - (ay - cy)(bx - cx) = ax by - ax cy - cx by - ay bx + ay cx + cy bx
    products = [(ax, by), (-ax, cy), (-cx, by), (-ay, bx), (ay, cx), (cy, bx)]
    return _sum_of_products_sign(products, coords, _orient_integers)


def _exact_in_floats(*coords: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Entries of ``mask`` where every coordinate is :func:`on_lattice`."""
    ok = mask.copy()
    for v in coords:
        ok[ok] = on_lattice(v[ok])
    return ok


def orient_sign_of(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """:func:`orient_sign` of one triangle given as Python floats (no arrays: for sort keys)."""
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    det = left - right
    if abs(det) > _ERRBOUND * (abs(left) + abs(right)):
        return 1.0 if det > 0 else -1.0
    return _orient_integers(ax, ay, bx, by, cx, cy)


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
    rows = np.nonzero(unsure)[0]
    if len(rows):
        coords = [t[rows] for t in args]
        ux, uy, ox, oy, vx, vy, px, py = coords
        products = [(ux, vx), (-ux, px), (-ox, vx), (ox, px),
                    (uy, vy), (-uy, py), (-oy, vy), (oy, py)]
        sign[rows] = _sum_of_products_sign(products, coords, _dot_integers)
    return sign.reshape(shape)


def _sum_of_products_sign(products, coords, integer_sign) -> np.ndarray:
    """Exact sign of sum(x * y for x, y in products), elementwise over 1-d arrays.

    Each product becomes two floats whose sum it is exactly; all terms are summed into one
    nonoverlapping expansion (components of growing magnitude, zeros anywhere), whose last
    nonzero component carries the sign. Entries with a coordinate (of ``coords``) outside the
    safe range go to ``integer_sign`` (one entry's floats in, its exact sign out) instead.
    """
    expansion: list[np.ndarray] = []
    for x, y in products:
        high, low = _two_product(x, y)
        for term in (low, high):
            expansion = _grow_expansion(expansion, term)
    sign = np.zeros(len(coords[0]))
    for component in expansion:  # increasing magnitude: the last nonzero one decides
        sign = np.where(component != 0, np.sign(component), sign)
    unsafe = np.zeros(len(sign), dtype=bool)
    for v in coords:
        size = np.abs(v)
        unsafe |= (v != 0) & ~((size >= _SAFE_LOW) & (size <= _SAFE_HIGH))
    for i in np.nonzero(unsafe)[0]:
        sign[i] = integer_sign(*(float(v[i]) for v in coords))
    return sign


def _two_product(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p, e) with p = fl(a * b) and p + e = a * b exactly (Dekker's product)."""
    p = a * b
    a_hi, a_lo = _split(a)
    b_hi, b_lo = _split(b)
    e = a_lo * b_lo - (((p - a_hi * b_hi) - a_lo * b_hi) - a_hi * b_lo)
    return p, e


def _split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two floats of at most 26 significant bits each whose sum is ``a`` exactly."""
    c = _SPLITTER * a
    high = c - (c - a)
    return high, a - high


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) with x = fl(a + b) and x + y = a + b exactly (Knuth's two-sum)."""
    x = a + b
    b_virtual = x - a
    a_virtual = x - b_virtual
    return x, (a - a_virtual) + (b - b_virtual)


def _grow_expansion(expansion: list[np.ndarray], term: np.ndarray) -> list[np.ndarray]:
    """The nonoverlapping expansion of sum(expansion) + term (Shewchuk's Grow-Expansion)."""
    out = []
    q = term
    for component in expansion:
        q, h = _two_sum(q, component)
        out.append(h)
    out.append(q)
    return out


def on_lattice(values) -> np.ndarray:
    """Elementwise: a multiple of 2**-10 below 2**15 in size, where float signs are exact.

    With |x| < 2**15 on a 2**-10 lattice, differences, products and the final difference of an
    orientation determinant all fit in 53 bits, so the float determinant (and its sign) has no
    rounding error. Grid plans and cell centres live in this regime, where the float sign needs
    no check at all.
    """
    s = np.asarray(values, dtype=float) * 1024.0
    return (s == np.round(s)) & (np.abs(s) < 2.0**25)


def _integers(*values: float) -> list[int]:
    """The floats as integers over one common power-of-two denominator (exact)."""
    ratios = [v.as_integer_ratio() for v in values]
    common = max(q for _, q in ratios)
    return [p * (common // q) for p, q in ratios]


def _orient_integers(ax, ay, bx, by, cx, cy) -> float:
    """The orientation sign in integer arithmetic on the floats' exact values."""
    ax, ay, bx, by, cx, cy = _integers(ax, ay, bx, by, cx, cy)
    det = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
    return float((det > 0) - (det < 0))


def _dot_integers(ux, uy, ox, oy, vx, vy, px, py) -> float:
    """The dot product's sign in integer arithmetic on the floats' exact values."""
    ux, uy, ox, oy, vx, vy, px, py = _integers(ux, uy, ox, oy, vx, vy, px, py)
    d = (ux - ox) * (vx - px) + (uy - oy) * (vy - py)
    return float((d > 0) - (d < 0))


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
    """Exact |pq| <= range on the float inputs (integer arithmetic); no range: True."""
    if range is None:
        return True
    px, py, qx, qy, r = _integers(float(p[0]), float(p[1]), float(q[0]), float(q[1]),
                                  float(range))
    return (qx - px) ** 2 + (qy - py) ** 2 <= r * r
