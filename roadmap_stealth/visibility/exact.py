"""Our visibility polygon: an angular sweep by vectorised ray casting.

From the viewpoint p, the directions to all boundary vertices of p's part of the free space cut
the full turn into open angular intervals. Inside one interval no vertex is crossed, so the first
wall hit is one fixed edge: we find it with ONE ray at the interval's middle (never through a
vertex, so no degenerate case), and the polygon's boundary there is that edge between the two
bounding rays. Vertices collinear with p are grouped by an exact orientation test, so rays exactly
through vertices (everywhere in grids) produce exact vertex coordinates and no slivers.

The result is the *regularised* closure of what p sees: one-dimensional antennas (sight lines
that graze aligned corners) have no area and are left out of the polygon; :func:`sees` still
reports them exactly. All rays of one viewpoint and all its candidate edges are tested in one
numpy broadcast.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cmp_to_key

import numpy as np
import shapely

from ..threads import thread_map
from .pinch import blocked_at_many
from .planindex import PartIndex, PinchIndex, PlanIndex, wedges_at
from .predicates import in_segment_box, on_lattice, open_arc, orient_sign, orient_sign_of
from .starmemo import star_memo

_TWO_PI = 2.0 * np.pi
#: Angular intervals narrower than this (radians) are slivers left by rounding.
_SLIVER = 1e-12
#: Positions along a wall this close to its end points (as a fraction of its length) snap to them.
_SNAP = 1e-12


@dataclass(frozen=True)
class Star:
    """The visibility of one viewpoint as angular intervals, each bounded by one wall edge.

    Interval k runs counter-clockwise from the ray through ``rep[k]`` to the ray through
    ``rep[k + 1]`` (cyclically); inside it p sees up to the line of edge ``edge_a[k]`` ->
    ``edge_b[k]`` (nothing at all when ``blocked[k]``). ``ring`` is the polygon boundary.
    """

    p: tuple[float, float]
    angle: np.ndarray  # (K,) float angle of each bounding ray, sorted
    rep: np.ndarray  # (K, 2) a boundary vertex on each bounding ray
    edge_a: np.ndarray  # (K, 2)
    edge_b: np.ndarray  # (K, 2)
    blocked: np.ndarray  # (K,) bool
    ring: np.ndarray  # ccw boundary vertices of the (regularised) visibility polygon
    on_wall: bool  # p lies on the boundary of the free space
    # for deciding points ON a bounding ray (see classify): the merged parts' edges, vertex
    # groups (ids sorted by group, group start offsets), and per bounding ray the edges that
    # cross it (CSR: cross_start[g] : cross_start[g + 1] into cross_edge)
    a: np.ndarray
    b: np.ndarray
    prv: np.ndarray
    pinch_of: np.ndarray
    sorted_ids: np.ndarray
    group_start: np.ndarray
    group: np.ndarray  # group of each vertex (-1 for p itself)
    pair_edge: np.ndarray  # (edge, ray) pairs of the sweep: edge crosses ray's interval
    pair_ray: np.ndarray
    pinches: PinchIndex


def star_ring(index: PlanIndex, p: tuple[float, float]) -> np.ndarray:
    """Counter-clockwise boundary vertices (k, 2) of the visibility polygon of p (unbounded).

    The ring is star-shaped from p; it may pass through p itself when p lies on a wall.
    """
    return star(index, p).ring


def star(index: PlanIndex, p: tuple[float, float]) -> Star:
    """The :class:`Star` of viewpoint p (p must lie in the closed free space).

    The general case of the sweep: p may lie on a wall, at a vertex, or at a pinch point where
    parts meet, and atan2 may fail to order vertices of nearly one direction; the batch sweep
    (:func:`stars`) hands such viewpoints here.
    """
    px, py = float(p[0]), float(p[1])
    if len(index.parts) == 1:
        parts = list(index.parts)
    else:
        parts = [part for part in index.parts if shapely.intersects_xy(part.polygon, px, py)]
    a, b, nxt, prv, pinch_of = _merge_parts(parts)
    fast = index.dyadic and bool(on_lattice((px, py)).all())  # float signs are exact
    rel = a - (px, py)
    ids = np.nonzero((rel[:, 0] != 0) | (rel[:, 1] != 0))[0]  # every vertex but p itself
    ang = np.arctan2(rel[ids, 1], rel[ids, 0])
    order = np.argsort(ang, kind="stable")
    ids, ang = ids[order], ang[order]
    # vertices on one ray from p have (nearly) equal float angles: only such neighbours need
    # the exact tests that repair their order and group them (same direction, collinear)
    near = np.empty(len(ids), dtype=bool)
    near[:-1] = ang[1:] - ang[:-1] <= 1e-9
    near[-1] = ang[0] + _TWO_PI - ang[-1] <= 1e-9
    same = np.zeros(len(ids), dtype=bool)
    if near.any():
        ids = _exact_order(ids, ang, a, px, py, fast)
        i = np.nonzero(near)[0]
        j = (i + 1) % len(ids)
        v0, v1 = a[ids[i]], a[ids[j]]
        col = orient_sign(px, py, v0[:, 0], v0[:, 1], v1[:, 0], v1[:, 1], fast) == 0
        r0, r1 = rel[ids[i]], rel[ids[j]]
        same[i] = col & (r0[:, 0] * r1[:, 0] + r0[:, 1] * r1[:, 1] > 0)
    if len(ids) > 1 and same.all():
        same[-1] = False
    # rotate so that a group never wraps around the end of the array
    if len(ids) > 1 and same[-1]:
        shift = int(np.nonzero(~same)[0][0]) + 1
        ids, ang, same = _shift(ids, shift), _shift(ang, shift), _shift(same, shift)
    side = orient_sign(a[:, 0], a[:, 1], b[:, 0], b[:, 1], px, py, fast)
    point = np.array([[px, py]])
    sweep = _sweep(a, b, nxt, point, ids[None], ang[None], same[None], side[None])
    on_wall = bool(((side == 0) & in_segment_box(a, b, px, py)).any())
    blocked = sweep.edge < 0
    if on_wall:
        blocked |= _blocked_at_start(parts, a, b, prv, side, px, py, sweep.ray)
    ring, _ = _boundary(sweep, a, b, nxt, point, blocked)
    ring = ring if len(ring) else point
    return _star_of_row(sweep, 0, (px, py), a, b, prv, pinch_of, index.pinches, ring, blocked,
                        on_wall)


@dataclass(frozen=True)
class _Sweep:
    """The angular sweep of one or more viewpoints (rows), their groups flattened.

    Global group g belongs to viewpoint ``row[g]``, is its ``local[g]``-th group and starts at
    sorted position ``col[g]``; ``nxt_g[g]`` is the next group of the same viewpoint
    (cyclically). Ray g runs at the middle of the interval from group g to ``nxt_g[g]`` and
    first meets wall edge ``edge[g]`` (-1: none). ``pair_edge``/``pair_ray`` are the (edge,
    global ray) pairs tested, ordered by viewpoint.
    """

    ids: np.ndarray  # (rows, m) vertex ids in angular order
    group: np.ndarray  # (rows, n) group of each vertex, -1 for a vertex at the viewpoint
    offset: np.ndarray  # (rows,) first global group of each viewpoint
    n_groups: np.ndarray  # (rows,)
    row: np.ndarray
    col: np.ndarray
    local: np.ndarray
    nxt_g: np.ndarray
    rep: np.ndarray  # (G, 2) a vertex on each bounding ray
    angle: np.ndarray  # (G,) float angle of each bounding ray
    gap: np.ndarray  # (G,) angular width of each interval
    ray: np.ndarray  # (G, 2) unit direction of each sweep ray
    edge: np.ndarray  # (G,)
    pair_edge: np.ndarray
    pair_ray: np.ndarray
    pair_row: np.ndarray


def _sweep(a, b, nxt, pts, ids, ang, same, side) -> _Sweep:
    """Group the angularly sorted vertices of each viewpoint and cast one ray per interval.

    ``ids``/``ang`` (rows, m): vertex ids sorted by angle around ``pts[row]`` and their
    angles; ``same[r, k]``: sorted vertex k + 1 is on the same ray as vertex k; ``side``
    (rows, n): exact side of each edge's line the viewpoint is on (> 0: the edge faces it).
    """
    n_pts = len(pts)
    starts = np.ones(ids.shape, dtype=bool)
    starts[:, 1:] = ~same[:, :-1]
    gsorted = np.cumsum(starts, axis=1) - 1
    n_groups = gsorted[:, -1] + 1
    group = np.full((n_pts, len(a)), -1)
    np.put_along_axis(group, ids, gsorted, axis=1)
    # flatten the groups of all viewpoints: global id = offset[row] + local group
    offset = np.concatenate([[0], np.cumsum(n_groups)[:-1]])
    row, col = np.nonzero(starts)
    local = np.arange(len(row)) - offset[row]
    nxt_g = np.where(local + 1 < n_groups[row], np.arange(len(row)) + 1, offset[row])
    g_ang = ang[row, col]
    gap = (g_ang[nxt_g] - g_ang) % _TWO_PI
    gap[n_groups[row] == 1] = _TWO_PI
    mid = g_ang + gap / 2
    ray = np.column_stack([np.cos(mid), np.sin(mid)])
    edge, pair_edge, pair_ray, pair_row = _first_hits(a, b, nxt, pts, side, group, offset,
                                                      n_groups, g_ang, ray)  # fmt: skip
    return _Sweep(ids, group, offset, n_groups, row, col, local, nxt_g, a[ids[row, col]],
                  g_ang, gap, ray, edge, pair_edge, pair_ray, pair_row)  # fmt: skip


def _first_hits(a, b, nxt, pts, side, group, offset, n_groups, g_ang, ray) -> tuple:
    """The first edge each sweep ray meets (-1: none), testing only edges that span the ray.

    Ray k lies strictly between vertex groups k and k+1, so a front-facing edge whose end points
    are in groups ga and gb is crossed by exactly the rays ga, ga+1, ..., gb-1 (cyclically) and
    by no other: no intersection test is needed, only the distance along each ray. Also returns
    the (edge, global ray, viewpoint) triples tested.
    """
    fr, fe = np.nonzero(side > 0)  # p strictly on an edge's free side: others are never hit
    ga, gb = group[fr, fe], group[fr, nxt[fe]]
    ng = n_groups[fr]
    count = (gb - ga) % ng
    # an edge seen from p turns by less than half a turn; more means atan2 misordered two
    # vertices of (nearly) the same direction, and the edge covers no ray
    span = (g_ang[offset[fr] + gb] - g_ang[offset[fr] + ga]) % _TWO_PI
    count[span > np.pi] = 0
    total = int(count.sum())
    first = np.cumsum(count) - count
    step = np.arange(total) - np.repeat(first, count)  # k-th ray of its edge
    pair_ray = np.repeat(offset[fr], count) + (np.repeat(ga, count) + step) % np.repeat(ng, count)
    pair_edge = np.repeat(fe, count)
    pair_row = np.repeat(fr, count)
    # what depends on the edge and the viewpoint only, once per (viewpoint, edge)
    edge_x, edge_y = b[fe, 0] - a[fe, 0], b[fe, 1] - a[fe, 1]
    along = (a[fe, 0] - pts[fr, 0]) * edge_y - (a[fe, 1] - pts[fr, 1]) * edge_x
    ex, ey = np.repeat(edge_x, count), np.repeat(edge_y, count)
    den = ray[pair_ray, 0] * ey - ray[pair_ray, 1] * ex
    den[den == 0] = np.inf  # parallel: no hit (a ray inside the edge's span never is)
    t = np.repeat(along, count) / den
    t[~(t > 0)] = np.inf
    best = _least_at(len(ray), pair_ray, t)
    nearest = (t == best[pair_ray]) & (t < np.inf)
    edge = np.full(len(ray), -1)
    edge[pair_ray[nearest]] = pair_edge[nearest]
    return edge, pair_edge, pair_ray, pair_row


def _least_at(n: int, at: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The least of the values ``t`` (each > 0 or +inf) that fall on each of ``n`` slots ``at``
    (+inf for a slot none falls on).

    Positive doubles and +inf order as their bit patterns do, so the minimum is taken over those
    bits as int64: the same doubles, without the float loop of ``np.minimum.at``, which runs
    tens of times slower on the sweep's distances.
    """
    best = np.full(n, np.inf).view(np.int64)
    np.minimum.at(best, at, t.view(np.int64))
    return best.view(np.float64)


def _boundary(sw: _Sweep, a, b, nxt, pts, blocked) -> tuple[np.ndarray, np.ndarray]:
    """Ring vertices (and their viewpoint) where each interval's wall meets its two rays;
    blocked intervals collapse to their viewpoint."""
    n = len(sw.row)
    edge = np.where(sw.edge < 0, 0, sw.edge)
    both = np.concatenate([np.arange(n), sw.nxt_g])
    e2 = np.concatenate([edge, edge])
    r2 = np.concatenate([sw.row, sw.row])
    on = _on_edge_rows(a, b, sw.group[r2, e2], sw.group[r2, nxt[e2]], e2, sw.local[both],
                       sw.rep[both], pts[r2])  # fmt: skip
    on[np.concatenate([blocked, blocked])] = pts[r2][np.concatenate([blocked, blocked])]
    return _assemble(on[:n], on[n:], edge, blocked, sw.gap, sw.row)


def _star_of_row(sw: _Sweep, i: int, point, a, b, prv, pinch_of, pinches, ring, blocked,
                 on_wall: bool) -> Star:
    """The :class:`Star` of viewpoint ``i`` (at ``point``) of a sweep."""
    gs = sw.offset[i]
    ge = gs + sw.n_groups[i]
    ps, pe = np.searchsorted(sw.pair_row, [i, i + 1])
    edge = np.where(sw.edge[gs:ge] < 0, 0, sw.edge[gs:ge])
    px, py = float(point[0]), float(point[1])
    return Star(
        p=(px, py), angle=sw.angle[gs:ge], rep=sw.rep[gs:ge], edge_a=a[edge], edge_b=b[edge],
        blocked=blocked[gs:ge], ring=ring, on_wall=on_wall, a=a, b=b, prv=prv, pinch_of=pinch_of,
        sorted_ids=sw.ids[i], group_start=np.concatenate([sw.col[gs:ge], [sw.ids.shape[1]]]),
        group=sw.group[i], pair_edge=sw.pair_edge[ps:pe], pair_ray=sw.pair_ray[ps:pe] - gs,
        pinches=pinches,
    )


def _assemble(start, end, edge, blocked, gap, row) -> tuple[np.ndarray, np.ndarray]:
    """Ring vertices (and their row) from each interval's two boundary points, rows in order.

    Sliver intervals (rays a rounding error apart) hold no area but may pick a far wall and draw
    a spike, so they are left out; where one wall continues across a left-out sliver, the next
    interval starts exactly where the last one ended, so the ring never steps back along the
    wall by an ulp. Consecutive duplicates are dropped.
    """
    keep = gap >= _SLIVER  # a lone interval has gap 2 pi
    start, end, edge, blocked, row = (
        start[keep],
        end[keep].copy(),
        edge[keep],
        blocked[keep],
        row[keep],
    )
    idx = np.arange(len(row))
    first = np.ones(len(row), dtype=bool)
    first[1:] = row[1:] != row[:-1]
    first_idx = np.maximum.accumulate(np.where(first, idx, 0))
    last = np.ones(len(row), dtype=bool)
    last[:-1] = first[1:]
    nxt = np.where(last, first_idx, idx + 1)
    start = start.copy()
    same_wall = (edge[nxt] == edge) & ~blocked & ~blocked[nxt]
    start[nxt[same_wall]] = end[same_wall]
    ring = np.empty((2 * len(row), 2))
    ring[0::2] = start
    ring[1::2] = end
    ring_row = np.repeat(row, 2)
    prev = np.empty_like(ring)
    prev[1:] = ring[:-1]
    first2 = np.repeat(first, 2) & (np.arange(2 * len(row)) % 2 == 0)
    last2 = np.repeat(last, 2) & (np.arange(2 * len(row)) % 2 == 1)
    prev[first2] = ring[last2]
    dup = np.all(ring == prev, axis=1)
    return ring[~dup], ring_row[~dup]


def _shift(x: np.ndarray, k: int = 1) -> np.ndarray:
    """x rotated left by k (np.roll(x, -k) without its overhead)."""
    k %= max(1, len(x))
    return np.concatenate([x[k:], x[:k]]) if k else x.copy()


def classify(st: Star, q: np.ndarray) -> np.ndarray:
    """Does p see each q (n, 2)? 1 yes, 0 no, -1 undecided here (needs the exact segment test).

    Decided exactly when q lies strictly inside one angular interval (exact orientation tests):
    then q is seen iff it is not beyond that interval's wall line. Points on a bounding ray (where
    antennas and pinch points live), intervals of half a turn or more, and q == p stay undecided.
    """
    px, py = st.p
    n_int = len(st.angle)
    out = np.full(len(q), -1, dtype=np.int8)
    if n_int < 2:
        return out
    phi = np.arctan2(q[:, 1] - py, q[:, 0] - px)
    k = (np.searchsorted(st.angle, phi, side="right") - 1) % n_int
    k1 = (k + 1) % n_int
    gap = (st.angle[k1] - st.angle[k]) % _TWO_PI
    r0, r1 = st.rep[k], st.rep[k1]
    inside = orient_sign(px, py, r0[:, 0], r0[:, 1], q[:, 0], q[:, 1]) > 0
    inside &= orient_sign(px, py, q[:, 0], q[:, 1], r1[:, 0], r1[:, 1]) > 0
    inside &= (gap < np.pi * (1 - 1e-9)) & (gap >= _SLIVER)  # slivers: mid-ray unreliable
    inside &= (q[:, 0] != px) | (q[:, 1] != py)
    ea, eb = st.edge_a[k], st.edge_b[k]
    seen = orient_sign(ea[:, 0], ea[:, 1], eb[:, 0], eb[:, 1], q[:, 0], q[:, 1]) >= 0
    seen &= ~st.blocked[k]
    out[inside] = seen[inside]
    if st.on_wall:
        return out
    qx, qy = q[:, 0] - px, q[:, 1] - py
    away = (qx != 0) | (qy != 0)
    on0 = ~inside & away & (orient_sign(px, py, r0[:, 0], r0[:, 1], q[:, 0], q[:, 1]) == 0)
    on0 &= qx * (r0[:, 0] - px) + qy * (r0[:, 1] - py) > 0
    on1 = ~inside & away & ~on0 & (orient_sign(px, py, q[:, 0], q[:, 1], r1[:, 0], r1[:, 1]) == 0)
    on1 &= qx * (r1[:, 0] - px) + qy * (r1[:, 1] - py) > 0
    on_ray = np.nonzero(on0 | on1)[0]
    if len(on_ray):
        g = np.where(on0, k, k1)[on_ray]
        out[on_ray] = _sees_along_rays(st, g, q[on_ray])
    return out


def _sees_along_rays(st: Star, g: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact sight from p to points q lying exactly on bounding rays g (p not on a wall).

    Along such a ray p's sight ends at the first wall edge crossed properly or at the first
    vertex on the ray it cannot pass (the ray would enter the obstacle there, forward or
    backward, or would slip through a pinch point). q is seen iff it is beyond neither.
    """
    px, py = st.p
    # 1) vertices on the needed rays that block: own ring corner, exact orientation signs
    groups = np.unique(g)
    lo, hi = st.group_start[groups], st.group_start[groups + 1]
    cnt = hi - lo
    member = st.sorted_ids[np.repeat(lo - np.cumsum(cnt) + cnt, cnt) + np.arange(cnt.sum())]
    member_group = np.repeat(groups, cnt)
    v = st.a[member]
    u = st.a[st.prv[member]]  # previous vertex
    w = st.b[member]  # next vertex
    cu = -orient_sign(px, py, v[:, 0], v[:, 1], u[:, 0], u[:, 1])  # cross(u - v, d)
    cw = orient_sign(px, py, v[:, 0], v[:, 1], w[:, 0], w[:, 1])  # cross(d, w - v)
    c = orient_sign(v[:, 0], v[:, 1], u[:, 0], u[:, 1], w[:, 0], w[:, 1])
    stops = open_arc(cu, cw, c) | open_arc(-cu, -cw, c)  # forward or backward into a wedge
    at_pinch = np.nonzero(~stops & (st.pinch_of[member] >= 0))[0]
    if len(at_pinch):
        stops[at_pinch] = blocked_at_many(st.pinches, st.pinch_of[member[at_pinch]], st.p)
    # position along each ray by exact coordinate comparison (points on one ray are collinear)
    d = st.rep[groups] - (px, py)
    axis = (np.abs(d[:, 1]) > np.abs(d[:, 0])).astype(int)
    sign = np.sign(d[np.arange(len(groups)), axis])
    gi = np.searchsorted(groups, member_group)
    key_v = v[np.arange(len(v)), axis[gi]] * sign[gi]
    first_stop = np.full(len(groups), np.inf)
    np.minimum.at(first_stop, gi[stops], key_v[stops])
    qi = np.searchsorted(groups, g)
    key_q = q[np.arange(len(q)), axis[qi]] * sign[qi]
    seen = key_q <= first_stop[qi]
    # 2) edges crossing the ray: q must not lie strictly beyond any of them. An edge crosses
    # bounding ray g when it covers sweep ray g without starting at group g.
    crossing = st.pair_ray != st.group[st.pair_edge]
    c_ray, c_edge = st.pair_ray[crossing], st.pair_edge[crossing]
    cross_edge = c_edge[np.argsort(c_ray, kind="stable")]
    cross_start = np.concatenate([[0], np.cumsum(np.bincount(c_ray, minlength=len(st.angle)))])
    c_lo, c_hi = cross_start[g], cross_start[g + 1]
    c_cnt = c_hi - c_lo
    if c_cnt.sum():
        pair_q = np.repeat(np.arange(len(q)), c_cnt)
        e = cross_edge[np.repeat(c_lo - np.cumsum(c_cnt) + c_cnt, c_cnt) + np.arange(c_cnt.sum())]
        ea, eb, qq = st.a[e], st.b[e], q[pair_q]
        beyond = orient_sign(ea[:, 0], ea[:, 1], eb[:, 0], eb[:, 1], qq[:, 0], qq[:, 1]) < 0
        seen &= np.bincount(pair_q[beyond], minlength=len(q)) == 0
    return seen.astype(np.int8)


def _exact_order(ids: np.ndarray, ang: np.ndarray, verts: np.ndarray, px, py, fast) -> np.ndarray:
    """Repair the float angular order where atan2 cannot separate two directions.

    Runs of (nearly) equal float angles are checked with exact orientation signs and re-sorted
    exactly when they are out of order, so consecutive groups are consecutive exactly.
    """
    near = ang[1:] - ang[:-1] <= 1e-13
    if not near.any():
        return ids
    i = np.nonzero(near)[0]
    v0, v1 = verts[ids[i]], verts[ids[i + 1]]
    wrong = orient_sign(px, py, v0[:, 0], v0[:, 1], v1[:, 0], v1[:, 1], fast) < 0
    if not wrong.any():
        return ids
    ids = ids.copy()
    run_start = np.concatenate([[True], ~near])  # position k starts a run unless near[k - 1]
    starts = np.nonzero(run_start)[0]
    ends = np.concatenate([starts[1:], [len(ids)]])
    px, py = float(px), float(py)
    for lo, hi in zip(starts, ends, strict=True):
        if hi - lo > 1 and wrong[(i >= lo) & (i < hi - 1)].any():
            run = ids[lo:hi].tolist()
            run.sort(key=_angular_key(px, py, dict(zip(run, verts[run].tolist(), strict=True))))
            ids[lo:hi] = run
    return ids


def _angular_key(px: float, py: float, xy: dict[int, list[float]]):
    """Sort key ordering vertex ids counter-clockwise around (px, py) by exact orientation."""
    return cmp_to_key(lambda u, w: -int(orient_sign_of(px, py, *xy[u], *xy[w])))


def _merge_parts(parts: list[PartIndex]) -> tuple[np.ndarray, ...]:
    if len(parts) == 1:
        part = parts[0]
        return part.a, part.b, part.nxt, part.prv, part.pinch_of
    offsets = np.cumsum([0] + [len(part.a) for part in parts[:-1]])
    a = np.concatenate([part.a for part in parts])
    b = np.concatenate([part.b for part in parts])
    nxt = np.concatenate([part.nxt + off for part, off in zip(parts, offsets, strict=True)])
    prv = np.concatenate([part.prv + off for part, off in zip(parts, offsets, strict=True)])
    return a, b, nxt, prv, np.concatenate([part.pinch_of for part in parts])


def _blocked_at_start(parts, a, b, prv, side, px, py, ray) -> np.ndarray:
    """Rays that leave p straight into an obstacle (p on a wall, the ray inside an obstacle
    wedge at p); with several parts meeting at p, a ray is blocked only when it is blocked in
    every part that holds p on its boundary or inside."""
    edges, u, w = wedges_at(a, b, prv, px, py, side)
    c = orient_sign(px, py, u[:, 0], u[:, 1], w[:, 0], w[:, 1])
    # the rays run strictly between vertex directions, so float cross signs with them are exact
    cu = np.sign((u[:, None, 0] - px) * ray[None, :, 1] - (u[:, None, 1] - py) * ray[None, :, 0])
    cw = np.sign(ray[None, :, 0] * (w[:, None, 1] - py) - ray[None, :, 1] * (w[:, None, 0] - px))
    inside = open_arc(cu, cw, c[:, None])  # (wedges, rays)
    blocked = np.ones(len(ray), dtype=bool)
    lo = 0
    for part in parts:
        mine = (edges >= lo) & (edges < lo + len(part.a))
        blocked &= inside[mine].any(axis=0)
        lo += len(part.a)
    return blocked


#: Viewpoints x vertices handled per block by :func:`star_rings`, to bound memory.
_BLOCK = 20_000


def star_rings(index: PlanIndex, points: np.ndarray) -> list[np.ndarray]:
    """:func:`star_ring` for many viewpoints at once: the same sweep on (points x vertices) arrays.

    Viewpoints of one part are swept together; the rare ones that need special care (on a wall,
    at a vertex, at a pinch between parts, or with an angular order floats cannot settle) go
    through :func:`star` one by one.
    """
    return _batch(index, points, full=False)


def stars(index: PlanIndex, points: np.ndarray) -> list[Star]:
    """:func:`star` for many viewpoints at once (see :func:`star_rings`)."""
    return _batch(index, points, full=True)


def _batch(index: PlanIndex, points: np.ndarray, full: bool) -> list:
    """Stars (``full``) or rings of many viewpoints; inside a :func:`.starmemo.sharing_stars`
    block each viewpoint's star is swept once (whole, so that it serves both)."""
    memo = star_memo(index)
    if memo is None:
        return _swept(index, points, full)
    keys = [(x, y) for x, y in points.tolist()]
    new = list(dict.fromkeys(k for k in keys if k not in memo))
    if new:
        memo.update(zip(new, _swept(index, np.array(new, dtype=float), True), strict=True))
    return [memo[k] if full else memo[k].ring for k in keys]


def _swept(index: PlanIndex, points: np.ndarray, full: bool) -> list:
    """Stars (``full``) or rings of many viewpoints: block sweeps, then :func:`star` for the
    viewpoints a block cannot decide."""
    out: list = [None] * len(points)
    if len(index.parts) == 1:
        owner = np.zeros(len(points), dtype=int)
    else:
        x, y = points[:, 0], points[:, 1]
        hits = np.array([shapely.intersects_xy(part.polygon, x, y) for part in index.parts])
        owner = np.where(hits.sum(axis=0) == 1, hits.argmax(axis=0), -1)
    blocks = []  # (part, viewpoints): independent array work, shared out to threads
    for k, part in enumerate(index.parts):
        mine = np.nonzero(owner == k)[0]
        step = max(1, _BLOCK // max(1, len(part.a)))
        blocks.extend((part, mine[lo : lo + step]) for lo in range(0, len(mine), step))
    swept = thread_map(lambda job: _sweep_block(index, job[0], points[job[1]], full), blocks)
    for (_, block), done in zip(blocks, swept, strict=True):
        for i, one in zip(block, done, strict=True):
            out[i] = one
    undecided = [i for i, done in enumerate(out) if done is None]
    for i, st in zip(undecided, thread_map(lambda i: star(index, points[i]), undecided),
                     strict=True):
        out[i] = st if full else st.ring
    return out


def _sweep_block(index: PlanIndex, part: PartIndex, pts: np.ndarray, full: bool) -> list:
    """Stars (``full``) or rings for viewpoints pts (all in ``part``, none on a wall); None
    where the block cannot decide: a viewpoint on a wall or at a vertex, a ray group around
    the +-pi cut, vertices floats misorder where star()'s exact repair (applied here too)
    leaves them so, or a ray that meets no wall."""
    a, b, nxt = part.a, part.b, part.nxt
    px, py = pts[:, 0:1], pts[:, 1:2]
    rx, ry = a[None, :, 0] - px, a[None, :, 1] - py
    ang = np.arctan2(ry, rx)
    ids = np.argsort(ang, axis=1, kind="stable")
    ang = np.take_along_axis(ang, ids, axis=1)
    bad = ((rx == 0) & (ry == 0)).any(axis=1)  # viewpoint at a vertex
    bad |= ang[:, 0] + _TWO_PI - ang[:, -1] <= 1e-9  # a ray group around the +-pi cut
    # exact order and grouping of neighbours with (nearly) equal float angles
    same = np.zeros(ids.shape, dtype=bool)
    r, k = np.nonzero(ang[:, 1:] - ang[:, :-1] <= 1e-9)
    if len(r):
        v0, v1 = a[ids[r, k]], a[ids[r, k + 1]]
        o = orient_sign(pts[r, 0], pts[r, 1], v0[:, 0], v0[:, 1], v1[:, 0], v1[:, 1])
        wrong = np.unique(r[o < 0])
        if len(wrong):
            # atan2 misorders vertices of one direction (on a lattice map, around nearly every
            # viewpoint): repaired row by row as star() repairs them, then tested again
            for row in wrong.tolist():
                ids[row] = _exact_order(ids[row], ang[row], a, pts[row, 0], pts[row, 1], False)
            v0, v1 = a[ids[r, k]], a[ids[r, k + 1]]
            o = orient_sign(pts[r, 0], pts[r, 1], v0[:, 0], v0[:, 1], v1[:, 0], v1[:, 1])
            bad[r[o < 0]] = True
        d0, d1 = v0 - pts[r], v1 - pts[r]
        same[r, k] = (o == 0) & (d0[:, 0] * d1[:, 0] + d0[:, 1] * d1[:, 1] > 0)
    side = orient_sign(a[None, :, 0], a[None, :, 1], b[None, :, 0], b[None, :, 1], px, py)
    r, e = np.nonzero(side == 0)  # on a wall's line; on the wall itself needs star()
    bad[r[in_segment_box(a[e], b[e], pts[r, 0], pts[r, 1])]] = True
    sweep = _sweep(a, b, nxt, pts, ids, ang, same, side)
    bad[sweep.row[sweep.edge < 0]] = True
    blocked = np.zeros(len(sweep.row), dtype=bool)
    ring, ring_row = _boundary(sweep, a, b, nxt, pts, blocked)
    bounds = np.searchsorted(ring_row, np.arange(len(pts) + 1))
    rings = [None if bad[i] else ring[bounds[i] : bounds[i + 1]] for i in range(len(pts))]
    if not full:
        return rings
    return [
        None if rings[i] is None else _star_of_row(
            sweep, i, pts[i], a, b, part.prv, part.pinch_of, index.pinches, rings[i], blocked,
            on_wall=False,
        )
        for i in range(len(pts))
    ]  # fmt: skip


def _on_edge_rows(a, b, g_a, g_b, edge, k, through, p) -> np.ndarray:
    """Boundary points on edges ``edge`` for rays ``direction`` from viewpoints ``p`` (per entry).

    The ray from p runs through the vertex ``through``; ``g_a``/``g_b`` are the vertex groups
    of each edge's end points and ``k`` the group of the ray. Exact cases are returned exactly:
    an end point in the ray's own group, or ``through`` itself when it lies on the edge's line
    (a vertex of another ring touching the wall).
    """
    direction = through - p
    ea, eb = a[edge], b[edge]
    ex, ey = eb[:, 0] - ea[:, 0], eb[:, 1] - ea[:, 1]
    wx, wy = ea[:, 0] - p[:, 0], ea[:, 1] - p[:, 1]
    dx, dy = direction[:, 0], direction[:, 1]
    den = dx * ey - dy * ex
    den[den == 0] = np.inf
    s = np.clip((wx * dy - wy * dx) / den, 0.0, 1.0)
    pt = np.empty((len(edge), 2))
    pt[:, 0] = ea[:, 0] + s * ex
    pt[:, 1] = ea[:, 1] + s * ey
    # an end point in the ray's own group, or within rounding of the ray, is taken exactly, so
    # neighbouring intervals meet at identical points instead of stepping back by an ulp
    at_a = (g_a == k) | (s <= _SNAP)
    pt[at_a] = ea[at_a]
    at_b = (g_b == k) | (s >= 1.0 - _SNAP)
    pt[at_b] = eb[at_b]
    rest = np.nonzero(~at_a & ~at_b)[0]
    if len(rest):
        ra, rb, rt = ea[rest], eb[rest], through[rest]
        on_line = orient_sign(ra[:, 0], ra[:, 1], rb[:, 0], rb[:, 1], rt[:, 0], rt[:, 1]) == 0
        pt[rest[on_line]] = rt[on_line]
    return pt
