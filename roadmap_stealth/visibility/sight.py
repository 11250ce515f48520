"""The exact sight predicate ``sees(p, q)`` and the all-pairs visibility matrix.

p sees q when the segment pq lies in the closed free space and does not slip through a pinch
point, where two obstacles touch at a single point. Every decision is an exact orientation sign
(:mod:`.predicates`), so grazing walls and passing exactly through vertices are decided on the
input coordinates as given. (GEOS ``covers`` is not used: on near-degenerate input, a segment
passing 1e-17 beside a pinch point, it can report a segment as covered that is not.)
"""

from __future__ import annotations

import numpy as np
import shapely

from ..threads import chunks, thread_map
from .pinch import blocked_at_many
from .planindex import PlanIndex, wedges_at
from .predicates import open_arc, orient_sign, within_range


def segment_sees(index: PlanIndex, p, q) -> bool:
    """Exact: segment pq lies in the closed free space and slips through no pinch point.

    p and q must lie in the closed free space. With all signs exact, pq is clear iff
    (1) no wall edge crosses it properly, (2) at every plan vertex strictly inside pq the line
    can pass on (it enters no obstacle wedge there, forward or backward, and crosses no pinch
    point between sectors), and (3) at each end lying on a wall the segment leaves into free space.
    """
    px, py, qx, qy = float(p[0]), float(p[1]), float(q[0]), float(q[1])
    if (px, py) == (qx, qy):
        return True
    a, b = index.all_a, index.all_b
    s_a = orient_sign(px, py, qx, qy, a[:, 0], a[:, 1])
    s_b = orient_sign(px, py, qx, qy, b[:, 0], b[:, 1])
    cand = np.nonzero(s_a * s_b < 0)[0]
    if len(cand):
        ca, cb = a[cand], b[cand]
        o_p = orient_sign(ca[:, 0], ca[:, 1], cb[:, 0], cb[:, 1], px, py)
        o_q = orient_sign(ca[:, 0], ca[:, 1], cb[:, 0], cb[:, 1], qx, qy)
        if (o_p * o_q < 0).any():
            return False
    # vertices on the segment (collinear, coordinates between the ends)
    on = np.nonzero(s_a == 0)[0]
    v = a[on]
    lo_x, hi_x = min(px, qx), max(px, qx)
    lo_y, hi_y = min(py, qy), max(py, qy)
    between = (lo_x <= v[:, 0]) & (v[:, 0] <= hi_x) & (lo_y <= v[:, 1]) & (v[:, 1] <= hi_y)
    at_p = (v[:, 0] == px) & (v[:, 1] == py)
    at_q = (v[:, 0] == qx) & (v[:, 1] == qy)
    inner = on[between & ~at_p & ~at_q]
    if len(inner) and _stops_at_vertices(index, inner, (px, py), (qx, qy)).any():
        return False
    return _leaves_into_free(index, (px, py), (qx, qy)) and _leaves_into_free(
        index, (qx, qy), (px, py)
    )


def _stops_at_vertices(index: PlanIndex, ids: np.ndarray, p, q) -> np.ndarray:
    """For plan vertices ids strictly inside segment pq: can the line not pass on there?"""
    px, py = p
    a = index.all_a
    v = a[ids]
    u = a[index.all_prv[ids]]
    w = index.all_b[ids]
    # d = q - p is parallel to v - p: cross(u - v, d) = -orient(p, v, u), cross(d, w - v) =
    # orient(p, v, w); the obstacle wedge is the open ccw arc from u - v to w - v
    cu = -orient_sign(px, py, v[:, 0], v[:, 1], u[:, 0], u[:, 1])
    cw = orient_sign(px, py, v[:, 0], v[:, 1], w[:, 0], w[:, 1])
    c = orient_sign(v[:, 0], v[:, 1], u[:, 0], u[:, 1], w[:, 0], w[:, 1])
    stops = open_arc(cu, cw, c) | open_arc(-cu, -cw, c)
    pin = np.nonzero(~stops & (index.all_pinch[ids] >= 0))[0]
    if len(pin):
        stops[pin] = blocked_at_many(index.pinches, index.all_pinch[ids[pin]], (px, py))
    return stops


def _leaves_into_free(index: PlanIndex, p, q) -> bool:
    """From p (in the closed free space) the segment towards q starts inside free space.

    Only matters when p is on a wall: each part with p on its boundary blocks the direction
    when it lies strictly inside one of that part's obstacle wedges at p; the direction is free
    when some part containing p does not block it.
    """
    px, py = p
    qx, qy = q
    edges, u, w = wedges_at(index.all_a, index.all_b, index.all_prv, px, py)
    if len(edges) == 0:
        return True
    cu = orient_sign(px, py, u[:, 0], u[:, 1], qx, qy)  # cross(u - p, d)
    cw = orient_sign(px, py, qx, qy, w[:, 0], w[:, 1])  # cross(d, w - p)
    c = orient_sign(px, py, u[:, 0], u[:, 1], w[:, 0], w[:, 1])
    inside = open_arc(cu, cw, c)
    blocked_in: dict[int, bool] = {}
    for part, into in zip(index.all_part[edges].tolist(), inside.tolist(), strict=True):
        blocked_in[part] = blocked_in.get(part, False) or into
    # parts that contain p in their interior never block
    for k, part in enumerate(index.parts):
        if k not in blocked_in and shapely.intersects_xy(part.polygon, px, py):
            return True
    return not all(blocked_in.values())


def segments_see(index: PlanIndex, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """:func:`segment_sees` for segments p[i] q[i] ((k, 2) arrays)."""
    return np.array([segment_sees(index, a, b) for a, b in zip(p, q, strict=True)], dtype=bool)


#: Segments tested per batch by :func:`visibility_matrix`.
_BATCH = 20_000
#: Viewpoints per piece of the votes that :func:`~roadmap_stealth.threads.thread_map` shares out.
_VOTE_ROWS = 16
#: Rows of the vote matrix resolved at a time: the pairwise temporaries are rows x n, not n x n
#: (at the game's 20,000-node limit the whole-matrix version peaked at 6 GB).
_ROWS = 512


def visibility_matrix(plan, points: np.ndarray, range: float | None = None) -> np.ndarray:
    """All-pairs sight (with the range test), symmetric with a true diagonal.

    Each viewpoint's angular intervals (:func:`exact.star`) decide most pairs exactly with three
    orientation tests; a pair is decided when both of its ends agree or only one end can decide.
    The rest (points on a ray through a vertex, where antennas and pinch points live) go to the
    exact segment test. The upper triangle is resolved a block of rows at a time.
    """
    from .exact import classify, stars
    from .planindex import plan_index

    index = plan_index(plan)
    n = len(points)
    votes = np.empty((n, n), dtype=np.int8)
    found = stars(index, points)

    def vote(chunk: range) -> None:  # rows of ``votes`` that are this piece's alone
        for i in chunk:
            votes[i] = classify(found[i], points)

    thread_map(vote, chunks(n, _VOTE_ROWS))
    r2 = None if range is None else float(range) * float(range)  # inf for huge ranges
    mat = np.zeros((n, n), dtype=bool)
    for r0 in np.arange(0, n, _ROWS):
        rows = np.arange(r0, min(r0 + _ROWS, n))
        mat[rows] = _upper_rows(index, points, votes, rows, r2, range)
    mat = mat | mat.T
    np.fill_diagonal(mat, True)
    return mat


def _upper_rows(index: PlanIndex, points: np.ndarray, votes: np.ndarray, rows: np.ndarray,
                r2: float | None, range: float | None) -> np.ndarray:
    """Sight from ``rows`` to every later point (the upper triangle's rows; False elsewhere):
    the two ends' votes where they decide, the exact segment test where they do not."""
    a, b = votes[rows], votes[:, rows].T  # b[k, j]: point j's vote on rows[k]
    decided = (a == b) & (a >= 0) | (a >= 0) & (b < 0) | (b >= 0) & (a < 0)
    upper = np.arange(len(points))[None, :] > rows[:, None]
    block = np.where(a >= 0, a, b).astype(bool) & upper
    todo = ~decided & upper
    if r2 is not None:
        d2 = ((points[rows][:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
        far = d2 > r2 * (1 + 1e-12)
        todo &= ~far
        block &= ~far
    ti, tj = np.nonzero(todo)
    for lo in np.arange(0, len(ti), _BATCH):
        sl = slice(lo, lo + _BATCH)
        block[ti[sl], tj[sl]] = segments_see(index, points[rows[ti[sl]]], points[tj[sl]])
    if r2 is not None:
        for k, j in zip(*np.nonzero(block & (np.abs(d2 - r2) <= 1e-9 * r2)), strict=True):
            block[k, j] = within_range(points[rows[k]], points[j], range)
    return block


