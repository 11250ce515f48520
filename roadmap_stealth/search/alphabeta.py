"""Alpha-beta only (no problem-specific pruning): the paper's middle column.

Children are tried in the graph's order (``order="given"``) or in a seeded random order
(``order="random", seed=...``), as in the paper's 30-order spread.
"""

from __future__ import annotations

from .minimax import MinimaxSolver


class AlphaBetaSolver(MinimaxSolver):
    name = "alphabeta"
    rules = ("alphabeta",)
    default_rules = ("alphabeta",)
