"""Geometry for pictures, made small: integer coordinates on one shared vertex table.

A page or a picture draws the same walls, visibility polygons and paths many times over: a
mission's seen region at step t is the union of the agent's polygons up to t, its guard stands
on a few nodes again and again. :class:`VertexTable` stores every point once (quantised to an
integer grid of ``quantum`` plan units, y flipped so that the integers are SVG coordinates), and
every polygon as rings of indices into it; polygons are simplified to a fraction of a pixel
first, since range-clipped visibility polygons carry arcs of thousands of vertices.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

#: At least this many integer steps across the plan's larger side; the step is a power of ten
#: (1 mm on a 30 m office), so plans drawn in round numbers are stored exactly.
GRID_STEPS = 20_000
#: Polygons are simplified to this fraction of the plan's larger side (under a pixel at 4,000
#: pixels across); the areas shown are the exact ones computed by the library, not redrawn ones.
SIMPLIFY_FRACTION = 1 / 4_000


class VertexTable:
    """Quantised points shared by every polygon and path of one scene.

    ``bounds``: (minx, miny, maxx, maxy) of the plan frame region drawn; a point (x, y) is stored
    as (round((x - minx) / q), round((maxy - y) / q)).
    """

    def __init__(self, bounds: tuple[float, float, float, float]) -> None:
        minx, miny, maxx, maxy = (float(b) for b in bounds)
        extent = max(maxx - minx, maxy - miny, 1e-9)
        self.quantum = 10.0 ** math.floor(math.log10(extent / GRID_STEPS))
        minx = math.floor(minx / self.quantum) * self.quantum
        maxy = math.ceil(maxy / self.quantum) * self.quantum
        self.tolerance = extent * SIMPLIFY_FRACTION
        self.minx, self.maxy = minx, maxy
        self.size = (int(round((maxx - minx) / self.quantum)),
                     int(round((maxy - miny) / self.quantum)))
        self._index: dict[tuple[int, int], int] = {}
        self.flat: list[int] = []

    def quantise(self, xy: Any) -> np.ndarray:
        """(n, 2) plan-frame points -> (n, 2) integer SVG coordinates."""
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        q = np.empty(arr.shape, dtype=np.int64)
        q[:, 0] = np.rint((arr[:, 0] - self.minx) / self.quantum)
        q[:, 1] = np.rint((self.maxy - arr[:, 1]) / self.quantum)
        return q

    def points(self, xy: Any) -> list[int]:
        """Indices of the points ``xy`` (added when new)."""
        out = []
        for x, y in self.quantise(xy).tolist():
            key = (x, y)
            i = self._index.get(key)
            if i is None:
                i = self._index[key] = len(self._index)
                self.flat.extend(key)
            out.append(i)
        return out

    def point(self, xy: Any) -> int:
        return self.points([xy])[0]

    def polygon(self, geom: Any, simplify: bool = True) -> list[list[int]]:
        """A (Multi)Polygon as rings of point indices (exteriors and holes alike: drawn with the
        even-odd rule); rings that collapse to fewer than three points are dropped."""
        if geom is None or geom.is_empty:
            return []
        if simplify:
            geom = shapely.simplify(geom, self.tolerance, preserve_topology=True)
        rings: list[list[int]] = []
        for part in shapely.get_parts(geom):
            if not isinstance(part, Polygon) or part.is_empty:
                continue
            for ring in (part.exterior, *part.interiors):
                index = self.points(np.asarray(ring.coords)[:-1])
                # consecutive repeats (two vertices closer than the quantum) draw nothing
                kept = [v for k, v in enumerate(index) if k == 0 or v != index[k - 1]]
                if len(kept) > 1 and kept[0] == kept[-1]:
                    kept.pop()
                if len(kept) >= 3:
                    rings.append(kept)
        return rings


def candidate_cells(plan: Any, points: np.ndarray) -> list[Any]:
    """The free space nearest to each point (Voronoi cells clipped to ``plan.free``): the
    region each candidate colours in a heat map."""
    if len(points) == 1:
        return [plan.free]
    minx, miny, maxx, maxy = plan.bounds
    frame = shapely.box(minx, miny, maxx, maxy).buffer(max(maxx - minx, maxy - miny))
    cells = shapely.voronoi_polygons(shapely.multipoints(points), extend_to=frame)
    parts = list(shapely.get_parts(cells))
    owner = [int(np.argmax(shapely.contains_xy(cell, points[:, 0], points[:, 1])))
             for cell in parts]
    out: list[Any] = [shapely.Polygon()] * len(points)
    for cell, i in zip(parts, owner, strict=True):
        out[i] = shapely.intersection(cell, plan.free)
    return out


def lonlat_fit(frame: Any, bounds: tuple[float, float, float, float],
               samples: int = 9) -> dict[str, Any]:
    """A cubic polynomial in plan-frame (x, y) for the file's (lon, lat), fitted on a
    ``samples`` x ``samples`` grid over ``bounds``, and its largest error on a finer grid.

    A page cannot carry PROJ; over a building's few hundred metres the transverse Mercator
    inverse is smooth enough that a cubic reproduces it to well under a millimetre.
    """
    minx, miny, maxx, maxy = bounds
    cx, cy = (minx + maxx) / 2, (miny + maxy) / 2
    half = max(maxx - minx, maxy - miny, 1e-9) / 2

    def design(xy: np.ndarray) -> np.ndarray:
        u, v = (xy[:, 0] - cx) / half, (xy[:, 1] - cy) / half
        return np.column_stack([u ** i * v ** j for i, j in _TERMS])

    def grid(count: int) -> np.ndarray:
        xs, ys = np.linspace(minx, maxx, count), np.linspace(miny, maxy, count)
        return np.array([(x, y) for x in xs for y in ys])

    fit_at = grid(samples)
    target = frame.to_file(fit_at)
    coeffs, *_ = np.linalg.lstsq(design(fit_at), target, rcond=None)
    check_at = grid(2 * samples + 1)
    error = float(np.abs(design(check_at) @ coeffs - frame.to_file(check_at)).max())
    return {"crs": str(frame.crs), "centre": [cx, cy], "half": half,
            "terms": [list(t) for t in _TERMS], "lon": coeffs[:, 0].tolist(),
            "lat": coeffs[:, 1].tolist(), "error_deg": error}


#: Exponents (i, j) of u^i v^j in the cubic of :func:`lonlat_fit`.
_TERMS = [(i, j) for i in range(4) for j in range(4 - i)]
