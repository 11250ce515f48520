"""What every solver returns: value, principal variation, policy, counts, exactness."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


@dataclass
class SolveResult:
    """The answer of a solver.

    ``agent_path``/``guard_path``: the principal variation, T+1 node ids each (t = 0 included);
    ``value``: the game value the agent can guarantee (exact when ``optimal``; otherwise the value
    of the best strategy found, a lower bound on the true value); ``detections`` and ``area``: of
    the principal variation; ``nodes``: tree nodes created, root excluded (see docs/solvers.md);
    ``policy``: the agent's best move at step 2 for each guard move at step 1 (empty when T = 1
    or when not computed); ``value_lower``/``value_upper``: a proven interval that holds the
    game's exact value (None: that side is not known; both equal ``value`` when ``optimal``).
    """

    value: float
    agent_path: list[int]
    guard_path: list[int]
    detections: int
    area: float | None
    nodes: int
    seconds: float
    optimal: bool
    method: str
    prune: tuple[str, ...] = ()
    policy: dict[int, int] = field(default_factory=dict)
    agent_positions: list[tuple[float, float] | None] = field(default_factory=list)
    guard_positions: list[tuple[float, float] | None] = field(default_factory=list)
    interrupted: bool = False
    reward: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    value_lower: float | None = None
    value_upper: float | None = None
    tree: Any = field(default=None, repr=False, compare=False)
    """The MCTS search tree (for the next mission step's subtree reuse); not serialised."""

    def __post_init__(self) -> None:
        if self.optimal and self.value_lower is None and self.value_upper is None:
            self.value_lower = self.value_upper = self.value

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (positions as [x, y] lists, policy keys as strings)."""
        def pts(seq: list) -> list:
            return [list(p) if p is not None else None for p in seq]

        return {
            "value": _finite(self.value),
            "value_lower": _finite(self.value_lower),
            "value_upper": _finite(self.value_upper),
            "agent_path": pts(self.agent_positions),
            "guard_path": pts(self.guard_positions),
            "agent_nodes": list(self.agent_path),
            "guard_nodes": list(self.guard_path),
            "detections": self.detections,
            "area": _finite(self.area),
            "reward": _finite(self.reward),
            "nodes": self.nodes,
            "seconds": self.seconds,
            "optimal": self.optimal,
            "interrupted": self.interrupted,
            "method": self.method,
            "prune": list(self.prune),
            "policy": {str(k): v for k, v in self.policy.items()},
            "stats": self.stats,
        }


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)
