"""The Monte-Carlo search against a team of k guards (docs/semantics.md "Several guards").

The tree plays the joint guard move as the game's play interface does: k guard *sub-plies* in
team order (``turn`` is GUARD + i while guard i moves, docs/mcts.md "Teams"). A node's ``guard``
is then the tuple of the guards' nodes; the edge into the agent-turn node after the last
sub-ply carries the step's detection (at most one, whoever sees the agent), inner edges carry
none. :class:`TeamSide` holds what the tree reads of the guard side in place of the one guard's
tables: each guard's detection rows and one-ply reach (shared by the guards of one kind), the
exact last step, the completion moves past the tree and the open-loop worst case of a fixed
agent walk. :class:`TeamRandomRollout` and :class:`TeamGreedyRollout` are the two rollout
policies with every guard moving.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any

from ..game import AGENT, GUARD
from ..game.protocol import GameProtocol
from .mcts_evaluators import GuardReplies
from .mcts_node import Node
from .mcts_streams import RandomStreams
from .mcts_tables import kind_can_hit
from .open_loop import WalkDetections


class TeamSide:
    """The guard side of a team game as the search tree reads it (see the module docstring)."""

    def __init__(self, game: GameProtocol) -> None:
        self.game = game
        self.size = game.team_size
        self.moves = game.moves
        self.kinds = game.guard_kinds
        #: ``detects[i][g][a]``: guard i on g detects an agent on a
        self.detects = game.guard_detect
        #: ``hits[i][g]``: bit set of agent nodes some move of guard i from g detects
        self.hits = tuple(kind_can_hit(game, c) for c in game.guard_kinds)
        self.last = GUARD + self.size - 1  # the turn of the last sub-ply

    def reach(self, guards: Sequence[int]) -> int:
        """Bit set of the agent nodes the team can detect with its next joint move."""
        bits = 0
        for hits, g in zip(self.hits, guards, strict=True):
            bits |= hits[g]
        return bits

    def detected(self, a: int, guards: Sequence[int]) -> int:
        """1 when some guard, on its node in ``guards``, detects an agent on ``a``."""
        for rows, g in zip(self.detects, guards, strict=True):
            if rows[g][a]:
                return 1
        return 0

    def can_detect(self, a: int, guards: Sequence[int], turn: int) -> int:
        """1 when the step under way is detected whatever the agent does from here: a guard
        that has moved (those before the mover at ``turn``) sees ``a``, or one still to move
        can reach a node that does (the exact value of the team's remaining sub-plies of a
        step, the agent's move made)."""
        i = turn - GUARD
        for j in range(self.size):
            if (self.detects[j][guards[j]][a] if j < i else (self.hits[j][guards[j]] >> a) & 1):
                return 1
        return 0

    def children(self, tree: Any, node: Node, option: int = -1,
                 last_option: int = -1) -> list[Node]:
        """The children of a guard sub-ply node: one per move of the mover, the next guard's
        sub-ply after it (``option``: the agent's commitment, kept), or after the last one the
        next step's agent-turn nodes (``last_option`` their commitment) with the step's
        detection on their edge."""
        t, turn, a, g, token = node.t, node.turn, node.agent, node.guard, node.token
        i = turn - GUARD
        new, before, after = tree.new_node, g[:i], g[i + 1:]
        if turn < self.last:
            return [new(t, turn + 1, a, (*before, h, *after), token, 0.0, None, option)
                    for h in self.moves[g[i]]]
        t += 1
        final = (tree.value(token),) * 2 if t == tree.T else None
        P, detected = tree.P, self.detected
        out = []
        for h in self.moves[g[i]]:
            guards = (*before, h)
            out.append(new(t, AGENT, a, guards, token, P if detected(a, guards) else 0.0, final,
                           last_option))
        return out

    def last_agent_value(self, tree: Any, a: int, guards: Sequence[int], token: Hashable) -> float:
        """The exact value of the last step from its agent-turn node (the solved tail)."""
        reach, value, advance, P = self.reach(guards), tree.value, tree.advance, tree.P
        return max(value(advance(token, b)) - (P if (reach >> b) & 1 else 0.0)
                   for b in self.moves[a])

    # ----------------------------------------------------------------- moves past the tree
    def greedy_move(self, tree: Any, turn: int, a: int, guards: Sequence[int],
                    token: Hashable) -> int:
        """One-ply greedy completion: the agent maximises reward minus the penalty of a
        detection the team can make at once; the mover detects when it can, else keeps to its
        first move."""
        if turn == AGENT:
            reach, value, advance, P = self.reach(guards), tree.value, tree.advance, tree.P
            return max(self.moves[a], key=lambda b: value(advance(token, b))
                       - (P if (reach >> b) & 1 else 0.0))
        i = turn - GUARD
        rows, moves = self.detects[i], self.moves[guards[i]]
        for h in moves:
            if rows[h][a]:
                return h
        return moves[0]

    def hide_and_seek_move(self, tree: Any, t: int, turn: int, a: int,
                           guards: Sequence[int]) -> int | None:
        """The mover's hide-and-seek move (the one-guard evasion tables of its kind) when it
        alone can detect the agent at every step still to come: the team can do no better
        whatever the agent does, so the move is optimal. None otherwise, for the agent, or
        when the tables are not used."""
        k = tree.T - t
        if turn == AGENT or k < 1:
            return None
        i = turn - GUARD
        tables = tree.evasion_tables(k, self.kinds[i])
        if tables is None:
            return None
        agent_first, guard_first = tables
        g = guards[i]
        if guard_first[k][a][g] < k:
            return None
        rows = self.detects[i]
        return max(self.moves[g], key=lambda h: rows[h][a] + agent_first[k - 1][a][h])

    def open_loop_value(self, tree: Any, agent: Sequence[int], guards: Sequence[int],
                        token: Hashable) -> float:
        """A proven lower bound on what the agent secures by walking ``agent`` (T + 1 nodes,
        the start first) whatever the team does: the path's reward minus P times an upper
        bound on the team's detections, the smaller of the sum of what each guard scores
        alone (one detection per step, so the team's are at most that) and the steps at which
        some guard can stand on a node that sees the agent."""
        if tree.walks is None:  # one per kind of guard
            tree.walks = {c: WalkDetections(self.moves, self.game.kind_detect_matrix[c], tree.T)
                          for c in sorted(set(self.kinds))}
        most = {c: walks.most(agent) for c, walks in tree.walks.items()}  # one pass per kind
        total, possible = 0, [False] * tree.T
        for c, g in zip(self.kinds, guards, strict=True):
            total += int(most[c][g])
            steps = tree.walks[c].steps(agent, g)
            possible = [p or s for p, s in zip(possible, steps, strict=True)]
        for v in agent[1:]:
            token = tree.advance(token, v)
        return tree.value(token) - tree.P * min(total, sum(possible))


# ----------------------------------------------------------------------- rollout policies
class TeamRandomRollout:
    """Uniformly random moves for the agent and every guard (the paper's rollouts)."""

    guard_epsilon = 1.0

    def __init__(self, game: GameProtocol, streams: RandomStreams, epsilon: float) -> None:
        self.T, self.P, self.k = game.horizon, game.penalty, game.team_size
        self.moves, self.detects = game.moves, game.guard_detect
        self.advance, self.value = game.reward.advance, game.reward.value
        self.streams = streams
        self.guard_replies = _replies(game)

    def evaluate(self, node: Node) -> float:
        T, k, moves, detects, advance = self.T, self.k, self.moves, self.detects, self.advance
        t, a, token, g = node.t, node.agent, node.token, list(node.guard)
        s = self.streams
        need = (1 + k) * (T - t + 1)
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        hits = 0
        first = 0 if node.turn == AGENT else node.turn - GUARD
        pending = node.turn != AGENT  # the sub-plies of the step under way come first
        while True:
            if pending:
                for j in range(first, k):
                    m = moves[g[j]]
                    g[j] = m[int(u[i] * len(m))]
                    i += 1
                hits += _seen(detects, g, a)
                t += 1
            if t >= T:
                break
            m = moves[a]
            a = m[int(u[i] * len(m))]
            i += 1
            token = advance(token, a)
            first, pending = 0, True
        s.ui = i
        return self.value(token) - self.P * hits


class TeamGreedyRollout:
    """:class:`~.mcts_evaluators.GreedyRolloutEvaluator` against a team: the agent draws among
    the moves no guard can detect at once (all when none is), with one second try for a move
    that leaves its reward token unchanged; each guard draws among its own detecting replies;
    each side moves uniformly instead with probability ``epsilon``."""

    def __init__(self, game: GameProtocol, streams: RandomStreams, epsilon: float) -> None:
        self.T, self.P, self.n, self.k = game.horizon, game.penalty, game.n, game.team_size
        self.moves, self.detects = game.moves, game.guard_detect
        self.advance, self.value = game.reward.advance, game.reward.value
        self.streams = streams
        self.guard_epsilon = epsilon
        self.guard_replies = _replies(game)
        self.hits = tuple(kind_can_hit(game, c) for c in game.guard_kinds)

    def safe(self, a: int, guards: Sequence[int]) -> tuple[int, ...]:
        """The agent's moves from a that no guard's next move can detect (all when none is)."""
        moves = self.moves[a]
        if self.P <= 0:
            return moves
        danger = 0
        for hits, g in zip(self.hits, guards, strict=True):
            danger |= hits[g]
        return tuple([b for b in moves if not (danger >> b) & 1]) or moves

    def evaluate(self, node: Node) -> float:
        T, k, n, eps = self.T, self.k, self.n, self.guard_epsilon
        moves, detects, advance = self.moves, self.detects, self.advance
        replies = self.guard_replies
        t, a, token, g = node.t, node.agent, node.token, list(node.guard)
        s = self.streams
        need = (3 + 2 * k) * (T - t + 1)
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        hits = 0
        first = 0 if node.turn == AGENT else node.turn - GUARD
        pending = node.turn != AGENT
        while True:
            if pending:
                for j in range(first, k):
                    gj = g[j]
                    m = replies[j][gj * n + a] if u[i] >= eps else moves[gj]
                    g[j] = m[int(u[i + 1] * len(m))]
                    i += 2
                hits += _seen(detects, g, a)
                t += 1
            if t >= T:
                break
            m = self.safe(a, g) if u[i] >= eps else moves[a]
            size = len(m)
            b = m[int(u[i + 1] * size)]
            new = advance(token, b)
            if new == token and size > 1:  # one second try for a move that changes the reward
                b = m[int(u[i + 2] * size)]
                new = advance(token, b)
            a, token = b, new
            i += 3
            first, pending = 0, True
        s.ui = i
        return self.value(token) - self.P * hits


def _seen(detects: Sequence[Sequence[bytes]], guards: Sequence[int], a: int) -> int:
    for rows, g in zip(detects, guards):  # noqa: B905 - the hot loop; lengths match
        if rows[g][a]:
            return 1
    return 0


def _replies(game: GameProtocol) -> tuple[GuardReplies, ...]:
    """One :class:`~.mcts_evaluators.GuardReplies` per guard, shared by guards of one kind."""
    by_kind = {c: GuardReplies(game, game.kind_detect[c]) for c in set(game.guard_kinds)}
    return tuple(by_kind[c] for c in game.guard_kinds)


#: Rollout policies against a team, by name (``MCTSOptions.rollout``).
TEAM_EVALUATORS: dict[str, type] = {"random": TeamRandomRollout, "greedy": TeamGreedyRollout}
