"""One node of the Monte-Carlo search tree: visit statistics and a proven interval."""

from __future__ import annotations

import math
from collections.abc import Hashable
from typing import Any

from ..game import GUARD

#: ``Node.option`` of a free agent node offered its options only (variable resolution): its
#: value is still the free agent's, but only its lower bound backs up from those children.
COARSE = -2


def clip(m: float, lower: float, upper: float) -> float:
    """``m`` clipped into [lower, upper]."""
    return lower if m < lower else upper if m > upper else m


class Node:
    """One search-tree node; ``t`` steps are complete, ``turn`` moves next (State's convention).

    ``agent``/``guard``: the players' nodes (``guard`` a tuple against a team of guards, whose
    joint move is one sub-ply per guard, ``turn`` GUARD + i while guard i moves; the first
    sub-ply's parent is the agent's node, the others' a guard's). ``edge_penalty`` is the
    detection penalty on the edge into the node: P when the guard's move into an agent-turn
    node detects the agent there, else 0. It depends on the node alone, so it lives here and a
    transposition shares it.
    ``explore_count`` and ``total_reward`` are the visit count and the sum of the evaluations
    backed up through the node (OpenSpiel's names); ``inv_sqrt_count`` is
    1 / sqrt(explore_count), kept for the UCB bonus. ``score`` is the node's mean as its parent's
    mover scores it (the mean at the nodes of the (first) guard's turn, whose parent is the
    agent's, ``edge_penalty - mean`` at the others, whose parent is a guard's;
    clipped into [lower, upper] when bounds are backed up), +inf while unvisited, so that
    selection is one maximisation and tries unvisited children first, in order. ``lower`` and
    ``upper`` bound the node's future-relative value (proven when they meet). ``option``: the
    waypoint (an index of the coarse structure) the agent is committed to walking to, -1 when
    it moves freely (macro-actions; the bounds are then those of the committed agent's value).
    """

    __slots__ = ("t", "turn", "agent", "guard", "token", "edge_penalty", "explore_count",
                 "total_reward", "score", "inv_sqrt_count", "lower", "upper", "children",
                 "option")

    def __init__(self, t: int, turn: int, agent: int, guard: Any, token: Hashable,
                 edge_penalty: float, lower: float = -math.inf, upper: float = math.inf,
                 option: int = -1) -> None:
        self.t = t
        self.turn = turn
        self.agent = agent
        self.guard = guard
        self.token = token
        self.edge_penalty = edge_penalty
        self.explore_count = 0
        self.total_reward = 0.0
        self.score = math.inf
        self.inv_sqrt_count = 0.0
        self.lower = lower
        self.upper = upper
        self.children: list[Node] | None = None
        self.option = option

    def mean(self) -> float:
        """Mean evaluation, clipped into the proven interval (its midpoint while unvisited)."""
        if self.explore_count == 0:
            return 0.5 * (self.lower + self.upper)
        return clip(self.total_reward / self.explore_count, self.lower, self.upper)

    def set_score(self, m: float, clipped: bool) -> None:
        """Set ``score`` from the mean ``m`` (``clipped`` into the interval when bounds back up)."""
        if clipped:
            m = clip(m, self.lower, self.upper)
        self.score = m if self.turn == GUARD else self.edge_penalty - m
