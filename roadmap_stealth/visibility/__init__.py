"""Exact visibility in a floor plan: visibility polygons, the sight predicate, detection matrix.

Semantics (docs/semantics.md): the free space is closed, so p sees q exactly when the
segment pq lies in the closure of the free space; grazing a wall or passing through a wall vertex
does not block, but sight never passes through a pinch point where two obstacles touch at a
corner. With a sensing range r, the polygon is intersected with the disc of radius r around p and
``sees`` also requires |pq| <= r.

Backends: ``"exact"`` (ours, :mod:`.exact`) and ``"cgal"`` (CGAL through pyvispoly, :mod:`.cgal`).
Per-plan precomputation is cached per FloorPlan object and dropped with it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..errors import InputError
from ..floorplan import FloorPlan
from . import cgal, exact
from .planindex import plan_index
from .predicates import within_range
from .rangeclip import DEFAULT_ARC_TOLERANCE, clip_star_ring, ring_polygon, rings_polygons
from .sight import segment_sees
from .sight import visibility_matrix as _visibility_matrix
from .starmemo import sharing_stars as _sharing_stars

__all__ = [
    "BACKENDS",
    "DEFAULT_ARC_TOLERANCE",
    "sees",
    "sharing_stars",
    "visibility_area",
    "visibility_matrix",
    "visibility_polygon",
    "visibility_polygons",
    "visibility_ring",
]

BACKENDS = ("exact", "cgal")


def sharing_stars(plan: FloorPlan):
    """A context: within it, the exact backend sweeps each viewpoint of ``plan`` once for
    :func:`visibility_matrix` and :func:`visibility_polygons` together (a game's build asks
    both of the same nodes); nothing is kept after it (:mod:`.starmemo`)."""
    return _sharing_stars(plan_index(plan))


def _check_range(range: float | None) -> None:
    if range is not None and not (
        isinstance(range, int | float) and math.isfinite(range) and range > 0
    ):
        raise InputError(f"sensing range must be a positive finite number, got {range!r}", "range")


def _star(plan: FloorPlan, p, backend: str) -> np.ndarray:
    if backend == "exact":
        return exact.star_ring(plan_index(plan), p)
    if backend == "cgal":
        return cgal.star_ring(plan, p)
    raise InputError(f"unknown visibility backend {backend!r}; choose one of {BACKENDS}", "backend")


def _point(plan: FloorPlan, p, what: str = "viewpoint") -> tuple[float, float]:
    try:
        x, y = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError) as exc:
        raise InputError(f"{what} must be an (x, y) pair, got {p!r}", what) from exc
    plan.require_free(x, y, what)
    return x, y


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise InputError(
            f"unknown visibility backend {backend!r}; choose one of {BACKENDS}", "backend"
        )


def visibility_ring(
    plan: FloorPlan,
    p: tuple[float, float],
    range: float | None = None,
    backend: str = "exact",
    arc_tolerance: float = DEFAULT_ARC_TOLERANCE,
) -> tuple[np.ndarray, float]:
    """Counter-clockwise boundary of p's visibility polygon and its EXACT area.

    Without a range the area is the shoelace area of the ring. With a range the area is the exact
    area of polygon ∩ disc (segments and circular sectors), while the ring approximates each arc
    by a polyline within ``arc_tolerance * range`` of the circle that keeps each sector's area.
    """
    _check_backend(backend)
    _check_range(range)
    p = _point(plan, p)
    ring = _star(plan, p, backend)
    if range is None:
        x, y = ring[:, 0], ring[:, 1]
        area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        return ring, area
    return clip_star_ring(ring, p, float(range), arc_tolerance)


def visibility_polygon(
    plan: FloorPlan,
    p: tuple[float, float],
    range: float | None = None,
    backend: str = "exact",
) -> Polygon | MultiPolygon:
    """The visibility polygon of p (closure of what p sees), clipped to the range disc if given.

    A MultiPolygon only when p is itself a pinch point whose free sectors meet just at p.
    One-dimensional antennas (sight lines grazing aligned corners) have no area and are not part
    of the polygon; :func:`sees` reports them.
    """
    _check_backend(backend)
    _check_range(range)
    return _polygon(plan, _point(plan, p), range, backend)


def visibility_polygons(
    plan: FloorPlan,
    points: Sequence[tuple[float, float]] | np.ndarray,
    range: float | None = None,
    backend: str = "exact",
    arc_tolerance: float = DEFAULT_ARC_TOLERANCE,
) -> list[Polygon | MultiPolygon]:
    """:func:`visibility_polygon` for many viewpoints, sharing the plan's precomputation.

    With a range, arcs become polylines within ``arc_tolerance * range`` of the circle (each
    sector's area kept exact); areas of *unions* of such polygons are then accurate to about
    ``arc_tolerance ** 1.5`` relative, so callers that need exact unions pass a smaller one.
    """
    _check_backend(backend)
    _check_range(range)
    pts = _free_points(plan, points)
    if backend != "exact":
        return [_polygon(plan, (x, y), range, backend, arc_tolerance) for x, y in pts.tolist()]
    rings = exact.star_rings(plan_index(plan), pts)
    if range is not None:
        rings = [
            clip_star_ring(ring, (x, y), float(range), arc_tolerance)[0]
            for ring, (x, y) in zip(rings, pts.tolist(), strict=True)
        ]
    return rings_polygons(rings, pts)


def _polygon(plan: FloorPlan, p: tuple[float, float], range, backend: str,
             arc_tolerance: float = DEFAULT_ARC_TOLERANCE):
    ring = _star(plan, p, backend)
    if range is not None:
        ring, _ = clip_star_ring(ring, p, float(range), arc_tolerance)
    return ring_polygon(ring, p)


def _free_points(plan: FloorPlan, points) -> np.ndarray:
    """points as an (n, 2) float array, each checked to lie in the closed free space."""
    pts = _points(points)
    inside = shapely.intersects_xy(plan.free, pts[:, 0], pts[:, 1])
    if not inside.all():
        i = int(np.nonzero(~inside)[0][0])
        plan.require_free(float(pts[i, 0]), float(pts[i, 1]), f"points[{i}]")
    return pts


def visibility_area(
    plan: FloorPlan, p: tuple[float, float], range: float | None = None, backend: str = "exact"
) -> float:
    """Exact area of p's visibility polygon (∩ the range disc, with true circular arcs)."""
    return visibility_ring(plan, p, range, backend)[1]


def _points(points) -> np.ndarray:
    arr = np.asarray(points, dtype=float)
    if arr.size == 0:  # no points at all (an empty list has shape (0,)): nothing to do
        return arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(
            f"points must be an (n, 2) array of (x, y), got shape {arr.shape}", "points"
        )
    return arr




def sees(plan: FloorPlan, p, q, range: float | None = None) -> bool:
    """Exact: p sees q (segment pq in the closed free space, no pinch crossed, |pq| <= range)."""
    _check_range(range)
    p = _point(plan, p, "p")
    q = _point(plan, q, "q")
    if not within_range(p, q, range):
        return False
    return segment_sees(plan_index(plan), p, q)


def visibility_matrix(plan: FloorPlan, points, range: float | None = None) -> np.ndarray:
    """Symmetric (n, n) bool matrix: entry (i, j) is ``sees(plan, points[i], points[j], range)``."""
    _check_range(range)
    return _visibility_matrix(plan, _free_points(plan, points), range)
