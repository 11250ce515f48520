"""The Monte-Carlo search tree itself: selection, expansion, evaluation, backpropagation.

This is the paper's Algorithms 2-4 (UCB selection, max at agent levels and min at guard levels;
expansion; uniformly random rollouts to the horizon; backpropagation; pruning of expanded nodes
with the sibling bounds of Theorems 1-2) plus improvements that keep it a Monte-Carlo tree
search, each one switchable (see :class:`MCTSOptions`):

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
    ``random`` (the paper) or ``greedy`` (the agent prefers moves the guard cannot punish at once
    and that change its reward token, the guard prefers moves that detect; a fraction ``epsilon``
    of the moves stays uniform).

Values stored in a node are *future-relative*: final reward minus P times the detections still
to come, so a transposition reached with a different detection history shares statistics exactly.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SolverError
from ..game import AGENT, GUARD, State
from .macro import CoarseStructure, coarse_structure, default_spacing
from .termination import MACRO_CHOICES

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol
    from .termination import Termination

#: Pruning rules (``prune=`` names).
RULES = ("sibling", "backup", "window", "reach", "evasion")
ROLLOUTS = ("random", "greedy")
UNBOUNDED = (-math.inf, math.inf)
#: ``Node.option`` of a free agent node offered its options only (variable resolution): its
#: value is still the free agent's, but only its lower bound backs up from those children.
COARSE = -2
#: Share of a time budget the one-off tables of the tight bounds (hide-and-seek evasion
#: tables, the reward's reach sets) may take before the search starts; what does not fit is
#: left for a later search of the same game (a mission's next step) and this one uses the
#: paper's bounds where a table is missing.
WARM_UP_SHARE = 0.5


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
                   rollout="random", order="random", ordering=False)

    @classmethod
    def uct(cls, c: float | None = None) -> MCTSOptions:
        """Textbook UCT: no pruning at all (for comparisons)."""
        return cls(c=c, prune=frozenset(), transpositions=False, tail=0, rollout="random",
                   order="random", ordering=False)


class Node:
    """One search-tree node; ``t`` steps are complete, ``turn`` moves next (State's convention).

    ``agent``/``guard``: the players' nodes. ``edge_penalty`` is the detection penalty on the
    edge into the node: P when the guard's move into an agent-turn node detects the agent there,
    else 0. It depends on the node alone, so it lives here and a transposition shares it.
    ``explore_count`` and ``total_reward`` are the visit count and the sum of the evaluations
    backed up through the node (OpenSpiel's names); ``inv_sqrt_count`` is
    1 / sqrt(explore_count), kept for the UCB bonus. ``score`` is the node's mean as its parent's
    mover scores it (the mean at guard-turn nodes, ``edge_penalty - mean`` at agent-turn nodes;
    clipped into [lower, upper] when bounds are backed up), +inf while unvisited, so that
    selection is one maximisation and tries unvisited children first, in order. ``lower`` and
    ``upper`` bound the node's future-relative value (proven when they meet). ``option``: the
    waypoint (an index of the coarse structure) the agent is committed to walking to, -1 when
    it moves freely (macro-actions; the bounds are then those of the committed agent's value).
    """

    __slots__ = ("t", "turn", "agent", "guard", "token", "edge_penalty", "explore_count",
                 "total_reward", "score", "inv_sqrt_count", "lower", "upper", "children",
                 "option")

    def __init__(self, t: int, turn: int, agent: int, guard: int, token: Hashable,
                 edge_penalty: float, lower: float = -math.inf, upper: float = math.inf) -> None:
        self.t = t
        self.turn = turn
        self.agent = agent
        self.guard = guard
        self.token = token
        self.edge_penalty = edge_penalty
        self.explore_count = 0
        self.total_reward = 0.0
        self.score = math.inf
        self.inv_sqrt_count = 0.0
        self.lower = lower
        self.upper = upper
        self.children: list[Node] | None = None
        self.option = -1

    def mean(self) -> float:
        """Mean evaluation, clipped into the proven interval."""
        if self.explore_count == 0:
            return 0.5 * (self.lower + self.upper)
        return min(max(self.total_reward / self.explore_count, self.lower), self.upper)


class SearchTree:
    """A Monte-Carlo search tree over a :class:`~roadmap_stealth.game.StealthGame`.

    Call :meth:`iterate` repeatedly; :attr:`root` holds the statistics. ``nodes`` counts every
    node created, root excluded (a transposition hit creates nothing). The exploration constant
    ``c`` is fixed when the tree is built (the UCB bonus is tabulated from it).
    ``termination``: the search's budget; with a time budget the one-off tables of the tight
    bounds get at most :data:`WARM_UP_SHARE` of it (:meth:`_warm_up`); ``skipped`` names the
    rules whose tables did not fit (their nodes get the paper's bounds: still admissible).
    """

    def __init__(self, game: GameProtocol, options: MCTSOptions, seed: int | None = None,
                 warm_start: SearchTree | None = None,
                 termination: Termination | None = None) -> None:
        self.game = game
        self.options = options
        self._seed = seed
        self._rng: np.random.Generator | None = None  # made at the first draw
        self._uniforms: list[float] = []
        self._ui = 0
        self._ints: list[int] = []  # uniform in [0, pick width), for random rollouts
        self._ri = 0
        self.T, self.P = game.horizon, game.penalty
        self.moves, self.detect = game.moves, game.detect
        reward = game.reward
        self.advance, self.value = reward.advance, reward.value
        self.can_hit = _can_hit(game)
        tables = _pick_tables(game) if options.rollout == "random" else None
        self._pick_width, self._pick = tables or (0, None)
        self._hitting: dict[int, tuple[int, ...]] = {}  # key g * n + a
        self._safe: dict[int, tuple[int, ...]] = {}  # key a * n + g
        prune = options.prune
        self._backup = "backup" in prune
        self._window = "window" in prune
        self._sibling = "sibling" in prune
        self._reach = "reach" in prune
        self._evasion = "evasion" in prune
        self._bounded = self._backup or self._window or self._sibling
        self._table: dict[tuple, Node] | None = {} if options.transpositions else None
        self._macro = options.macro > 0
        # subtree reuse: statistics of the previous step's tree, one step later in its time
        self._prior = None if warm_start is None else _node_table(warm_start)
        self._count_offset = 0 if warm_start is None else WARM_START_VISITS
        self.coarse: CoarseStructure | None = None
        if self._macro:
            self.coarse = coarse_structure(
                game, options.macro_spacing or default_spacing(game.horizon))
        # Without transpositions the same state recurs at many tree nodes: its bounds are cached.
        self._bounds: dict[tuple, tuple[float, float]] | None = (
            None if options.transpositions else {})
        self.nodes = 0
        self.iterations = 0
        self.rollouts = 0
        s0 = game.initial_state()
        self.evasion_levels = self.T  # levels of the evasion tables this search may read
        self.skipped: list[str] = []
        self.reserve = 0.0  # seconds kept for reading the answer out (time budgets only)
        if termination is not None and termination.max_seconds is not None:
            self.reserve = self._read_out_cost(termination, s0)
            self._warm_up(termination, s0)
        self.eps = 0.0
        self.root: Node | None = None  # the root's bounds are computed anyway (they scale c)
        self.root = self._new_node(0, AGENT, s0.agent, s0.guard, s0.token, 0.0)
        self.nodes = 0
        self.eps = 1e-9 * max(1.0, abs(self.root.lower), abs(self.root.upper))
        spread = self.root.upper - self.root.lower
        spread = spread if math.isfinite(spread) else 1.0
        self.c = options.c if options.c is not None else options.c_scale * max(spread, 1e-9)
        # bonus[n] = c * sqrt(2 ln n) (0 for n <= 1) and isq[n] = 1 / sqrt(n), grown on demand
        self._bonus: list[float] = [0.0, 0.0]
        self._isq: list[float] = [0.0]
        self._grow_tables()

    @property
    def rng(self) -> np.random.Generator:
        if self._rng is None:
            self._rng = np.random.default_rng(self._seed)
        return self._rng

    # ----------------------------------------------------------------- randomness
    def _refill(self, need: int = 0) -> None:
        # Blocks grow from 256 to 8192 draws: short searches do not pay for a big block.
        size = max(need, min(8192, max(256, 2 * len(self._uniforms))))
        self._uniforms = self.rng.random(size).tolist()
        self._ui = 0

    def _refill_ints(self, need: int) -> None:
        size = max(need, min(8192, max(256, 2 * len(self._ints))))
        self._ints = self.rng.integers(0, self._pick_width, size).tolist()
        self._ri = 0

    def _shuffled(self, count: int) -> list[int]:
        """A uniformly random permutation of range(count) (Fisher-Yates on the uniform stream)."""
        if self._ui + count > len(self._uniforms):
            self._refill(count)
        u, i = self._uniforms, self._ui
        index = list(range(count))
        for j in range(count - 1, 0, -1):
            r = int(u[i] * (j + 1))
            i += 1
            index[j], index[r] = index[r], index[j]
        self._ui = i
        return index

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
    def _new_node(self, t: int, turn: int, a: int, g: int, token: Hashable, pen: float,
                  bounds: tuple[float, float] | None = None, option: int = -1) -> Node:
        """The node of this state (a transposition's when shared); ``bounds``: its interval
        when the caller knows it already; ``option``: the waypoint the agent is committed to
        (macro-actions; shared only by transpositions with the same commitment)."""
        table = self._table
        if table is not None:
            key = (t, turn, a, g, token) if option < 0 else (t, turn, a, g, token, option)
            node = table.get(key)
            if node is not None:
                return node
        if bounds is None:
            bounds = (self._static_bounds(t, turn, a, g, token) if option < 0
                      else self._option_bounds(t, turn, a, g, token, option))
        node = Node(t, turn, a, g, token, pen, *bounds)
        if option >= 0:
            node.option = option
        self.nodes += 1
        if table is not None:
            table[key] = node
        if self._prior is not None:
            self._inherit(node)
        return node

    def _static_bounds(self, t: int, turn: int, a: int, g: int,
                       token: Hashable) -> tuple[float, float]:
        """Admissible interval of a fresh node; exact when it lies within the solved tail."""
        k = self.T - t  # agent moves still to come (the pending one at GUARD turns)
        value, P = self.value, self.P
        if turn == AGENT:
            if k == 0:
                v = value(token)
                return v, v
            if k == 1 and self.options.tail >= 2:
                can_hit, advance = self.can_hit[g], self.advance
                v = max(value(advance(token, b)) - (P if (can_hit >> b) & 1 else 0.0)
                        for b in self.moves[a])
                return v, v
        elif k == 1 and self.options.tail >= 1:
            v = value(token) - (P if (self.can_hit[g] >> a) & 1 else 0.0)
            return v, v
        if not self._bounded and self.root is not None:
            return UNBOUNDED  # no rule reads bounds (textbook UCT): skip the cost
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
        variation's greedy completion and the second moves evaluate every move at up to
        T + (the guard's moves) steps, so that many times the measured cost of one greedy move
        at the start (whose rewards the search needs anyway), at most half the time left. On
        exact games of tens of thousands of regions it is about a tenth of a second."""
        clock = termination.clock
        start = clock()
        greedy_move(self, AGENT, s0.agent, s0.guard, s0.token)
        cost = (clock() - start) * (self.T + len(self.moves[s0.guard]))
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
            tables = self.game.evasion_tables(self.T, stop)
            if tables is not None and len(tables[0]) <= self.T:
                self.evasion_levels = len(tables[0]) - 1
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

    def evasion_tables(self, steps: int) -> tuple[list, list] | None:
        """The game's evasion tables when this search uses them for nodes ``steps`` from the
        horizon (None: the rule is off, not tabulated for this graph, or that level did not fit
        the budget)."""
        if not self._evasion or steps > self.evasion_levels:
            return None
        return self.game.evasion_tables(steps)

    def _expand(self, node: Node) -> list[Node]:
        if self._macro:
            return self._expand_macro(node)
        new = self._new_node
        if node.turn == AGENT:
            advance, token, g, t = self.advance, node.token, node.guard, node.t
            kids = [new(t, GUARD, b, g, advance(token, b), 0.0) for b in self.moves[node.agent]]
        else:
            detect, a, P, token, t = self.detect, node.agent, self.P, node.token, node.t + 1
            # the guard's move leaves the token alone: terminal children share one value
            final = (self.value(token),) * 2 if t == self.T else None
            kids = [new(t, AGENT, a, h, token, P if detect[h][a] else 0.0, final)
                    for h in self.moves[node.guard]]
        return self._order(node, kids)

    def _order(self, node: Node, kids: list[Node]) -> list[Node]:
        """Put ``node``'s new children in the search's base order, then its bound order."""
        if self.options.order == "random":
            kids = [kids[i] for i in self._shuffled(len(kids))]
        if self.options.ordering:  # stable: ties keep the base order
            if node.turn == AGENT:  # most optimistic first, then the better worst case
                kids.sort(key=lambda k: (-k.upper, -k.lower))
            else:
                kids.sort(key=lambda k: (k.lower - k.edge_penalty, k.upper - k.edge_penalty))
        node.children = kids
        return kids

    # ----------------------------------------------------------------- macro-actions
    def _expand_macro(self, node: Node) -> list[Node]:
        """Children with macro-actions. A free agent node gets its primitive moves plus one
        child per option (the first step of the walk to a nearby waypoint, committed to the
        rest of it); a committed agent node gets the walk's next step only; guard nodes keep
        all their replies (the guard is never restricted, so values stay the game's)."""
        coarse, advance, new = self.coarse, self.advance, self._new_node
        t, a, g, token, i = node.t, node.agent, node.guard, node.token, node.option
        if node.turn == AGENT:
            if i >= 0:
                b = coarse.next_hop(i, a)
                arrived = b == coarse.waypoints[i]  # the walk ends: the agent is free again
                kids = [new(t, GUARD, b, g, advance(token, b), 0.0, None, -1 if arrived else i)]
            else:
                options = self._options(a, token, self.T - t)
                fine = self.options.macro_fine_steps
                if options and fine is not None and t >= fine:
                    node.option, kids = COARSE, []  # far ahead: the options only, for now
                else:
                    kids = [new(t, GUARD, b, g, advance(token, b), 0.0) for b in self.moves[a]]
                for w in options:
                    b = coarse.next_hop(w, a)
                    kids.append(new(t, GUARD, b, g, advance(token, b), 0.0, None, w))
        else:
            detect, P, t = self.detect, self.P, t + 1
            final = (self.value(token),) * 2 if t == self.T else None
            if i < 0 or final is not None:
                kids = [new(t, AGENT, a, h, token, P if detect[h][a] else 0.0, final)
                        for h in self.moves[g]]
            else:
                kids = [new(t, AGENT, a, h, token, P if detect[h][a] else 0.0, None, i)
                        for h in self.moves[g]]
        return self._order(node, kids)

    def _options(self, a: int, token: Hashable, steps: int) -> list[int]:
        """The waypoints (indices) of a free agent node's options, at most ``macro`` of them,
        among those 2 to ``steps`` hops away. ``nearest``: the nearest. ``reveal``: those whose
        walk gains the most reward per hop from this node's token (the walk's nodes added to
        the seen set), walks that gain nothing left out, ties to the nearer, then the lower
        index. Either way an option is only a walk the agent could make move by move, so the
        free node's value is the game's (docs/mcts.md "Macro-actions")."""
        coarse, count = self.coarse, self.options.macro
        if self.options.macro_choice == "nearest":
            return coarse.nearest(a, count, steps)
        advance, value = self.advance, self.value
        base = value(token)
        scored = []
        for d, w in coarse.within(a, steps):
            seen = token
            for v in coarse.path(w, a):
                seen = advance(seen, v)
            gain = value(seen) - base
            if gain > self.eps:
                scored.append((-gain / d, d, w))
        scored.sort()
        return [w for _, _, w in scored[:count]]

    # ----------------------------------------------------------------- subtree reuse
    def _inherit(self, node: Node) -> None:
        """Start ``node``'s statistics from the previous step's tree: the node of the same
        state one step later there (same positions, seen set and commitment). Only visit
        counts and means carry over (capped at :data:`WARM_START_VISITS`); the interval is this
        game's own, so every proof stays sound."""
        old = self._prior.get(_state_key(node, 1))
        if old is None or old.explore_count == 0:
            return
        n = min(old.explore_count, WARM_START_VISITS)
        m = old.total_reward / old.explore_count
        node.explore_count, node.total_reward = n, m * n
        node.inv_sqrt_count = 1.0 / math.sqrt(n)
        if self._backup:
            m = node.lower if m < node.lower else node.upper if m > node.upper else m
        node.score = m if node.turn else node.edge_penalty - m

    def _option_bounds(self, t: int, turn: int, a: int, g: int, token: Hashable,
                       option: int) -> tuple[float, float]:
        """Interval of the committed agent's value: exact in the solved tail (the walk's step
        is forced), else the game's upper bound (it holds for any agent play) and, below, the
        reward so far minus a detection at every remaining step (the game's lower bound
        assumes an agent free to hide)."""
        k, value, P = self.T - t, self.value, self.P
        if turn == AGENT and k == 1 and self.options.tail >= 2:
            b = self.coarse.next_hop(option, a)
            v = value(self.advance(token, b)) - (P if (self.can_hit[g] >> b) & 1 else 0.0)
            return v, v
        lo, hi = self._static_bounds(t, turn, a, g, token)
        if (turn == GUARD and k == 1 and self.options.tail >= 1) or not math.isfinite(lo):
            return lo, hi  # the guard's last reply (no agent move left), or no bounds at all
        return value(token) - P * k, hi

    def _walk_option(self, node: Node) -> tuple[Node, int]:
        """Play a committed node's walk to its waypoint (the guard replying by the rollout
        policy): the free agent-turn node where the walk ends (or the horizon), and the
        detections on the way."""
        T, moves, detect, advance = self.T, self.moves, self.detect, self.advance
        eps = self.options.epsilon if self.options.rollout == "greedy" else 1.0
        n, hitting = self.game.n, self._hitting
        t, a, g, token = node.t, node.agent, node.guard, node.token
        target, hop = self.coarse.waypoints[node.option], self.coarse.next_hop
        need = 2 * (T - t) + 2
        if self._ui + need > len(self._uniforms):
            self._refill(need)
        u, i = self._uniforms, self._ui
        hits = 0
        pending = node.turn == GUARD
        while t < T:
            if not pending:
                if a == target:
                    break
                a = hop(node.option, a)
                token = advance(token, a)
            pending = False
            m = (hitting.get(g * n + a) or self._hitting_moves(g, a)) if u[i] >= eps else moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        self._ui = i
        return Node(t, AGENT, a, g, token, 0.0), hits

    def _refine(self, node: Node) -> None:
        """A coarse node whose options are all settled or excluded gets its primitive moves
        too (variable resolution refines where the search needs it): a free node again."""
        advance, token, g, t = self.advance, node.token, node.guard, node.t
        node.option = -1
        kids = [self._new_node(t, GUARD, b, g, advance(token, b), 0.0)
                for b in self.moves[node.agent]]
        self._order(node, kids + node.children)
        if self._backup:
            self._refresh(node)

    def _refresh(self, node: Node) -> bool:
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
        if changed and node.explore_count and self._backup:
            m = node.total_reward / node.explore_count
            m = node.lower if m < node.lower else node.upper if m > node.upper else m
            node.score = m if node.turn == GUARD else node.edge_penalty - m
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
        UCB (max for the agent, min for the guard, both as a maximum of ``q``) among the
        children the bounds leave open, i.e. those that can still beat a sibling's worst case
        (Theorems 1-2) and the window."""
        self.iterations += 1
        if self.iterations + self._count_offset >= len(self._isq):
            self._grow_tables()
        node = self.root
        path = [node]
        if node.upper - node.lower <= self.eps:
            child = self._settling_child()
            if child is not None:
                path.append(child)
                node = child
        alpha, beta = -math.inf, math.inf  # ancestors' window, relative to the current node
        eps, backup, window, bounded = self.eps, self._backup, self._window, self._bounded
        only_sibling = self._sibling and not backup
        bonus_of, inf = self._bonus, math.inf
        while True:
            if node.upper - node.lower <= eps:
                value = node.lower
                break
            kids = node.children
            if kids is None:
                kids = self._expand(node)
                if backup:
                    self._refresh(node)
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
                if only_sibling:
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
                if only_sibling:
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
                if node.option == COARSE:  # the options are exhausted: add the moves
                    self._refine(node)
                    return
                # Every child is settled or outside the window: back the bounds up; if that
                # proves the node it counts as an evaluation, else the ancestors now exclude it.
                for done in reversed(path):
                    if done.children is not None:
                        self._refresh(done)
                if not self.proven(node):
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

    def _backprop(self, path: list[Node], value: float) -> None:
        # Bounds change only along this path; once a node's interval is unchanged, so are its
        # ancestors' (stale ancestors elsewhere in a transposition DAG stay valid, only looser).
        # The node expanded this iteration (last or last but one) was refreshed already.
        isq = self._isq
        if not self._backup:
            for node in reversed(path):
                n = node.explore_count = node.explore_count + 1
                w = node.total_reward = node.total_reward + value
                node.inv_sqrt_count = isq[n]
                # GUARD is 1, AGENT 0
                node.score = w / n if node.turn else node.edge_penalty - w / n
                value -= node.edge_penalty
            return
        changed = True
        fresh = len(path) - 2
        i = len(path)
        for node in reversed(path):
            i -= 1
            n = node.explore_count = node.explore_count + 1
            w = node.total_reward = node.total_reward + value
            node.inv_sqrt_count = isq[n]
            if changed and node.children is not None:
                changed = self._refresh(node) or i >= fresh
            m = w / n
            m = node.lower if m < node.lower else node.upper if m > node.upper else m
            node.score = m if node.turn else node.edge_penalty - m
            value -= node.edge_penalty

    # ----------------------------------------------------------------- rollouts
    def _rollout(self, node: Node) -> float:
        """Play to the horizon from ``node``; return the future-relative value."""
        self.rollouts += 1
        if self._macro and node.option >= 0:  # finish the committed walk first
            node, hits = self._walk_option(node)
            return self._play_out(node) - self.P * hits
        return self._play_out(node)

    def _play_out(self, node: Node) -> float:
        """The rollout policy's play from ``node`` to the horizon (future-relative value)."""
        if self.options.rollout == "greedy":
            return self._greedy_rollout(node)
        if self._pick is None:
            return self._uniform_rollout(node)
        T, pick, detect, advance = self.T, self._pick, self.detect, self.advance
        t, a, g, token = node.t, node.agent, node.guard, node.token
        need = 2 * (T - t)
        if self._ri + need > len(self._ints):
            self._refill_ints(need)
        r, i = self._ints, self._ri
        hits = 0
        if node.turn == GUARD:
            g = pick[g][r[i]]
            i += 1
            hits += detect[g][a]
            t += 1
        for _ in range(T - t):
            a = pick[a][r[i]]
            token = advance(token, a)
            g = pick[g][r[i + 1]]
            i += 2
            hits += detect[g][a]
        self._ri = i
        return self.value(token) - self.P * hits

    def _uniform_rollout(self, node: Node) -> float:
        """The random rollout on graphs too irregular for pick tables (uniform floats)."""
        T = self.T
        moves, detect, advance = self.moves, self.detect, self.advance
        if self._ui + 2 * T + 2 > len(self._uniforms):
            self._refill(2 * T + 2)
        u, i = self._uniforms, self._ui
        t, a, g, token = node.t, node.agent, node.guard, node.token
        hits = 0
        if node.turn == GUARD:
            m = moves[g]
            g = m[int(u[i] * len(m))]
            i += 1
            hits += detect[g][a]
            t += 1
        while t < T:
            m = moves[a]
            a = m[int(u[i] * len(m))]
            token = advance(token, a)
            m = moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        self._ui = i
        return self.value(token) - self.P * hits

    def _greedy_rollout(self, node: Node) -> float:
        T, P, eps, n = self.T, self.P, self.options.epsilon, self.game.n
        moves, detect, advance = self.moves, self.detect, self.advance
        hitting, safe = self._hitting, self._safe
        t, a, g, token = node.t, node.agent, node.guard, node.token
        need = 5 * (T - t) + 2  # 3 draws per agent move, 2 per guard move
        if self._ui + need > len(self._uniforms):
            self._refill(need)
        u, i = self._uniforms, self._ui
        hits = 0
        if node.turn == GUARD:  # the pending guard move, then whole steps
            m = (hitting.get(g * n + a) or self._hitting_moves(g, a)) if u[i] >= eps else moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        for _ in range(T - t):
            m = (safe.get(a * n + g) or self._safe_moves(a, g)) if u[i] >= eps else moves[a]
            k = len(m)
            b = m[int(u[i + 1] * k)]
            new = advance(token, b)
            if new == token and k > 1:  # one second try for a move that changes the reward
                b = m[int(u[i + 2] * k)]
                new = advance(token, b)
            a, token = b, new
            m = ((hitting.get(g * n + a) or self._hitting_moves(g, a)) if u[i + 3] >= eps
                 else moves[g])
            g = m[int(u[i + 4] * len(m))]
            i += 5
            hits += detect[g][a]
        self._ui = i
        return self.value(token) - P * hits

    def _hitting_moves(self, g: int, a: int) -> tuple[int, ...]:
        """Guard moves from g that detect an agent on a (all moves when none does)."""
        out = tuple(h for h in self.moves[g] if self.detect[h][a]) or self.moves[g]
        self._hitting[g * self.game.n + a] = out
        return out

    def _safe_moves(self, a: int, g: int) -> tuple[int, ...]:
        """Agent moves from a that no guard reply from g can detect (all moves when none is)."""
        danger = self.can_hit[g] if self.P > 0 else 0
        out = tuple(b for b in self.moves[a] if not (danger >> b) & 1) or self.moves[a]
        self._safe[a * self.game.n + g] = out
        return out


def greedy_move(tree: SearchTree, turn: int, a: int, g: int, token: Any) -> int:
    """One-ply greedy completion past the tree: the agent maximises reward minus the penalty of
    an immediate detection; the guard detects when it can, else keeps to its first move."""
    if turn == AGENT:
        hit = tree.can_hit[g]
        return max(tree.moves[a], key=lambda b: tree.value(tree.advance(token, b))
                   - (tree.P if (hit >> b) & 1 else 0.0))
    for h in tree.moves[g]:
        if tree.detect[h][a]:
            return h
    return tree.moves[g][0]


#: Most visits a node inherits from the previous step's tree (subtree reuse): enough to steer
#: the first iterations, few enough for this step's own search to outweigh stale means.
WARM_START_VISITS = 256


def _state_key(node: Node, shift: int = 0) -> tuple:
    """A node's state (time shifted by ``shift``), with its commitment when it has one."""
    key = (node.t + shift, node.turn, node.agent, node.guard, node.token)
    return key if node.option < 0 else (*key, node.option)


def _node_table(tree: SearchTree) -> dict[tuple, Node]:
    """Every node of ``tree`` by state (its transposition table when it keeps one)."""
    if tree._table is not None:
        return tree._table
    out: dict[tuple, Node] = {}
    stack = [tree.root]
    while stack:
        node = stack.pop()
        key = _state_key(node)
        if key not in out or out[key].explore_count < node.explore_count:
            out[key] = node
        stack.extend(node.children or ())
    return out


#: Widest pick table (see :func:`_pick_tables`); beyond it random rollouts draw floats.
PICK_WIDTH_LIMIT = 5040

_CAN_HIT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_PICK: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _per_game(cache: weakref.WeakKeyDictionary, game: GameProtocol, build: Any) -> Any:
    """``build(game)``, computed once per game, or once for all the games that share their
    tables (``game.shared``, see ``StealthGame.with_starts``); games that cannot be weakly
    referenced are not cached."""
    game_key = getattr(game, "shared", game)
    try:
        return cache[game_key]
    except (KeyError, TypeError):
        pass
    out = build(game)
    try:
        cache[game_key] = out
    except TypeError:
        pass
    return out


def _can_hit(game: GameProtocol) -> list[int]:
    """``can_hit[g]``: bit set of agent nodes some guard move from g detects (one-ply lookahead);
    computed once per game."""
    return _per_game(_CAN_HIT, game, _build_can_hit)


def _build_can_hit(game: GameProtocol) -> list[int]:
    packed = np.packbits(np.asarray(game.detect_matrix, dtype=bool), axis=1, bitorder="little")
    rows = [int.from_bytes(row.tobytes(), "little") for row in packed]
    out = []
    for g in range(game.n):
        bits = 0
        for h in game.moves[g]:
            bits |= rows[h]
        out.append(bits)
    return out


def _pick_tables(game: GameProtocol) -> tuple[int, list[tuple[int, ...]]] | None:
    """(L, pick): ``pick[v]`` is ``moves[v]`` repeated to the common length L, the least common
    multiple of the move lists' lengths, so a uniform integer r in [0, L) makes ``pick[v][r]`` a
    uniformly random move (exactly) at the cost of two subscripts. None when L would exceed
    :data:`PICK_WIDTH_LIMIT` (very irregular graphs); computed once per game."""
    return _per_game(_PICK, game, _build_pick_tables)


def _build_pick_tables(game: GameProtocol) -> tuple[int, list[tuple[int, ...]]] | None:
    width = math.lcm(*{len(m) for m in game.moves if m})
    if width > PICK_WIDTH_LIMIT:
        return None
    return width, [m * (width // len(m)) if m else m for m in game.moves]
