"""Monte-Carlo tree search as a solver: same interface and result as the exact solvers.

``MCTSSolver(game, iterations=2000, c=None, seed=0, prune=None, ...).solve(termination)`` or
``solve(game, method="mcts", iterations=..., seed=..., max_seconds=...)``. The search itself is in
:mod:`roadmap_stealth.search.mcts_tree`; this module turns the tree into a
:class:`~roadmap_stealth.search.result.SolveResult`:

* the recommended first move (what a user should execute): a child proven best when there is
  one, else the most visited child among those not excluded by the bounds;
* ``value``: the search's *estimate* of the game value, clipped into the root's proven interval
  (exact when ``optimal``, i.e. when the interval has closed); ``value_lower``/``value_upper``
  (also in ``stats``): that interval (docs/mcts.md "MCTS-Solver"); ``stats["iterations"]``:
  iterations done;
* ``agent_path``/``guard_path``: the principal variation down the tree (best child at each level),
  completed past the tree's frontier by a one-ply greedy playout;
* ``policy``: the agent's recommended second move for each guard reply to the first move.

``nodes`` counts every tree node created, root excluded; with transpositions a node reached
again by another path is not created again.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

from ..config import MACRO_OPTIONS, MCTS_DEFAULT_ITERATIONS, MCTS_PRESETS
from ..errors import SolverError
from ..game import AGENT, GUARD
from ..game.protocol import GameProtocol
from .base import Solver, build_result, has_behaviours
from .mcts_chance import ChanceTree, check_chance_options
from .mcts_chance_readout import chance_result
from .mcts_exact import exact_slice, exact_stats
from .mcts_node import Node, clip
from .mcts_options import RULES, MCTSOptions
from .mcts_tree import SearchTree, greedy_move, open_loop_value
from .termination import Termination

#: Iterations run when neither ``iterations`` nor a termination budget is given.
DEFAULT_ITERATIONS = MCTS_DEFAULT_ITERATIONS
PRESETS = MCTS_PRESETS

__all__ = ["DEFAULT_ITERATIONS", "MCTSOptions", "MCTSSolver", "RULES", "SearchTree",
           "greedy_move", "run_iterations"]


class MCTSSolver(Solver):
    """Monte-Carlo tree search (the paper's Algorithms 2-4 and switchable improvements).

    ``warm_start``: the tree of the previous mission step's search (``result.tree``), whose
    node one step later (the move played and the guard's reply) seeds this search's visit
    statistics (subtree reuse; bounds are always this game's own); ``keep_tree``: put the tree
    in ``result.tree`` for that (off by default: a tree can be large).
    ``preset``: ``default`` (every improvement), ``paper`` (the paper's plain version), ``uct``
    (no pruning) or ``macro`` (the default plus macro-actions: ``macro=4`` options per free
    agent node); any option given explicitly overrides the preset. ``prune``: rule names from
    :data:`RULES`. ``iterations``: stop after this many iterations (the search also stops early
    once the root's value and a first move reaching it are proven). ``seed`` None means seed 0:
    runs are reproducible.
    """

    name = "mcts"
    rules = RULES
    default_rules = RULES
    supports_teams = True
    #: games with guard behaviours: a chance tree (:mod:`.mcts_chance`)
    supports_chance = True

    def __init__(
        self,
        game: GameProtocol,
        *,
        prune: Any = None,
        order: str | None = None,
        seed: int | None = None,
        policy: bool = True,
        iterations: int | None = None,
        c: float | None = None,
        preset: str = "default",
        warm_start: SearchTree | None = None,
        keep_tree: bool = False,
        **options: Any,
    ) -> None:
        if preset not in PRESETS:
            raise SolverError(f"mcts: unknown preset {preset!r}; choose from {', '.join(PRESETS)}")
        base = {"default": MCTSOptions(), "paper": MCTSOptions.paper(),
                "uct": MCTSOptions.uct(), "macro": MCTSOptions(macro=MACRO_OPTIONS)}[preset]
        fields = {f.name for f in dataclasses.fields(MCTSOptions)} - {"prune", "order", "c"}
        unknown = set(options) - fields
        if unknown:
            raise SolverError(f"mcts: unknown option(s) {', '.join(sorted(unknown))}")
        if prune is None:
            prune = [r for r in RULES if r in base.prune]
        super().__init__(game, prune=prune, seed=seed, policy=policy)
        if iterations is not None and (
            isinstance(iterations, bool) or int(iterations) != iterations or iterations < 1
        ):
            raise SolverError(f"mcts: iterations must be a positive integer, got {iterations!r}")
        changes = {k: v for k, v in options.items() if v is not None}
        if order is not None:
            changes["order"] = order
        if c is not None:
            changes["c"] = c
        self.options = dataclasses.replace(base, prune=frozenset(self.prune), **changes)
        self.order = self.options.order
        self.iterations = None if iterations is None else int(iterations)
        if warm_start is not None and not isinstance(warm_start, SearchTree):
            raise SolverError("mcts: warm_start must be the search tree of an earlier search "
                              f"(result.tree), got {type(warm_start).__name__}")
        if has_behaviours(game):
            check_chance_options(self.options, warm_start)
        self.warm_start = warm_start
        self.keep_tree = bool(keep_tree)
        self.tree: SearchTree | None = None

    def solve(self, termination: Termination | None = None) -> Any:
        term = termination or Termination()
        t0 = time.perf_counter()
        budget = self.iterations
        if budget is None and term.unlimited:
            budget = DEFAULT_ITERATIONS
        exact = exact_slice(self.game, self.options.exact_share, term, self.want_policy)
        if exact is not None and (exact.optimal or exact.interrupted):
            return self._exact_answer(exact, time.perf_counter() - t0)
        seed = 0 if self.seed is None else self.seed  # reproducible unless asked otherwise
        if has_behaviours(self.game):
            return self._chance_solve(term, budget, seed, t0)
        tree = self.tree = SearchTree(self.game, self.options, seed, self.warm_start, term)
        self.warm_start = None  # the old tree is read while nodes are made; let it go after
        interrupted = False
        try:
            run_iterations(tree, term, budget, tree.reserve)
        except KeyboardInterrupt:
            interrupted = True
        return self._result(tree, time.perf_counter() - t0, interrupted, term, exact)

    def _exact_answer(self, exact: Any, seconds: float) -> Any:
        """The exact slice's answer as this solver's result: solved (``optimal``), or cut
        short by Ctrl-C (its proven interval and line); no tree was searched."""
        stats = {
            "iterations": 0, "rollouts": 0, "value_estimate": exact.value,
            "value_lower": exact.value_lower, "value_upper": exact.value_upper, "c": None,
            "first_move": exact.agent_path[1] if len(exact.agent_path) > 1 else None,
            "move_proven": bool(exact.optimal), "root_children": [], "skipped_rules": [],
            "exact": exact_stats(exact), "options": self._option_stats(None),
        }
        return dataclasses.replace(exact, seconds=seconds, method=self.name, prune=self.prune,
                                   stats=stats)

    def _option_stats(self, tree: SearchTree | None) -> dict[str, Any]:
        options = self.options
        return {
            "transpositions": options.transpositions, "tail": options.tail,
            "rollout": options.rollout, "epsilon": options.epsilon, "order": options.order,
            "ordering": options.ordering, "macro": options.macro,
            "macro_choice": options.macro_choice if options.macro else None,
            "macro_fine_steps": options.macro_fine_steps if options.macro else None,
            "macro_spacing": tree.coarse.spacing if tree is not None and tree.coarse else None,
            "exact_share": options.exact_share,
        }

    def _chance_solve(self, term: Termination, budget: int | None, seed: int,
                      t0: float) -> Any:
        """A game with guard behaviours: the search through chance nodes."""
        tree = ChanceTree(self.game, self.options, seed, term)
        interrupted = False
        try:
            run_iterations(tree, term, budget, tree.reserve)
        except KeyboardInterrupt:
            interrupted = True
        return chance_result(self, tree, time.perf_counter() - t0, interrupted)

    # ----------------------------------------------------------------- reading the tree
    def _result(self, tree: SearchTree, seconds: float, interrupted: bool,
                term: Termination, exact: Any = None) -> Any:
        """``exact``: an unfinished exact slice, whose proven interval and line bound the
        root and the line's first move (:func:`exact_floor`)."""
        root = tree.root
        optimal = tree.proven(root) and not interrupted
        stop = None if term.max_seconds is None else lambda: term.remaining() <= 0
        floors = {} if optimal else open_loop_floors(tree, stop)
        upper = root.upper
        if exact is not None and not optimal:
            exact_floor(tree, exact, floors)
            if exact.value_upper is not None:
                upper = min(upper, exact.value_upper)
        lower = max([root.lower, *floors.values()])
        first = best_child(tree, root, floors)
        if optimal:
            value = root.lower
        elif first is not None:
            value = _read_out(first[0].mean() - first[1], lower, upper)
        else:
            value = _read_out(root.mean(), lower, upper)
        pv = principal_variation(tree, first[0] if first else None)
        policy = second_moves(tree, first[0] if first else None) if self.want_policy else {}
        stats = {
            "iterations": tree.iterations,
            "rollouts": tree.rollouts,
            "value_estimate": value,
            "value_lower": _finite(lower),
            "value_upper": _finite(upper),
            "c": tree.c,
            "first_move": self.game.node_ids[pv[0]],
            "move_proven": first is not None and (
                _decided(tree, root, first[0], floors)
                or (optimal and tree.reaches(root, first[0]))),
            "root_children": [
                {"move": self.game.node_ids[k.agent], "option": _waypoint(tree, k),
                 "visits": k.explore_count,
                 "mean": _finite(k.mean()), "lower": _finite(floors.get(k, k.lower)),
                 "upper": _finite(k.upper)}
                for k in root.children or ()
            ],
            "skipped_rules": list(tree.skipped),
            "options": self._option_stats(tree),
        }
        if exact is not None:
            stats["exact"] = exact_stats(exact)
        result = build_result(self.game, value, pv, tree.nodes, seconds, optimal, self.name,
                              self.prune, policy, interrupted, stats)
        if not optimal:  # optimal: SolveResult makes the interval the value itself
            result.value_lower, result.value_upper = stats["value_lower"], stats["value_upper"]
        if self.keep_tree:
            result.tree = tree
        return result


def run_iterations(tree: SearchTree, term: Termination, budget: int | None,
                   reserve: float = 0.0) -> None:
    """Iterate ``tree`` until ``budget`` iterations, ``term`` says stop (``reserve`` seconds
    before its time budget ends: the time reading the answer out takes), or the root is settled.

    The budget is polled after every iteration (one clock read, about 0.1 us against the 4-30 us
    of an iteration on a warm grid), so a time budget holds to within one iteration however
    much an iteration costs: a cold exact game's first iterations can take a tenth of a second
    each (a poll every 64 iterations overran 0.25-1 s budgets by up to seconds)."""
    limit, max_nodes = term.max_seconds, term.max_nodes
    clock = term.clock
    deadline = math.inf if limit is None else term.started + limit - reserve
    most_nodes = math.inf if max_nodes is None else max_nodes
    stop = math.inf if budget is None else budget
    iterate, settled = tree.iterate, tree.settled
    while tree.iterations < stop and not settled():
        iterate()
        if tree.nodes >= most_nodes or (limit is not None and clock() >= deadline):
            return


def _waypoint(tree: SearchTree, kid: Node) -> Any:
    """The waypoint (node id) a root child's option walks to; None for a primitive move."""
    if kid.option < 0:
        return None
    return tree.game.node_ids[tree.coarse.waypoints[kid.option]]


def _read_out(estimate: float, lower: float, upper: float) -> float:
    """The reported value: ``estimate`` clipped into the proven interval. An unvisited child
    without finite bounds of its own (UCT keeps none) has no estimate (its mean is the midpoint
    of an infinite interval): the proven floor is reported then, else the ceiling."""
    if not math.isfinite(estimate):
        estimate = lower if math.isfinite(lower) else upper if math.isfinite(upper) else 0.0
    return min(max(estimate, lower), upper)


def _finite(x: float) -> float | None:
    """JSON has no infinities: an unbounded side (rules off) is reported as None."""
    return float(x) if math.isfinite(x) else None


def _decided(tree: SearchTree, node: Node, kid: Node, floors: dict | None = None) -> bool:
    """``kid`` is proven at least as good, for the mover, as every sibling (``floors``: proven
    lower bounds of agent moves beyond the tree's, :func:`open_loop_floors`)."""
    eps, p = tree.eps, kid.edge_penalty
    kid_lower = floors.get(kid, kid.lower) if floors else kid.lower
    for k in node.children:
        if k is kid:
            continue
        if node.turn == AGENT and k.upper - k.edge_penalty > kid_lower - p + eps:
            return False
        if node.turn != AGENT and k.lower - k.edge_penalty < kid.upper - p - eps:
            return False
    return True


def best_child(tree: SearchTree, node: Node,
               floors: dict | None = None) -> tuple[Node, float] | None:
    """The mover's recommended child: proven best if one is, else the most visited among the
    children the bounds do not exclude (ties: the better clipped mean). ``floors``: proven
    lower bounds of agent moves beyond the tree's (:func:`open_loop_floors`), given by the
    read-out of the first move (``{}`` when there are none); then a child whose proven lower
    bound exceeds the most visited child's estimate is preferred (the highest such bound)."""
    if not node.children:
        return None
    pairs = [(k, k.edge_penalty) for k in node.children]
    if tree.proven(node):
        for k, p in pairs:
            if tree.reaches(node, k):
                return k, p
    eps = tree.eps
    if node.turn == AGENT:
        floors = floors or {}
        low = {k: floors.get(k, k.lower) for k, _ in pairs}
        cut = max(low[k] - p for k, p in pairs)
        live = [(k, p) for k, p in pairs if k.upper - p > cut + eps or low[k] - p >= cut - eps]
        sign = 1.0
    else:
        cut = min(k.upper - p for k, p in pairs)
        live = [(k, p) for k, p in pairs if k.lower - p < cut - eps or k.upper - p <= cut + eps]
        sign = -1.0
    for k, p in live:
        if _decided(tree, node, k, floors):
            return k, p
    pick = max(live, key=lambda kp: (kp[0].explore_count, sign * (kp[0].mean() - kp[1])))
    if floors is None or node.turn != AGENT:
        return pick
    # the read-out (floors given): a move proven to secure more than the most visited move's
    # estimate (its mean clipped into its proven interval) is the better bet
    estimate = clip(pick[0].mean(), low[pick[0]], pick[0].upper)
    secure = max(live, key=lambda kp: low[kp[0]])
    return secure if low[secure[0]] > estimate + eps else pick


def hide_and_seek_move(tree: SearchTree, t: int, turn: int, a: int, g: Any,
                       token: Any) -> int | None:
    """The optimal move when nothing more can be seen (the game's gain bound is 0, so the value
    is the reward so far minus P times the detections): the hide-and-seek tables' move (agent:
    fewest detections the guard can then force; guard: most). None when reward can still be
    gained or the tables are not used. A node proven by its bounds alone at two or more plies
    from the horizon is such a state, so this completes a proven principal variation exactly.
    Against a team: :meth:`.TeamSide.hide_and_seek_move`."""
    if tree.team is not None:
        return tree.team.hide_and_seek_move(tree, t, turn, a, g)
    k = tree.T - t
    tables = tree.evasion_tables(k) if k >= 1 else None
    if tables is None:
        return None
    if tree.game.reward.gain_bound(token, a, k if turn == AGENT else k - 1, tree._reach) > 0:
        return None
    agent_first, guard_first = tables
    if turn == AGENT:
        return min(tree.moves[a], key=lambda b: guard_first[k][b][g])
    return max(tree.moves[g], key=lambda h: tree.detect[h][a] + agent_first[k - 1][a][h])


def completion_move(tree: SearchTree, t: int, turn: int, a: int, g: Any, token: Any,
                    option: int) -> int:
    """A move past the tree's frontier: the committed walk's next step (macro-actions), else
    the hide-and-seek move when nothing more can be seen, else the one-ply greedy move."""
    if turn == AGENT and option >= 0:
        return tree.coarse.next_hop(option, a)
    move = hide_and_seek_move(tree, t, turn, a, g, token)
    return greedy_move(tree, turn, a, g, token) if move is None else move


def principal_variation(tree: SearchTree, first: Node | None = None) -> tuple[int, ...]:
    """(a1, g1, ..., aT, gT): best children down the tree (``first``: the root's child to
    start with), then :func:`completion_move`. Against a team each g is the guards' k
    sub-moves in team order (a1, g1_1, ..., g1_k, a2, ...)."""
    node: Node | None = tree.root
    t, turn, a, g, token = 0, AGENT, tree.root.agent, tree.root.guard, tree.root.token
    option = -1
    pv: list[int] = []
    while t < tree.T:
        if first is not None and node is tree.root:
            step: tuple[Node, float] | None = (first, first.edge_penalty)
        else:
            step = best_child(tree, node) if node is not None else None
        if step is not None:
            node = step[0]
            if turn == AGENT:
                move = node.agent
            else:
                move = node.guard if tree.team is None else node.guard[turn - GUARD]
            option = node.option
        else:
            node = None
            move = completion_move(tree, t, turn, a, g, token, option)
            if turn == AGENT and option >= 0 and move == tree.coarse.waypoints[option]:
                option = -1
        pv.append(move)
        if turn == AGENT:
            a, token = move, tree.advance(token, move)
            turn = GUARD
        else:
            t, turn, g = after_guard_move(tree, t, turn, g, move)
    return tuple(pv)


def after_guard_move(tree: SearchTree, t: int, turn: int, g: Any,
                     move: int) -> tuple[int, int, Any]:
    """(t, turn, guard nodes) after the guard move ``move`` at ``turn``: the next step's agent
    turn, or against a team the next guard's sub-ply until the last one's."""
    if tree.team is None:
        return t + 1, AGENT, move
    i = turn - GUARD
    g = (*g[:i], move, *g[i + 1:])
    return (t, turn + 1, g) if turn < tree.team.last else (t + 1, AGENT, g)


def recommended_variation(tree: SearchTree) -> tuple[int, ...]:
    """The principal variation as a solve reads it out: from the first move :func:`best_child`
    picks with the open-loop floors (none once the root is proven)."""
    floors = {} if tree.proven(tree.root) else open_loop_floors(tree)
    first = best_child(tree, tree.root, floors)
    return principal_variation(tree, first[0] if first else None)


def open_loop_floors(tree: SearchTree,
                     stop: Callable[[], bool] | None = None) -> dict[Node, float]:
    """Each root child's proven lower bound raised by :func:`open_loop_value` of its principal
    variation (the child's own lower bound where that is higher); empty when the root is not
    expanded. The search's bounds back up from the tree's leaves, whose lower bounds assume an
    agent that gains nothing more; the walk the tree found often secures much more. ``stop``
    (a time budget's end): asked before each child, most visited first; the children left
    keep their own lower bounds (a read-out dearer than its reserve ends within the budget)."""
    root = tree.root
    out: dict[Node, float] = {}
    kids = root.children or ()
    if stop is not None:
        kids = sorted(kids, key=lambda k: -k.explore_count)
    for kid in kids:
        if stop is not None and out and stop():
            break
        path = principal_variation(tree, kid)
        walk = [root.agent, *path[0::tree.step_plies]]
        out[kid] = max(kid.lower, open_loop_value(tree, walk, root.guard, root.token))
    return out


def exact_floor(tree: SearchTree, exact: Any, floors: dict[Node, float]) -> None:
    """Raise ``floors`` (proven lower bounds of the root's children, :func:`open_loop_floors`)
    by an unfinished exact search's proven line: the agent strategy it found is worth at least
    its ``value_lower``, so the root child of the line's first move is."""
    if exact.value_lower is None or len(exact.agent_path) < 2:
        return
    ids, move = tree.game.node_ids, exact.agent_path[1]
    for kid in tree.root.children or ():
        if ids[kid.agent] == move and kid.option < 0:
            floors[kid] = max(floors.get(kid, kid.lower), exact.value_lower)


def second_moves(tree: SearchTree, first: Node | None) -> dict[Any, int]:
    """Agent's recommended move at step 2 for each guard move at step 1 (empty when T = 1).
    Against a team: for each joint reply (the guards' nodes, a tuple) whose node the search
    expanded (there are up to the product of the guards' move counts of them)."""
    if first is None or tree.T < 2:
        return {}
    if tree.team is not None:
        level = [first]
        for _ in range(tree.team.size):  # down the guards' sub-plies
            level = [k for node in level for k in node.children or ()]
        return {node.guard: step[0].agent for node in level if node.children
                for step in (best_child(tree, node),) if step is not None}
    out: dict[int, int] = {}
    kids = first.children or []
    by_guard = {k.guard: k for k in kids}
    for h in tree.moves[first.guard]:
        node = by_guard.get(h)
        step = best_child(tree, node) if node is not None else None
        out[h] = step[0].agent if step else greedy_move(tree, AGENT, first.agent, h, first.token)
    return out
