"""Seen areas inside one subtree of the search, on a few merged regions instead of all of them.

Below a state whose visited nodes are ``base`` (seen regions S) with ``k`` moves left from node
``a``, every token the search meets is ``base`` plus nodes of the ball B of radius k around ``a``,
and every area it asks for (the value of a token, a gain bound over a reach set inside B, the
transfer bound between two such tokens) is the area of S plus, or of, a set of regions outside S
that B's polygons cover. Regions outside S with the same cover set *restricted to B* are never
told apart there, so they merge into one **group** whose integer weight is the sum of theirs;
regions outside S that no polygon of B covers are left out. On the real maps a polygon covers
half of the 36,000-560,000 regions, while four moves from the leaves a few hundred groups remain
(docs/pruning.md, "Areas in a subtree").

Sums stay exact: a group's fine and coarse weights are the integer sums of its regions' weights
(:class:`~roadmap_stealth.game.arrangement.Arrangement`), so every area is the same integer of
units, hence the same float, as the whole arrangement's; only the bit sets are shorter.
A projection is derived from a larger one (the first from the arrangement itself), at a cost
proportional to the larger one's groups times the ball's polygons.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial

import numpy as np

from .arrangement import Arrangement, ByteWeights, bit_planes, plane_units

#: A projection's weights are summed by bit planes, or as every group times its weight
#: (:meth:`ByteWeights.dense_units`) when that costs less: ``PLANE_NS`` per group of a plane's
#: mask (the groups, heaviest first, up to the last whose weight has that bit), against
#: ``DENSE_NS`` per group plus ``DENSE_FIXED_NS`` per sum (nanoseconds, measured on the
#: AWS warehouse and Westport floor 1 searches at T = 10).
PLANE_NS = 0.09
DENSE_NS = 1.2
DENSE_FIXED_NS = 5000.0
#: Seen sets a projection keeps, by token, before it forgets them all (each about its groups
#: / 8 bytes; on the AWS warehouse at T = 10 about 40 % of the seen sets asked for).
SEEN_CACHE = 64


class Projection:
    """The regions outside ``base``'s seen set, grouped by their cover sets within ``span``.

    ``bits[v]``: the groups polygon ``v`` covers (for every node of the span with a polygon);
    ``units_base``: the fine units of ``base``'s seen set. Valid for a token that contains
    ``base`` and no node outside ``span`` (:meth:`covers`). ``sums``: the fine and coarse
    weighted counts of group sets (default: :func:`weighted_count` of the group weights; the
    whole projection uses the arrangement's own).
    """

    __slots__ = ("base", "span", "units_base", "rows", "packed", "fine", "coarse", "bits",
                 "size", "reach", "seen_cache", "fine_sum", "coarse_sum")

    def __init__(self, base: int, span: int, units_base: int, nodes: Sequence[int],
                 packed: np.ndarray, fine: np.ndarray, coarse: np.ndarray,
                 sums: tuple[Callable[[int], int], Callable[[int], int]] | None = None) -> None:
        self.base, self.span, self.units_base = base, span, units_base
        self.rows = {v: i for i, v in enumerate(nodes)}
        self.packed = packed  # row i: the groups of nodes[i], bit j of byte j // 8 little-endian
        self.fine, self.coarse = fine, coarse
        self.size = len(fine)
        self.bits = {v: int.from_bytes(packed[i].tobytes(), "little") for i, v in enumerate(nodes)}
        self.fine_sum, self.coarse_sum = sums or (weighted_count(fine), weighted_count(coarse))
        self.reach: dict[tuple[int, int], int] = {}
        self.seen_cache: dict[int, int] = {}

    def covers(self, token: int) -> bool:
        """True if ``token`` holds ``base`` and no node outside the span."""
        return token & self.base == self.base and not token & ~self.span

    def seen(self, token: int) -> int:
        """The groups seen from the nodes of a covered ``token`` beyond ``base`` (the last
        :data:`SEEN_CACHE` tokens' kept: transfer bounds ask about the same few tokens again
        and again)."""
        out = self.seen_cache.get(token)
        if out is None:
            out = 0
            rest = token & ~self.base
            bits = self.bits
            while rest:
                low = rest & -rest
                out |= bits.get(low.bit_length() - 1, 0)
                rest ^= low
            if len(self.seen_cache) >= SEEN_CACHE:
                self.seen_cache.clear()
            self.seen_cache[token] = out
        return out

    def units(self, token: int) -> int:
        """Fine units of a covered token's seen set (the arrangement's integer)."""
        return self.units_base + self.fine_sum(self.seen(token))

    def coarse_units(self, groups: int) -> int:
        """Coarse units (area_upper's integer) of the regions in ``groups``."""
        return self.coarse_sum(groups)

    def reach_groups(self, node: int, steps: int, ball: Sequence[int]) -> int:
        """The groups some node of ``ball`` (the nodes within ``steps`` of ``node``, inside the
        span) covers."""
        out = self.reach.get((node, steps))
        if out is None:
            out = 0
            bits = self.bits
            for v in ball:
                out |= bits.get(v, 0)
            self.reach[node, steps] = out
        return out


def weighted_count(weights: np.ndarray) -> Callable[[int], int]:
    """The exact weighted count of bit sets over ``weights`` (int64, >= 0, heaviest first), by
    bit planes or densely, whichever costs less at these weights (the same integer)."""
    # plane j's mask ends at the last weight of at least 2**j: the masks hold about the
    # weights' bit lengths in all (frexp's exponent; exact below 2**53)
    plane_groups = int(np.frexp(weights.astype(np.float64))[1].sum()) if len(weights) else 0
    if plane_groups * PLANE_NS > len(weights) * DENSE_NS + DENSE_FIXED_NS:
        return ByteWeights.of_weights(weights).dense_units
    return partial(plane_units, planes=bit_planes(weights))


class _Subtree:
    """A node of :class:`ProjectionTree`: a subtree's base and span (``outside``: the nodes not
    in it), the queries that came from inside it, and its projection once enough of them have
    (None until then)."""

    __slots__ = ("base", "span", "outside", "ball", "parent", "children", "projection",
                 "queries", "wait")

    def __init__(self, base: int, span: int, ball: Sequence[int], parent: _Subtree | None,
                 projection: Projection | None = None) -> None:
        self.base, self.span, self.ball, self.parent = base, span, ball, parent
        self.outside = ~span
        self.children: list[_Subtree] = []
        self.projection = projection
        self.queries = 0
        self.wait = 0


class ProjectionTree:
    """The projections of the subtrees a depth-first search enters, each narrowing its parent.

    :meth:`open` announces a subtree (a gain bound's token, node and steps); its projection is
    only computed once ``wait`` times its ball's size in queries have come from inside it
    (:meth:`find`), from the deepest projection above it, which answers the queries before.
    Subtrees that pruning cuts cost nothing, and those that only a few queries reach cost those
    queries on a larger projection instead of a narrowing (about the larger one's groups times
    the ball's nodes; on the AWS warehouse at T = 10 half of the subtrees saw at most 8
    queries). Queries arrive in depth-first order, so the search for the deepest covering
    subtree starts where the last one ended.
    """

    def __init__(self, arrangement: Arrangement, n_nodes: int, split: int, limit: int,
                 wait: float = 0.0) -> None:
        self.arrangement, self.n_nodes, self.split, self.limit = arrangement, n_nodes, split, limit
        self.wait = wait
        self.root: _Subtree | None = None
        self.last: _Subtree | None = None
        self.count = 0

    def _reset(self) -> _Subtree:
        whole = whole_projection(self.arrangement, self.n_nodes)
        self.root = self.last = _Subtree(0, whole.span, (), None, whole)
        self.count = 1
        return self.root

    def _deepest(self, token: int, other: int) -> tuple[_Subtree, Projection]:
        """The deepest subtree covering ``token`` and ``other``, and the deepest projection
        on the way to it (its own once it has had ``wait`` queries)."""
        at = self.last or self._reset()
        # a subtree covers both tokens when both hold its base and neither leaves its span
        both, either = token & other, token | other
        while at.parent is not None and (both & at.base != at.base or either & at.outside):
            at = at.parent
        descend = True
        while descend:
            descend = False
            for child in at.children:
                if both & child.base == child.base and not either & child.outside:
                    at, descend = child, True
                    break
        self.last = at
        waiting = []  # the subtrees between ``at`` and the deepest projection above it
        found = at
        while found.projection is None:
            waiting.append(found)
            found = found.parent
        projection = found.projection
        for subtree in reversed(waiting):
            subtree.queries += 1
            if subtree.queries >= subtree.wait:
                subtree.projection = projection = narrow(projection, subtree.base, subtree.ball,
                                                         subtree.span & ~subtree.base)
        return at, projection

    def find(self, token: int, other: int | None = None) -> Projection:
        """The projection of the deepest projected subtree covering ``token`` (and
        ``other``)."""
        return self._deepest(token, token if other is None else other)[1]

    def open(self, token: int, ball: Sequence[int], ball_mask: int, steps: int,
             min_steps: int) -> Projection:
        """The projection to answer a gain bound with: the deepest covering ``token`` and the
        ball; below it, a subtree for ``token`` and the ball is announced when that projection
        holds more than ``split`` groups and ``steps >= min_steps``."""
        if self.count >= self.limit:
            self._reset()
        at, projection = self._deepest(token, token | ball_mask)
        if projection.size > self.split and steps >= min_steps:
            child = _Subtree(token, token | ball_mask, ball, at)
            child.wait = self.wait * len(ball)
            at.children.append(child)
            self.count += 1
        return projection


def whole_projection(arrangement: Arrangement, n_nodes: int) -> Projection:
    """Every region its own group, nothing seen: the arrangement itself, as a projection."""
    nodes = [v for v, bits in enumerate(arrangement.node_bits) if bits]
    n = arrangement.n_regions
    n_bytes = -(-n // 8)
    packed = np.zeros((len(nodes), n_bytes), dtype=np.uint8)
    for i, v in enumerate(nodes):
        packed[i] = np.frombuffer(arrangement.node_bits[v].to_bytes(n_bytes, "little"),
                                  dtype=np.uint8)
    fine = arrangement.fine_bytes.flat[:n]
    coarse = arrangement.coarse_bytes.flat[:n]
    return Projection(0, (1 << n_nodes) - 1, 0, nodes, packed, fine, coarse,
                      sums=(arrangement.units, arrangement.coarse_units))


def narrow(parent: Projection, base: int, ball: Sequence[int], ball_mask: int) -> Projection:
    """The projection for ``base`` (a token the parent covers) and the nodes ``ball``: the
    parent's groups that ``base`` does not see and some polygon of the ball covers, merged by
    their cover sets within the ball."""
    new_seen = parent.seen(base)
    units_base = parent.units_base + parent.fine_sum(new_seen)
    nodes = [v for v in ball if v in parent.rows]
    rows = parent.packed[[parent.rows[v] for v in nodes]]  # (node, byte)
    keep = np.bitwise_or.reduce(rows, axis=0)  # the groups some node covers, as bytes
    if new_seen:
        keep &= ~np.frombuffer(new_seen.to_bytes(rows.shape[1], "little"), dtype=np.uint8)
    groups = np.flatnonzero(np.unpackbits(keep, count=parent.size, bitorder="little"))
    keys = _cover_keys(rows, parent.size).T[groups]  # (group, byte of its key)
    fine, coarse = parent.fine[groups], parent.coarse[groups]
    if len(groups):
        keys, fine, coarse = _merge_equal_keys(keys, fine, coarse)
        # heaviest groups first: a high bit plane's mask ends at the last group that has that
        # bit, so it is short (the coarse weights' 11 planes cover 15-35 % of 11 full masks)
        heaviest = np.argsort(fine, kind="stable")[::-1]
        keys, fine, coarse = keys[heaviest], fine[heaviest], coarse[heaviest]
    # each node's groups as a little-endian bit row
    by_byte = np.ascontiguousarray(keys.T)
    flags = np.empty((len(nodes), len(keys)), dtype=np.uint8)
    for i in range(len(nodes)):
        np.bitwise_and(by_byte[i >> 3] >> (i & 7), 1, out=flags[i])
    packed = np.packbits(flags, axis=1, bitorder="little")
    return Projection(base, base | ball_mask, units_base, nodes, packed, fine, coarse)


def _cover_keys(rows: np.ndarray, size: int) -> np.ndarray:
    """``keys[c, j]``: which of nodes ``8 c .. 8 c + 7`` cover group ``j`` (node ``8 c + b`` at
    bit ``b``), from the nodes' little-endian bit rows ``rows``: each 8 x 8 block of bits (8
    nodes' bytes for the same 8 groups, as one uint64) transposed in three swaps of its
    off-diagonal halves."""
    n_nodes, n_bytes = rows.shape
    n_chunks = -(-n_nodes // 8)
    block = np.zeros((n_chunks, n_bytes, 8), dtype=np.uint8)
    for i in range(n_nodes):
        block[i >> 3, :, i & 7] = rows[i]
    x = block.view(np.uint64).reshape(n_chunks, n_bytes)
    for shift, mask in _TRANSPOSE_8X8:
        swap = ((x >> shift) ^ x) & mask
        x ^= swap ^ (swap << shift)
    return x.view(np.uint8).reshape(n_chunks, 8 * n_bytes)[:, :size]


#: (shift, mask) of the three swaps that transpose an 8 x 8 bit matrix held in a uint64 (row r
#: in byte r, column c at bit c of it)
_TRANSPOSE_8X8 = tuple((np.uint64(shift), np.uint64(mask)) for shift, mask in
                       ((7, 0x00AA00AA00AA00AA), (14, 0x0000CCCC0000CCCC),
                        (28, 0x00000000F0F0F0F0)))


def _merge_equal_keys(keys: np.ndarray, fine: np.ndarray, coarse: np.ndarray):
    """Groups (rows of ``keys``) merged where their cover keys are equal, their weights summed
    (int64: the arrangement keeps every total below 2**52, so the sums are exact). Keys longer
    than 8 bytes are sorted by a hash of their words: equal keys are then adjacent, and two
    keys of equal hash that interleave only leave a group unmerged, a projection that holds
    it twice and sums the same."""
    width = keys.shape[1]
    width = width if width in (1, 2, 4) else 4 if width == 3 else -(-width // 8) * 8
    padded = np.zeros((len(keys), width), dtype=np.uint8)
    padded[:, :keys.shape[1]] = keys
    words = padded.view({1: np.uint8, 2: np.uint16, 4: np.uint32}.get(width, np.uint64))
    sort_key = words[:, 0]
    if words.shape[1] > 1:
        sort_key = sort_key.copy()
        for w in range(1, words.shape[1]):
            sort_key *= _HASH_MULTIPLIER  # wraps around modulo 2**64
            sort_key ^= words[:, w]
    order = np.argsort(sort_key, kind="stable")  # radix sorts for 1-2 byte keys
    ordered = words[order]
    starts = np.flatnonzero(np.r_[True, (ordered[1:] != ordered[:-1]).any(axis=1)])
    return (keys[order[starts]], np.add.reduceat(fine[order], starts),
            np.add.reduceat(coarse[order], starts))


_HASH_MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)
