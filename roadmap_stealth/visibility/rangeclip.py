"""Clipping a star-shaped visibility polygon to a sensing disc, with the exact clipped area.

A visibility polygon V is star-shaped from its viewpoint p, so V ∩ disc(p, r) is, edge by edge, a
segment part (inside the disc) and circular-arc parts (where the edge runs outside the disc). The
exact area is the sum of the segment triangles and the circular sectors. The returned Polygon
replaces each arc by a polyline whose interior vertices sit on a slightly larger radius chosen so
that every arc piece keeps the circular sector's area exactly: the polygon's area equals the exact
area up to float rounding, and its boundary is within ``arc_tolerance * r`` of the true circle.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

#: Default largest distance of an arc's polyline from the true circle, as a fraction of r.
DEFAULT_ARC_TOLERANCE = 1e-4


def clip_star_ring(
    ring: np.ndarray, p: tuple[float, float], r: float, arc_tolerance: float = DEFAULT_ARC_TOLERANCE
) -> tuple[np.ndarray, float]:
    """The ring of V ∩ disc(p, r) (as polyline vertices) and the exact area of V ∩ disc(p, r).

    ``ring`` lists V's boundary counter-clockwise around p (closing point not repeated).
    """
    px, py = float(p[0]), float(p[1])
    step = 2.0 * math.sqrt(max(arc_tolerance, 1e-15))
    out: list[np.ndarray] = []
    area = 0.0
    n = len(ring)
    r2 = r * r
    for i in range(n):
        a = ring[i] - (px, py)
        b = ring[(i + 1) % n] - (px, py)
        e = b - a
        ee = float(e @ e)
        if ee == 0.0:
            continue
        # |a + u e|^2 = r^2
        ae = float(a @ e)
        aa = float(a @ a)
        disc = ae * ae - ee * (aa - r2)
        if disc > 0:
            sq = math.sqrt(disc)
            u1, u2 = (-ae - sq) / ee, (-ae + sq) / ee
            lo, hi = max(0.0, u1), min(1.0, u2)
        else:
            lo, hi = 1.0, 0.0
        if lo >= hi:  # edge entirely outside the disc: one arc
            area += _arc(out, a, b, r, step)
            continue
        c_lo = a + lo * e if lo > 0 else a
        c_hi = a + hi * e if hi < 1 else b
        if lo > 0:
            area += _arc(out, a, c_lo, r, step)
        else:
            out.append(a)
        out.append(c_hi)
        area += 0.5 * float(c_lo[0] * c_hi[1] - c_lo[1] * c_hi[0])
        if hi < 1:
            area += _arc(out, c_hi, b, r, step)
    if not out:
        return np.array([[px, py]]), 0.0
    pts = np.array(out) + (px, py)
    keep = np.any(pts != np.roll(pts, 1, axis=0), axis=1)
    return (pts[keep] if keep.any() else pts[:1]), area


def _arc(out: list[np.ndarray], a: np.ndarray, b: np.ndarray, r: float, step: float) -> float:
    """Append the polyline of the ccw arc at radius r from direction a to direction b.

    Returns the exact sector area. Interior vertices sit at radius rho chosen so the fan of the
    polyline has exactly the sector's area: with k pieces of angle d, endpoints at r,
    (k - 2) rho^2 + 2 r rho = r^2 k d / sin d.
    """
    t0 = math.atan2(a[1], a[0])
    # angle from a to b, ccw; an edge of a star ring never turns back, so negatives are rounding
    span = max(0.0, math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))
    ca = r * np.array([math.cos(t0), math.sin(t0)])
    if span == 0.0:
        out.append(ca)
        return 0.0
    k = max(2, math.ceil(span / step))
    d = span / k
    ratio = d / math.sin(d)
    if k == 2:
        rho = r * ratio
    else:
        rho = r * (math.sqrt(1.0 + (k - 2) * k * ratio) - 1.0) / (k - 2)
    out.append(ca)
    angles = t0 + d * np.arange(1, k)
    out.extend(np.column_stack([rho * np.cos(angles), rho * np.sin(angles)]))
    out.append(r * np.array([math.cos(t0 + span), math.sin(t0 + span)]))
    return 0.5 * r * r * span


def ring_polygon(ring: np.ndarray, p: tuple[float, float]) -> Polygon | MultiPolygon:
    """A shapely polygon from a star ring around p (empty when the ring has no area).

    When p is itself a pinch point the ring passes through p more than once (sectors that meet
    only at p); that ring is split into its valid parts, a MultiPolygon.
    """
    if len(ring) < 3:
        return Polygon()
    poly = Polygon(ring)
    return poly if poly.is_valid else _valid_parts(poly)


def _valid_parts(poly: Polygon) -> Polygon | MultiPolygon:
    """Split an invalid star ring into its valid parts: sectors meeting only at a pinch
    viewpoint, or an ulp-sized back-step where rounded hit points on a wall passing within
    rounding of the viewpoint overlap. Slivers below 1e-12 of the area are dropped."""
    fixed = shapely.make_valid(poly)  # may nest: a collection holding a MultiPolygon
    areal = [g for g in shapely.get_parts(fixed) if isinstance(g, Polygon | MultiPolygon)]
    parts = [q for g in areal for q in shapely.get_parts(g) if q.area > 0]
    total = sum(g.area for g in parts)
    parts = [g for g in parts if g.area > 1e-12 * total] or parts
    if not parts:
        return Polygon()
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


def rings_polygons(rings: list[np.ndarray], points: np.ndarray) -> list[Polygon | MultiPolygon]:
    """:func:`ring_polygon` for many rings, built by shapely in one vectorised call."""
    out: list[Polygon | MultiPolygon] = [Polygon()] * len(rings)
    plain = []
    for i, (ring, p) in enumerate(zip(rings, points, strict=True)):
        if len(ring) < 3:
            continue
        if np.count_nonzero((ring[:, 0] == p[0]) & (ring[:, 1] == p[1])) > 1:
            out[i] = ring_polygon(ring, (float(p[0]), float(p[1])))
        else:
            plain.append(i)
    if plain:
        coords = np.concatenate([rings[i] for i in plain])
        which = np.repeat(np.arange(len(plain)), [len(rings[i]) for i in plain])
        polys = shapely.polygons(shapely.linearrings(coords, indices=which))
        valid = shapely.is_valid(polys)
        for i, poly, ok in zip(plain, polys, valid, strict=True):
            out[i] = poly if ok else _valid_parts(poly)
    return out
