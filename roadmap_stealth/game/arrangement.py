"""Atomic regions as bit sets: the geometry-free half of the seen-area model.

An :class:`Arrangement` holds the areas of the atomic regions of a set of polygons (built by
:func:`roadmap_stealth.game.regions.build_arrangement`) and, per node, the bit set of the regions
its polygon covers. "What the agent has seen" is then a Python ``int`` and its area a weighted
bit count.

Areas are kept in fixed point (integer multiples of ``2**-frac_bits``):
``area(bits) = units(bits) * 2**-frac_bits`` with ``units`` the sum of the integer weights of the
regions in ``bits``. That is exact arithmetic on the rounded region areas, so equal seen sets always
have bit-identical areas, and the rounding error is below ``n_regions * 2**-(frac_bits + 1)``
(about 1e-12 of the plan's area).

Two ways compute ``units``, giving the same integer: by bit planes of the Python int,
``sum_j 2**j * popcount(bits & plane_j)`` (:func:`plane_units`, about 45 big-int operations, the
cheaper one for small arrangements), and, from :data:`BYTE_SUM_MIN_REGIONS` regions on, byte by
byte in numpy (:class:`ByteWeights`): the seen sets of large games are unions of big polygons, so
most of their bytes are all zeros or all ones and only the mixed bytes need their bits' weights.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: Regions from which :meth:`Arrangement.units` sums bytes (:class:`ByteWeights`) instead of
#: bit planes: below it the planes' few small-int operations cost less than numpy's calls
#: (crossover measured by ``scripts/bench_exact_reward.py --crossover``).
BYTE_SUM_MIN_REGIONS = 4096
#: The same crossover for :meth:`Arrangement.area_upper`, whose coarse weights have far fewer bit
#: planes (16-25 against 45-50): the planes cost 34 us against the bytes' 43 at 16,384 regions,
#: 137 against 128 at 65,536 (``scripts/bench_exact_reward.py --crossover``).
BYTE_SUM_MIN_REGIONS_UPPER = 32768


class ByteWeights:
    """Exact weighted bit counts of bit sets read byte by byte (numpy).

    ``weights[i, b]`` is the integer weight of bit ``8 i + b`` and ``totals[i]`` the sum over
    byte ``i``. A set's weight is the totals of its all-ones bytes plus the weights of the set
    bits of its mixed bytes: the seen sets of large games are unions of big polygons, so most
    bytes are all zeros or all ones (80-91 % in MCTS on the 100 m building). All sums are int64
    and exact (the arrangement keeps every total below 2**52), so the result is the same integer
    as :func:`plane_units` in any order of summation. A set with more than half of its bytes
    mixed (no such structure to use) is summed as all its bits times their weights.
    """

    def __init__(self, planes: Sequence[tuple[int, int]], n: int) -> None:
        weights = np.zeros(n, dtype=np.int64)
        for j, mask in planes:  # plane j: the bits whose weight has bit j set
            weights += unpack_bits(mask, n).astype(np.int64) << j
        self._set_weights(weights)

    @classmethod
    def of_weights(cls, weights: np.ndarray) -> ByteWeights:
        """The table of the integer weights ``weights[r]`` of bits ``r``."""
        out = cls.__new__(cls)
        out._set_weights(weights)
        return out

    def _set_weights(self, weights: np.ndarray) -> None:
        n = len(weights)
        self.n_bytes = -(-n // 8)
        self.flat = np.zeros(self.n_bytes * 8, dtype=np.int64)
        self.flat[:n] = weights
        self.weights = self.flat.reshape(self.n_bytes, 8)
        self.totals = self.weights.sum(axis=1)

    def units(self, bits: int) -> int:
        """Sum of the weights of the bits set in ``bits`` (bits beyond the regions, or a
        negative int's infinite ones, weigh nothing, as in :func:`plane_units`)."""
        raw = self._bytes(bits)
        full = raw == 255
        mixed = np.flatnonzero((raw != 0) & ~full)
        if 2 * len(mixed) > len(raw):
            return self._dense(raw)
        set_bits = np.unpackbits(raw[mixed], bitorder="little")
        # np.take gathers whole rows several times faster than fancy indexing
        mixed_weights = np.take(self.weights, mixed, axis=0).ravel()
        return int(self.totals @ full) + int(mixed_weights @ set_bits)

    def dense_units(self, bits: int) -> int:
        """:meth:`units` as every bit times its weight: for sets with no runs of whole bytes
        (a cost of about 1.2 ns per bit, whatever the set)."""
        return self._dense(self._bytes(bits))

    def _dense(self, raw: np.ndarray) -> int:
        return int(np.unpackbits(raw, bitorder="little") @ self.flat)

    def _bytes(self, bits: int) -> np.ndarray:
        if bits < 0 or bits.bit_length() > 8 * self.n_bytes:
            bits &= (1 << 8 * self.n_bytes) - 1
        return np.frombuffer(bits.to_bytes(self.n_bytes, "little"), dtype=np.uint8)


#: The cached properties of :class:`Arrangement` that pickles leave out.
_BYTE_TABLES = ("fine_bytes", "coarse_bytes")


def plane_units(bits: int, planes: Sequence[tuple[int, int]]) -> int:
    """Weighted popcount by bit planes: ``sum_j 2**j * popcount(bits & plane_j)``."""
    return sum([(bits & mask).bit_count() << j for j, mask in planes])


def unpack_bits(bits: int, n: int) -> np.ndarray:
    """Bool array of the low ``n`` bits of ``bits`` (bit r at index r)."""
    raw = np.frombuffer(bits.to_bytes(-(-n // 8) or 1, "little"), dtype=np.uint8)
    return np.unpackbits(raw, bitorder="little")[:n].astype(bool)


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
        if self.n_regions >= BYTE_SUM_MIN_REGIONS:
            return self.fine_bytes.units(bits)
        return plane_units(bits, self.planes)

    def area(self, bits: int) -> float:
        """Area of the union of the regions in ``bits``."""
        return math.ldexp(self.units(bits), -self.frac_bits)

    def area_upper(self, bits: int) -> float:
        """A cheap upper bound on :meth:`area` (region areas rounded up to few bits)."""
        if self.uniform_units:
            return self.area(bits)
        return math.ldexp(self.coarse_units(bits), -self.coarse_bits)

    def coarse_units(self, bits: int) -> int:
        """The integer of :meth:`area_upper` (units of ``2**-coarse_bits``) on a non-uniform
        arrangement."""
        if self.n_regions >= BYTE_SUM_MIN_REGIONS_UPPER:
            return self.coarse_bytes.units(bits)
        return plane_units(bits, self.coarse_planes)

    @cached_property
    def fine_bytes(self) -> ByteWeights:
        """The fine weights' byte table (built on first use, not pickled)."""
        return ByteWeights(self.planes, self.n_regions)

    @cached_property
    def coarse_bytes(self) -> ByteWeights:
        """The coarse weights' byte table (built on first use, not pickled)."""
        return ByteWeights(self.coarse_planes, self.n_regions)

    def __getstate__(self) -> dict:
        # the byte tables are rebuilt on first use: pickles (games sent to sweep workers) stay
        # as small as the bit sets themselves
        return {k: v for k, v in self.__dict__.items() if k not in _BYTE_TABLES}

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
    # a scaling by a power of two is exact and rint rounds half to even as round() does; every
    # weight is below 2**52, so the int64 conversion is exact too
    weights = np.rint(np.ldexp(areas, frac_bits)).astype(np.int64)
    # Coarse weights are the fine ones rounded *up*, so area_upper(b) >= area(b) exactly.
    shift = min(30, frac_bits)
    coarse = -((-weights) >> shift)
    uniform = int(weights[0]) if len(weights) and np.all(weights == weights[0]) else 0
    return Arrangement(
        uniform_units=uniform,
        region_areas=tuple(areas.tolist()),
        node_bits=tuple(bits),
        frac_bits=frac_bits,
        planes=bit_planes(weights),
        coarse_planes=bit_planes(coarse),
        coarse_bits=frac_bits - shift,
    )


def bit_planes(weights: Sequence[int] | np.ndarray) -> tuple[tuple[int, int], ...]:
    """(j, mask of regions whose weight has bit j set), for the weighted popcount."""
    w = np.asarray(weights, dtype=np.int64)
    top = int(w.max()).bit_length() if len(w) else 0
    flags = (w[None, :] >> np.arange(top, dtype=np.int64)[:, None]) & 1  # (plane, region)
    rows = np.packbits(flags.astype(np.uint8), axis=1, bitorder="little")
    used = flags.any(axis=1)
    return tuple((j, int.from_bytes(rows[j].tobytes(), "little"))
                 for j in range(top) if used[j])
