"""Flat lookup tables the Monte-Carlo tree search runs on.

MCTS spends its time in selection, rollouts and bound updates, so it works on plain Python lists
and integer bit sets instead of calling the game object at every step: per node, the agent's and
the guard's moves, the agent's visibility as a bit set over the game's atomic regions, which agent
nodes a guard at each node detects, and the unions of visibility reachable within k moves (the
admissible bound F on future gain). The tables are built once per search from the game.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..errors import GameError


@dataclass
class GameTables:
    """The game, flattened for search (node ids are ``0..n-1``).

    ``detect[g]`` is a bit set over agent nodes: bit ``a`` is set when a guard standing at ``g``
    detects an agent standing at ``a`` (in its visibility region or on the same node).
    ``seen0`` is the region bit set already seen at t = 0 (it includes ``vis[a0]``).
    """

    agent_moves: list[tuple[int, ...]]
    guard_moves: list[tuple[int, ...]]
    vis: list[int]
    detect: list[int]
    area_of: Callable[[int], float]
    horizon: int
    penalty: float
    agent_start: int
    guard_start: int
    seen0: int
    can_hit: list[int] = field(init=False)
    _area_cache: dict[int, float] = field(init=False, repr=False)
    _reach: dict[int, list[int]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.agent_moves)
        if len(self.guard_moves) != n or len(self.vis) != n or len(self.detect) != n:
            raise GameError("move, visibility and detection tables must have one entry per node")
        if self.horizon < 1:
            raise GameError(f"horizon must be >= 1, got {self.horizon}")
        if not self.penalty >= 0:
            raise GameError(f"penalty must be >= 0, got {self.penalty}")
        for name, node in (("agent start", self.agent_start), ("guard start", self.guard_start)):
            if not 0 <= node < n:
                raise GameError(f"{name} {node} is not a node of the game")
        # can_hit[g]: agent nodes that some guard move from g detects (one-ply lookahead).
        self.can_hit = []
        for g in range(n):
            bits = 0
            for h in self.guard_moves[g]:
                bits |= self.detect[h]
            self.can_hit.append(bits)
        self._area_cache = {}
        self._reach = {0: list(self.vis)}

    @property
    def n(self) -> int:
        return len(self.agent_moves)

    def area(self, bits: int) -> float:
        """Area of the union of the regions in ``bits`` (memoised; cleared when it grows big)."""
        cache = self._area_cache
        value = cache.get(bits)
        if value is None:
            if len(cache) > 2_000_000:
                cache.clear()
            value = cache[bits] = float(self.area_of(bits))
        return value

    def reach(self, k: int) -> list[int]:
        """``reach(k)[a]``: union of the visibility of every node within k agent moves of a."""
        table = self._reach.get(k)
        if table is None:
            previous = self.reach(k - 1)
            table = []
            for a, moves in enumerate(self.agent_moves):
                bits = previous[a]
                for b in moves:
                    bits |= previous[b]
                table.append(bits)
            self._reach[k] = table
        return table

    def detected(self, guard: int, agent: int) -> bool:
        return bool((self.detect[guard] >> agent) & 1)

    def value_of_paths(self, agent_path: Sequence[int], guard_path: Sequence[int]) -> tuple:
        """(value, area, detections) of a complete pair of paths, from the tables alone."""
        seen = self.seen0
        for a in agent_path[1:]:
            seen |= self.vis[a]
        detections = sum(
            self.detected(g, a) for a, g in zip(agent_path[1:], guard_path[1:], strict=True)
        )
        area = self.area(seen)
        return area - self.penalty * detections, area, detections
