"""The exact sight predicate ``sees(p, q)`` and the all-pairs visibility matrix.

p sees q when the segment pq lies in the closed free space (GEOS ``covers``, an exact predicate)
and does not slip through a pinch point, where two obstacles touch at a single point: there the
segment passes from one free sector to another exactly when obstacle material lies on BOTH sides
of the sight line at that point. Side tests are done in exact rational arithmetic.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import shapely

from .planindex import PinchIndex, PlanIndex
from .predicates import orient_sign


def segment_sees(index: PlanIndex, free, p, q) -> bool:
    """Exact: segment pq lies in the closed free space and crosses no pinch point."""
    return bool(
        segments_see(index, free, np.array([p], dtype=float), np.array([q], dtype=float))[0]
    )


def segments_see(index: PlanIndex, free, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Vectorised :func:`segment_sees` for segments p[i] q[i] ((k, 2) arrays)."""
    same = (p[:, 0] == q[:, 0]) & (p[:, 1] == q[:, 1])
    geoms = shapely.linestrings(np.stack([p, q], axis=1)[~same])
    out = np.ones(len(p), dtype=bool)
    out[~same] = shapely.covers(free, geoms)
    if len(index.pinches.points) and out.any():
        cand = np.nonzero(out & ~same)[0]
        out[cand] = ~_through_pinch(index.pinches, p[cand], q[cand])
    return out


def _through_pinch(pinches: PinchIndex, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Segments (already known to lie in the closed free space) blocked at a pinch point."""
    x = pinches.points
    blocked = np.zeros(len(p), dtype=bool)
    # pinch points on the open segment: collinear and strictly between p and q
    o = orient_sign(
        p[:, None, 0], p[:, None, 1], q[:, None, 0], q[:, None, 1], x[None, :, 0], x[None, :, 1]
    )
    lo = np.minimum(p, q)[:, None, :]
    hi = np.maximum(p, q)[:, None, :]
    inside = np.all((lo <= x[None]) & (x[None] <= hi), axis=2)
    not_end = ~np.all(x[None] == p[:, None], axis=2) & ~np.all(x[None] == q[:, None], axis=2)
    for i, k in zip(*np.nonzero((o == 0) & inside & not_end), strict=True):
        if not blocked[i] and _blocks(pinches, int(k), p[i], q[i]):
            blocked[i] = True
    return blocked


def _blocks(pinches: PinchIndex, k: int, p: np.ndarray, q: np.ndarray) -> bool:
    """Obstacle material touches pinch k on both sides of the line pq."""
    x = pinches.points[k]
    fx, fy = Fraction(float(x[0])), Fraction(float(x[1]))
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    left = right = False
    for j in np.nonzero(pinches.wedge_of == k)[0]:
        u = (
            Fraction(float(pinches.wedge_u[j, 0])) - fx,
            Fraction(float(pinches.wedge_u[j, 1])) - fy,
        )
        w = (
            Fraction(float(pinches.wedge_w[j, 0])) - fx,
            Fraction(float(pinches.wedge_w[j, 1])) - fy,
        )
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
    # both bounding rays in the closed right half: the wedge reaches left only if it holds n
    # n = left normal (-dy, dx); cross(u, n) = u . d ; cross(n, w) = -(w . d)
    c = u[0] * w[1] - u[1] * w[0]
    un = u[0] * dx + u[1] * dy
    nw = -(w[0] * dx + w[1] * dy)
    if c > 0:
        return un > 0 and nw > 0
    if c < 0:
        return not (nw <= 0 and un <= 0)
    if u[0] * w[0] + u[1] * w[1] < 0:
        return un > 0
    return True


#: Segments tested per batch by :func:`visibility_matrix`.
_BATCH = 20_000


def visibility_matrix(plan, points: np.ndarray, range: float | None = None) -> np.ndarray:
    """All-pairs :func:`segment_sees` (with the range test), symmetric with a true diagonal."""
    from .planindex import plan_index

    index = plan_index(plan)
    n = len(points)
    iu, ju = np.triu_indices(n, k=1)
    if range is not None:
        d2 = ((points[iu] - points[ju]) ** 2).sum(axis=1)
        near = d2 <= float(range) ** 2 * (1 + 1e-12)
        iu, ju = iu[near], ju[near]
        d2 = d2[near]
    ok = np.empty(len(iu), dtype=bool)
    for lo in np.arange(0, len(iu), _BATCH):
        sl = slice(lo, lo + _BATCH)
        ok[sl] = segments_see(index, plan.free, points[iu[sl]], points[ju[sl]])
    if range is not None:
        edge = np.nonzero(ok & (np.abs(d2 - float(range) ** 2) <= 1e-9 * float(range) ** 2))[0]
        for k in edge:
            ok[k] = _within(points[iu[k]], points[ju[k]], range)
    mat = np.zeros((n, n), dtype=bool)
    mat[iu[ok], ju[ok]] = True
    mat |= mat.T
    np.fill_diagonal(mat, True)
    return mat


def _within(p, q, range: float) -> bool:
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    r = Fraction(float(range))
    return dx * dx + dy * dy <= r * r
