"""Sampled seen areas: the visibility polygons rasterised onto one grid of square cells.

For games whose exact atomic regions would take too long to build (thousands of polygons), the
seen area is estimated as ``cell**2`` times the number of cell centres inside the union of the
polygons. The result is an ordinary :class:`~.arrangement.Arrangement` whose regions are the
covered cells (all of area ``cell**2``), so the exploration reward, its bounds and every solver
work unchanged.

Error bound (stated per seen region S, see :func:`raster_error_bound`): a cell whose interior
misses the boundary of S lies wholly inside or wholly outside S, and its centre says which, so
only cells whose interior meets the boundary contribute, each by at most ``cell**2``. A boundary
segment of length l (extents lx, ly) crosses at most ``lx/cell + ly/cell + 3 <= sqrt(2) l/cell + 3``
cell interiors, so ``|estimate - area(S)| <= sqrt(2) * cell * L + 3 * m * cell**2`` with L the
boundary length of S and m its number of segments. Centres are classified by a scanline
(even-odd rule over every ring), exact up to rounding of the crossing abscissae.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .arrangement import Arrangement, bits_of, make_arrangement

#: Default number of cells over the plan's bounding box (2**18: bit sets of at most 32 kB, so
#: a union or a popcount costs microseconds).
DEFAULT_CELLS = 1 << 18


class Grid:
    """A grid of square cells of side ``cell`` with its lower-left corner at (x0, y0)."""

    def __init__(self, bounds: tuple[float, float, float, float], cell: float | None = None,
                 cells: int = DEFAULT_CELLS) -> None:
        x0, y0, x1, y1 = bounds
        if cell is None:
            cell = math.sqrt(max((x1 - x0) * (y1 - y0), 1e-12) / cells)
        self.cell = float(cell)
        self.x0, self.y0 = float(x0), float(y0)
        self.cols = max(1, math.ceil((x1 - x0) / self.cell))
        self.rows = max(1, math.ceil((y1 - y0) / self.cell))
        self._template: Arrangement | None = None

    def inside(self, polygon: BaseGeometry) -> np.ndarray:
        """Flat indices (row * cols + col) of the cell centres inside ``polygon``."""
        rings = [shapely.get_coordinates(r) for part in shapely.get_parts(polygon)
                 for r in (part.exterior, *part.interiors)]
        if not rings:
            return np.zeros(0, dtype=np.int64)
        p = np.concatenate([r[:-1] for r in rings])
        q = np.concatenate([r[1:] for r in rings])
        h = self.cell
        # row j's centre line is y0 + (j + 0.5) h; an edge crosses the rows with
        # min(y) <= y_j < max(y) (half-open, so a vertex is counted once)
        lo = np.minimum(p[:, 1], q[:, 1])
        hi = np.maximum(p[:, 1], q[:, 1])
        first = np.ceil((lo - self.y0) / h - 0.5).astype(np.int64)
        stop = np.ceil((hi - self.y0) / h - 0.5).astype(np.int64)
        first, stop = np.clip(first, 0, self.rows), np.clip(stop, 0, self.rows)
        count = np.maximum(stop - first, 0)
        if not count.sum():
            return np.zeros(0, dtype=np.int64)
        edge = np.repeat(np.arange(len(p)), count)
        row = first[edge] + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
        yc = self.y0 + (row + 0.5) * h
        px, py, qx, qy = p[edge, 0], p[edge, 1], q[edge, 0], q[edge, 1]
        x = px + (yc - py) * (qx - px) / (qy - py)
        order = np.lexsort((x, row))
        row, x = row[order], x[order]
        start_x, end_x, span_row = x[0::2], x[1::2], row[0::2]
        c0 = np.clip(np.ceil((start_x - self.x0) / h - 0.5).astype(np.int64), 0, self.cols)
        c1 = np.clip(np.ceil((end_x - self.x0) / h - 0.5).astype(np.int64), 0, self.cols)
        width = np.maximum(c1 - c0, 0)
        which = np.repeat(np.arange(len(width)), width)
        col = c0[which] + (np.arange(width.sum()) - np.repeat(np.cumsum(width) - width, width))
        return span_row[which] * self.cols + col

    def bits(self, polygon: BaseGeometry | None) -> int:
        """Bit set (bit = flat cell index) of the cells whose centres lie inside ``polygon``."""
        if polygon is None or polygon.is_empty:
            return 0
        flags = np.zeros(self.rows * self.cols, dtype=bool)
        flags[self.inside(polygon)] = True
        return bits_of(flags)

    def arrangement(self, polygons: Sequence[BaseGeometry | None]) -> Arrangement:
        """The raster arrangement of ``polygons`` (one region per cell)."""
        return self.arrangement_of_bits([self.bits(p) for p in polygons])

    def arrangement_of_bits(self, node_bits: Sequence[int]) -> Arrangement:
        """The raster arrangement with the given per-node cell bit sets: every arrangement of a
        grid shares its cells, so only the bit sets differ (cached per node by the caller)."""
        if self._template is None:
            areas = np.full(self.rows * self.cols, self.cell ** 2)
            self._template = dataclasses.replace(make_arrangement(areas, []), method="raster",
                                                 cell=self.cell)
        return dataclasses.replace(self._template, node_bits=tuple(node_bits))


def raster_error_bound(seen: BaseGeometry, cell: float) -> float:
    """Bound on ``|raster estimate - area(seen)|`` for the region ``seen`` (module docstring)."""
    if seen.is_empty:
        return 0.0
    rings = [r for part in shapely.get_parts(seen) for r in (part.exterior, *part.interiors)]
    segments = sum(len(r.coords) - 1 for r in rings)
    return math.sqrt(2.0) * cell * float(seen.boundary.length) + 3.0 * segments * cell ** 2
