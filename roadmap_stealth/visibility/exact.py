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

import numpy as np
import shapely

from .planindex import PartIndex, PlanIndex
from .predicates import orient_sign

_TWO_PI = 2.0 * np.pi


def star_ring(index: PlanIndex, p: tuple[float, float]) -> np.ndarray:
    """Counter-clockwise boundary vertices (k, 2) of the visibility polygon of p (unbounded).

    The ring is star-shaped from p; it may pass through p itself when p lies on a wall.
    """
    px, py = float(p[0]), float(p[1])
    parts = [part for part in index.parts if shapely.intersects_xy(part.polygon, px, py)]
    a, b, nxt = _merge_parts(parts)
    verts = a
    rel = verts - (px, py)
    not_p = (rel[:, 0] != 0) | (rel[:, 1] != 0)
    ids = np.nonzero(not_p)[0]
    ang = np.arctan2(rel[ids, 1], rel[ids, 0])
    order = np.argsort(ang, kind="stable")
    ids, ang = ids[order], ang[order]

    # group vertices that lie on one ray from p (exact collinearity, same direction)
    nxt_ids = np.roll(ids, -1)
    same = orient_sign(px, py, verts[ids, 0], verts[ids, 1], verts[nxt_ids, 0], verts[nxt_ids, 1])
    same = (same == 0) & (np.einsum("ij,ij->i", rel[ids], rel[nxt_ids]) > 0)
    if len(ids) > 1 and same.all():
        same[-1] = False
    # rotate so that a group never wraps around the end of the array
    if len(ids) > 1 and same[-1]:
        first_break = int(np.nonzero(~same)[0][0])
        shift = first_break + 1
        ids, ang, same = np.roll(ids, -shift), np.roll(ang, -shift), np.roll(same, -shift)
    starts = np.concatenate([[True], ~same[:-1]])
    group_of_sorted = np.cumsum(starts) - 1
    n_groups = int(group_of_sorted[-1]) + 1
    group = np.full(len(verts), -1)
    group[ids] = group_of_sorted
    rep = ids[starts]  # representative vertex of each group
    g_ang = ang[starts]
    g_dir = rel[rep]

    gap = (np.roll(g_ang, -1) - g_ang) % _TWO_PI
    if n_groups == 1:
        gap[:] = _TWO_PI
    mid = g_ang + gap / 2
    ray = np.column_stack([np.cos(mid), np.sin(mid)])

    # candidate edges: p strictly on their free side (others are never hit first)
    side = orient_sign(a[:, 0], a[:, 1], b[:, 0], b[:, 1], px, py)
    front = np.nonzero(side > 0)[0]
    blocked = _blocked_at_start(a, b, nxt, side, px, py, ray)
    edge = _first_hits(a, b, front, group, nxt, g_ang, px, py, ray)
    blocked |= edge < 0
    edge[edge < 0] = 0

    k_next = (np.arange(n_groups) + 1) % n_groups
    start_pt = _on_edge(a, b, nxt, group, edge, np.arange(n_groups), g_dir, px, py)
    end_pt = _on_edge(a, b, nxt, group, edge, k_next, g_dir[k_next], px, py)
    start_pt[blocked] = (px, py)
    end_pt[blocked] = (px, py)
    ring = np.empty((2 * n_groups, 2))
    ring[0::2] = start_pt
    ring[1::2] = end_pt
    keep = np.any(ring != np.roll(ring, 1, axis=0), axis=1)
    return ring[keep] if keep.any() else ring[:1]


def _merge_parts(parts: list[PartIndex]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if len(parts) == 1:
        part = parts[0]
        return part.a, part.b, part.nxt
    offsets = np.cumsum([0] + [len(part.a) for part in parts[:-1]])
    a = np.concatenate([part.a for part in parts])
    b = np.concatenate([part.b for part in parts])
    nxt = np.concatenate([part.nxt + off for part, off in zip(parts, offsets, strict=True)])
    return a, b, nxt


def _first_hits(
    a: np.ndarray,
    b: np.ndarray,
    front: np.ndarray,
    group: np.ndarray,
    nxt: np.ndarray,
    ang: np.ndarray,
    px: float,
    py: float,
    ray: np.ndarray,
) -> np.ndarray:
    """Index of the first edge each ray meets (-1: none), testing only edges that span the ray.

    Ray k lies strictly between vertex groups k and k+1, so a front-facing edge whose end points
    are in groups ga and gb is crossed by exactly the rays ga, ga+1, ..., gb-1 (cyclically) and
    by no other: no intersection test is needed, only the distance along each ray.
    """
    n_rays = len(ray)
    ga = group[front]
    gb = group[nxt[front]]
    count = (gb - ga) % n_rays
    # an edge seen from p turns by less than half a turn; more means atan2 misordered two
    # vertices of (nearly) the same direction, and the edge covers no ray
    span = (ang[gb] - ang[ga]) % (2 * np.pi)
    count[span > np.pi] = 0
    pair_edge = np.repeat(front, count)
    starts = np.cumsum(count) - count
    pair_ray = (np.repeat(ga - starts, count) + np.arange(int(count.sum()))) % n_rays
    ea = a[pair_edge]
    ex = b[pair_edge, 0] - ea[:, 0]
    ey = b[pair_edge, 1] - ea[:, 1]
    dx = ray[pair_ray, 0]
    dy = ray[pair_ray, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((ea[:, 0] - px) * ey - (ea[:, 1] - py) * ex) / (dx * ey - dy * ex)
    t = np.where(t > 0, t, np.inf)
    order = np.lexsort((t, pair_ray))
    ray_sorted = pair_ray[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = ray_sorted[1:] != ray_sorted[:-1]
    out = np.full(n_rays, -1)
    out[ray_sorted[first]] = pair_edge[order[first]]
    return out


def _blocked_at_start(a, b, nxt, side, px, py, ray) -> np.ndarray:
    """Rays that leave p straight into an obstacle (p on a wall, ray pointing into the wall)."""
    blocked = np.zeros(len(ray), dtype=bool)
    on_line = side == 0
    if not on_line.any():
        return blocked
    within = (
        (np.minimum(a[:, 0], b[:, 0]) <= px)
        & (px <= np.maximum(a[:, 0], b[:, 0]))
        & (np.minimum(a[:, 1], b[:, 1]) <= py)
        & (py <= np.maximum(a[:, 1], b[:, 1]))
    )
    touching = np.nonzero(on_line & within)[0]
    if len(touching) == 0:
        return blocked
    # wedges at p: an edge through p's inside gives a half-plane; a vertex at p joins two edges
    at_start = {int(i) for i in touching if a[i, 0] == px and a[i, 1] == py}
    at_start |= {int(nxt[i]) for i in touching if b[i, 0] == px and b[i, 1] == py}
    at_end = {int(i) for i in touching if b[i, 0] == px and b[i, 1] == py}
    wedges = []
    for i in touching:
        i = int(i)
        if i not in at_start and i not in at_end:
            wedges.append((a[i], b[i]))
    for i in at_end:  # edge i arrives at p, edge nxt[i] leaves it: one corner of the ring
        wedges.append((a[i], b[nxt[i]]))
    p = np.array([px, py])
    for u, w in wedges:
        blocked |= in_open_arc(u - p, w - p, ray)
    return blocked


def in_open_arc(u: np.ndarray, w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Directions d (k, 2) strictly inside the counter-clockwise arc from u to w (floats)."""
    cu = u[0] * d[:, 1] - u[1] * d[:, 0]  # cross(u, d)
    cw = d[:, 0] * w[1] - d[:, 1] * w[0]  # cross(d, w)
    c = u[0] * w[1] - u[1] * w[0]
    if c > 0:
        return (cu > 0) & (cw > 0)
    if c < 0:
        return ~((cu <= 0) & (cw <= 0))
    if u[0] * w[0] + u[1] * w[1] < 0:
        return cu > 0
    return ~((cu == 0) & (d @ u > 0))


def _on_edge(a, b, nxt, group, edge, k, direction, px, py) -> np.ndarray:
    """Where the ray of group k meets edge[k]'s line; an edge endpoint in that group exactly."""
    ea = a[edge]
    eb = b[edge]
    ga = group[edge]
    gb = group[nxt[edge]]
    ex = eb[:, 0] - ea[:, 0]
    ey = eb[:, 1] - ea[:, 1]
    wx = ea[:, 0] - px
    wy = ea[:, 1] - py
    dx, dy = direction[:, 0], direction[:, 1]
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # the point as a position along the edge, so it stays on the wall (exactly so for
        # axis-parallel walls) even when the ray nearly grazes it
        s = np.clip((wx * dy - wy * dx) / den, 0.0, 1.0)
        pt = np.column_stack([ea[:, 0] + s * ex, ea[:, 1] + s * ey])
    pt = np.where((ga == k)[:, None], ea, pt)
    pt = np.where((gb == k)[:, None], eb, pt)
    return pt
