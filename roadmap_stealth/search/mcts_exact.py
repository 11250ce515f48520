"""The exact slice of a time-budgeted Monte-Carlo search.

Under a time budget the search first gives a share of it (``MCTSOptions.exact_share``) to the
exact minimax solver, when the game's size estimate says the attempt can fit. On the 25 x 15
grids at T = 10 the pruned exact search answers most games in a fraction of a second, where
a second of Monte-Carlo search leaves the value 3-10% short of the optimum (the tree's proven
lower bound) in about a fifth of the games. A finished attempt is the answer, exact and
proven; an unfinished one still leaves a proven interval and a proven line (its first move
is worth at least the interval's lower end), which the Monte-Carlo search's read-out uses as
one more proven floor and ceiling (docs/mcts.md "The exact slice").
"""

from __future__ import annotations

from typing import Any

from ..game.protocol import GameProtocol
from .base import has_behaviours
from .limits import tree_size
from .minimax import MinimaxSolver
from .result import SolveResult
from .termination import Termination

#: Largest full game tree (brute-force nodes) an exact attempt of one second is made for. The
#: pruned search's time about doubles per step while the full tree grows about 16-fold (the
#: bundled 25 x 15 grid, T = 8-13: 0.2-5 s for 3.4e9-3.4e15 nodes), so the limit scales with
#: the fourth power of the slice's seconds; it lets attempts through up to about four times
#: what the bundled grid needs, because single games of one size differ up to 30-fold.
EXACT_ATTEMPT_NODES = 3 * 10**15


def attempt_fits(game: GameProtocol, seconds: float) -> bool:
    """The game is small enough that an exact search of ``seconds`` may finish
    (:data:`EXACT_ATTEMPT_NODES`)."""
    limit = EXACT_ATTEMPT_NODES * seconds**4
    if limit < 1:
        return False
    nodes, exact = tree_size(game, cap=int(limit) + 1)
    return exact and nodes <= limit


def exact_slice(game: GameProtocol, share: float, termination: Termination,
                policy: bool) -> SolveResult | None:
    """The exact minimax solver's answer within ``share`` of the time ``termination`` has
    left (and within its node budget), or None when no attempt is made: no time budget, no
    share, a game with guard behaviours (a chance game), or one too large to fit
    (:func:`attempt_fits`). ``policy``: also the second moves (the minimax solver's policy)."""
    if share <= 0 or termination.max_seconds is None or has_behaviours(game):
        return None
    seconds = share * termination.remaining()
    if seconds <= 0 or not attempt_fits(game, seconds):
        return None
    budget = Termination(max_nodes=termination.max_nodes, max_seconds=seconds,
                         clock=termination.clock)
    return MinimaxSolver(game, policy=policy).solve(budget)


def exact_stats(exact: SolveResult) -> dict[str, Any]:
    """What the result's ``stats["exact"]`` says of an attempt: whether it finished, its
    seconds and nodes, and its proven interval."""
    return {"solved": bool(exact.optimal), "seconds": exact.seconds, "nodes": exact.nodes,
            "value_lower": exact.value_lower, "value_upper": exact.value_upper}
