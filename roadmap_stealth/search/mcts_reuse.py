"""Subtree reuse between mission steps: a new search starts its nodes' statistics from the
previous step's tree, at the node of the same state one step later there (the move played and
the guard's reply shift every time by one). Only visit counts and means carry over; each
node's interval is the new game's own, so every proof stays sound."""

from __future__ import annotations

import math

from .mcts_node import Node

#: Most visits a node inherits from the previous step's tree: enough to steer the first
#: iterations, few enough for this step's own search to outweigh stale means.
WARM_START_VISITS = 256


def state_key(node: Node, shift: int = 0) -> tuple:
    """A node's state (time shifted by ``shift``), with its commitment when it has one."""
    key = (node.t + shift, node.turn, node.agent, node.guard, node.token)
    return key if node.option < 0 else (*key, node.option)


def node_table(table: dict[tuple, Node] | None, root: Node) -> dict[tuple, Node]:
    """Every node of a tree by state: its transposition ``table`` when it keeps one, else the
    most visited node of each state below ``root``."""
    if table is not None:
        return table
    out: dict[tuple, Node] = {}
    stack = [root]
    while stack:
        node = stack.pop()
        key = state_key(node)
        if key not in out or out[key].explore_count < node.explore_count:
            out[key] = node
        stack.extend(node.children or ())
    return out


def inherit(node: Node, prior: dict[tuple, Node], clipped: bool) -> None:
    """Start a fresh ``node``'s statistics from ``prior`` (:func:`node_table` of the previous
    step's tree): at most :data:`WARM_START_VISITS` visits at the old node's mean (its score
    ``clipped`` into the new interval when bounds back up)."""
    old = prior.get(state_key(node, 1))
    if old is None or old.explore_count == 0:
        return
    n = min(old.explore_count, WARM_START_VISITS)
    m = old.total_reward / old.explore_count
    node.explore_count, node.total_reward = n, m * n
    node.inv_sqrt_count = 1.0 / math.sqrt(n)
    node.set_score(m, clipped)
