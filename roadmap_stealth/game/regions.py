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

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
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


def build_arrangement(polygons: Sequence[BaseGeometry | None]) -> Arrangement:
    """Overlay ``polygons`` (some may be None or empty) into atomic regions.

    The boundaries are noded together (``union_all`` of the boundary lines), faces are built with
    ``polygonize``, and each face is assigned to the polygons containing an interior point of it.
    """
    geoms = [p if p is not None and not p.is_empty else None for p in polygons]
    present = [i for i, p in enumerate(geoms) if p is not None]
    for i in present:
        if geoms[i].geom_type not in ("Polygon", "MultiPolygon"):
            raise GameError(f"visibility region {i} is a {geoms[i].geom_type}, not a polygon")
    if not present:
        return _make_arrangement([], [0] * len(geoms))
    polys = [geoms[i] for i in present]
    total = float(shapely.union_all(polys).area)
    lines = shapely.union_all([shapely.boundary(p) for p in polys])
    faces = [f for f in shapely.get_parts(shapely.polygonize([lines])) if isinstance(f, Polygon)]
    faces = [f for f in faces if f.area > _SLIVER * max(total, 1.0)]
    if not faces:
        return _make_arrangement([], [0] * len(geoms))
    points = shapely.point_on_surface(np.array(faces, dtype=object))
    tree = shapely.STRtree(polys)
    pt_idx, poly_idx = tree.query(points, predicate="intersects")
    members: list[list[int]] = [[] for _ in faces]
    for f, p in zip(pt_idx.tolist(), poly_idx.tolist(), strict=True):
        members[f].append(present[p])
    by_key: dict[tuple[int, ...], float] = {}
    for face, who in zip(faces, members, strict=True):
        if who:
            key = tuple(sorted(who))
            by_key[key] = by_key.get(key, 0.0) + float(face.area)
    areas = list(by_key.values())
    bits = [0] * len(geoms)
    for r, key in enumerate(by_key):
        for i in key:
            bits[i] |= 1 << r
    return _make_arrangement(areas, bits)


def _make_arrangement(areas: list[float], bits: list[int]) -> Arrangement:
    total = sum(areas)
    # Keep integer unit totals below 2**52 so every area is an exactly representable float.
    frac_bits = max(0, 50 - max(0, math.ceil(math.log2(total + 1.0))))
    weights = [round(math.ldexp(a, frac_bits)) for a in areas]
    # Coarse weights are the fine ones rounded *up*, so area_upper(b) >= area(b) exactly.
    shift = min(30, frac_bits)
    coarse_bits = frac_bits - shift
    coarse = [-((-w) >> shift) for w in weights]
    return Arrangement(
        region_areas=tuple(areas),
        node_bits=tuple(bits),
        frac_bits=frac_bits,
        planes=_bit_planes(weights),
        coarse_planes=_bit_planes(coarse),
        coarse_bits=coarse_bits,
    )


def _bit_planes(weights: list[int]) -> tuple[tuple[int, int], ...]:
    """(j, mask of regions whose weight has bit j set), for the weighted popcount."""
    top = max(weights, default=0).bit_length()
    planes = []
    for j in range(top):
        mask = 0
        for r, w in enumerate(weights):
            if (w >> j) & 1:
                mask |= 1 << r
        if mask:
            planes.append((j, mask))
    return tuple(planes)
