"""The "cgal" backend: CGAL's exact visibility (triangular expansion) through pyvispoly.

pyvispoly wants each part as a PolygonWithHoles with a counter-clockwise outer ring and clockwise
holes (it raises otherwise); points are given as floats, which CGAL converts exactly. Its polygon
is converted back to a shapely Polygon. One calculator is built per part of the plan and cached.
"""

from __future__ import annotations

import weakref

import numpy as np
import shapely

from ..errors import InputError
from ..floorplan import FloorPlan
from .planindex import plan_index

_CACHE: weakref.WeakKeyDictionary[FloorPlan, list] = weakref.WeakKeyDictionary()


def _pyvispoly():
    try:
        import pyvispoly
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError(
            "backend 'cgal' needs the optional package pyvispoly (install the 'cgal' extra)",
            "backend",
        ) from exc
    return pyvispoly


def calculators(plan: FloorPlan) -> list:
    """One pyvispoly VisibilityPolygonCalculator per part of the plan (cached)."""
    calcs = _CACHE.get(plan)
    if calcs is None:
        pv = _pyvispoly()
        calcs = []
        for part in plan_index(plan).parts:
            poly = part.polygon  # already oriented: outer ccw, holes cw
            rings = [
                [pv.Point(float(x), float(y)) for x, y in np.asarray(r.coords)[:-1]]
                for r in (poly.exterior, *poly.interiors)
            ]
            calcs.append(pv.VisibilityPolygonCalculator(pv.PolygonWithHoles(rings[0], rings[1:])))
        _CACHE[plan] = calcs
    return calcs


def star_ring(plan: FloorPlan, p: tuple[float, float]) -> np.ndarray:
    """CGAL's visibility polygon of p as a ccw vertex array (closing point not repeated)."""
    pv = _pyvispoly()
    index = plan_index(plan)
    px, py = float(p[0]), float(p[1])
    rings = []
    for part, calc in zip(index.parts, calculators(plan), strict=True):
        if shapely.intersects_xy(part.polygon, px, py):
            vis = calc.compute_visibility_polygon(pv.Point(px, py))
            rings.append(np.array([(float(v.x()), float(v.y())) for v in vis.boundary()]))
    if not rings:
        raise InputError(f"point ({px:g}, {py:g}) is in no part of the plan", "point")
    return rings[0] if len(rings) == 1 else _join_at(rings, px, py)


def _join_at(rings: list[np.ndarray], px: float, py: float) -> np.ndarray:
    """One ring through p from star rings of parts that touch only at p (p is a pinch point)."""
    out = []
    for ring in rings:
        at = np.nonzero((ring[:, 0] == px) & (ring[:, 1] == py))[0]
        start = int(at[0]) if len(at) else 0
        out.append(np.roll(ring, -start, axis=0))
    return np.concatenate(out)
