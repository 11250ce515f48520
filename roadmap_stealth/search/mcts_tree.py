"""The Monte-Carlo search tree itself: selection, expansion, evaluation, backpropagation.

This is the paper's Algorithms 2-4 (UCB selection, max at agent levels and min at guard levels;
expansion; a rollout to the horizon; backpropagation; pruning of expanded nodes with the
sibling bounds of Theorems 1-2) plus improvements that keep it a Monte-Carlo tree search, each
one switchable (:class:`~.mcts_options.MCTSOptions`): proven bounds backed up the tree
(score-bounded MCTS, Cazenave & Saffidine 2010; the MCTS-solver of Winands et al. 2008 is the
special case of proven values), the ancestors' alpha-beta window, the game's tighter
admissible bounds, transpositions, an exactly solved tail, rollout policies
(:mod:`.mcts_evaluators`), macro-actions (:class:`~.macro.MacroActions`) and subtree reuse
(:mod:`.mcts_reuse`).

Values stored in a node are *future-relative*: final reward minus P times the detections still
to come, so a transposition reached with a different detection history shares statistics exactly.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from typing import Any

from ..game import AGENT, GUARD, State
from ..game.protocol import GameProtocol
from ..game.team import TeamGame
from .macro import MacroActions
from .mcts_evaluators import make_evaluator
from .mcts_node import COARSE, Node
from .mcts_options import MCTSOptions
from .mcts_reuse import WARM_START_VISITS, inherit, node_table, state_key
from .mcts_streams import RandomStreams
from .mcts_tables import can_hit
from .mcts_team import TEAM_EVALUATORS, TeamSide
from .open_loop import WalkDetections
from .termination import Termination

UNBOUNDED = (-math.inf, math.inf)
#: Share of a time budget the one-off tables of the tight bounds (hide-and-seek evasion
#: tables, the reward's reach sets) may take before the search starts; what does not fit is
#: left for a later search of the same game (a mission's next step) and this one uses the
#: paper's bounds where a table is missing.
WARM_UP_SHARE = 0.5
#: Timings of the read-out's pieces whose fastest sets the read-out reserve: on a loaded
#: machine one timing can include a wait for the core, which once cost a search half its
#: budget.
READ_OUT_SAMPLES = 3


class SearchTree:
    """A Monte-Carlo search tree over a :class:`~roadmap_stealth.game.StealthGame`.

    Call :meth:`iterate` repeatedly; :attr:`root` holds the statistics. ``nodes`` counts every
    node created, root excluded (a transposition hit creates nothing). The exploration constant
    ``c`` is fixed when the tree is built (the UCB bonus is tabulated from it).
    ``warm_start``: the previous mission step's tree (subtree reuse, :mod:`.mcts_reuse`).
    ``termination``: the search's budget; with a time budget the one-off tables of the tight
    bounds get at most :data:`WARM_UP_SHARE` of it (:meth:`_warm_up`); ``skipped`` names the
    rules whose tables did not fit (their nodes get the paper's bounds: still admissible).
    Against a team of guards (a :class:`~roadmap_stealth.game.team.TeamGame`) the joint guard
    move is k sub-plies and ``team`` holds the guard side's tables
    (:class:`~.mcts_team.TeamSide`); else it is None.
    """

    def __init__(self, game: GameProtocol, options: MCTSOptions, seed: int | None = None,
                 warm_start: SearchTree | None = None,
                 termination: Termination | None = None) -> None:
        self.game = game
        self.options = options
        self.streams = RandomStreams(seed)
        self.T, self.P = game.horizon, game.penalty
        self.team = TeamSide(game) if isinstance(game, TeamGame) else None
        #: plies per time step: the agent's move and one per guard
        self.step_plies = 2 if self.team is None else 1 + self.team.size
        self.moves = game.moves
        self.advance, self.value = game.reward.advance, game.reward.value
        if self.team is None:
            self.detect, self.can_hit = game.detect, can_hit(game)
            self.evaluator = make_evaluator(options.rollout, game, self.streams, options.epsilon)
        else:
            self.detect = self.can_hit = None
            self.evaluator = TEAM_EVALUATORS[options.rollout](game, self.streams,
                                                              options.epsilon)
        self.evaluate = self.evaluator.evaluate
        prune = options.prune
        self.backup = "backup" in prune
        self._window = "window" in prune
        self._sibling = "sibling" in prune
        self._reach = "reach" in prune
        self._evasion = "evasion" in prune
        self._bounded = self.backup or self._window or self._sibling
        # Selection reads the children's own best bound: needed for Theorems 1-2 without
        # backup, and with transpositions, where a node's backed-up bound can lag children
        # whose bounds moved through another parent (docs/mcts.md "MCTS-Solver").
        self._scan = (self._sibling and not self.backup) or (
            self.backup and options.transpositions)
        self.table: dict[tuple, Node] | None = {} if options.transpositions else None
        # Without transpositions the same state recurs at many tree nodes: its bounds are cached.
        self._bounds: dict[tuple, tuple[float, float]] | None = (
            None if options.transpositions else {})
        self.prior = None if warm_start is None else node_table(warm_start.table,
                                                                warm_start.root)
        self._count_offset = 0 if warm_start is None else WARM_START_VISITS
        self.macro = MacroActions(self) if options.macro > 0 else None
        self.coarse = self.macro.coarse if self.macro is not None else None
        self.nodes = self.iterations = self.rollouts = 0
        #: the guard's (a team's: each guard's) :class:`~.open_loop.WalkDetections`, made at
        #: the first open-loop value
        self.walks: Any = None
        s0 = game.initial_state()
        self.evasion_levels = self.T  # levels of the evasion tables this search may read
        self.skipped: list[str] = []
        self.reserve = 0.0  # seconds kept for reading the answer out (time budgets only)
        if termination is not None and termination.max_seconds is not None:
            self.reserve = self._read_out_cost(termination, s0)
            self._warm_up(termination, s0)
        # the root's bounds are computed even when no rule reads them: they scale c and eps
        lower, upper = self.static_bounds(0, AGENT, s0.agent, s0.guard, s0.token, always=True)
        self.eps = 1e-9 * max(1.0, abs(lower), abs(upper))
        root = Node(0, AGENT, s0.agent, s0.guard, s0.token, 0.0, lower, upper)
        self.root = self._add(root, state_key(root))
        spread = upper - lower if math.isfinite(upper - lower) else 1.0
        self.c = options.c if options.c is not None else options.c_scale * max(spread, 1e-9)
        # bonus[n] = c * sqrt(2 ln n) (0 for n <= 1) and isq[n] = 1 / sqrt(n), grown on demand
        self._bonus: list[float] = [0.0, 0.0]
        self._isq: list[float] = [0.0]
        self._grow_tables()

    def _grow_tables(self) -> None:
        """Extend the UCB tables past the visit counts the next iterations can reach (a node's
        count never exceeds the iterations done: a path meets each node once)."""
        bonus, isq, c = self._bonus, self._isq, self.c
        start = len(isq)
        stop = max(128, 2 * start, 2 * (self.iterations + self._count_offset + 1))
        log, sqrt = math.log, math.sqrt
        bonus.extend(c * sqrt(2.0 * log(n)) for n in range(len(bonus), stop))
        isq.extend(1.0 / sqrt(n) for n in range(start, stop))

    # ----------------------------------------------------------------- nodes and bounds
    def new_node(self, t: int, turn: int, a: int, g: int, token: Hashable, pen: float,
                 bounds: tuple[float, float] | None = None, option: int = -1) -> Node:
        """The node of this state (a transposition's when shared); ``bounds``: its interval
        when the caller knows it already; ``option``: the waypoint the agent is committed to
        (macro-actions; shared only by transpositions with the same commitment)."""
        table, key = self.table, None
        if table is not None:
            key = (t, turn, a, g, token) if option < 0 else (t, turn, a, g, token, option)
            node = table.get(key)
            if node is not None:
                return node
        if bounds is None:
            bounds = (self.static_bounds(t, turn, a, g, token) if option < 0
                      else self.macro.bounds(t, turn, a, g, token, option))
        self.nodes += 1
        return self._add(Node(t, turn, a, g, token, pen, *bounds, option), key)

    def _add(self, node: Node, key: tuple | None) -> Node:
        """Enter a fresh node under its state ``key`` in the transposition table and give it
        its inherited statistics (subtree reuse)."""
        if self.table is not None:
            self.table[key] = node
        if self.prior is not None:
            inherit(node, self.prior, self.backup)
        return node

    def static_bounds(self, t: int, turn: int, a: int, g: int, token: Hashable,
                      always: bool = False) -> tuple[float, float]:
        """Admissible interval of a fresh node; exact when it lies within the solved tail.
        Unbounded when no rule reads bounds (textbook UCT: skip the cost), unless ``always``."""
        k = self.T - t  # agent moves still to come (the pending one at GUARD turns)
        value, P = self.value, self.P
        if turn == AGENT:
            if k == 0:
                v = value(token)
                return v, v
            if k == 1 and self.options.tail >= 2:
                if self.team is not None:
                    v = self.team.last_agent_value(self, a, g, token)
                    return v, v
                can_hit, advance = self.can_hit[g], self.advance
                v = max(value(advance(token, b)) - (P if (can_hit >> b) & 1 else 0.0)
                        for b in self.moves[a])
                return v, v
        elif k == 1 and self.options.tail >= 1:
            seen = ((self.can_hit[g] >> a) & 1 if self.team is None
                    else self.team.can_detect(a, g, turn))
            v = value(token) - (P if seen else 0.0)
            return v, v
        if not (self._bounded or always):
            return UNBOUNDED
        evasion = self._evasion and k <= self.evasion_levels
        cache = self._bounds
        if cache is None:  # transpositions: every state has one node, computed once anyway
            return self.game.bounds(State(t, turn, a, g, token, 0), tight=self._reach,
                                    evasion=evasion)
        key = (t, turn, a, g, token)
        bounds = cache.get(key)
        if bounds is None:
            state = State(t, turn, a, g, token, 0)
            bounds = cache[key] = self.game.bounds(state, tight=self._reach, evasion=evasion)
        return bounds

    def _read_out_cost(self, termination: Termination, s0: State) -> float:
        """Seconds to keep for reading the answer out under a time budget: the principal
        variations of the first moves (their greedy completions and the walks' worst-case
        detections, :func:`open_loop_value`) and the second moves evaluate every move at up to
        T per first move plus the guard's moves, so that many times the measured cost of one
        greedy move at the start (whose rewards the search needs anyway), plus one walk's
        detections per first move (each the fastest of :data:`READ_OUT_SAMPLES` timings); at
        most half the time left."""
        clock = termination.clock
        greedy = walk = math.inf
        for _ in range(READ_OUT_SAMPLES):
            start = clock()
            greedy_move(self, AGENT, s0.agent, s0.guard, s0.token)
            middle = clock()
            open_loop_value(self, [s0.agent] * (self.T + 1), s0.guard, s0.token)  # as any walk
            end = clock()
            greedy, walk = min(greedy, middle - start), min(walk, end - middle)
        firsts = len(self.moves[s0.agent])
        # a team's second moves are read off the tree only (no greedy move per joint reply)
        replies = len(self.moves[s0.guard]) if self.team is None else 0
        cost = greedy * (self.T * (1 + firsts) + replies) + walk * firsts
        return min(0.5 * termination.remaining(), cost)

    def _warm_up(self, termination: Termination, s0: State) -> None:
        """Compute the one-off tables of the tight bounds within :data:`WARM_UP_SHARE` of the
        time left: the evasion tables level by level (level k serves nodes k steps from the
        horizon, so a partial table still tightens the deep nodes), then the reward's bound
        at the root for 1, 2, ..., T steps (the reach sets, bottom up). A table that does not
        fit is not used beyond what was made ("reach": the paper's all-unseen-area bound for
        every node); the work done stays in the game's caches for the next search."""
        now = termination.elapsed()
        limit = now + WARM_UP_SHARE * max(0.0, termination.remaining() - self.reserve)
        last = [now]

        def stop() -> bool:  # also when the next step, as dear as the last, would not fit
            now = termination.elapsed()
            step, last[0] = now - last[0], now
            return now + step >= limit

        if self._evasion:
            game = self.game
            kinds = [None] if self.team is None else sorted(set(self.team.kinds))
            levels = self.T
            for kind in kinds:  # a team: the tables of each kind of guard
                tables = (game.evasion_tables(self.T, stop) if kind is None
                          else game.kind_evasion_tables(kind, self.T, stop))
                if tables is None:
                    break
                levels = min(levels, len(tables[0]) - 1)
            if levels < self.T:
                self.evasion_levels = levels
                self.skipped.append("evasion")
        if self._reach:
            gain_bound = self.game.reward.gain_bound
            last[0] = termination.elapsed()
            for k in range(1, self.T + 1):
                if stop():
                    self._reach = False
                    self.skipped.append("reach")
                    break
                gain_bound(s0.token, s0.agent, k, True)

    def evasion_tables(self, steps: int, kind: int | None = None) -> tuple[list, list] | None:
        """The game's evasion tables (a team's: those of guards of ``kind``) when this search
        uses them for nodes ``steps`` from the horizon (None: the rule is off, not tabulated
        for this graph, or that level did not fit the budget)."""
        if not self._evasion or steps > self.evasion_levels:
            return None
        if kind is None:
            return self.game.evasion_tables(steps)
        return self.game.kind_evasion_tables(kind, steps)

    def _expand(self, node: Node) -> list[Node]:
        if self.macro is not None:
            return self.macro.expand(node)
        new = self.new_node
        if node.turn == AGENT:
            advance, token, g, t = self.advance, node.token, node.guard, node.t
            kids = [new(t, GUARD, b, g, advance(token, b), 0.0) for b in self.moves[node.agent]]
        elif self.team is not None:  # one guard's sub-ply (docs/mcts.md "Teams")
            kids = self.team.children(self, node)
        else:
            detect, a, P, token, t = self.detect, node.agent, self.P, node.token, node.t + 1
            # the guard's move leaves the token alone: terminal children share one value
            final = (self.value(token),) * 2 if t == self.T else None
            kids = [new(t, AGENT, a, h, token, P if detect[h][a] else 0.0, final)
                    for h in self.moves[node.guard]]
        return self.order(node, kids)

    def order(self, node: Node, kids: list[Node]) -> list[Node]:
        """Put ``node``'s new children in the search's base order, then its bound order."""
        if self.options.order == "random":
            kids = [kids[i] for i in self.streams.shuffled(len(kids))]
        if self.options.ordering:  # stable: ties keep the base order
            if node.turn == AGENT:  # most optimistic first, then the better worst case
                kids.sort(key=lambda k: (-k.upper, -k.lower))
            else:
                kids.sort(key=lambda k: (k.lower - k.edge_penalty, k.upper - k.edge_penalty))
        node.children = kids
        return kids

    def refresh(self, node: Node) -> bool:
        """Back up the children's intervals into ``node`` (only ever tightens it); True when
        the interval changed. A coarse node (options only) backs up its lower bound only: the
        options' best is a value the free agent can reach, not the most it can."""
        if node.turn == AGENT:  # edges into guard-turn nodes carry no penalty
            lo = hi = -math.inf
            for k in node.children:
                if k.lower > lo:
                    lo = k.lower
                if k.upper > hi:
                    hi = k.upper
            if node.option == COARSE:
                hi = math.inf
        else:
            lo = hi = math.inf
            for k in node.children:
                p = k.edge_penalty
                if k.lower - p < lo:
                    lo = k.lower - p
                if k.upper - p < hi:
                    hi = k.upper - p
        changed = False
        if lo > node.lower:
            node.lower, changed = lo, True
        if hi < node.upper:
            node.upper, changed = hi, True
        if changed and node.explore_count and self.backup:
            node.set_score(node.total_reward / node.explore_count, True)
        return changed

    def proven(self, node: Node) -> bool:
        return node.upper - node.lower <= self.eps

    def reaches(self, node: Node, kid: Node) -> bool:
        """``kid`` is proven to reach ``node``'s proven value (so it is a best move there)."""
        if node.turn == AGENT:
            return kid.lower - kid.edge_penalty >= node.lower - self.eps
        return kid.upper - kid.edge_penalty <= node.upper + self.eps

    def settled(self) -> bool:
        """The root's value is proven and so is a first move that reaches it: nothing is left
        to search for."""
        root = self.root
        return (self.proven(root) and root.children is not None
                and any(self.reaches(root, k) for k in root.children))

    def _start(self) -> list[Node]:
        """Where selection starts: the root, with its settling child below it when the root's
        interval is closed but no child is proven to reach its value yet."""
        root = self.root
        if root.upper - root.lower <= self.eps:
            child = self._settling_child()
            if child is not None:
                return [root, child]
        return [root]

    def _settling_child(self) -> Node | None:
        """Bounds can close the root's interval before any child is proven to reach its value
        (even before the root is expanded); then the search goes on below the root: the UCB
        choice among the children that may still reach it. None when one is proven to."""
        root = self.root
        kids = root.children if root.children is not None else self._expand(root)
        if any(self.reaches(root, k) for k in kids):
            return None
        target, bonus = root.lower - self.eps, self._bonus[root.explore_count]
        open_kids = [k for k in kids if k.upper >= target]
        if not open_kids:
            return None
        return max(open_kids, key=lambda k: k.score + bonus * k.inv_sqrt_count)

    # ----------------------------------------------------------------- one iteration
    def iterate(self) -> None:
        """One selection - expansion - evaluation - backpropagation pass.

        Selection is written out here (not a method call per level) because it is the hot loop:
        UCB (max for the agent, min for the guard, both as a maximum of ``score + bonus *
        inv_sqrt_count``, see :class:`~.mcts_node.Node`) among the children the bounds leave
        open: not proven, and able to beat the best proven bound of their siblings (the node's
        backed-up bound; Theorems 1-2 without backup) and the window (docs/mcts.md
        "MCTS-Solver"). A proven child draws no more visits."""
        self.iterations += 1
        if self.iterations + self._count_offset >= len(self._isq):
            self._grow_tables()
        path = self._start()
        node = path[-1]
        alpha, beta = -math.inf, math.inf  # ancestors' window, relative to the current node
        eps, backup, window, bounded = self.eps, self.backup, self._window, self._bounded
        scan = self._scan
        bonus_of, inf = self._bonus, math.inf
        while True:
            if node.upper - node.lower <= eps:
                value = node.lower
                break
            kids = node.children
            if kids is None:
                kids = self._expand(node)
                if backup:
                    self.refresh(node)
                    if node.upper - node.lower <= eps:
                        value = node.lower
                        break
            # --- selection
            bonus = bonus_of[node.explore_count]
            child, best = None, -inf
            if not bounded:  # textbook UCT: no interval excludes a child
                for k in kids:
                    score = k.score + bonus * k.inv_sqrt_count
                    if score > best:
                        child, best = k, score
            elif node.turn == AGENT:
                cut = node.lower if backup else -inf
                if scan:  # the children's own best lower bound
                    for k in kids:
                        if k.lower > cut:
                            cut = k.lower
                if window and alpha > cut:
                    cut = alpha
                cut += eps
                for k in kids:
                    if k.upper > cut:
                        score = k.score + bonus * k.inv_sqrt_count
                        if score > best:
                            child, best = k, score
            else:
                cut = node.upper if backup else inf
                if scan:
                    for k in kids:
                        if k.upper - k.edge_penalty < cut:
                            cut = k.upper - k.edge_penalty
                if window and beta < cut:
                    cut = beta
                cut -= eps
                for k in kids:
                    if k.lower - k.edge_penalty < cut:
                        score = k.score + bonus * k.inv_sqrt_count
                        if score > best:
                            child, best = k, score
            if child is None:
                if not self._exhausted(node, path):
                    return
                value = node.lower
                break
            if window:  # the window as the child sees it (edges into guard nodes cost 0)
                if node.turn == AGENT:
                    if node.lower > alpha:
                        alpha = node.lower
                else:
                    if node.upper < beta:
                        beta = node.upper
                    alpha += child.edge_penalty
                    beta += child.edge_penalty
            path.append(child)
            node = child
            if child.explore_count == 0:
                value = child.lower if child.upper - child.lower <= eps else self._rollout(child)
                break
        self._backprop(path, value)

    def _exhausted(self, node: Node, path: list[Node]) -> bool:
        """No child of ``node`` is open. A coarse node gets its primitive moves, backed up
        along ``path`` (False: the iteration ends there). Otherwise every child is settled or
        outside the window: the bounds are backed up along ``path``; True when that proves the
        node (it then counts as an evaluation), else False (the ancestors now exclude it)."""
        refined = node.option == COARSE
        if refined:
            self.macro.refine(node)
        if self.backup or not refined:
            for done in reversed(path):
                if done.children is not None:
                    self.refresh(done)
        return not refined and self.proven(node)

    def _backprop(self, path: list[Node], value: float) -> None:
        # Bounds change only along this path; once a node's interval is unchanged, so are its
        # ancestors' (stale ancestors elsewhere in a transposition DAG stay valid, only looser).
        # The node expanded this iteration (last or last but one) was refreshed already.
        # Node.set_score is written out in both loops: the call cost 2-12% per iteration.
        # a node whose parent is the agent's has turn GUARD (the first guard's sub-ply)
        isq, below_agent = self._isq, GUARD
        if not self.backup:
            for node in reversed(path):
                n = node.explore_count = node.explore_count + 1
                w = node.total_reward = node.total_reward + value
                node.inv_sqrt_count = isq[n]
                node.score = w / n if node.turn == below_agent else node.edge_penalty - w / n
                value -= node.edge_penalty
            return
        refresh = self.refresh
        changed = True
        fresh = len(path) - 2
        i = len(path)
        for node in reversed(path):
            i -= 1
            n = node.explore_count = node.explore_count + 1
            w = node.total_reward = node.total_reward + value
            node.inv_sqrt_count = isq[n]
            if changed and node.children is not None:
                changed = refresh(node) or i >= fresh
            m = w / n
            m = node.lower if m < node.lower else node.upper if m > node.upper else m
            node.score = m if node.turn == below_agent else node.edge_penalty - m
            value -= node.edge_penalty

    def _rollout(self, node: Node) -> float:
        """Play to the horizon from ``node`` by the rollout policy (a committed macro-action's
        walk first); return the future-relative value."""
        self.rollouts += 1
        if node.option >= 0:
            node, hits = self.macro.walk(node)
            return self.evaluate(node) - self.P * hits
        return self.evaluate(node)


def open_loop_value(tree: SearchTree, agent: list[int], guard: Any, token: Hashable) -> float:
    """What the agent secures by walking ``agent`` (T + 1 nodes, the start first; ``token``:
    the reward token at the start) whatever the guard, starting on ``guard``, does: the path's
    reward minus P times the most detections a guard can score against it
    (:class:`~.open_loop.WalkDetections`; a team's bound: :meth:`.TeamSide.open_loop_value`).
    Any such walk secures no more than the game's value from its first move on, so this is a
    proven lower bound there."""
    if tree.team is not None:
        return tree.team.open_loop_value(tree, agent, guard, token)
    if tree.walks is None:
        tree.walks = WalkDetections(tree.moves, tree.game.detect_matrix, tree.T)
    most = int(tree.walks.most(agent)[guard])
    for v in agent[1:]:
        token = tree.advance(token, v)
    return tree.value(token) - tree.P * most


def greedy_move(tree: SearchTree, turn: int, a: int, g: Any, token: Any) -> int:
    """One-ply greedy completion past the tree: the agent maximises reward minus the penalty of
    an immediate detection; the guard detects when it can, else keeps to its first move (a
    team's: :meth:`.TeamSide.greedy_move`)."""
    if tree.team is not None:
        return tree.team.greedy_move(tree, turn, a, g, token)
    if turn == AGENT:
        hit = tree.can_hit[g]
        return max(tree.moves[a], key=lambda b: tree.value(tree.advance(token, b))
                   - (tree.P if (hit >> b) & 1 else 0.0))
    for h in tree.moves[g]:
        if tree.detect[h][a]:
            return h
    return tree.moves[g][0]
