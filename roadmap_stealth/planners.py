"""Mission planners: how the agent of an online mission chooses its next move each step.

A planner is a small class registered by name in :data:`PLANNERS` (as solvers are in
:data:`roadmap_stealth.search.SOLVERS`); :func:`roadmap_stealth.online.simulate` makes one per
mission and asks :meth:`Planner.plan` every step, on the mission's game re-started at the true
positions (what the agent has seen counts as seen). The built-in ones: searches of the horizon-H
game (``minimax``, exact; ``mcts``), then one-step baselines that ignore the horizon:
``greedy`` (most new area next step, guard ignored), ``cautious`` (most new area among the
moves no guard reply detects; greedy when every move can be caught) and ``random`` (a
uniformly random move).

A new planner is a subclass with a ``name`` and a :meth:`~Planner.plan`, added with
:func:`register_planner`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar, NamedTuple

import numpy as np

from .game.protocol import GameProtocol
from .registry import Registry
from .search import check_tree, solve, solver_class
from .search.teams import detection_rows


class PlannedMove(NamedTuple):
    """The agent's next node, the planned game value (NaN for a baseline) and whether the
    search proved it optimal."""

    move: int
    value: float
    optimal: bool


class Planner:
    """A mission planner. ``options`` go to :func:`roadmap_stealth.search.solve` for searching
    planners (ignored by the baselines); ``rng`` is the mission's random stream; ``reuse``: keep
    what one step's search learnt for the next (planners that cannot ignore it)."""

    name: ClassVar[str]

    def __init__(self, options: Mapping[str, Any] | None, rng: np.random.Generator,
                 reuse: bool = False) -> None:
        self.options = dict(options or {})
        self.rng = rng
        self.reuse = reuse

    def check(self, game: GameProtocol) -> None:
        """Refuse, before step 1, a planner whose search could never finish."""

    def plan(self, game: GameProtocol) -> PlannedMove:
        raise NotImplementedError


#: Planners by name, built-in ones first (``config.PLANNER_NAMES``).
PLANNERS: Registry[type[Planner]] = Registry("planner", "planner")
#: Add a planner (a class decorator); the planner class registered under a name.
register_planner = PLANNERS.register
planner_class = PLANNERS.lookup


class SearchPlanner(Planner):
    """Plays the first move of the horizon-H game's answer by the solver ``name``."""

    def check(self, game: GameProtocol) -> None:
        options = self.options
        solver_class(self.name).check_team(getattr(game, "team_size", 1))  # before step 1
        check_tree(game, self.name, max_nodes=options.get("max_nodes"),
                   max_seconds=options.get("max_seconds"), iterations=options.get("iterations"))

    def solver_options(self) -> dict[str, Any]:
        """This step's options for ``solve``."""
        return dict(self.options)

    def plan(self, game: GameProtocol) -> PlannedMove:
        result = solve(game, self.name, **self.solver_options())
        self.searched(result)
        if result.interrupted:  # the solver caught Ctrl-C: the mission stops too
            raise KeyboardInterrupt
        return PlannedMove(result.agent_path[1], float(result.value), bool(result.optimal))

    def searched(self, result: Any) -> None:
        """Called with each step's search result (before an interrupt is passed on)."""


@register_planner
class MinimaxPlanner(SearchPlanner):
    name = "minimax"


@register_planner
class MCTSPlanner(SearchPlanner):
    """MCTS each step, seeded from the mission's stream (unless the options fix a seed); with
    ``reuse``, each search starts from the previous tree's statistics below the move played and
    the guard's reply."""

    name = "mcts"

    def __init__(self, options: Mapping[str, Any] | None, rng: np.random.Generator,
                 reuse: bool = False) -> None:
        super().__init__(options, rng, reuse)
        self.tree: Any = None  # the previous step's tree (reuse)

    def solver_options(self) -> dict[str, Any]:
        options = dict(self.options)
        if "seed" not in options:
            options["seed"] = int(self.rng.integers(2**31))
        if self.reuse:
            options.update(keep_tree=True, warm_start=self.tree)
        return options

    def searched(self, result: Any) -> None:
        if self.reuse:
            self.tree = result.tree


@register_planner
class GreedyPlanner(Planner):
    """The move that reveals the most new area next step, the guard ignored; the first in move
    order on ties (staying comes first)."""

    name = "greedy"

    def candidates(self, game: GameProtocol) -> tuple[int, ...]:
        return game.moves[game.agent_start]

    def plan(self, game: GameProtocol) -> PlannedMove:
        reward, token = game.reward, game.initial_token()
        now = reward.value(token)
        best = max(self.candidates(game),
                   key=lambda b: reward.value(reward.advance(token, b)) - now)
        return PlannedMove(best, math.nan, False)


@register_planner
class CautiousPlanner(GreedyPlanner):
    """Greedy among the moves no guard reply detects (no reply of any guard, against a team;
    among all when every move can be caught)."""

    name = "cautious"

    def candidates(self, game: GameProtocol) -> tuple[int, ...]:
        moves = game.moves[game.agent_start]
        guards = list(zip(detection_rows(game), game.guard_starts, strict=True))
        safe = tuple(b for b in moves if not any(
            rows[h][b] for rows, g in guards for h in game.moves[g]))
        return safe or moves


@register_planner
class RandomPlanner(Planner):
    """A uniformly random legal move, from the mission's random stream."""

    name = "random"

    def plan(self, game: GameProtocol) -> PlannedMove:
        moves = game.moves[game.agent_start]
        return PlannedMove(moves[int(self.rng.integers(len(moves)))], math.nan, False)
