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

from .pinch import crosses_between_sectors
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
        if not blocked[i] and crosses_between_sectors(pinches, int(k), p[i], q[i]):
            blocked[i] = True
    return blocked


#: Segments tested per batch by :func:`visibility_matrix`.
_BATCH = 20_000


def visibility_matrix(plan, points: np.ndarray, range: float | None = None) -> np.ndarray:
    """All-pairs sight (with the range test), symmetric with a true diagonal.

    Each viewpoint's angular intervals (:func:`exact.star`) decide most pairs exactly with three
    orientation tests; a pair is decided when both of its ends agree or only one end can decide.
    The rest (points on a ray through a vertex, where antennas and pinch points live) go to the
    exact segment test.
    """
    from .exact import classify, star
    from .planindex import plan_index

    index = plan_index(plan)
    n = len(points)
    votes = np.empty((n, n), dtype=np.int8)
    for i, p in enumerate(points):
        votes[i] = classify(star(index, p), points)
    a, b = votes, votes.T
    decided = (a == b) & (a >= 0) | (a >= 0) & (b < 0) | (b >= 0) & (a < 0)
    mat = np.where(a >= 0, a, b).astype(bool)
    iu, ju = np.triu_indices(n, k=1)
    todo = ~decided[iu, ju]
    if range is not None:
        d2 = ((points[iu] - points[ju]) ** 2).sum(axis=1)
        r2 = float(range) ** 2
        far = d2 > r2 * (1 + 1e-12)
        todo &= ~far
        mat[iu[far], ju[far]] = False
    ti, tj = iu[todo], ju[todo]
    for lo in np.arange(0, len(ti), _BATCH):
        sl = slice(lo, lo + _BATCH)
        mat[ti[sl], tj[sl]] = segments_see(index, plan.free, points[ti[sl]], points[tj[sl]])
    upper = np.triu(mat, k=1)
    if range is not None:
        close = np.nonzero(upper[iu, ju] & (np.abs(d2 - r2) <= 1e-9 * r2))[0]
        for k in close:
            upper[iu[k], ju[k]] = _within(points[iu[k]], points[ju[k]], range)
    mat = upper | upper.T
    np.fill_diagonal(mat, True)
    return mat


def _within(p, q, range: float) -> bool:
    dx = Fraction(float(q[0])) - Fraction(float(p[0]))
    dy = Fraction(float(q[1])) - Fraction(float(p[1]))
    r = Fraction(float(range))
    return dx * dx + dy * dy <= r * r
