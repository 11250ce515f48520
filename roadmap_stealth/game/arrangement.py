"""Atomic regions as bit sets: the geometry-free half of the seen-area model.

An :class:`Arrangement` holds the areas of the atomic regions of a set of polygons (built by
:func:`roadmap_stealth.game.regions.build_arrangement`) and, per node, the bit set of the regions
its polygon covers. "What the agent has seen" is then a Python ``int`` and its area a weighted
bit count.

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
    #: "walls" (window edges noded against the walls), "overlay" (every boundary noded), both
    #: exact, or "raster" (regions are grid cells, see :mod:`.raster`; areas are estimates).
    method: str = "overlay"
    #: the raster's cell side (0 for the exact methods)
    cell: float = 0.0
    #: the common weight (in units) of every region when they all weigh the same, else 0
    uniform_units: int = 0

    @property
    def area_model(self) -> str:
        """"exact" (atomic regions of the polygons) or "raster" (sampled at cell centres)."""
        return "raster" if self.method == "raster" else "exact"

    @property
    def n_regions(self) -> int:
        return len(self.region_areas)

    @property
    def all_bits(self) -> int:
        return (1 << self.n_regions) - 1

    def units(self, bits: int) -> int:
        """Area of the regions in ``bits``, in units of ``2**-frac_bits`` (an exact integer)."""
        if self.uniform_units:  # every region weighs the same (a raster): one popcount
            return bits.bit_count() * self.uniform_units
        return sum((bits & mask).bit_count() << j for j, mask in self.planes)

    def area(self, bits: int) -> float:
        """Area of the union of the regions in ``bits``."""
        return math.ldexp(self.units(bits), -self.frac_bits)

    def area_upper(self, bits: int) -> float:
        """A cheap upper bound on :meth:`area` (region areas rounded up to few bits)."""
        if self.uniform_units:
            return self.area(bits)
        return math.ldexp(
            sum((bits & mask).bit_count() << j for j, mask in self.coarse_planes),
            -self.coarse_bits,
        )

    def union_bits(self, nodes: Sequence[int]) -> int:
        out = 0
        for v in nodes:
            out |= self.node_bits[v]
        return out


def bits_of(flags: np.ndarray) -> int:
    """Python int with bit r set where ``flags[r]``."""
    return int.from_bytes(np.packbits(flags, bitorder="little").tobytes(), "little")


def make_arrangement(areas: np.ndarray | list[float], bits: list[int]) -> Arrangement:
    areas = np.asarray(areas, dtype=float)
    total = float(areas.sum())
    # Keep integer unit totals below 2**52 so every area is an exactly representable float.
    frac_bits = max(0, 50 - max(0, math.ceil(math.log2(total + 1.0))))
    weights = [round(math.ldexp(float(a), frac_bits)) for a in areas]
    # Coarse weights are the fine ones rounded *up*, so area_upper(b) >= area(b) exactly.
    shift = min(30, frac_bits)
    coarse = [-((-w) >> shift) for w in weights]
    uniform = weights[0] if weights and all(w == weights[0] for w in weights) else 0
    return Arrangement(
        uniform_units=uniform,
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
            planes.append((j, bits_of(flags)))
    return tuple(planes)
