"""The switches of the Monte-Carlo search (:mod:`.mcts_tree`); each improvement over the paper's
Algorithms 2-4 can be turned off (the first five are the ``prune=`` names, :data:`RULES`):

``backup``
    proven bounds backed up the tree (score-bounded MCTS, Cazenave & Saffidine 2010; the
    MCTS-solver of Winands et al. 2008 is the special case of proven values): every node keeps an
    interval [lo, hi] that surely holds its minimax value; a parent's interval is recomputed from
    its children's after each iteration, so proofs travel up.
``window``
    the alpha-beta window of the ancestors' intervals restricts selection: a child whose interval
    cannot reach into the window is not explored (its bounds stay valid, they are just not needed).
``sibling``
    the paper's Theorems 1-2: a child whose best case cannot beat a sibling's worst case is pruned.
``reach`` / ``evasion``
    the game's tighter admissible bounds (reward still collectable within the remaining moves;
    detections the guard can force whatever the agent does). Off: the paper's bounds.
``transpositions``
    nodes are shared by (time, mover, agent node, guard node, reward token); values are kept
    relative to the node (past detections excluded) so sharing is exact.
``tail``
    the last ``tail`` plies are solved exactly when a node is created (an MCTS-minimax hybrid,
    Baier & Winands 2013): with ``tail=2`` the agent's last move and the guard's last reply.
``rollout``
    the rollout policy by name, :data:`.mcts_evaluators.EVALUATORS`: ``random`` (the paper) or
    ``greedy`` (with a fraction ``epsilon`` of the moves uniform).
``exact_share``
    under a time budget, this share of it first goes to the exact minimax solver when the
    game's size says it may fit (:mod:`.mcts_exact`): a finished attempt is the answer, an
    unfinished one's proven interval and line bound the Monte-Carlo search's answer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import MACRO_CHOICES
from ..errors import SolverError
from .mcts_evaluators import ROLLOUTS

#: Pruning rules (``prune=`` names).
RULES = ("sibling", "backup", "window", "reach", "evasion")


@dataclass(frozen=True)
class MCTSOptions:
    """Switches of the search. ``MCTSOptions.paper()`` is the paper's plain version."""

    c: float | None = None
    """Exploration constant in ``mean +- c * sqrt(2 ln N / n)``; None: ``c_scale`` times the
    root's value range (its upper bound minus its lower bound)."""
    c_scale: float = 0.1
    prune: frozenset[str] = field(default_factory=lambda: frozenset(RULES))
    transpositions: bool = True
    tail: int = 2
    rollout: str = "greedy"
    epsilon: float = 0.2
    order: str = "given"
    """Base order of a node's children: the game's (``given``) or shuffled (``random``)."""
    ordering: bool = True
    """Try unvisited children most-promising-bound first (off: in base order, as the paper)."""
    exact_share: float = 0.5
    """Share of a time budget first given to the exact solver (:mod:`.mcts_exact`); 0: none.
    Without a time budget no exact attempt is made."""
    macro: int = 0
    """Macro-actions: at each free agent node, also offer walks to the ``macro`` nearest
    waypoints (rooms and doors of :mod:`.macro`); 0: primitive moves only."""
    macro_spacing: int | None = None
    """Hops between room waypoints (None: :func:`.macro.default_spacing` of the horizon)."""
    macro_fine_steps: int | None = None
    """Variable resolution (with ``macro``): free agent nodes at time ``macro_fine_steps`` or
    later offer only their options (coarser steps far ahead), until those are exhausted (then
    the primitive moves are added); None: primitive moves at every free node."""
    macro_choice: str = "reveal"
    """Which ``macro`` waypoints a free agent node offers: ``reveal``, those whose walk reveals
    the most unseen reward per hop from the node's seen set; ``nearest``, the nearest by
    hops (the first version, which committed the agent to nearby rooms whatever they hold)."""

    def __post_init__(self) -> None:
        unknown = set(self.prune) - set(RULES)
        if unknown:
            raise SolverError(
                f"mcts: unknown pruning rule(s) {', '.join(sorted(unknown))}; "
                f"this solver knows: {', '.join(RULES)}"
            )
        if self.rollout not in ROLLOUTS:
            raise SolverError(
                f"mcts: unknown rollout policy {self.rollout!r}; choose from {', '.join(ROLLOUTS)}"
            )
        if self.macro_choice not in MACRO_CHOICES:
            raise SolverError(f"mcts: unknown macro choice {self.macro_choice!r}; choose from "
                              f"{', '.join(MACRO_CHOICES)}")
        if self.order not in ("given", "random"):
            raise SolverError(f"mcts: unknown child order {self.order!r}; choose given or random")
        if self.tail not in (0, 1, 2):
            raise SolverError(f"mcts: tail must be 0, 1 or 2 exact plies, got {self.tail!r}")
        if self.c is not None and not (math.isfinite(self.c) and self.c >= 0):
            raise SolverError(f"mcts: exploration constant c must be finite and >= 0, got {self.c}")
        if not (math.isfinite(self.c_scale) and self.c_scale >= 0):
            raise SolverError(f"mcts: c_scale must be finite and >= 0, got {self.c_scale}")
        if not (isinstance(self.exact_share, int | float) and 0.0 <= self.exact_share < 1.0):
            raise SolverError(f"mcts: exact_share must lie in [0, 1), got {self.exact_share!r}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise SolverError(f"mcts: epsilon must lie in [0, 1], got {self.epsilon}")
        for name, least in (("macro", 0), ("macro_spacing", 1), ("macro_fine_steps", 1)):
            v = getattr(self, name)
            if v is None and name != "macro":
                continue
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < least:
                raise SolverError(f"mcts: {name} must be an integer >= {least}, got {v!r}")

    @classmethod
    def paper(cls, c: float | None = None) -> MCTSOptions:
        """The paper's Algorithms 2-4: random rollouts and child order, paper bounds, Theorems 1-2
        on siblings only, no transpositions, no exact tail."""
        return cls(c=c, prune=frozenset({"sibling"}), transpositions=False, tail=0,
                   rollout="random", order="random", ordering=False, exact_share=0.0)

    @classmethod
    def uct(cls, c: float | None = None) -> MCTSOptions:
        """Textbook UCT: no pruning at all (for comparisons)."""
        return cls(c=c, prune=frozenset(), transpositions=False, tail=0, rollout="random",
                   order="random", ordering=False, exact_share=0.0)
