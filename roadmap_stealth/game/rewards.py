"""Reward models: what the agent earns along its path (before detection penalties).

A reward model turns the agent's positions a_0, a_1, ... into a number through a *token*: a
hashable summary of the path so far (the seen bit set, the closest distance to a goal, ...).
Solvers never look inside a token; they only ask the model:

* ``initial(node)``: token after standing at a_0 (tokens must be hashable; equal tokens
  must mean equal futures);
* ``advance(token, node)``: token after moving to ``node``;
* ``value(token)``: reward collected so far;
* ``gain_bound(token, node, steps, tight=True)``: an admissible upper bound on how much the reward
  can still grow in ``steps`` more moves starting from ``node`` (``tight=False``: the paper's
  "everything not yet collected" bound);
* ``transfer_bound(src, dst)``: an upper bound on ``U(dst) - U(src)`` where U is the future value
  of two states that differ only in their token (same time, positions); ``None`` when unknown.
  It powers the sound history rule (see docs/pruning.md);
* ``prepare(balls)``: called once by the game with ``balls[k][v]``, the nodes within k moves of v.

Any object with these methods is a valid user-supplied reward (see :class:`RewardModel`).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from typing import Protocol, runtime_checkable

from ..errors import GameError
from .arrangement import Arrangement
from .projections import Projection, ProjectionTree


@runtime_checkable
class RewardModel(Protocol):
    """The interface every reward model implements (structural: no base class needed)."""

    def prepare(self, balls: Sequence[Sequence[Sequence[int]]]) -> None: ...

    def initial(self, node: int) -> Hashable: ...

    def advance(self, token: Hashable, node: int) -> Hashable: ...

    def value(self, token: Hashable) -> float: ...

    def gain_bound(self, token: Hashable, node: int, steps: int, tight: bool = True) -> float: ...

    def transfer_bound(self, src: Hashable, dst: Hashable) -> float | None: ...


class ExplorationReward:
    """The paper's reconnaissance reward: area of the union of the agent's visibility polygons.

    Token: the set of visited nodes as a bit mask over nodes (small, cheap to hash); the seen
    region is the union of their region bit sets over the
    :class:`~roadmap_stealth.game.regions.Arrangement`, and areas are cached per token, because
    the same agent path recurs under every guard reply. Tight gain bound: area of the regions
    visible from some node within ``steps`` moves and not yet seen (rounded up). Transfer bound:
    ``U(S') <= U(S) + area(S' minus S)``.
    """

    name = "exploration"

    #: Cached tokens beyond which the caches are dropped (keeps memory bounded).
    CACHE_LIMIT = 2_000_000
    BITS_LIMIT = 4096
    #: Memory for cached reach bit sets (tight gain bounds); beyond it bounds are looser.
    REACH_BYTES = 256 << 20
    #: Bytes of region bit sets unioned per level of reach sets before deeper levels give up
    #: tightness (a 1,000-node raster game at T = 20 spent seconds on them before the search).
    REACH_WORK = 1 << 30
    #: Regions from which areas missing from the caches are summed on a :class:`Projection` of
    #: the subtree the search is in (below it the whole arrangement's bit planes are cheap).
    PROJECTION_MIN_REGIONS = 4096
    #: A gain bound over at least PROJECTION_MIN_STEPS moves opens a projection of its subtree
    #: when the best projection at hand holds more than PROJECTION_SPLIT groups.
    PROJECTION_SPLIT = 4096
    PROJECTION_MIN_STEPS = 2
    #: Queries from inside an announced subtree, per node of its ball, before it is projected
    #: (until then the projection above it answers them): narrowing costs about the parent's
    #: groups times the ball's nodes, so subtrees that only a few queries reach are not worth it.
    PROJECTION_WAIT = 4.0
    #: Subtrees remembered before the tree of projections starts again from the whole one.
    PROJECTION_LIMIT = 20_000

    def __init__(self, arrangement: Arrangement) -> None:
        self.arrangement = arrangement
        self.node_bits = arrangement.node_bits
        self.all_bits = arrangement.all_bits
        self._balls: Sequence[Sequence[Sequence[int]]] = ()
        self._reach: dict[tuple[int, int], int] = {}
        self._reach_limit = 0
        self._union = arrangement.all_bits
        self._reach_depth = 0
        self._area: dict[int, float] = {}
        self._bound: dict[tuple, float] = {}
        self._bits: dict[int, int] = {}
        self._transfer: dict[tuple[int, int], float] = {}
        self._projections: ProjectionTree | None = None
        self._balls_seen: dict[tuple[int, int], tuple[tuple[int, ...], int]] = {}

    def clear_caches(self) -> None:
        """Forget cached areas and bounds (for fair timing of repeated solves)."""
        self._area.clear()
        self._bound.clear()
        self._bits.clear()
        self._transfer.clear()
        self._projections = None

    def __getstate__(self) -> dict:
        # projections are rebuilt when needed: pickles (games sent to workers) stay small
        return {**self.__dict__, "_projections": None, "_balls_seen": {}}

    def prepare(self, balls: Sequence[Sequence[Sequence[int]]]) -> None:
        # reach bit sets are computed when first asked for: a large game only ever needs the
        # few the search touches
        self._balls = balls
        self._reach = {}
        self._projections = None
        self._balls_seen = {}
        # at most REACH_BYTES of cached reach bit sets (each about n_regions / 8 bytes)
        self._reach_limit = max(1024, self.REACH_BYTES // max(1, self.arrangement.n_regions // 8))
        # every region any node sees: what no path can exceed (tighter than all regions when
        # the arrangement holds more, e.g. a raster's empty cells)
        seeing = [v for v, bits in enumerate(self.node_bits) if bits]
        self._union = _or_bits(self.node_bits, seeing)
        # deeper reach sets cost (nodes x degree) unions of region-sized ints per level; past
        # REACH_WORK bytes of them the bound is the union of every node's regions
        degree = sum(len(self._moves_of(v)) for v in seeing) if seeing else 0
        per_level = max(1, degree) * max(1, self.arrangement.n_regions // 8)
        self._reach_depth = max(1, self.REACH_WORK // per_level)

    def initial(self, node: int) -> int:
        return 1 << node

    def advance(self, token: int, node: int) -> int:
        return token | (1 << node)

    def seen_bits(self, token: int) -> int:
        """Region bit set seen from the visited nodes in ``token``."""
        out = self._bits.get(token)
        if out is None:
            out = 0
            rest = token
            node_bits = self.node_bits
            while rest:
                low = rest & -rest
                out |= node_bits[low.bit_length() - 1]
                rest ^= low
            if len(self._bits) >= self.BITS_LIMIT:
                self._bits.clear()
            self._bits[token] = out
        return out

    def value(self, token: int) -> float:
        out = self._area.get(token)
        if out is None:
            found = self._projection_for(token) if self._use_projections() else None
            if found is None:
                out = self.arrangement.area(self.seen_bits(token))
            else:
                out = math.ldexp(found.units(token), -self.arrangement.frac_bits)
            if len(self._area) >= self.CACHE_LIMIT:
                self._area.clear()
            self._area[token] = out
        return out

    def gain(self, token: int, node: int) -> float:
        """Area newly seen by moving to ``node``."""
        return self.arrangement.area(self.node_bits[node] & ~self.seen_bits(token))

    def reach_bits(self, node: int, steps: int) -> int:
        """Regions visible from some node within ``steps`` moves of ``node``."""
        if steps >= len(self._balls):
            return self._union
        if steps > self._reach_depth:
            return self._union
        out = self._reach.get((steps, node))
        if out is not None:
            return out
        moves = getattr(self._balls, "moves", None)
        if moves is None:
            out = _or_bits(self.node_bits, self._balls[steps][node])
            if len(self._reach) < self._reach_limit:
                self._reach[steps, node] = out
            return out
        # ball(k, v) = {v} + the balls of radius k - 1 around v's neighbours, filled in bottom
        # up with an explicit stack (a horizon of 2,000 steps would overflow Python's recursion)
        reach = self._reach
        stack = [(steps, node)]
        while stack:
            k, v = stack[-1]
            if (k, v) in reach:
                stack.pop()
                continue
            if len(reach) >= self._reach_limit:
                return self._union  # memory cap reached: a looser bound (still admissible)
            if k == 0:
                reach[0, v] = self.node_bits[v]
                stack.pop()
                continue
            missing = [(k - 1, u) for u in moves[v] if (k - 1, u) not in reach]
            if missing:
                stack.extend(missing)
                continue
            union = self._union
            if any(reach[k - 1, u] is union for u in moves[v]):
                bits = union  # a neighbour already reaches every region: no unions needed
            else:
                bits = self.node_bits[v]
                for u in moves[v]:
                    bits |= reach[k - 1, u]
                if bits == union:
                    bits = union  # saturated sets share one int (deep levels: most of them)
            reach[k, v] = bits
            stack.pop()
        return reach[steps, node]

    def _moves_of(self, node: int) -> Sequence[int]:
        moves = getattr(self._balls, "moves", None)
        return moves[node] if moves is not None else ()

    def gain_bound(self, token: int, node: int, steps: int, tight: bool = True) -> float:
        if steps <= 0:
            return 0.0
        key = (token, node, steps, tight)
        out = self._bound.get(key)
        if out is None:
            mask = self.reach_bits(node, steps) if tight else self.all_bits
            found = (self._projection_at(token, node, steps)
                     if tight and mask is not self._union and self._use_projections() else None)
            if found is None:
                out = self.arrangement.area_upper(mask & ~self.seen_bits(token))
            else:
                groups = found.reach_groups(node, steps, self._ball(node, steps)[0])
                out = math.ldexp(found.coarse_units(groups & ~found.seen(token)),
                                 -self.arrangement.coarse_bits)
            if len(self._bound) >= self.CACHE_LIMIT:
                self._bound.clear()
            self._bound[key] = out
        return out

    def transfer_bound(self, src: int, dst: int) -> float:
        # the history rule asks about the same few pairs of recent tokens again and again
        key = (src, dst)
        out = self._transfer.get(key)
        if out is None:
            found = self._projection_for(src, dst) if self._use_projections() else None
            if found is None:
                extra = self.seen_bits(dst) & ~self.seen_bits(src)
                out = self.arrangement.area_upper(extra) if extra else 0.0
            else:
                extra = found.seen(dst) & ~found.seen(src)
                out = (math.ldexp(found.coarse_units(extra), -self.arrangement.coarse_bits)
                       if extra else 0.0)
            if len(self._transfer) >= self.CACHE_LIMIT:
                self._transfer.clear()
            self._transfer[key] = out
        return out


    def _use_projections(self) -> bool:
        arrangement = self.arrangement
        return (not arrangement.uniform_units
                and arrangement.n_regions >= self.PROJECTION_MIN_REGIONS)

    def _projection_for(self, token: int, other: int | None = None) -> Projection:
        """The projection of the deepest announced subtree holding ``token`` (and ``other``)."""
        if self._projections is None:
            self._projections = ProjectionTree(self.arrangement, len(self.node_bits),
                                               self.PROJECTION_SPLIT, self.PROJECTION_LIMIT,
                                               self.PROJECTION_WAIT)
        return self._projections.find(token, other)

    def _projection_at(self, token: int, node: int, steps: int) -> Projection:
        """The projection to answer a gain bound from ``node`` over ``steps`` moves with,
        announcing the subtree below it (:meth:`ProjectionTree.open`)."""
        ball, ball_mask = self._ball(node, steps)
        self._projection_for(token)  # creates the tree on first use
        return self._projections.open(token, ball, ball_mask, steps, self.PROJECTION_MIN_STEPS)

    def _ball(self, node: int, steps: int) -> tuple[tuple[int, ...], int]:
        """The nodes within ``steps`` moves of ``node``, and as a node bit mask."""
        key = (node, steps)
        out = self._balls_seen.get(key)
        if out is None:
            ball = tuple(self._balls[steps][node])
            mask = 0
            for v in ball:
                mask |= 1 << v
            out = self._balls_seen[key] = (ball, mask)
        return out


class GoalReward:
    """The paper's second mission: reward that grows as the agent nears a goal.

    With d(v) the shortest-path length (sum of edge lengths) from node v to the goal node and
    ``d_ref`` the largest finite d over the graph, the reward of a path is
    ``weight * (1 - min_t d(a_t) / d_ref)``: 0 far away, ``weight`` on the goal, and it never
    decreases (the agent keeps credit for the closest approach). Nodes that cannot reach the goal
    count as ``d_ref``. Token: the smallest d so far.
    """

    name = "goal"

    def __init__(self, distances: Sequence[float], weight: float = 100.0) -> None:
        finite = [d for d in distances if math.isfinite(d)]
        if not finite:
            raise GameError("goal reward: no node can reach the goal")
        if not (math.isfinite(weight) and weight >= 0):
            raise GameError(f"goal reward: weight must be finite and >= 0, got {weight}")
        self.d_ref = max(max(finite), 1e-12)
        self.dist = [min(d, self.d_ref) for d in distances]
        self.weight = float(weight)
        self._balls: Sequence[Sequence[Sequence[int]]] = ()
        self._best: dict[tuple[int, int], float] = {}

    def prepare(self, balls: Sequence[Sequence[Sequence[int]]]) -> None:
        self._balls = balls  # closest distances within k steps are computed when asked for
        self._best = {}

    def _closest(self, node: int, steps: int) -> float:
        out = self._best.get((steps, node))
        if out is None:
            dist = self.dist
            out = self._best[steps, node] = min(dist[u] for u in self._balls[steps][node])
        return out

    def initial(self, node: int) -> float:
        return self.dist[node]

    def advance(self, token: float, node: int) -> float:
        return min(token, self.dist[node])

    def value(self, token: float) -> float:
        return self.weight * (1.0 - token / self.d_ref)

    def gain_bound(self, token: float, node: int, steps: int, tight: bool = True) -> float:
        if steps <= 0:
            return 0.0
        if tight and steps < len(self._balls):
            return max(0.0, self.value(min(token, self._closest(node, steps)))
                       - self.value(token))
        return self.weight - self.value(token)

    def transfer_bound(self, src: float, dst: float) -> float:
        return max(0.0, self.value(dst) - self.value(src))


def _or_bits(bits: Sequence[int], nodes: Sequence[int]) -> int:
    out = 0
    for v in nodes:
        out |= bits[v]
    return out
