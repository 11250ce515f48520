"""Exact values of the agent's first moves, through the T - 1 sub-games.

After the agent's first move a1 and the guard's reply g1, the rest of the game is the same game
of horizon T - 1 from (a1, g1) with a0 already visited; so ``value(a1) = min over g1 of
[-P * detect(g1, a1) + V(sub-game)]``, and the game's value is the best a1's. Used as the
reference MCTS is judged against and by the online "minimax" guard.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ..errors import GameError
from . import solve

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol


def reply_value(game: GameProtocol, agent_move: int, guard_move: int | Sequence[int],
                method: str = "minimax", **budget: Any) -> float:
    """Value of the game when the agent's first move is ``agent_move`` (a node index) and the
    guard answers ``guard_move`` (against a team: the joint reply, one node per guard); the
    sub-game is solved by ``method`` (an exact solver) within ``budget`` (``max_seconds``,
    ``max_nodes``; none: exactly)."""
    T, P = game.horizon, game.penalty
    team = getattr(game, "team_size", 1) > 1
    now = -P * (game.detected(agent_move, guard_move) if team
                else game.detect[guard_move][agent_move])
    if T == 1:
        return now + game.reward.value(game.reward.advance(game.initial_token(), agent_move))
    ids = game.node_ids
    guard = [ids[g] for g in guard_move] if team else ids[guard_move]
    sub = game.with_starts(ids[agent_move], guard, horizon=T - 1,
                           visited=[ids[v] for v in (game.agent_start, *game.visited)])
    result = solve(sub, method, **budget)
    if result.interrupted:  # the solver caught Ctrl-C: so does the caller
        raise KeyboardInterrupt
    return now + result.value


def best_reply(game: GameProtocol, agent_move: int, method: str = "minimax", *,
               max_seconds: float | None = None, max_nodes: int | None = None) -> int:
    """The guard's optimal answer to ``agent_move`` (the first in move order on ties); a budget
    is shared by the replies' sub-games (then the answer is the best found within it)."""
    best, best_value = None, math.inf
    replies = game.moves[game.guard_start]
    budget: dict[str, Any] = {}
    if max_seconds is not None:
        budget["max_seconds"] = max_seconds / max(1, len(replies))
    if max_nodes is not None:
        budget["max_nodes"] = max_nodes // max(1, len(replies))
    for h in replies:
        value = reply_value(game, agent_move, h, method, **budget)
        if value < best_value - 1e-9 * max(1.0, abs(value)):
            best, best_value = h, value
    if best is None:
        raise GameError("the guard has no legal move")
    return best


def first_move_values(game: GameProtocol, method: str = "minimax") -> dict[int, float]:
    """Exact value of each agent first move (node index -> value); their maximum is the game's
    value."""
    return {a1: float(min(reply_value(game, a1, g1, method)
                          for g1 in game.moves[game.guard_start]))
            for a1 in game.moves[game.agent_start]}
