"""Exact brute-force tree sizes without enumerating the tree.

The full minimax tree has, for each step t = 1..T, one MIN-level node per pair (agent walk of
length t, guard walk of length t-1) and one MAX-level node per pair (agent walk of length t, guard
walk of length t). Against k guards the joint move is k sub-moves: after guard j's sub-move of
step t there is one node per agent walk of length t, walk of length t for guards 1..j and of
length t-1 for the others. Walk counts from a start node follow from powers of the move
matrix, so the size is a short dynamic programme over walk counts (exact Python integers, any
T).
"""

from __future__ import annotations

from collections.abc import Sequence


def walk_counts(moves: Sequence[Sequence[int]], start: int, steps: int) -> list[int]:
    """Number of walks of length 0..steps from ``start`` along ``moves``."""
    counts = [0] * len(moves)
    counts[start] = 1
    out = [1]
    for _ in range(steps):
        nxt = [0] * len(moves)
        for v, c in enumerate(counts):
            if c:
                for w in moves[v]:
                    nxt[w] += c
        counts = nxt
        out.append(sum(counts))
    return out


def bruteforce_nodes(game) -> int:
    """Tree nodes the brute-force solver creates (root excluded) for ``game``."""
    return sum(bruteforce_nodes_by_level(game))


def bruteforce_nodes_by_level(game) -> list[int]:
    """Nodes per tree level 1..(k + 1)T against k guards (per step: after the agent's move, then
    after each guard's sub-move; one guard: odd levels after the agent's move, even after the
    guard's)."""
    T = game.horizon
    wa = walk_counts(game.moves, game.agent_start, T)
    walks = [walk_counts(game.moves, g, T) for g in game.guard_starts]
    out = []
    for t in range(1, T + 1):
        level = wa[t]
        for wg in walks:
            level *= wg[t - 1]
        out.append(level)
        for wg in walks:
            level = level // wg[t - 1] * wg[t]
            out.append(level)
    return out
