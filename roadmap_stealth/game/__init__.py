"""The stealth game: state, moves, detections, rewards, and the bounds pruning relies on.

Semantics are ARCHITECTURE.md's "The game, precisely": each step the agent moves, then the guard;
after the guard's move the agent is detected when it is in the guard's visibility region (guard's
range) or on the guard's node; detections count at steps 1..T; value = reward of the agent's path
(default: area of the union of its visibility polygons at a_0..a_T) - P * detections.

Interface every solver uses (OpenSpiel-like, but plain tuples for speed)::

    game = StealthGame(graph, detect, agent, guard, horizon, penalty, visibility=polys)
    game = StealthGame.from_plan(plan, graph, agent=(x, y), guard=(x, y), horizon=T, penalty=P)

    s = game.initial_state()        # State(t, turn, agent, guard, token, detections)
    game.current_player(s)          # AGENT (0) or GUARD (1); the agent moves first each step
    game.legal_moves(s)             # tuple of node ids (the mover's own node first when staying)
    s2 = game.apply(s, move)        # new State; GUARD moves add this step's detection
    game.is_terminal(s)             # t == T and the agent is to move
    game.returns(s)                 # reward so far - P * detections so far (= value at terminal)
    game.bounds(s)                  # admissible (lower, upper) bounds on the final value
    game.steps_left(s)              # agent moves still to come

Raw tables for fast solvers: ``game.n``, ``game.horizon``, ``game.penalty``,
``game.initial_token()`` (reward token at t = 0, previously ``visited`` nodes included),
``game.moves[v]`` (tuple of successors of v), ``game.detect[g][a]`` (0/1), ``game.reward`` (a
:class:`RewardModel`: ``initial``, ``advance``, ``value``, ``gain_bound``, ``transfer_bound``),
``game.forced_detections(k, a, g, turn)`` (detections the guard can force in k steps),
``game.agent_start``, ``game.guard_start``, ``game.positions[v]``, ``game.snaps``.
These names are stable.
"""

from .core import AGENT, GUARD, Snap, State, StealthGame
from .instances import grid_game, random_graph_game
from .regions import Arrangement, build_arrangement
from .rewards import ExplorationReward, GoalReward, RewardModel

__all__ = [
    "AGENT",
    "GUARD",
    "Arrangement",
    "ExplorationReward",
    "GoalReward",
    "RewardModel",
    "Snap",
    "State",
    "StealthGame",
    "build_arrangement",
    "grid_game",
    "random_graph_game",
]
