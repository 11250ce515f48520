"""The arrangement of visibility polygons into atomic regions, so a seen region is a bit set.

Overlaying every agent visibility polygon cuts the plane into faces; faces covered by exactly the
same polygons are merged into one *atomic region*. The union of any subset of polygons is then a
union of whole regions, so "what the agent has seen" is a Python ``int`` with one bit per region
and its area is a weighted bit count.

Areas are kept in fixed point (integer multiples of ``2**-frac_bits``) and summed by bit planes:
``area(bits) = sum_j 2**j * popcount(bits & plane_j) * 2**-frac_bits``. That is exact arithmetic on
the rounded region areas, so equal seen sets always have bit-identical areas, and the rounding
error is below ``n_regions * 2**-(frac_bits + 1)`` (about 1e-12 of the plan's area).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..errors import GameError

#: Faces thinner than this fraction of the total area are numerical slivers of the overlay.
_SLIVER = 1e-15


@dataclass(frozen=True, eq=False)
class Arrangement:
    """Atomic regions of a set of polygons: their areas and which polygon covers which region.

    ``node_bits[i]`` is the bit set of regions inside polygon ``i`` (0 for a missing polygon).
    """

    region_areas: tuple[float, ...]
    node_bits: tuple[int, ...]
    frac_bits: int
    planes: tuple[tuple[int, int], ...]
    coarse_planes: tuple[tuple[int, int], ...]
    coarse_bits: int
    #: "walls" (window edges noded against the walls) or "overlay" (every boundary noded).
    method: str = "overlay"

    @property
    def n_regions(self) -> int:
        return len(self.region_areas)

    @property
    def all_bits(self) -> int:
        return (1 << self.n_regions) - 1

    def units(self, bits: int) -> int:
        """Area of the regions in ``bits``, in units of ``2**-frac_bits`` (an exact integer)."""
        return sum((bits & mask).bit_count() << j for j, mask in self.planes)

    def area(self, bits: int) -> float:
        """Area of the union of the regions in ``bits``."""
        return math.ldexp(self.units(bits), -self.frac_bits)

    def area_upper(self, bits: int) -> float:
        """A cheap upper bound on :meth:`area` (region areas rounded up to few bits)."""
        return math.ldexp(
            sum((bits & mask).bit_count() << j for j, mask in self.coarse_planes),
            -self.coarse_bits,
        )

    def union_bits(self, nodes: Sequence[int]) -> int:
        out = 0
        for v in nodes:
            out |= self.node_bits[v]
        return out


def build_arrangement(
    polygons: Sequence[BaseGeometry | None], walls: BaseGeometry | None = None
) -> Arrangement:
    """Overlay ``polygons`` (some may be None or empty) into atomic regions.

    The boundaries are noded together (``union_all`` of the boundary lines), faces are built with
    ``polygonize``, and each face is assigned to the polygons containing an interior point of it.

    ``walls`` (the free space's boundary, for visibility polygons of a plan) enables a faster
    path: edges lying on a wall are shared by many polygons and are replaced by the walls
    themselves, so only the window edges are noded (snap-rounded to a 1e-12-relative grid). The
    result is checked (every polygon's regions must add up to its area within 1e-10); on failure
    the plain overlay is used.
    """
    geoms = [p if p is not None and not p.is_empty else None for p in polygons]
    present = [i for i, p in enumerate(geoms) if p is not None]
    for i in present:
        if geoms[i].geom_type not in ("Polygon", "MultiPolygon"):
            raise GameError(f"visibility region {i} is a {geoms[i].geom_type}, not a polygon")
    if not present:
        return _make_arrangement([], [0] * len(geoms))
    polys = np.array([geoms[i] for i in present], dtype=object)
    lines = None
    if walls is not None:
        try:
            lines = _window_lines(polys, walls)
        except shapely.errors.GEOSException:
            lines = None
    if lines is not None:
        areas, member = _faces(polys, lines)
        if _consistent(polys, areas, member):
            return dataclasses.replace(
                _from_members(areas, member, present, len(geoms)), method="walls"
            )
    lines = shapely.union_all(shapely.boundary(polys))
    areas, member = _faces(polys, lines)
    return _from_members(areas, member, present, len(geoms))


def _window_lines(polys: np.ndarray, walls: BaseGeometry) -> BaseGeometry:
    """Polygon edges not lying on a wall, plus the walls once, noded by snap rounding."""
    rings = []
    for poly in polys:
        for part in shapely.get_parts(poly):
            rings.append(shapely.get_coordinates(part.exterior))
            rings += [shapely.get_coordinates(h) for h in part.interiors]
    starts = np.concatenate([r[:-1] for r in rings])
    ends = np.concatenate([r[1:] for r in rings])
    edges = shapely.linestrings(np.stack([starts, ends], axis=1))
    scale = max(1.0, float(np.abs(starts).max()))
    band = shapely.buffer(walls, 1e-11 * scale, quad_segs=1)
    shapely.prepare(band)
    # an edge is dropped only when it lies wholly along the walls (within the thin band)
    on_wall = shapely.covered_by(edges, band)
    window = edges[~on_wall]
    grid = 2.0 ** math.floor(math.log2(1e-12 * scale))
    return shapely.union_all([*window, walls], grid_size=grid)


def _faces(polys: np.ndarray, lines: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Faces of the noded ``lines``: their areas, and a (faces x polygons) membership matrix."""
    faces = shapely.get_parts(shapely.polygonize([lines]))
    faces = faces[shapely.get_type_id(faces) == 3]
    total = float(shapely.area(polys).max())
    areas = shapely.area(faces)
    keep = areas > _SLIVER * max(total, 1.0)
    faces, areas = faces[keep], areas[keep]
    member = np.zeros((len(faces), len(polys)), dtype=bool)
    if len(faces):
        points = shapely.point_on_surface(faces)
        px, py = shapely.get_x(points), shapely.get_y(points)
        for k, poly in enumerate(polys):
            shapely.prepare(poly)
            member[:, k] = shapely.contains_xy(poly, px, py)
    return areas, member


def _consistent(polys: np.ndarray, areas: np.ndarray, member: np.ndarray) -> bool:
    """Every polygon's faces add up to its area (catches lost or doubled faces)."""
    per_poly = areas @ member
    expected = shapely.area(polys)
    return bool(np.all(np.abs(per_poly - expected) <= 1e-10 * np.maximum(expected, 1.0)))


def _from_members(areas: np.ndarray, member: np.ndarray, present: list[int], n: int) -> Arrangement:
    """Merge faces with identical membership into regions; one bit set per polygon."""
    covered = member.any(axis=1)
    areas, member = areas[covered], member[covered]
    bits = [0] * n
    if not len(areas):
        return _make_arrangement(np.zeros(0), bits)
    packed = np.ascontiguousarray(np.packbits(member, axis=1))
    keys = packed.view(np.dtype((np.void, packed.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    rows = member[first]
    merged = np.bincount(inverse.ravel(), weights=areas, minlength=len(rows))
    for k, i in enumerate(present):
        bits[i] = _bits_of(rows[:, k])
    return _make_arrangement(merged, bits)


def _bits_of(flags: np.ndarray) -> int:
    """Python int with bit r set where ``flags[r]``."""
    return int.from_bytes(np.packbits(flags, bitorder="little").tobytes(), "little")


def _make_arrangement(areas: np.ndarray | list[float], bits: list[int]) -> Arrangement:
    areas = np.asarray(areas, dtype=float)
    total = float(areas.sum())
    # Keep integer unit totals below 2**52 so every area is an exactly representable float.
    frac_bits = max(0, 50 - max(0, math.ceil(math.log2(total + 1.0))))
    weights = [round(math.ldexp(float(a), frac_bits)) for a in areas]
    # Coarse weights are the fine ones rounded *up*, so area_upper(b) >= area(b) exactly.
    shift = min(30, frac_bits)
    coarse = [-((-w) >> shift) for w in weights]
    return Arrangement(
        region_areas=tuple(areas.tolist()),
        node_bits=tuple(bits),
        frac_bits=frac_bits,
        planes=_bit_planes(weights),
        coarse_planes=_bit_planes(coarse),
        coarse_bits=frac_bits - shift,
    )


def _bit_planes(weights: list[int]) -> tuple[tuple[int, int], ...]:
    """(j, mask of regions whose weight has bit j set), for the weighted popcount."""
    top = max(weights, default=0).bit_length()
    w = np.array(weights, dtype=np.int64)
    planes = []
    for j in range(top):
        flags = ((w >> j) & 1).astype(bool)
        if flags.any():
            planes.append((j, _bits_of(flags)))
    return tuple(planes)
