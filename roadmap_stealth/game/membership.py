"""Which visibility polygons hold which points: the overlay's face assignment, exactly.

A visibility polygon is star-shaped from its node, up to the rounding of its hit points: a ray
from the node that passes a wall corner ends on a wall behind it, at a rounded point that may
lie a little on the wrong side of the ray, so the ring steps back by a tiny angle there. Away
from those steps every ray from the node leaves the polygon once, through the edge (a, b) whose
cone (left of the ray node -> a, right of node -> b) holds it, so a point p of that cone is inside
exactly when it lies left of a -> b.

The edge is found by p's direction from the node (:func:`direction`, a float that grows with the
angle, cheaper than ``arctan2``; a look-up table of bins of it, else a binary search over the
vertices' directions), kept clear of the back-steps' directions by a bound on the floats' error.
The ring's own turns around the node are exact orientation signs
(:func:`~..visibility.predicates.orient_sign`); p's cone and side are decided only where the
floats certify the sign (:func:`~..visibility.predicates.certain_orient_sign`). Such a point is
farther from the edge, and from every other part of the boundary, than any rounding reaches,
where GEOS's point-in-polygon test (its orientations are exact but for products of differences
below about 2**-100 of their terms) gives the exact answer too: the same answer (a point on
the boundary is outside). Points the floats do not certify, points near a back-step, points
with coordinates so small that a product could underflow, and polygons that do not wind once
around their node (a hole, several parts, the node on the boundary) go to GEOS's test instead.
"""

from __future__ import annotations

import threading

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..visibility.predicates import certain_orient_sign, orient_sign

#: :func:`direction` runs over -2 .. 2 once around (as ``arctan2`` runs over -pi .. pi).
_HALF_TURN = 2.0
_TURN = 2.0 * _HALF_TURN
#: Bound on the error of one float direction around the centre (:func:`direction` of an exactly
#: rounded difference: a few units in the last place of 2), and of each step of the running sum.
_ANGLE_ERROR = 1e-14
#: Angular bins per ring vertex in :meth:`StarPolygon.contains_xy`'s look-up table.
BINS_PER_VERTEX = 16


#: A polygon's star is built once it has been asked about this many points per ring vertex
#: (building costs about as much as GEOS's test of 14 points per vertex saves on the depot's
#: overlays, ``scripts/bench_face_assignment.py``); before that GEOS answers.
STAR_POINTS_PER_VERTEX = 16
#: Points a star tests per batch of array operations (the batch's arrays stay in cache).
CHUNK = 16384


class StarPolygon:
    """``polygon`` with the node ``centre`` it was seen from, for :meth:`contains_xy`.

    The star (the ring's angles around the centre and its bins) is built when the polygon has
    been asked about :data:`STAR_POINTS_PER_VERTEX` points per vertex in all; ``star`` then says
    whether the ring was certified to wind once around the centre (one ring without holes, the
    centre off it). Until then, and for a polygon not certified, every test is GEOS's."""

    def __init__(self, polygon: BaseGeometry, centre: tuple[float, float] | None) -> None:
        self.polygon = polygon
        self.star = False
        self._centre = centre
        self._asked = 0
        self._built = centre is None
        self._vertices = shapely.get_num_coordinates(polygon)

    def _build(self) -> None:
        """Certify the ring as a star around the centre and build its bins (or leave ``star``
        False)."""
        self._built = True
        polygon, centre = self.polygon, self._centre
        if polygon.geom_type != "Polygon" or len(polygon.interiors):
            return
        coords = shapely.get_coordinates(polygon.exterior)[:-1]
        if not shapely.is_ccw(polygon.exterior):
            coords = coords[::-1]
        coords = coords[np.any(coords != np.roll(coords, 1, axis=0), axis=1)]
        cx, cy = float(centre[0]), float(centre[1])
        if (len(coords) < 3 or np.any((coords[:, 0] == cx) & (coords[:, 1] == cy))
                or np.any(_tiny(coords)) or np.any(_tiny(np.array([cx, cy])))):
            return
        nxt = np.roll(coords, -1, axis=0)
        turn = orient_sign(cx, cy, coords[:, 0], coords[:, 1], nxt[:, 0], nxt[:, 1])
        u, w = coords[turn == 0] - (cx, cy), nxt[turn == 0] - (cx, cy)
        # collinear with the centre: the float products' signs are exact, so is the dot's
        if np.any((u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1]) <= 0):
            return  # the centre on that edge
        angle = direction(coords[:, 0] - cx, coords[:, 1] - cy)
        step = np.mod(np.roll(angle, -1) - angle + _HALF_TURN, _TURN) - _HALF_TURN
        step = np.where(turn > 0, np.maximum(step, 0.0), np.minimum(step, 0.0))
        step[turn == 0] = 0.0
        if abs(step.sum() - _TURN) > 1.0:  # winds more than once (the true sum is k turns)
            return
        unwrapped = angle[0] + np.concatenate([[0.0], np.cumsum(step)])
        self.star = True
        self.centre = (cx, cy)
        self.forward = turn > 0
        # each edge j runs (ax[j], ay[j]) -> (bx[j], by[j]); contiguous columns for the gathers
        self.ax, self.ay = coords[:, 0].copy(), coords[:, 1].copy()
        self.bx, self.by = nxt[:, 0].copy(), nxt[:, 1].copy()
        self.first = float(angle[0])
        self.reach = np.maximum.accumulate(unwrapped)  # edge j holds angles reach[j] ..
        drift = _ANGLE_ERROR * (len(coords) + 2)
        back = np.nonzero(turn < 0)[0]
        self.zones = _merged(np.concatenate([unwrapped[back + 1] + s for s in (-_TURN, 0, _TURN)])
                             - drift,
                             np.concatenate([unwrapped[back] + s for s in (-_TURN, 0, _TURN)])
                             + drift)
        self._bins(drift)

    def _bins(self, drift: float) -> None:
        """A table of :data:`BINS_PER_VERTEX` bins per vertex over the directions -2 .. 2 (as
        :func:`direction` gives them): the edge whose cone holds each bin wholly (clear of every
        other edge and back-step by the floats' error), or -1. A point in such a bin needs no search
        and no exact cone test, only the side test."""
        count = BINS_PER_VERTEX * len(self.ax)
        self.bin_scale = count / _TURN
        width = 1.0 / self.bin_scale
        starts = self.first + np.mod(-_HALF_TURN + np.arange(count) * width - self.first,
                                     _TURN)
        margin = drift + 4 * _ANGLE_ERROR
        edge = np.clip(np.searchsorted(self.reach, starts, side="right") - 1,
                       0, len(self.ax) - 1)
        clean = self.forward[edge] & (self.reach[edge] + margin <= starts) & (
            starts + width <= self.reach[edge + 1] - margin)  # (a bin across the wrap is not)
        if len(self.zones):
            lo = np.searchsorted(self.zones, starts - margin, side="right")
            hi = np.searchsorted(self.zones, starts + width + margin, side="right")
            clean &= (lo == hi) & (lo % 2 == 0)
        self.bin_edge = np.where(clean, edge, -1)

    def contains_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per point (x[i], y[i]): strictly inside the polygon (GEOS's ``contains_xy``)."""
        if not self._built:
            self._asked += len(x)
            if self._asked >= STAR_POINTS_PER_VERTEX * self._vertices:
                self._build()
        if not self.star or not len(x):
            return _geos_contains(self.polygon, x, y)
        return np.concatenate([self._star_contains(x[i:i + CHUNK], y[i:i + CHUNK])
                               for i in range(0, len(x), CHUNK)])

    def _star_contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`contains_xy` of a certified star."""
        cx, cy = self.centre
        angle = direction(x - cx, y - cy)
        edge = self.bin_edge[np.minimum(((angle + _HALF_TURN) * self.bin_scale).astype(np.intp),
                                        len(self.bin_edge) - 1)]
        rest = np.nonzero(edge < 0)[0]
        if len(rest):
            turned = self.first + np.mod(angle[rest] - self.first, _TURN)
            edge[rest] = self._edges(turned, x[rest], y[rest])
        found = edge >= 0
        edge = np.where(found, edge, 0)
        side = certain_orient_sign(self.ax[edge], self.ay[edge], self.bx[edge], self.by[edge],
                                   x, y)  # 0: GEOS decides
        side[~found] = 0.0
        if np.abs(x).min() < TINY or np.abs(y).min() < TINY:
            side[_tiny(x) | _tiny(y)] = 0.0
        inside = side > 0
        unsure = np.nonzero(side == 0)[0]
        if len(unsure):
            inside[unsure] = _geos_contains(self.polygon, x[unsure], y[unsure])
        return inside

    def _edges(self, angle: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per point: the edge whose open cone holds it, found by its float ``angle`` and
        certified by the floats, clear of the back-steps; -1 where that fails (GEOS decides)."""
        cx, cy = self.centre
        edge = np.clip(np.searchsorted(self.reach, angle, side="right") - 1,
                       0, len(self.ax) - 1)
        clear = self.forward[edge]
        if len(self.zones):  # both ends of the angle's error interval in one gap between zones
            lo = np.searchsorted(self.zones, angle - _ANGLE_ERROR, side="right")
            hi = np.searchsorted(self.zones, angle + _ANGLE_ERROR, side="right")
            clear &= (lo == hi) & (lo % 2 == 0)
        clear &= (certain_orient_sign(cx, cy, self.ax[edge], self.ay[edge], x, y) > 0) & (
            certain_orient_sign(cx, cy, self.bx[edge], self.by[edge], x, y) < 0)
        return np.where(clear, edge, -1)


def direction(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """The direction of (dx, dy) as a float in -2 .. 2 that grows with its angle (from -pi to pi,
    as ``arctan2(dy, dx)``: 0 along +x, 1 along +y, +-2 along -x, 0 for (0, 0)):
    dy / (|dx| + |dy|) where dx >= 0, else +-2 minus it. Three roundings (the sum, the quotient,
    the difference from 2) put it within a few units in the last place of 2 of its exact value.
    """
    ratio = dy / np.maximum(np.abs(dx) + np.abs(dy), 5e-324)  # (0, 0): 0, not 0 / 0
    return np.where(dx < 0, np.copysign(_HALF_TURN, dy) - ratio, ratio)


def _merged(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The union of the intervals [lo[i], hi[i]] as sorted disjoint ends lo0, hi0, lo1, ..."""
    if not len(lo):
        return np.zeros(0)
    order = np.argsort(lo)
    lo, hi = lo[order], np.maximum.accumulate(hi[order])
    starts = np.concatenate([[True], lo[1:] > hi[:-1]])
    ends = np.concatenate([starts[1:], [True]])
    return np.stack([lo[starts], hi[ends]], axis=1).ravel()


#: Coordinates nonzero but below this in magnitude could make a product of differences
#: underflow, where neither the float filter nor GEOS's own orientation test is sure.
TINY = 2.0**-400


def _tiny(v: np.ndarray) -> np.ndarray:
    return (v != 0) & (np.abs(v) < TINY)


def _geos_contains(polygon: BaseGeometry, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    shapely.prepare(polygon)
    return shapely.contains_xy(polygon, x, y)


#: :meth:`PointCells.states`: the cell lies in the polygon's interior, its exterior, or within
#: a cell of its boundary (its points need a point test).
OUTSIDE, INSIDE, NEAR = 0, 1, 2
#: Samples along each boundary edge at most this fraction of a cell apart, and the half side
#: of the square around each sample whose cells are marked (a little more than half the
#: spacing: every boundary point lies in the square of a sample, clear of its sides).
_SAMPLE_SPACING = 0.45
_SAMPLE_REACH = 0.23


class PointCells:
    """Points binned into square cells of side ``side``, for deciding whole cells at once.

    Samples :data:`_SAMPLE_SPACING` cells apart along every ring edge put every boundary point
    within 0.225 cells of one; the cells meeting the square of half side :data:`_SAMPLE_REACH`
    cells around each sample (those holding its corners: the square is smaller than a cell)
    are marked. An unmarked cell is then farther than 0.005 cells from the boundary: all its
    points are inside or all outside, as its centre is. The centre's answer is the
    parity of the ring edges (of the shell and the holes) crossing the cell row's centre line
    left of it; a crossing computed in floats is off by some 2**-50 of the coordinates, far less
    than its distance from the centre. That is the answer of GEOS's prepared ``contains_xy``
    there too (it counts the crossings of all rings; the rounding of its orientations reaches
    as far). Only points in the cells along the boundary (:data:`NEAR`) are left to a point
    test. For Polygons only (GEOS answers for a MultiPolygon whose parts overlap are not the
    parity).
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, side: float) -> None:
        self.side = side
        self.x0, self.y0 = float(x.min()) - 2 * side, float(y.min()) - 2 * side
        self.shape = (int((float(x.max()) - self.x0) / side) + 3,
                      int((float(y.max()) - self.y0) / side) + 3)
        ix, iy = self._index(x, y)
        cell = ix * self.shape[1] + iy  # each point's cell, row-major in (x, y)
        #: the points sorted by their cells (stably), and each sorted point's cell
        self.order = np.argsort(cell, kind="stable")
        self.sorted_cell = cell[self.order]
        self._scratch = threading.local()  # each thread's cell states, OUTSIDE between calls

    def _index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.floor((x - self.x0) / self.side).astype(np.intp)
        iy = np.floor((y - self.y0) / self.side).astype(np.intp)
        return np.clip(ix, 0, self.shape[0] - 1), np.clip(iy, 0, self.shape[1] - 1)

    def _window(self, polygon: BaseGeometry) -> tuple[int, int, int, int]:
        """The cells i0 .. i1 - 1 by j0 .. j1 - 1 around the polygon's bounding box (one more
        on each side, within the grid)."""
        x0, y0, x1, y1 = shapely.bounds(polygon)
        (i0, i1), (j0, j1) = self._index(np.array([x0, x1]), np.array([y0, y1]))
        return (max(int(i0) - 1, 0), min(int(i1) + 2, self.shape[0]),
                max(int(j0) - 1, 0), min(int(j1) + 2, self.shape[1]))

    def window_cells(self, polygon: BaseGeometry) -> int:
        """How many cells :meth:`states` labels for ``polygon``."""
        i0, i1, j0, j1 = self._window(polygon)
        return (i1 - i0) * (j1 - j0)

    def span(self, polygon: BaseGeometry) -> tuple[int, int]:
        """The sorted points lo .. hi - 1 whose cells lie between the first and the last cell
        around ``polygon``'s bounding box (every point of the box among them)."""
        i0, i1, j0, j1 = self._window(polygon)
        ny = self.shape[1]
        return (int(np.searchsorted(self.sorted_cell, i0 * ny + j0, side="left")),
                int(np.searchsorted(self.sorted_cell, (i1 - 1) * ny + j1 - 1, side="right")))

    def point_states(self, polygon: BaseGeometry, lo: int, hi: int) -> np.ndarray:
        """Per sorted point lo .. hi - 1 (:meth:`span`): :data:`INSIDE`, :data:`OUTSIDE` or
        :data:`NEAR` for ``polygon``, by its cell's state (a cell beyond the polygon's box is
        outside)."""
        i0, i1, j0, j1 = self._window(polygon)
        grid = getattr(self._scratch, "states", None)
        if grid is None:
            grid = self._scratch.states = np.zeros(self.shape, dtype=np.int8)
        grid[i0:i1, j0:j1] = self._cell_states(polygon, i0, i1, j0, j1)
        states = grid.ravel()[self.sorted_cell[lo:hi]]
        grid[i0:i1, j0:j1] = OUTSIDE
        return states

    def _cell_states(self, polygon: BaseGeometry, i0: int, i1: int, j0: int, j1: int
                     ) -> np.ndarray:
        """The states of the cells i0 .. i1 - 1 by j0 .. j1 - 1 around ``polygon``."""
        w, h = i1 - i0, j1 - j0
        starts, ends = _ring_segments(polygon)
        state = self._crossing_parity(starts, ends, i0, j0, w, h).view(np.int8)  # 1: INSIDE
        sx, sy = _samples(starts, ends, _SAMPLE_SPACING * self.side).T
        reach = _SAMPLE_REACH * self.side
        for dx in (-reach, reach):
            for dy in (-reach, reach):  # the corners' cells: within the window
                si, sj = self._index(sx + dx, sy + dy)
                state[si - i0, sj - j0] = NEAR
        return state

    def _crossing_parity(self, starts: np.ndarray, ends: np.ndarray, i0: int, j0: int, w: int,
                         h: int) -> np.ndarray:
        """Per cell of the window: the parity (uint8 0 or 1) of the ring edges crossing its
        row's centre line in it or left of it (for a cell the boundary does not meet, the
        crossings left of its centre: the ray-crossing answer there)."""
        rows = self.y0 + (np.arange(j0, j0 + h) + 0.5) * self.side  # the centre lines
        lo, hi = np.minimum(starts[:, 1], ends[:, 1]), np.maximum(starts[:, 1], ends[:, 1])
        # the lines lo <= y < hi (the rule by which a ray's crossings count), found by their
        # float order and with a row to spare on each side
        first = np.searchsorted(rows, lo, side="left") - 1
        count = np.maximum(np.searchsorted(rows, hi, side="left") + 1 - first, 0)
        edge = np.repeat(np.arange(len(starts)), count)
        row = np.repeat(first, count) + np.arange(len(edge)) - np.repeat(np.cumsum(count) - count,
                                                                          count)
        keep = (row >= 0) & (row < h)
        edge, row = edge[keep], row[keep]
        a, b, y = starts[edge], ends[edge], rows[row]
        crosses = (a[:, 1] > y) != (b[:, 1] > y)
        a, b, y, row = a[crosses], b[crosses], y[crosses], row[crosses]
        x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        column = np.clip(np.floor((x - self.x0) / self.side).astype(np.intp) - i0, 0, w - 1)
        flips = (np.bincount(column * h + row, minlength=w * h) & 1).astype(np.uint8)
        return np.bitwise_xor.accumulate(flips.reshape(w, h), axis=0)


def _samples(starts: np.ndarray, ends: np.ndarray, spacing: float) -> np.ndarray:
    """Points along each segment starts[i] -> ends[i], at most ``spacing`` apart, both ends
    included."""
    length = np.hypot(*(ends - starts).T)
    pieces = np.ceil(length / spacing).astype(np.intp) + 1
    edge = np.repeat(np.arange(len(starts)), pieces)
    t = (np.arange(len(edge)) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[edge]
    return np.concatenate([starts[edge] + t[:, None] * (ends[edge] - starts[edge]), ends])


def _ring_segments(polygon: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points of every ring edge of ``polygon``."""
    rings = shapely.get_rings(shapely.get_parts(polygon))
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return coords[:-1][same], coords[1:][same]
