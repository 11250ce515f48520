"""Proven lower bounds from open-loop agent paths (rule ``beam``).

An agent path fixed in advance, a_0 .. a_T, is worth ``reward(path) - P * D(path)`` against the
worst guard, where D is the most detections a guard walk can score against it: a dynamic
programme over guard nodes (:func:`~roadmap_stealth.search.base.guard_best_response`). Whatever
the guard does, the agent that walks the path gets at least that, so it is a proven lower bound
on the game's value: rule ``aspiration`` opens the root window just below the best such bound,
and a search stopped before its first root move completes answers with that path.

:func:`beam_strategy` looks for a good path by beam search: step by step it extends the
``width`` best path prefixes by every move, scores each prefix by its exact open-loop value so
far (the reward of its visited set minus P times the guard's best-response detections over the
prefix, carried along as one vector over the guard's reachable nodes), keeps one prefix per
(node, visited set), and keeps the ``width`` best. The greedy paths of ``fallback_strategy``
look one step ahead on reward alone; on the 25 x 15 benchmark grid (P = 3) the beam's path is
worth 10 to 21 more than theirs at T = 10 to 16 and 0 to 22 less than the optimum (the agent's
best play reacts to the guard, which no fixed path does), so the aspiration window cuts more
at the shorter of those horizons (docs/solvers.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .base import guard_best_response

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol

#: Prefixes kept per step: on the benchmark grid (T = 10 to 16) 100 cost 0.03-0.1 s of CPU and
#: find paths within 3% of what 400 find (docs/solvers.md).
BEAM_WIDTH = 100

_UNREACHED = -(1 << 30)


def beam_strategy(game: GameProtocol, width: int = BEAM_WIDTH,
                  stop: Callable[[], bool] | None = None) -> tuple[float, tuple[int, ...]] | None:
    """The best open-loop path a beam of ``width`` prefixes finds, as (value, principal
    variation a1, g1, a2, g2, ...) with the guard's best response; None if ``stop`` says yes
    (asked once per step) before the last step."""
    reward, penalty, horizon = game.reward, game.penalty, game.horizon
    guards = sorted(game.balls[horizon][game.guard_start])
    where = {g: i for i, g in enumerate(guards)}
    # the guard nodes one move can come from, padded with a repeat to one width
    sources: list[list[int]] = [[] for _ in guards]
    for g in guards:
        for g2 in game.moves[g]:
            if g2 in where:
                sources[where[g2]].append(where[g])
    span = max(len(s) for s in sources)
    pad = np.array([s + [s[0]] * (span - len(s)) for s in sources], dtype=np.int64)
    seen_from = np.asarray(game.detect_matrix, dtype=bool)[guards]  # [guard index][agent node]
    detected = np.full(len(guards), _UNREACHED, dtype=np.int64)
    detected[where[game.guard_start]] = 0
    token = game.initial_token()
    layer = [(reward.value(token), game.agent_start, token, detected, (game.agent_start,))]
    for _ in range(horizon):
        if stop is not None and stop():
            return None
        extended: dict = {}
        for _, a, token, detected, path in layer:
            before = detected[pad].max(axis=1)  # best detections so far, per guard node now
            for a2 in game.moves[a]:
                token2 = reward.advance(token, a2)
                after = before + seen_from[:, a2]
                score = reward.value(token2) - penalty * int(after.max())
                old = extended.get((a2, token2))
                if old is None or score > old[0]:
                    extended[a2, token2] = (score, a2, token2, after, (*path, a2))
        layer = sorted(extended.values(), key=_score, reverse=True)[:width]
    path = list(layer[0][4])
    detections, guard = guard_best_response(game, path)
    value = reward.value(layer[0][2]) - penalty * detections
    pv = tuple(x for pair in zip(path[1:], guard[1:], strict=True) for x in pair)
    return value, pv


class WalkDetections:
    """The most detections one guard (detection table ``matrix[g][a]``, moving along
    ``moves``) can score against a fixed agent walk of ``horizon`` steps: the backward
    programme D_t(g) = max over g' in moves[g] of det[g'][a_{t+1}] + D_{t+1}(g'), run over every
    node at once as NumPy vectors (a walk costs T passes over the move lists, whatever the
    guard's reach);
    and at which steps the guard can detect the walk at all. Made once per search and asked for
    many walks (the read-out's open-loop floors)."""

    def __init__(self, moves: Sequence[Sequence[int]], matrix: np.ndarray, horizon: int) -> None:
        lists = [m if m else (v,) for v, m in enumerate(moves)]  # an isolated node: itself
        #: every node's moves end to end, and where each node's run starts (for reduceat)
        self.flat = np.fromiter((w for m in lists for w in m), dtype=np.int64)
        self.starts = np.cumsum([0] + [len(m) for m in lists[:-1]], dtype=np.int64)
        self.matrix = matrix
        self.horizon = horizon
        self._reach: dict[int, list[np.ndarray]] = {}

    def most(self, agent: Sequence[int]) -> np.ndarray:
        """``most(agent)[g]``: the most detections a guard starting on g scores against
        ``agent`` (T + 1 nodes, the start first), for every g at once."""
        flat, starts, det = self.flat, self.starts, self.matrix
        future = np.zeros(len(starts), dtype=np.int16)  # at most T <= MAX_HORIZON detections
        for t in range(self.horizon - 1, -1, -1):
            future = np.maximum.reduceat((future + det[:, agent[t + 1]])[flat], starts)
        return future

    def steps(self, agent: Sequence[int], guard: int) -> list[bool]:
        """For each step 1..T, whether some node the guard can reach by then sees the walk."""
        reach = self._reach.get(guard)
        if reach is None:
            now = np.zeros(len(self.starts), dtype=bool)
            now[guard] = True
            reach = []
            for _ in range(self.horizon):  # moves are symmetric: who can step onto h
                now = np.logical_or.reduceat(now[self.flat], self.starts)
                reach.append(now)
            self._reach[guard] = reach
        det = self.matrix
        return [bool(det[reach[t - 1], agent[t]].any()) for t in range(1, self.horizon + 1)]


def _score(entry: tuple) -> float:
    return entry[0]
