"""The stealth game: state, moves, detections, rewards, and the bounds pruning relies on.

Semantics are docs/semantics.md: each step the agent moves, then the guard; after the guard's move
the agent is detected when it is in the guard's visibility region (guard's range) or on the
guard's node; detections count at steps 1..T; value = reward of the agent's path (default: area
of the union of its visibility polygons at a_0..a_T) - P * detections.

The game (:mod:`.core`) knows no geometry; :mod:`.build` builds it from a floor plan and a
roadmap. The interface every solver uses is :class:`GameProtocol` (OpenSpiel-like, but plain
tuples for speed)::

    game = StealthGame(graph, detect, agent, guard, horizon, penalty,
                       visibility=PolygonCover(polys))
    game = build_game(plan, graph, agent=(x, y), guard=(x, y), horizon=T, penalty=P,
                      options=GameOptions(agent_range=5.0))   # the one way in from a plan
    other = game.with_starts(agent=node, guard=node, visited=(...))  # shares every table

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
``game.balls[k][v]`` (nodes within k moves of v), ``game.agent_start``, ``game.guard_start``,
``game.positions[v]``, ``game.build_info`` (a :class:`BuildInfo`: snaps, estimate, stage times,
notes; None for a game made from tables). These names are stable; :class:`GameProtocol` lists
every one a solver, a mission or a sweep uses.

Against several guards (:mod:`.team`, docs/semantics.md "Several guards") the game is a
:class:`TeamGame`: ``state.guard`` is a tuple of nodes, the joint guard move is played as one
sub-move per guard (``state.turn == GUARD + i`` while guard i moves), ``game.guard_starts``,
``game.guard_detect[i][g][a]`` and ``game.guard_kinds`` replace ``guard_start`` and ``detect``::

    team = TeamGame(graph, detect, agent, [g1, g2], horizon, penalty, visibility=...)
    team = build_game(plan, graph, agent=(x, y), guard=[(x1, y1), (x2, y2)], horizon=T,
                      penalty=P, options=GameOptions(guard_range=(5.0, 8.0)))  # or one range
"""

from .arrangement import Arrangement
from .build import BuildBudget, GameOptions, build_game, snap_point
from .core import (
    AGENT,
    GUARD,
    BuildInfo,
    Snap,
    State,
    StealthGame,
    VisibilityCover,
    hop_distances,
)
from .instances import grid_game, random_graph_game
from .protocol import GameProtocol, TeamGameProtocol
from .regions import PolygonCover, build_arrangement
from .rewards import ExplorationReward, GoalReward, RewardModel
from .team import TeamGame

__all__ = [
    "AGENT",
    "GUARD",
    "Arrangement",
    "BuildBudget",
    "BuildInfo",
    "ExplorationReward",
    "GameOptions",
    "GameProtocol",
    "GoalReward",
    "RewardModel",
    "PolygonCover",
    "Snap",
    "State",
    "StealthGame",
    "TeamGame",
    "TeamGameProtocol",
    "build_arrangement",
    "build_game",
    "grid_game",
    "hop_distances",
    "random_graph_game",
    "VisibilityCover",
    "snap_point",
]
