"""The arrangement of visibility polygons into atomic regions, so a seen region is a bit set.

Overlaying every agent visibility polygon cuts the plane into faces; faces covered by exactly the
same polygons are merged into one *atomic region*. The union of any subset of polygons is then a
union of whole regions, so "what the agent has seen" is a Python ``int`` with one bit per region
and its area is a weighted bit count.

The geometry-free result (areas and bit sets) is :class:`~.arrangement.Arrangement`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..config import AREA_MODELS
from ..errors import GameError
from ..threads import chunks, thread_map
from .arrangement import Arrangement, bits_of, make_arrangement
from .membership import INSIDE, NEAR, PointCells, StarPolygon

#: Faces thinner than this fraction of the total area are numerical slivers of the overlay.
_SLIVER = 1e-15


#: Most polygons the default ("auto") area model overlays exactly; larger covers are rasterised
#: (the exact overlay grows super-linearly: about 40 s for 550 polygons of the office).
EXACT_POLYGON_LIMIT = 600


class PolygonCover:
    """Visibility polygons per node, given or computed on demand, and their arrangements.

    ``polygons``: one polygon (or None) per node; or give ``n`` and ``source``, a callable
    returning the polygons of a list of nodes, called only for nodes some game needs.
    ``walls``: the free space's boundary (the fast overlay, see :func:`build_arrangement`, and
    the raster's extent). ``area_model``: "exact" (atomic regions), "raster" (cell centres, see
    :mod:`.raster`; ``cell`` its side, default about 2**18 cells over the extent) or "auto":
    exact up to :data:`EXACT_POLYGON_LIMIT` polygons, raster beyond. ``centres``: the point
    each polygon was seen from (its node), which makes the overlay's face assignment cheaper
    (:mod:`.membership`); without them GEOS tests every face.
    One cover serves every game :meth:`~roadmap_stealth.game.StealthGame.with_starts` makes.
    """

    def __init__(self, polygons: Sequence[BaseGeometry | None] | None = None, *,
                 n: int | None = None,
                 source: Callable[[list[int]], Sequence[BaseGeometry]] | None = None,
                 walls: BaseGeometry | None = None, area_model: str = "auto",
                 cell: float | None = None,
                 centres: Sequence[tuple[float, float]] | None = None) -> None:
        if polygons is None:
            if n is None or source is None:
                raise GameError("a polygon cover needs polygons, or a node count and a source")
            polygons = [None] * n
        if area_model not in AREA_MODELS:
            raise GameError(f"unknown area model {area_model!r}; choose from "
                            f"{', '.join(AREA_MODELS)}")
        if cell is not None and not (math.isfinite(cell) and cell > 0):
            raise GameError(f"raster cell must be a positive finite number, got {cell!r}")
        self.polygons: list[BaseGeometry | None] = list(polygons)
        self.source = source
        self.walls = walls
        self.area_model = area_model
        self.cell = cell
        self.centres = centres
        #: called with a stage name between the overlay's stages (the build's clock, which
        #: raises once the time budget is spent); None outside a budgeted build
        self.check: Callable[[str], None] | None = None
        self._grid = None
        self._raster_bits: dict[int, int] = {}  # node -> its cells on the grid (never change)

    def arrangement(self, nodes: Sequence[int]) -> Arrangement:
        """The arrangement of the polygons of ``nodes`` (other nodes have no regions)."""
        polygons = self.polygons
        missing = [v for v in nodes if polygons[v] is None]
        if missing and self.source is not None:
            for v, poly in zip(missing, self.source(missing), strict=True):
                polygons[v] = poly
        chosen = set(nodes)
        wanted = [p if i in chosen else None for i, p in enumerate(polygons)]
        raster = self.area_model == "raster" or (
            self.area_model == "auto" and len(chosen) > EXACT_POLYGON_LIMIT)
        if raster:
            grid, cache = self.grid(), self._raster_bits
            for v in chosen:
                if v not in cache:
                    cache[v] = grid.bits(polygons[v])
            return grid.arrangement_of_bits([cache[v] if v in chosen else 0
                                             for v in range(len(polygons))])
        return build_arrangement(wanted, walls=self.walls, check=self.check,
                                 centres=self.centres)

    def area_error_bound(self, arrangement: Arrangement, nodes: Sequence[int]) -> float:
        """Bound on the error of ``arrangement``'s area of the region seen from ``nodes``: the
        raster bound of :func:`.raster.raster_error_bound` on their exact union, or the exact
        overlay's rounding bound (module :mod:`.arrangement`)."""
        if arrangement.area_model == "raster":
            from .raster import raster_error_bound

            seen = shapely.union_all([self.polygons[v] for v in set(nodes)
                                      if self.polygons[v] is not None])
            return raster_error_bound(seen, arrangement.cell)
        return math.ldexp(arrangement.n_regions, -(arrangement.frac_bits + 1))

    def grid(self) -> Any:
        """The raster grid (one for every arrangement of this cover, so areas agree)."""
        if self._grid is None:
            from .raster import Grid

            extent = self.walls if self.walls is not None else shapely.union_all(
                [p for p in self.polygons if p is not None])
            self._grid = Grid(extent.bounds, self.cell)
        return self._grid


def build_arrangement(
    polygons: Sequence[BaseGeometry | None], walls: BaseGeometry | None = None,
    check: Callable[[str], None] | None = None, tiles: int | None = None,
    centres: Sequence[tuple[float, float] | None] | None = None,
) -> Arrangement:
    """Overlay ``polygons`` (some may be None or empty) into atomic regions.

    The boundaries are noded together (``union_all`` of the boundary lines), faces are built with
    ``polygonize``, and each face is assigned to the polygons containing an interior point of it.

    ``walls`` (the free space's boundary, for visibility polygons of a plan) enables a faster
    path: edges lying on a wall are shared by many polygons and are replaced by the walls
    themselves, so only the window edges are noded (snap-rounded to a 1e-12-relative grid). The
    result is checked (every polygon's regions must add up to its area within 1e-10); on failure
    the plain overlay is used. A large fast overlay is cut into ``tiles`` x ``tiles`` tiles
    (default :func:`overlay_tiles` of its window edges and polygons), each noded, polygonised
    and assigned on its own (:func:`_tiled_faces`).

    ``centres[i]`` (optional): the point polygon i was seen from; a polygon certified
    star-shaped from it has its faces assigned by :class:`~.membership.StarPolygon` (the same
    answer as GEOS's test, for less).

    ``check(stage)`` is called while edges are sorted into walls and windows, after the noding,
    after the polygonising and between the polygons of the face assignment, tile by tile (a
    time budget's clock: it may raise to stop the overlay; each GEOS call inside runs to its
    end).
    """
    check = check or _no_check
    geoms = [p if p is not None and not p.is_empty else None for p in polygons]
    present = [i for i, p in enumerate(geoms) if p is not None]
    for i in present:
        if geoms[i].geom_type not in ("Polygon", "MultiPolygon"):
            raise GameError(f"visibility region {i} is a {geoms[i].geom_type}, not a polygon")
    if not present:
        return make_arrangement([], [0] * len(geoms))
    polys = np.array([geoms[i] for i in present], dtype=object)
    stars = [StarPolygon(geoms[i], None if centres is None else centres[i]) for i in present]
    if walls is not None:
        try:
            faces = _wall_faces(polys, stars, walls, check, tiles)
        except shapely.errors.GEOSException:
            faces = None
        if faces is not None and _consistent(polys, faces[2]):
            return dataclasses.replace(
                _from_members(*faces[:2], present, len(geoms)), method="walls"
            )
    lines = shapely.union_all(shapely.boundary(polys))
    check("overlay noding")
    areas, held, _ = _faces(polys, stars, lines, check, _sliver_area(polys))
    return _from_members(areas, held, present, len(geoms))


#: Edges tested against the walls per call (the overlay's clock is checked between calls).
EDGE_CHUNK = 4096


def window_edges(polys: Sequence[BaseGeometry], walls: BaseGeometry,
                 check: Callable[[str], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The edges of ``polys`` not lying wholly on a wall (the only ones the fast overlay nodes)
    and, per edge, the index of the polygon it bounds (the build estimate counts their
    crossings, :mod:`.estimate`). ``check(stage)`` is called after each distance test and after
    each :data:`EDGE_CHUNK` edges of the band test (the test is per edge, so the chunks do not
    change the result).

    An edge lies on the walls when it lies within a thin band around them (:class:`WallTest`).
    A visibility polygon has a vertex wherever a ray met a wall, so most of its vertices lie
    straight between their neighbours along one wall: such a run of edges is tested as one
    segment first, by its end points' distances alone. Where both lie near one wall segment,
    every edge whose own end points lie as near that segment is on the walls, as the per-edge
    test would find; the other edges of a run are tested one by one. The result is the per-edge
    test's, at a fraction of the edges. Whole rings are tested side by side on the build's
    threads (:data:`WALL_TEST_EDGES` edges or more each): every decision is one edge's or one
    ring's own, so the pieces change nothing.
    """
    starts, ends, owners, ring = _ring_edges(polys)
    test = WallTest(walls, 1e-11 * _coordinate_scale(starts), check)
    pieces = _ring_pieces(ring, WALL_TEST_EDGES)
    on_wall = np.concatenate(thread_map(
        lambda piece: _edges_on_walls(test, starts[piece], ends[piece], ring[piece]), pieces))
    window = np.nonzero(~on_wall)[0]
    return shapely.linestrings(np.stack([starts[window], ends[window]], axis=1)), owners[window]


#: Fewest polygon edges per piece of :func:`window_edges`'s test on the build's threads (the
#: office DXF at T = 10 has 1.85 million edges; a nav2 map at T = 6 about 250,000).
WALL_TEST_EDGES = 100_000


def _ring_pieces(ring: np.ndarray, size: int) -> list[slice]:
    """The edges cut into slices of whole rings, each of at least ``size`` edges (but the
    last), one slice for fewer."""
    heads = np.flatnonzero(np.diff(ring)) + 1  # each ring's first edge but the first ring's
    cuts, at = [0], 0
    while True:
        k = np.searchsorted(heads, at + size, side="left")
        if k >= len(heads) or len(ring) - heads[k] < size:
            break
        at = int(heads[k])
        cuts.append(at)
    cuts.append(len(ring))
    return [slice(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


def _edges_on_walls(test: WallTest, starts: np.ndarray, ends: np.ndarray, ring: np.ndarray
                    ) -> np.ndarray:
    """Per edge of whole rings: whether it lies wholly on the walls (:func:`window_edges`)."""
    first, last, run = _straight_runs(starts, ring - ring[0])  # the piece's rings from 0
    run_on, run_wall = test.on_walls(starts[first], ends[last], band=False)
    on_wall, wall = run_on[run], run_wall[run]
    multi = np.nonzero((first != last)[run])[0]
    sure = multi[wall[multi] >= 0]
    sure = sure[test.near(starts[sure], wall[sure]) & test.near(ends[sure], wall[sure])]
    redo = np.setdiff1d(multi, sure, assume_unique=True)
    if len(redo):
        on_wall[redo] = test.on_walls(starts[redo], ends[redo])[0]
    return on_wall


class WallTest:
    """Whether segments lie on the walls: wholly within the band of half-width ``width``
    around them.

    Most segments are decided by their end points' distances to the wall segments alone
    (:func:`_by_distance`): both within a quarter of the band of one segment, it lies in the
    band; its midpoint farther than twice the band from every segment, it does not. Only the
    others are tested against the band polygon itself (built on first need).
    """

    def __init__(self, walls: BaseGeometry, width: float,
                 check: Callable[[str], None] | None = None) -> None:
        self.walls, self.width, self.check = walls, width, check
        self.wall_a, self.wall_b = _wall_segments(walls)
        self.tree = shapely.STRtree(shapely.linestrings(np.stack([self.wall_a, self.wall_b],
                                                                 axis=1)))
        self._band: BaseGeometry | None = None
        self._band_lock = threading.Lock()  # pieces on several threads may ask for it at once

    def on_walls(self, starts: np.ndarray, ends: np.ndarray, band: bool = True
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Per segment starts[i] -> ends[i]: does it lie wholly in the band; and the wall
        segment both its end points lie near when that decided it (else -1). Without
        ``band``, what the distances leave undecided counts as off the walls."""
        edges = shapely.linestrings(np.stack([starts, ends], axis=1))
        wall, off_wall = _by_distance(self, edges, starts, ends)
        on_wall = wall >= 0
        if self.check is not None:
            self.check("overlay wall-edge test")
        unsure = np.nonzero(~on_wall & ~off_wall)[0] if band else []
        if len(unsure):
            with self._band_lock:
                if self._band is None:
                    band = shapely.buffer(self.walls, self.width, quad_segs=1)
                    shapely.prepare(band)
                    self._band = band
        for start in range(0, len(unsure), EDGE_CHUNK):
            part = unsure[start:start + EDGE_CHUNK]
            on_wall[part] = shapely.covered_by(edges[part], self._band)
            if self.check is not None:
                self.check("overlay wall-edge test")
        return on_wall, wall

    def near(self, points: np.ndarray, walls: np.ndarray) -> np.ndarray:
        """Per point: within a quarter of the band of its wall segment (as the distance test
        computes it)."""
        return _point_segment_distance(points, self.wall_a[walls],
                                       self.wall_b[walls]) <= self.width / 4


def polygon_edges(polys: Sequence[BaseGeometry]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every ring edge of ``polys``: start points, end points and the index of its polygon."""
    starts, ends, owners, _ = _ring_edges(polys)
    return starts, ends, owners


def _ring_edges(polys: Sequence[BaseGeometry]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`polygon_edges` and each edge's ring number (the edges in ring order)."""
    rings, owners = [], []
    for k, poly in enumerate(polys):
        for part in shapely.get_parts(poly):
            for ring in (part.exterior, *part.interiors):
                rings.append(shapely.get_coordinates(ring))
                owners.append(np.full(len(rings[-1]) - 1, k))
    starts = np.concatenate([r[:-1] for r in rings])
    ends = np.concatenate([r[1:] for r in rings])
    ring = np.repeat(np.arange(len(rings)), [len(r) - 1 for r in rings])
    return starts, ends, np.concatenate(owners), ring


def _straight_runs(starts: np.ndarray, ring: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of ring edges joined at (nearly) straight vertices, in floats: each run's
    first and last edge, and each edge's run. A ring's last run may wrap past its first edge.
    (Only a grouping: :func:`window_edges` checks every edge of a run against its wall.)"""
    index = np.arange(len(starts))
    lo = np.searchsorted(ring, ring, side="left")  # each edge's ring holds edges lo .. hi - 1
    hi = np.searchsorted(ring, ring, side="right")
    u = starts - starts[np.where(index == lo, hi - 1, index - 1)]  # from the vertex before
    w = starts[np.where(index == hi - 1, lo, index + 1)] - starts  # to the vertex after
    cross = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    dot = u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1]
    straight = (np.abs(cross) <= STRAIGHT * dot) & (dot > 0)
    bent = np.zeros(int(ring[-1]) + 1, dtype=bool)  # (a ring straight all round has no run)
    np.logical_or.at(bent, ring, ~straight)
    straight &= bent[ring]
    heads = np.nonzero(~straight)[0]  # each run's first edge, in ring order
    head_ring = ring[heads]
    ring_first = heads[np.searchsorted(head_ring, head_ring, side="left")]
    after = np.append(heads[1:], -1)
    same = np.append(head_ring[1:] == head_ring[:-1], False)
    wrap_last = np.where(ring_first > lo[heads], ring_first - 1, hi[heads] - 1)
    last = np.where(same, after - 1, wrap_last)
    # an edge belongs to the latest head before it in its ring, else to the ring's last run
    run = np.searchsorted(heads, index, side="right") - 1
    mine = (run >= 0) & (head_ring[np.maximum(run, 0)] == ring)
    run = np.where(mine, run, np.searchsorted(head_ring, ring, side="right") - 1)
    return heads, last, run


#: A vertex is straight between its neighbours when the sine of its turn is below this.
STRAIGHT = 1e-9


def _by_distance(test: WallTest, edges: np.ndarray, starts: np.ndarray, ends: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The wall segment (-1: none) of the segments certainly inside the band of half-width
    ``test.width`` around the walls (both end points within ``width / 4`` of one wall segment:
    the whole segment is, and the band holds every point that close to a wall even where its
    corners are cut), and the segments certainly not (their midpoint beyond ``2 * width`` of
    every wall segment). The wall segments near each segment come from one tree query; the
    distances are then computed in floats, whose error (about 1e-16 of the coordinates) is far
    below the band's 1e-11.
    ``edges``: the segments starts -> ends as linestrings (the caller's, built once)."""
    width = test.width
    edge, seg = test.tree.query(edges, predicate="dwithin", distance=2 * width)
    sa, sb = test.wall_a[seg], test.wall_b[seg]
    near = (_point_segment_distance(starts[edge], sa, sb) <= width / 4) & (
        _point_segment_distance(ends[edge], sa, sb) <= width / 4)
    wall = np.full(len(starts), -1, dtype=np.int64)
    wall[edge[near]] = seg[near]  # one such wall segment of each
    mid_near = _point_segment_distance((starts[edge] + ends[edge]) / 2, sa, sb) <= 2 * width
    off_wall = np.ones(len(starts), dtype=bool)
    off_wall[edge[mid_near]] = False
    return wall, off_wall


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise distance from points p to segments a -> b."""
    d = b - a
    length2 = (d * d).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length2 > 0, ((p - a) * d).sum(axis=1) / length2, 0.0)
    foot = a + np.clip(t, 0.0, 1.0)[:, None] * d
    return np.hypot(*(p - foot).T)


def _wall_segments(walls: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The walls' segments: start and end points."""
    coords, index = shapely.get_coordinates(shapely.get_parts(walls), return_index=True)
    same = index[1:] == index[:-1]
    return coords[:-1][same], coords[1:][same]


def _coordinate_scale(coords: np.ndarray) -> float:
    return max(1.0, float(np.abs(coords).max()))


#: Window edges from which the fast overlay is cut into tiles (:func:`overlay_tiles`): GEOS's
#: snap rounding tests each segment against every hot pixel in its bounding box, and each
#: polygon's face assignment tests every face in its box, so long window edges and many
#: polygons across a crowded overlay cost more than linearly; cut into tiles they cost less.
TILE_MIN_EDGES = 2250
#: Window edges and polygons per tile side that :func:`overlay_tiles` aims at (measured on the
#: nav2 depot, 70 and 180 polygons of 7,000 and 21,000 window edges: 4.9 -> 2.9 s and 65 -> 36
#: s CPU; on the tb3 sandbox, 192 polygons of 7,300 edges: 12 -> 7 s).
TILE_EDGES, TILE_POLYGONS = 1000, 20


def overlay_tiles(window_edges: int, polygons: int) -> int:
    """Tiles per side of the fast overlay of this many window edges of this many polygons (1:
    one overlay, below :data:`TILE_MIN_EDGES`, so small overlays are exactly as without
    tiles)."""
    if window_edges < TILE_MIN_EDGES:
        return 1
    return max(2, round(math.sqrt(window_edges / TILE_EDGES)), round(polygons / TILE_POLYGONS))


def _wall_faces(polys: np.ndarray, stars: Sequence[StarPolygon], walls: BaseGeometry,
                check: Callable[[str], None], tiles: int | None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fast overlay's faces (as :func:`_faces` gives them): the polygon edges not lying on
    a wall, plus the walls once, noded by snap rounding, in one piece or tile by tile."""
    window, _ = window_edges(polys, walls, check)
    scale = _coordinate_scale(shapely.get_coordinates(polys))  # as the band's: the same vertices
    grid = 2.0 ** math.floor(math.log2(1e-12 * scale))
    tiles = overlay_tiles(len(window), len(polys)) if tiles is None else tiles
    if tiles > 1:
        return _tiled_faces(polys, stars, window, walls, grid, tiles, check)
    lines = _snap_noded([*window, walls], grid)
    check("overlay noding")
    return _faces(polys, stars, lines, check, _sliver_area(polys))


def _snap_noded(lines: Sequence[BaseGeometry], grid: float) -> BaseGeometry:
    """The union of ``lines``, noded by snap rounding to multiples of ``grid``."""
    return shapely.union_all(lines, grid_size=grid)


def _tiled_faces(polys: np.ndarray, stars: Sequence[StarPolygon], window: np.ndarray,
                 walls: BaseGeometry, grid: float, tiles: int, check: Callable[[str], None]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_faces` of the fast overlay cut into ``tiles`` x ``tiles`` rectangles.

    Each tile nodes its share of the window edges and walls with its own outline (tile lines on
    the snap grid) and is polygonised on its own; the faces of all tiles, in tile order, are then
    assigned at once (each polygon tests the face points of every tile in its box in one call).
    Faces of different tiles are disjoint and together are the one overlay's faces cut at the
    tile lines, so each polygon's faces still add up to its area and the regions (faces merged
    by the polygons covering them) are the same; an area differs only by the snap rounding of
    the cut points (each within half a grid step, about 1e-12 of the coordinates), which
    :func:`_consistent` bounds like any other.
    """
    x0, y0, x1, y1 = shapely.total_bounds(polys)
    pad = 16 * grid  # no polygon vertex on the outer tile lines
    xs = np.round(np.linspace(x0 - pad, x1 + pad, tiles + 1) / grid) * grid
    ys = np.round(np.linspace(y0 - pad, y1 + pad, tiles + 1) / grid) * grid
    edge_tree = shapely.STRtree(window)
    sliver = _sliver_area(polys)
    boxes = [(xs[i], ys[j], xs[i + 1], ys[j + 1]) for i in range(tiles) for j in range(tiles)]
    edges = [window[edge_tree.query(shapely.box(*box))] for box in boxes]

    def tile_faces(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        box = boxes[k]
        clipped = shapely.clip_by_rect(edges[k], *box)
        lines = _snap_noded([*clipped, shapely.clip_by_rect(walls, *box),
                             shapely.box(*box).boundary], grid)
        check("overlay noding")
        return _face_points(lines, check, sliver)

    # the tiles are independent GEOS work: threads share them out, the parts keep tile order
    parts = thread_map(tile_faces, range(len(boxes)))
    return _assigned_faces(polys, stars, parts, check)


def _no_check(stage: str) -> None:
    """No time budget: the overlay runs to its end."""


def _sliver_area(polys: np.ndarray) -> float:
    """Faces smaller than this are numerical slivers of the overlay (dropped)."""
    return _SLIVER * max(float(shapely.area(polys).max()), 1.0)


def _faces(polys: np.ndarray, stars: Sequence[StarPolygon], lines: BaseGeometry,
           check: Callable[[str], None], sliver: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Faces of the noded ``lines`` (those larger than ``sliver``): their areas, a (polygons x
    faces) matrix of which polygon holds which face and each polygon's total area of faces (for
    :func:`_consistent`). ``stars``: the polygons ready for the face test, one per polygon."""
    return _assigned_faces(polys, stars, [_face_points(lines, check, sliver)], check)


def _assigned_faces(polys: np.ndarray, stars: Sequence[StarPolygon],
                    parts: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]],
                    check: Callable[[str], None]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_faces` of the :func:`_face_points` of one or more disjoint ``parts`` (tiles),
    assigned at once; each polygon's area of faces is summed part by part, then over the
    parts."""
    areas, px, py = (np.concatenate(column) for column in zip(*parts, strict=True))
    held = _assigned(polys, stars, px, py, check)
    ends = np.cumsum([len(part[0]) for part in parts])
    sums = np.zeros((len(parts), len(polys)))
    for k, row in enumerate(held):
        inside = np.nonzero(row)[0]
        for t, chunk in enumerate(np.split(inside, np.searchsorted(inside, ends[:-1]))):
            if len(chunk):
                sums[t, k] = areas[chunk].sum()
    return areas, held, np.sum(sums, axis=0)


def _face_points(lines: BaseGeometry, check: Callable[[str], None], sliver: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The faces of the noded ``lines`` larger than ``sliver``: their areas and one interior
    point of each (x and y)."""
    faces = shapely.get_parts(shapely.polygonize([lines]))
    check("overlay polygonising")
    faces = faces[shapely.get_type_id(faces) == 3]
    areas = shapely.area(faces)
    keep = areas > sliver
    faces, areas = faces[keep], areas[keep]
    points = shapely.point_on_surface(faces)
    return areas, shapely.get_x(points), shapely.get_y(points)


def _assigned(polys: np.ndarray, stars: Sequence[StarPolygon], px: np.ndarray, py: np.ndarray,
              check: Callable[[str], None]) -> np.ndarray:
    """The (polygons x points) matrix of which polygon holds which point strictly inside.

    Only the points in a polygon's bounding box are tested. In a large overlay the points are
    sorted by cells (:class:`~.membership.PointCells`): a polygon with many points per cell of
    its box has whole cells decided at once, only the points near its boundary tested one by
    one."""
    held = np.zeros((len(polys), len(px)), dtype=bool)
    if not len(px):
        return held
    cells = _point_cells(px, py)
    # sorted by x (or by cells, column by column), a polygon's box is one slice, then a mask
    order = np.argsort(px, kind="stable") if cells is None else cells.order
    xs, ys = px[order], py[order]
    boxes = shapely.bounds(polys)

    def assign(chunk: range) -> None:  # row k of ``held`` is polygon k's alone
        for k in chunk:
            star, (x0, y0, x1, y1) = stars[k], boxes[k]
            if cells is None:
                lo = np.searchsorted(xs, x0, side="left")
                hi = np.searchsorted(xs, x1, side="right")
            else:
                lo, hi = cells.span(polys[k])
            if (cells is not None and polys[k].geom_type == "Polygon"
                    and hi - lo >= CELL_POINTS * cells.window_cells(polys[k])):
                state = cells.point_states(polys[k], lo, hi)
                held[k, lo:hi] = state == INSIDE
                near = lo + np.flatnonzero(state == NEAR)
            else:
                near = lo + np.flatnonzero((xs[lo:hi] >= x0) & (xs[lo:hi] <= x1)
                                           & (ys[lo:hi] >= y0) & (ys[lo:hi] <= y1))
            if len(near):
                held[k, near[star.contains_xy(xs[near], ys[near])]] = True
            check("overlay face assignment")

    thread_map(assign, chunks(len(polys), ASSIGN_CHUNK))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return np.take(held, rank, axis=1)  # the points' own order


#: Polygons per piece of the face assignment that :func:`thread_map` shares out.
ASSIGN_CHUNK = 8
#: Fewest faces of an overlay whose face assignment sorts points by cells.
CELL_MIN_FACES = 20000
#: Face points per cell of :class:`~.membership.PointCells` over the overlay's extent.
POINTS_PER_CELL = 2.0
#: A polygon's cells are labelled when its box holds at least this many points per cell
#: (else the labelling costs more than the point tests it saves).
CELL_POINTS = 0.25


def _point_cells(x: np.ndarray, y: np.ndarray) -> PointCells | None:
    """The face points' cells (None for too few points to gain from them)."""
    if len(x) < CELL_MIN_FACES:
        return None
    extent = max(float(x.max() - x.min()), float(y.max() - y.min()))
    area = float(x.max() - x.min()) * float(y.max() - y.min())
    side = max(math.sqrt(area * POINTS_PER_CELL / len(x)), extent / 4096)
    if not side > 2.0**-30 * _coordinate_scale(np.stack([x, y], axis=1)):
        return None
    return PointCells(x, y, side)


def _packed_rows(flags: np.ndarray) -> np.ndarray:
    """``np.packbits(flags, axis=0)`` of a row-major boolean matrix, eight rows at a time (the
    same bytes; packing across rows reads the matrix with a stride and costs about five times
    as much)."""
    padded = np.zeros((-(-len(flags) // 8) * 8, flags.shape[1]), dtype=np.uint8)
    padded[:len(flags)] = flags
    octets = padded.reshape(-1, 8, flags.shape[1])
    packed = np.zeros(octets.shape[::2], dtype=np.uint8)
    for bit in range(8):  # row 8 j + bit is bit 7 - bit of byte j, as packbits puts it
        packed |= octets[:, bit] << np.uint8(7 - bit)
    return packed


def _consistent(polys: np.ndarray, sums: np.ndarray) -> bool:
    """Every polygon's faces add up to its area (catches lost or doubled faces)."""
    expected = shapely.area(polys)
    return bool(np.all(np.abs(sums - expected) <= 1e-10 * np.maximum(expected, 1.0)))


def _from_members(areas: np.ndarray, held: np.ndarray, present: list[int], n: int) -> Arrangement:
    """Merge faces held by the same polygons (``held``: polygons x faces) into regions; one bit
    set per polygon."""
    covered = np.flatnonzero(held.any(axis=0))
    bits = [0] * n
    if not len(covered):
        return make_arrangement(np.zeros(0), bits)
    # columns gathered with take from the row-major matrix: rows that stay contiguous (a
    # boolean-masked column selection comes out column-major, and packing its rows is slow)
    packed = np.ascontiguousarray(np.take(_packed_rows(held), covered, axis=1).T)
    keys = packed.view(np.dtype((np.void, packed.shape[1]))).ravel()  # a face's polygons
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    rows = np.take(held, covered[first], axis=1)  # (polygons x regions)
    merged = np.bincount(inverse.ravel(), weights=areas[covered], minlength=rows.shape[1])
    for k, i in enumerate(present):
        bits[i] = bits_of(rows[k])
    return make_arrangement(merged, bits)
