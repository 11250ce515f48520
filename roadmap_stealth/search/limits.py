"""Estimates before work: how big a search is, whether it can finish, and how to say so.

Every exact solver creates nodes of the same game tree; its full size (what brute force
creates) is an exact integer from walk counts (:mod:`.counting`). ``check_tree(game, method,
budgeted)`` turns it into a decision *before* the search starts, so Python callers and the
command line get the same refusal: brute force over more than :data:`BRUTEFORCE_LIMIT` nodes and
alpha-beta alone over more than :data:`ALPHABETA_LIMIT` (it creates at least about the square
root of the tree) cannot finish and are refused unless a budget is given, and so is any exact
search of a tree above :data:`EXACT_LIMIT` (10^28 nodes: the pruned search takes a minute at
4e21 on the benchmark grid and about doubles per step); very large trees get a note.
Counts are printed with :func:`format_count`, which never converts to float (a 10^500-node
tree overflows a float).
"""

from __future__ import annotations

import math
from typing import Any

from ..config import MCTS_DEFAULT_ITERATIONS
from ..errors import SolverError

#: Brute force creates every node, so a larger tree is refused unless a budget is given.
BRUTEFORCE_LIMIT = 10**9
#: alpha-beta alone creates at least about the square root of the tree: refused beyond this.
ALPHABETA_LIMIT = BRUTEFORCE_LIMIT**2
#: Tree size above which an unbudgeted alpha-beta search gets a note.
ALPHABETA_NOTE = 10**12
#: Tree size above which an unbudgeted search by any other method gets a note.
LARGE_TREE = 10**16
#: An unbudgeted exact search of a larger tree is refused: the pruned search takes about a minute
#: at 4e21 nodes (T = 18 on the 25 x 15 benchmark grid) and about doubles per step, so 10^28 is
#: hours to days. A time budget runs it anyway (still exact if it completes).
EXACT_LIMIT = 10**28
#: Counting stops once the tree is known to exceed this (nothing above it changes a decision).
COUNT_CAP = 10**40
#: MCTS work (iterations x 2T tree levels) refused without a time budget beyond this (days at
#: the order of 10^6 node visits per second of this implementation), a note beyond MCTS_NOTE.
MCTS_LIMIT = 10**12
MCTS_NOTE = 10**9
#: Longest online mission (each step replans; the log keeps a polygon per step).
MAX_MISSION_STEPS = 100_000


def format_count(n: int) -> str:
    """``n`` as ``1.23e+45`` (three significant digits) for any size, without float overflow;
    below a million as the plain integer."""
    n = int(n)
    if n < 10**6:
        return str(n)
    exponent = int((n.bit_length() - 1) * math.log10(2))
    while 10**exponent > n:
        exponent -= 1
    while 10 ** (exponent + 1) <= n:
        exponent += 1
    mantissa = (n * 100 + 10**exponent // 2) // 10**exponent  # 100..1000, rounded
    if mantissa >= 1000:
        mantissa, exponent = mantissa // 10, exponent + 1
    return f"{mantissa // 100}.{mantissa % 100:02d}e+{exponent:02d}"


def tree_size(game: Any, cap: int = COUNT_CAP) -> tuple[int, bool]:
    """(nodes, exact): the full game tree's size below the root, or a lower bound above
    ``cap`` (``exact`` False) once the count passes it, so long horizons stay cheap. Against a
    team every guard's sub-move is a level of its own (:mod:`.counting`)."""
    T = game.horizon
    moves = game.moves
    agent = {game.agent_start: 1}
    guards = [{g: 1} for g in game.guard_starts]
    walks_agent, walks_guards = 1, [1] * len(guards)
    total = 0
    for _ in range(T):
        agent, walks_agent = _step(moves, agent)
        total += walks_agent * math.prod(walks_guards)  # after the agent's move
        for i, guard in enumerate(guards):
            guards[i], walks_guards[i] = _step(moves, guard)
            total += walks_agent * math.prod(walks_guards)  # after guard i's reply
        if total > cap:
            return total, False
    return total, True


def _step(moves: Any, counts: dict[int, int]) -> tuple[dict[int, int], int]:
    """Walk counts one move further, and their sum."""
    nxt: dict[int, int] = {}
    for v, c in counts.items():
        for w in moves[v]:
            nxt[w] = nxt.get(w, 0) + c
    return nxt, sum(nxt.values())


def describe_size(nodes: int, exact: bool) -> str:
    return format_count(nodes) if exact else f"more than {format_count(nodes)}"


def check_tree(game: Any, method: str, *, max_nodes: int | None = None,
               max_seconds: float | None = None, iterations: int | None = None) -> str | None:
    """Refuse (SolverError with the estimate) a search that cannot finish within its budget;
    return a note for one that may take long, else None. A time budget always bounds it; a node
    budget above :data:`BRUTEFORCE_LIMIT` counts as none. MCTS is judged by its work,
    ``iterations`` (None: its default) times the tree's 2T levels."""
    if max_seconds is not None or (max_nodes is not None and max_nodes <= BRUTEFORCE_LIMIT):
        return None
    if method == "mcts":
        return _check_mcts(game, iterations)
    nodes, exact = tree_size(game)
    size = describe_size(nodes, exact)
    feasible = (f"give a time budget (`max_seconds`) or a node budget of at most "
                f"{format_count(BRUTEFORCE_LIMIT)} (`max_nodes`) to run it anyway")
    if method == "bruteforce" and nodes > BRUTEFORCE_LIMIT:
        raise SolverError(
            f"estimate: brute force would create {size} nodes"
            f"{' (exact count)' if exact else ''}, more than "
            f"{format_count(BRUTEFORCE_LIMIT)}, and would not finish; {feasible}, or use the "
            "minimax method", "method")
    if method == "alphabeta" and nodes > ALPHABETA_LIMIT:
        raise SolverError(
            f"estimate: the full tree has {size} nodes and alpha-beta alone creates at least "
            f"about its square root, more than {format_count(BRUTEFORCE_LIMIT)}: it would not "
            f"finish; {feasible}, or use the minimax method", "method")
    if not exact or nodes > EXACT_LIMIT:
        raise SolverError(
            f"estimate: the full game tree has {size} nodes, more than "
            f"{format_count(EXACT_LIMIT)}; even with pruning an exact search of a tree this size "
            f"would take hours or more; {feasible} (the answer is still exact if "
            "the search completes within it)", "method")
    if nodes > (ALPHABETA_NOTE if method == "alphabeta" else LARGE_TREE):
        return (f"estimate up front: the full game tree has {size} nodes; pruning usually cuts "
                "it by orders of magnitude, but this may take long: a time budget bounds it, "
                "Ctrl-C returns the best answer so far")
    return None


def _check_mcts(game: Any, iterations: int | None) -> str | None:
    if iterations is None:
        iterations = MCTS_DEFAULT_ITERATIONS
    if isinstance(iterations, bool) or not isinstance(iterations, int):
        return None  # the solver refuses it with its own message
    work = iterations * 2 * game.horizon
    if work > MCTS_LIMIT:
        raise SolverError(
            f"estimate: {format_count(iterations)} iterations over {2 * game.horizon} tree "
            f"levels is up to {format_count(work)} node visits, more than "
            f"{format_count(MCTS_LIMIT)} (days): it would not finish; give a time budget "
            "(`max_seconds`) to run it anyway, or fewer `iterations`", "iterations")
    if work > MCTS_NOTE:
        return (f"estimate up front: up to {format_count(work)} node visits "
                f"({format_count(iterations)} iterations x {2 * game.horizon} levels); this may "
                "take long: a time budget bounds it, Ctrl-C returns the best answer so far")
    return None


def check_mission(steps: Any) -> None:
    """Refuse a mission longer than :data:`MAX_MISSION_STEPS` before any work."""
    if isinstance(steps, int) and not isinstance(steps, bool) and steps > MAX_MISSION_STEPS:
        raise SolverError(f"a mission of {format_count(steps)} steps is above the limit of "
                          f"{MAX_MISSION_STEPS:,} (each step replans)", "steps")
