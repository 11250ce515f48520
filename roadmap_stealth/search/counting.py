"""Exact brute-force tree sizes without enumerating the tree.

The full minimax tree has, for each step t = 1..T, one MIN-level node per pair (agent walk of
length t, guard walk of length t-1) and one MAX-level node per pair (agent walk of length t, guard
walk of length t). Walk counts from a start node follow from powers of the move matrix, so the
size is a short dynamic programme over walk counts (exact Python integers, any T).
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
    """Nodes per tree level 1..2T (odd levels: after the agent's move; even: after the guard's)."""
    T = game.horizon
    wa = walk_counts(game.moves, game.agent_start, T)
    wg = walk_counts(game.moves, game.guard_start, T)
    out = []
    for t in range(1, T + 1):
        out += [wa[t] * wg[t - 1], wa[t] * wg[t]]
    return out
