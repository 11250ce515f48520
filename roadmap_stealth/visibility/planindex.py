"""Per-plan precomputation shared by every visibility query on one :class:`FloorPlan`.

Rings are re-oriented so the free space is always on the LEFT of each directed edge (outer walls
counter-clockwise, holes clockwise). Pinch points, where two obstacles meet at a single point
(a hole touching the shell or another hole, two parts of a MultiPolygon touching), are found once,
each with the obstacle wedges that meet there, because sight must not pass through them.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from ..floorplan import FloorPlan
from .predicates import in_segment_box, on_lattice, orient_sign


@dataclass(frozen=True)
class PartIndex:
    """One connected part (a Polygon) of the free space, as edge arrays."""

    polygon: Polygon
    a: np.ndarray  # (m, 2) edge start points
    b: np.ndarray  # (m, 2) edge end points; free space is on the left of a -> b
    nxt: np.ndarray  # (m,) index of edge i's end point in ``a`` (edge i starts at a[i])
    pinch_of: np.ndarray  # (m,) index into PinchIndex.points of vertex a[i], -1 if no pinch
    prv: np.ndarray  # (m,) index of the vertex before a[i] on its ring (inverse of nxt)


@dataclass(frozen=True)
class PinchIndex:
    """Pinch points and, per pinch point, the obstacle wedges meeting there.

    ``wedge_u[k]``/``wedge_w[k]`` are the ring neighbours of ``points[wedge_of[k]]``: the obstacle
    occupies the open counter-clockwise arc from direction u - x to direction w - x.
    """

    points: np.ndarray  # (q, 2)
    wedge_of: np.ndarray  # (k,) index into points
    wedge_u: np.ndarray  # (k, 2)
    wedge_w: np.ndarray  # (k, 2)


@dataclass(frozen=True)
class PlanIndex:
    """All parts' edges, also concatenated (``all_*``) for whole-plan segment tests."""

    parts: tuple[PartIndex, ...]
    pinches: PinchIndex
    all_a: np.ndarray
    all_b: np.ndarray
    all_prv: np.ndarray  # index (into all_a) of the vertex before all_a[i] on its ring
    dyadic: bool  # all coordinates on the 2**-10 lattice below 2**15: float signs are exact
    all_pinch: np.ndarray  # pinch id of vertex all_a[i], -1 if none
    all_part: np.ndarray  # part number of edge i


_CACHE: weakref.WeakKeyDictionary[FloorPlan, PlanIndex] = weakref.WeakKeyDictionary()


def plan_index(plan: FloorPlan) -> PlanIndex:
    """The cached :class:`PlanIndex` of ``plan`` (built on first use, dropped with the plan)."""
    index = _CACHE.get(plan)
    if index is None:
        index = _build(plan)
        _CACHE[plan] = index
    return index


def _ring_edges(ring_coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = ring_coords[:-1]
    return pts, np.roll(pts, -1, axis=0)


def _build(plan: FloorPlan) -> PlanIndex:
    parts = []
    rings: list[np.ndarray] = []  # open rings (no closing point), free on the left
    for poly in plan.sight_polygons:  # visibility runs in the sight space
        # no zero-length edges: every corner then has a well-defined wedge (predicates.open_arc)
        poly = shapely.remove_repeated_points(orient(poly, 1.0))
        shapely.prepare(poly)
        a_list, b_list, nxt_list = [], [], []
        start = 0
        for ring in (poly.exterior, *poly.interiors):
            coords = np.asarray(ring.coords, dtype=float)
            a, b = _ring_edges(coords)
            a_list.append(a)
            b_list.append(b)
            nxt_list.append(start + (np.arange(len(a)) + 1) % len(a))
            start += len(a)
            rings.append(a)
        parts.append(
            (poly, np.concatenate(a_list), np.concatenate(b_list), np.concatenate(nxt_list))
        )
    pinches = _find_pinches(rings)
    pinch_id = {(float(x), float(y)): k for k, (x, y) in enumerate(pinches.points)}
    indexed = tuple(
        PartIndex(
            poly,
            a,
            b,
            nxt,
            np.array([pinch_id.get((x, y), -1) for x, y in a.tolist()]),
            _inverse(nxt),
        )
        for poly, a, b, nxt in parts
    )
    all_a = np.concatenate([p.a for p in indexed])
    all_b = np.concatenate([p.b for p in indexed])
    offsets = np.cumsum([0] + [len(p.a) for p in indexed[:-1]])
    all_nxt = np.concatenate([p.nxt + off for p, off in zip(indexed, offsets, strict=True)])
    all_pinch = np.concatenate([p.pinch_of for p in indexed])
    all_part = np.concatenate([np.full(len(p.a), i) for i, p in enumerate(indexed)])
    dyadic = bool(on_lattice(all_a).all())
    return PlanIndex(indexed, pinches, all_a, all_b, _inverse(all_nxt), dyadic, all_pinch, all_part)


def _inverse(perm: np.ndarray) -> np.ndarray:
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    return inv


def _find_pinches(rings: list[np.ndarray]) -> PinchIndex:
    """Points where two or more rings meet, with every ring's obstacle wedge there."""
    lines = [shapely.LineString(np.vstack([r, r[:1]])) for r in rings]
    tree = shapely.STRtree(lines)
    verts = np.concatenate(rings)
    owner = np.concatenate([np.full(len(r), i) for i, r in enumerate(rings)])
    pts = shapely.points(verts)
    vi, ri = tree.query(pts, predicate="intersects")
    other = owner[vi] != ri
    vi, ri = vi[other], ri[other]
    if len(vi) == 0:
        empty = np.zeros((0, 2))
        return PinchIndex(empty, np.zeros(0, dtype=int), empty, empty)
    # unique pinch locations
    cand = np.unique(verts[vi], axis=0)
    point_id = {tuple(p): k for k, p in enumerate(cand)}
    wedges: set[tuple[int, float, float, float, float]] = set()
    for v, r in zip(vi, ri, strict=True):
        for ring_id in (owner[v], r):
            x = verts[v]
            for u, w in _wedges_at(rings[ring_id], x):
                wedges.add((point_id[tuple(x)], u[0], u[1], w[0], w[1]))
    arr = np.array(sorted(wedges), dtype=float)
    return PinchIndex(cand, arr[:, 0].astype(int), arr[:, 1:3], arr[:, 3:5])


def _wedges_at(ring: np.ndarray, x: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(u, w) obstacle wedges of one open ring (free on the left) at point x."""
    n = len(ring)
    prv = (np.arange(n) - 1) % n
    _, u, w = wedges_at(ring, np.roll(ring, -1, axis=0), prv, x[0], x[1])
    return list(zip(u, w, strict=True))


def wedges_at(a, b, prv, px, py, side=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The obstacle wedges at point p of rings given as edges a[i] -> b[i] (free on the left,
    ``prv[i]``: the edge before edge i on its ring).

    Each is the open counter-clockwise arc from u - p to w - p: for an edge through p (not at an
    end) u, w are its end points (a half-plane); for a vertex at p they are the vertices before
    and after it. Returns (edge ids, u, w); ``side`` is ``orient_sign(a, b, p)`` if known.
    """
    if side is None:
        side = orient_sign(a[:, 0], a[:, 1], b[:, 0], b[:, 1], px, py)
    touch = np.nonzero((side == 0) & in_segment_box(a, b, px, py))[0]
    touch = touch[(b[touch, 0] != px) | (b[touch, 1] != py)]  # a corner goes with its next edge
    at_start = (a[touch, 0] == px) & (a[touch, 1] == py)
    u = np.where(at_start[:, None], a[prv[touch]], a[touch])
    return touch, u, b[touch]
