"""Solvers for the stealth game, behind one interface (OMPL-style).

``solve(game, method="minimax", prune=None, order="given", seed=None, max_nodes=None,
max_seconds=None, **options) -> SolveResult``; or build a solver object yourself:
``SOLVERS[name](game, **options).solve(Termination(...))``.

``SOLVERS`` maps a method name to ``"module:Class"`` (imported on first use: a
method's dependencies load only when it is asked for) or directly to a class.
:func:`register_solver` adds one. Before any search starts, :func:`solve` checks the tree
size (:mod:`.limits`): an unbudgeted brute-force or alpha-beta search that cannot finish is
refused with the estimate, and a very large one gets a note in ``result.stats["notes"]``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ..errors import SolverError
from .base import Solver, has_behaviours
from .counting import bruteforce_nodes
from .limits import check_tree, format_count
from .minimax import RULES
from .result import SolveResult
from .termination import Termination

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol

SOLVERS: dict[str, Any] = {
    "bruteforce": "roadmap_stealth.search.bruteforce:BruteForceSolver",
    "alphabeta": "roadmap_stealth.search.alphabeta:AlphaBetaSolver",
    "minimax": "roadmap_stealth.search.minimax:MinimaxSolver",
    "mcts": "roadmap_stealth.search.mcts:MCTSSolver",
    "expectimax": "roadmap_stealth.search.expectimax:ExpectimaxSolver",
}


def register_solver(name: str, target: Any) -> None:
    """Add a solver: a Solver subclass or a lazy ``"module:Class"`` path."""
    SOLVERS[name] = target


def solver_class(method: str) -> type[Solver]:
    """The solver class registered as ``method`` (imports it on first use)."""
    if method not in SOLVERS:
        raise SolverError(f"unknown method {method!r}; choose from {', '.join(SOLVERS)}")
    target = SOLVERS[method]
    if isinstance(target, str):
        module_name, _, cls_name = target.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            raise SolverError(f"method {method!r} is not available in this installation") \
                from None
        target = getattr(module, cls_name)
        SOLVERS[method] = target
    return target


def solve(
    game: GameProtocol,
    method: str = "minimax",
    *,
    prune: Any = None,
    order: str | None = None,
    seed: int | None = None,
    max_nodes: int | None = None,
    max_seconds: float | None = None,
    **options: Any,
) -> SolveResult:
    """Solve ``game`` with ``method``; a budget makes the answer possibly non-optimal.

    ``order`` (``given`` or ``random``) is passed on only when set, so each solver (and each MCTS
    preset, the paper's random order included) keeps its own default otherwise. A search that
    cannot finish without a budget raises :class:`~roadmap_stealth.errors.SolverError` with the
    tree-size estimate (see :func:`.limits.check_tree`) before any work.
    """
    termination = Termination(max_nodes=max_nodes, max_seconds=max_seconds)
    cls = solver_class(exact_method(game, method))
    if order is not None:
        options["order"] = order
    solver = cls(game, prune=prune, seed=seed, **options)
    note = check_tree(game, method, max_nodes=max_nodes, max_seconds=max_seconds,
                      iterations=options.get("iterations"))
    termination.restart()
    result = solver.solve(termination)
    _report_area_model(game, result)
    if note:
        result.stats.setdefault("notes", []).append(note)
    return result


def exact_method(game: GameProtocol, method: str) -> str:
    """The method that runs for ``method``: ``minimax`` on a game with guard behaviours is
    exact expectimax."""
    return "expectimax" if method == "minimax" and has_behaviours(game) else method


def _report_area_model(game: GameProtocol, result: SolveResult) -> None:
    """Name the game's area model in the result; estimated areas never claim optimality."""
    model = getattr(game, "area_model", None)
    if model is None:
        return
    result.stats["area_model"] = model
    result.stats["area_error_bound"] = game.area_error_bound(result.agent_path)
    if model != "exact":
        result.optimal = False


__all__ = [
    "RULES",
    "SOLVERS",
    "SolveResult",
    "Solver",
    "Termination",
    "bruteforce_nodes",
    "check_tree",
    "exact_method",
    "format_count",
    "register_solver",
    "solve",
    "solver_class",
]
