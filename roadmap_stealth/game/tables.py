"""The tables a game derives from its move lists alone: balls of every radius, hop distances,
the move lists themselves, and the one-guard hide-and-seek (evasion) tables.

They depend on the graph and the detections only, never on the starts, so a game shares them
with every game :meth:`~.core.StealthGame.with_starts` makes (see :mod:`.core`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Sequence

import networkx as nx
import numpy as np


class Balls:
    """``balls[k][v]``: the nodes within k moves of v (k = 0..horizon), in breadth-first order.

    Computed per node when first asked for (one breadth-first search to the full horizon), so a
    large game pays only for the nodes the search touches; games made by
    :meth:`StealthGame.with_starts` share the searches.
    """

    def __init__(self, moves: Sequence[Sequence[int]], horizon: int,
                 distances: dict[int, dict[int, int]] | None = None,
                 limit: int | None = None) -> None:
        self.moves = moves
        self.horizon = horizon
        self._limit = horizon if limit is None else limit  # depth of the cached searches
        self._dist: dict[int, dict[int, int]] = {} if distances is None else distances

    def __len__(self) -> int:
        return self.horizon + 1

    def __getitem__(self, k: int) -> _BallsAt:
        if not 0 <= k <= self.horizon:
            raise IndexError(f"ball radius {k} outside 0..{self.horizon}")
        return _BallsAt(self, k)

    def limited(self, horizon: int) -> Balls:
        """The same balls up to a radius ``horizon`` <= this one's (the searches are shared)."""
        return Balls(self.moves, horizon, self._dist, self._limit)

    def distances(self, v: int) -> dict[int, int]:
        """Hop distances from v, up to the horizon."""
        out = self._dist.get(v)
        if out is None:
            out = self._dist[v] = hop_distances(self.moves, v, self._limit)
        return out

    def ball(self, k: int, v: int) -> tuple[int, ...]:
        return tuple(u for u, d in self.distances(v).items() if d <= k)


class _BallsAt:
    """``balls[k]``: the balls of radius k, indexed by node."""

    __slots__ = ("_balls", "_k")

    def __init__(self, balls: Balls, k: int) -> None:
        self._balls, self._k = balls, k

    def __len__(self) -> int:
        return len(self._balls.moves)

    def __getitem__(self, v: int) -> tuple[int, ...]:
        return self._balls.ball(self._k, v)

    def __iter__(self):
        return (self[v] for v in range(len(self)))


def move_lists(graph: nx.Graph, index: dict[Hashable, int],
               allow_stay: bool) -> tuple[tuple[int, ...], ...]:
    """``moves[v]``: v itself first when staying is on, then its neighbours in index order.

    An isolated node has no move when staying is off (an error only if someone starts there).
    """
    moves: list[set[int]] = [set() for _ in index]
    for u, v in graph.edges:
        if u != v:
            moves[index[u]].add(index[v])
            moves[index[v]].add(index[u])
    return tuple(tuple([i, *sorted(nb)] if allow_stay else sorted(nb))
                 for i, nb in enumerate(moves))


def hop_distances(moves: Sequence[Sequence[int]], source: int,
                  limit: int | None = None) -> dict[int, int]:
    """Breadth-first hop distances from ``source`` along ``moves`` (up to ``limit`` hops)."""
    dist = {source: 0}
    queue = deque([source])
    while queue:
        u = queue.popleft()
        d = dist[u]
        if limit is not None and d >= limit:
            continue
        for w in moves[u]:
            if w not in dist:
                dist[w] = d + 1
                queue.append(w)
    return dist


class EvasionTables:
    """The hide-and-seek tables by value iteration, one level (one more step to go) at a time:
    ``agent_first[k][a][g]`` = min over a' of ``guard_first[k][a'][g]``, ``guard_first[k][a'][g]``
    = max over g' of (det[g'][a'] + ``agent_first[k - 1][a'][g']``); level 0 is all zeros.

    :meth:`extend` adds levels until a wanted one, or until its ``stop`` says yes (a searcher
    under a time budget); levels already made are kept, so a later call goes on from there.
    """

    def __init__(self, moves: Sequence[Sequence[int]], det: np.ndarray) -> None:
        n = len(moves)
        width = max(len(m) for m in moves)
        # pad short move lists with a repeat (an isolated, unreachable node pads with itself)
        self._pad = np.array([list(m) + [m[0] if m else v] * (width - len(m))
                              for v, m in enumerate(moves)], dtype=np.int64)
        self._det_ag = det.T.astype(np.int16)  # [a][g]
        self._e = np.zeros((n, n), dtype=np.int16)
        self.agent_first: list = [self._e.tolist()]
        self.guard_first: list = [self.agent_first[0]]

    @property
    def levels(self) -> int:
        """The highest level computed (steps to go)."""
        return len(self.agent_first) - 1

    def extend(self, level: int, stop: Callable[[], bool] | None = None) -> int:
        """Compute levels up to ``level`` (``stop`` is asked before each new one); the highest
        level now computed."""
        pad = self._pad
        while self.levels < level and (stop is None or not stop()):
            total = self._det_ag + self._e  # [a'][g']
            g_next = total[:, pad].max(axis=2)  # [a'][g] = max over g' in moves[g]
            self._e = g_next[pad, :].min(axis=1)  # [a][g] = min over a' in moves[a]
            self.guard_first.append(g_next.tolist())
            self.agent_first.append(self._e.tolist())
        return self.levels
