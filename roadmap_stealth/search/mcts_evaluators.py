"""Leaf evaluators of the Monte-Carlo search: rollout policies behind one small interface.

As OpenSpiel's ``Evaluator`` (``algorithms/mcts.py``), an evaluator turns a freshly reached
leaf into a value; here a node (not a game state) and one number, the agent's future-relative
value (final reward minus P times the detections still to come), since the game is zero-sum.
Policies are chosen by name from :data:`EVALUATORS`:

``random``
    the paper's uniformly random play of both sides to the horizon;
``greedy``
    the agent prefers moves the guard cannot punish at once and that change its reward token,
    the guard prefers moves that detect; a fraction ``epsilon`` of the moves stays uniform.

Every evaluator draws from the tree's :class:`~.mcts_streams.RandomStreams`, so a seed fixes
every rollout.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from ..game import GUARD
from ..game.protocol import GameProtocol
from .mcts_node import Node
from .mcts_streams import RandomStreams
from .mcts_tables import can_hit, pick_tables


class Evaluator(Protocol):
    """What the tree asks of a rollout policy."""

    #: Share of the guard's moves a walk past the tree (a committed macro-action) draws
    #: uniformly; the rest answer by :attr:`guard_replies` (1.0: always uniform).
    guard_epsilon: float
    guard_replies: GuardReplies

    def evaluate(self, node: Node) -> float:
        """The future-relative value of one play from ``node`` to the horizon."""
        ...


class GuardReplies(dict):
    """Guard moves from g that detect an agent on a (all of g's moves when none does), keyed
    ``g * n + a`` and computed at the first lookup: ``replies[g * n + a]``. ``detect``: the
    guard's detection rows (default: the one-guard game's)."""

    def __init__(self, game: GameProtocol, detect: Sequence[bytes] | None = None) -> None:
        super().__init__()
        self.n, self.moves = game.n, game.moves
        self.detect = game.detect if detect is None else detect

    def __missing__(self, key: int) -> tuple[int, ...]:
        g, a = divmod(key, self.n)
        rows = self.detect
        out = tuple([h for h in self.moves[g] if rows[h][a]]) or self.moves[g]
        self[key] = out
        return out


class SafeMoves(dict):
    """Agent moves from a that no guard reply from g can detect (all of a's moves when none
    is), keyed ``a * n + g`` and computed at the first lookup."""

    def __init__(self, game: GameProtocol) -> None:
        super().__init__()
        self.n, self.moves, self.P = game.n, game.moves, game.penalty
        self.can_hit = can_hit(game)

    def __missing__(self, key: int) -> tuple[int, ...]:
        a, g = divmod(key, self.n)
        danger = self.can_hit[g] if self.P > 0 else 0
        out = tuple(b for b in self.moves[a] if not (danger >> b) & 1) or self.moves[a]
        self[key] = out
        return out


class RandomRolloutEvaluator:
    """Uniformly random moves for both sides (the paper's rollouts). On graphs whose pick
    tables fit (:func:`~.mcts_tables.pick_tables`) a move costs two subscripts of an integer
    stream; otherwise it scales a uniform float by the move list's length."""

    guard_epsilon = 1.0

    def __init__(self, game: GameProtocol, streams: RandomStreams, epsilon: float) -> None:
        self.T, self.P = game.horizon, game.penalty
        self.moves, self.detect = game.moves, game.detect
        self.advance, self.value = game.reward.advance, game.reward.value
        self.streams = streams
        self.guard_replies = GuardReplies(game)
        tables = pick_tables(game)
        self.pick_width, self.pick = tables or (0, None)
        self.evaluate = self._float_rollout if self.pick is None else self._pick_rollout

    def _pick_rollout(self, node: Node) -> float:
        T, pick, detect, advance = self.T, self.pick, self.detect, self.advance
        t, a, g, token = node.t, node.agent, node.guard, node.token
        s = self.streams
        need = 2 * (T - t)
        if s.ri + need > len(s.ints):
            s.refill_ints(need, self.pick_width)
        r, i = s.ints, s.ri
        hits = 0
        if node.turn == GUARD:
            g = pick[g][r[i]]
            i += 1
            hits += detect[g][a]
            t += 1
        for _ in range(T - t):
            a = pick[a][r[i]]
            token = advance(token, a)
            g = pick[g][r[i + 1]]
            i += 2
            hits += detect[g][a]
        s.ri = i
        return self.value(token) - self.P * hits

    def _float_rollout(self, node: Node) -> float:
        T = self.T
        moves, detect, advance = self.moves, self.detect, self.advance
        s = self.streams
        if s.ui + 2 * T + 2 > len(s.uniforms):
            s.refill(2 * T + 2)
        u, i = s.uniforms, s.ui
        t, a, g, token = node.t, node.agent, node.guard, node.token
        hits = 0
        if node.turn == GUARD:
            m = moves[g]
            g = m[int(u[i] * len(m))]
            i += 1
            hits += detect[g][a]
            t += 1
        while t < T:
            m = moves[a]
            a = m[int(u[i] * len(m))]
            token = advance(token, a)
            m = moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        s.ui = i
        return self.value(token) - self.P * hits


class GreedyRolloutEvaluator:
    """The agent draws among its safe moves (:class:`SafeMoves`), with one second try when the
    first leaves its reward token unchanged; the guard draws among its detecting replies
    (:class:`GuardReplies`); each side moves uniformly instead with probability ``epsilon``."""

    def __init__(self, game: GameProtocol, streams: RandomStreams, epsilon: float) -> None:
        self.T, self.P, self.n = game.horizon, game.penalty, game.n
        self.moves, self.detect = game.moves, game.detect
        self.advance, self.value = game.reward.advance, game.reward.value
        self.streams = streams
        self.guard_epsilon = epsilon
        self.guard_replies = GuardReplies(game)
        self.safe_moves = SafeMoves(game)

    def evaluate(self, node: Node) -> float:
        T, P, eps, n = self.T, self.P, self.guard_epsilon, self.n
        moves, detect, advance = self.moves, self.detect, self.advance
        hitting, safe = self.guard_replies, self.safe_moves
        t, a, g, token = node.t, node.agent, node.guard, node.token
        s = self.streams
        need = 5 * (T - t) + 2  # 3 draws per agent move, 2 per guard move
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        hits = 0
        if node.turn == GUARD:  # the pending guard move, then whole steps
            m = hitting[g * n + a] if u[i] >= eps else moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        for _ in range(T - t):
            m = safe[a * n + g] if u[i] >= eps else moves[a]
            k = len(m)
            b = m[int(u[i + 1] * k)]
            new = advance(token, b)
            if new == token and k > 1:  # one second try for a move that changes the reward
                b = m[int(u[i + 2] * k)]
                new = advance(token, b)
            a, token = b, new
            m = hitting[g * n + a] if u[i + 3] >= eps else moves[g]
            g = m[int(u[i + 4] * len(m))]
            i += 5
            hits += detect[g][a]
        s.ui = i
        return self.value(token) - P * hits


#: Rollout policies by name (``MCTSOptions.rollout``).
EVALUATORS: dict[str, type] = {"random": RandomRolloutEvaluator,
                               "greedy": GreedyRolloutEvaluator}
ROLLOUTS = tuple(EVALUATORS)


def make_evaluator(name: str, game: GameProtocol, streams: RandomStreams,
                   epsilon: float) -> Evaluator:
    """The rollout policy ``name`` of :data:`EVALUATORS` over ``game``, drawing from ``streams``."""
    return EVALUATORS[name](game, streams, epsilon)
