"""The Monte-Carlo search tree itself: selection, expansion, evaluation, backpropagation.

This is the paper's Algorithms 2-4 (UCB selection, max at agent levels and min at guard levels;
expansion; uniformly random rollouts to the horizon; backpropagation; pruning of expanded nodes
with the sibling bounds of Theorems 1-2) plus improvements that keep it a Monte-Carlo tree
search, each one switchable (see :class:`MCTSOptions`):

``backup``
    proven bounds backed up the tree (score-bounded MCTS, Cazenave & Saffidine 2010; the MCTS-solver
    of Winands et al. 2008 is the special case of proven values): every node keeps an interval
    [lo, hi] that surely holds its minimax value; a parent's interval is recomputed from its
    children's after each iteration, so proofs travel up.
``window``
    the alpha-beta window of the ancestors' intervals restricts selection: a child whose interval
    cannot reach into the window is not explored (its bounds stay valid, they are just not needed).
``sibling``
    the paper's Theorems 1-2: a child whose best case cannot beat a sibling's worst case is pruned.
``transpositions``
    nodes are shared by (time, mover, agent node, guard node, seen set); values are kept relative
    to the node (past detections excluded) so sharing is exact.
``tail``
    the last ``tail`` plies are solved exactly when a node is created (an MCTS-minimax hybrid,
    Baier & Winands 2013): with ``tail=2`` the agent's last move and the guard's last reply.
``rollout``
    ``random`` (the paper) or ``greedy`` (the agent prefers safe moves that see something new, the
    guard prefers moves that detect; a fraction ``epsilon`` of moves stays uniform).

Values stored in a node are *future-relative*: final area minus P times the detections still to
come, so a transposition reached with a different detection history shares statistics exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError
from .mcts_tables import GameTables

RULES = ("sibling", "backup", "window")
ROLLOUTS = ("random", "greedy")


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
    order: str = "bounds"
    """Order in which unvisited children are tried: ``bounds`` (most promising static bound
    first, ties at random) or ``random`` (the paper)."""

    def __post_init__(self) -> None:
        unknown = set(self.prune) - set(RULES)
        if unknown:
            raise SolverError(
                f"unknown MCTS pruning rule(s) {', '.join(sorted(unknown))}; "
                f"choose from {', '.join(RULES)}"
            )
        if self.rollout not in ROLLOUTS:
            raise SolverError(f"unknown rollout policy {self.rollout!r}; choose from {ROLLOUTS}")
        if self.order not in ("bounds", "random"):
            raise SolverError(f"unknown child order {self.order!r}; choose bounds or random")
        if self.tail not in (0, 1, 2):
            raise SolverError(f"tail must be 0, 1 or 2 exact plies, got {self.tail}")
        if self.c is not None and not (math.isfinite(self.c) and self.c >= 0):
            raise SolverError(f"exploration constant c must be finite and >= 0, got {self.c}")
        if not (math.isfinite(self.c_scale) and self.c_scale >= 0):
            raise SolverError(f"c_scale must be finite and >= 0, got {self.c_scale}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise SolverError(f"epsilon must lie in [0, 1], got {self.epsilon}")

    @classmethod
    def paper(cls, c: float | None = None) -> MCTSOptions:
        """The paper's Algorithms 2-4: random rollouts, random child order, sibling pruning only."""
        return cls(
            c=c, prune=frozenset({"sibling"}), transpositions=False, tail=0, rollout="random",
            order="random",
        )


class Node:
    """One search-tree node. ``agent_turn``: the agent moves next (a MAX node)."""

    __slots__ = ("t", "agent_turn", "a", "g", "seen", "n", "w", "lo", "hi", "kids", "pens")

    def __init__(self, t: int, agent_turn: bool, a: int, g: int, seen: int) -> None:
        self.t = t
        self.agent_turn = agent_turn
        self.a = a
        self.g = g
        self.seen = seen
        self.n = 0
        self.w = 0.0
        self.lo = -math.inf
        self.hi = math.inf
        self.kids: list[Node] | None = None
        self.pens: list[float] | None = None

    def mean(self) -> float:
        """Mean rollout value clipped into the proven interval."""
        if self.n == 0:
            return 0.5 * (self.lo + self.hi)
        return min(max(self.w / self.n, self.lo), self.hi)


class SearchTree:
    """A Monte-Carlo search tree over :class:`GameTables`; call :meth:`iterate` repeatedly."""

    def __init__(self, tables: GameTables, options: MCTSOptions, seed: int | None = None) -> None:
        self.tables = tables
        self.options = options
        self.rng = np.random.default_rng(seed)
        self._uniforms: list[float] = []
        self._ui = 0
        self._table: dict[tuple, Node] | None = {} if options.transpositions else None
        self.nodes = 0  # nodes created, root excluded
        self.iterations = 0
        self.rollouts = 0
        self.eps = 1e-9
        self.root = self._new_node(0, True, tables.agent_start, tables.guard_start, tables.seen0)
        self.nodes = 0
        scale = max(1.0, abs(self.root.lo), abs(self.root.hi))
        self.eps = 1e-9 * scale
        spread = self.root.hi - self.root.lo
        self.c = options.c if options.c is not None else options.c_scale * max(spread, 1e-9)
        self._backup = "backup" in options.prune
        self._window = "window" in options.prune
        self._sibling = "sibling" in options.prune

    # ----------------------------------------------------------------- randomness
    def _refill(self) -> None:
        self._uniforms = self.rng.random(4096).tolist()
        self._ui = 0

    def _uniform(self) -> float:
        if self._ui >= len(self._uniforms):
            self._refill()
        u = self._uniforms[self._ui]
        self._ui += 1
        return u

    # ----------------------------------------------------------------- nodes and bounds
    def _new_node(self, t: int, agent_turn: bool, a: int, g: int, seen: int) -> Node:
        table = self._table
        if table is not None:
            key = (t, agent_turn, a, g, seen)
            node = table.get(key)
            if node is not None:
                return node
        node = Node(t, agent_turn, a, g, seen)
        self._static_bounds(node)
        self.nodes += 1
        if table is not None:
            table[key] = node
        return node

    def _static_bounds(self, node: Node) -> None:
        """Admissible interval of a fresh node; exact when it lies within the solved tail."""
        tb = self.tables
        T, P = tb.horizon, tb.penalty
        k = T - node.t  # agent moves still to come after this node's own ply
        area = tb.area
        if node.agent_turn:
            if k == 0:
                node.lo = node.hi = area(node.seen)
                return
            if k == 1 and self.options.tail >= 2:
                can_hit = tb.can_hit[node.g]
                best = -math.inf
                for b in tb.agent_moves[node.a]:
                    v = area(node.seen | tb.vis[b]) - (P if (can_hit >> b) & 1 else 0.0)
                    if v > best:
                        best = v
                node.lo = node.hi = best
                return
            node.hi = area(node.seen | tb.reach(k)[node.a])
            node.lo = area(node.seen) - P * k
        else:
            if k == 0 and self.options.tail >= 1:
                hit = (tb.can_hit[node.g] >> node.a) & 1
                node.lo = node.hi = area(node.seen) - (P if hit else 0.0)
                return
            node.hi = area(node.seen | tb.reach(k)[node.a])
            node.lo = area(node.seen) - P * (k + 1)

    def _expand(self, node: Node) -> None:
        tb = self.tables
        kids: list[Node] = []
        pens: list[float] = []
        if node.agent_turn:
            vis = tb.vis
            for b in tb.agent_moves[node.a]:
                kids.append(self._new_node(node.t + 1, False, b, node.g, node.seen | vis[b]))
                pens.append(0.0)
        else:
            detect, a, P = tb.detect, node.a, tb.penalty
            for h in tb.guard_moves[node.g]:
                kids.append(self._new_node(node.t, True, a, h, node.seen))
                pens.append(P if (detect[h] >> a) & 1 else 0.0)
        order = self._order(node.agent_turn, kids, pens)
        node.kids = [kids[i] for i in order]
        node.pens = [pens[i] for i in order]

    def _order(self, agent_turn: bool, kids: list[Node], pens: list[float]) -> list[int]:
        noise = self.rng.random(len(kids))
        if self.options.order == "random":
            return [int(i) for i in np.argsort(noise)]
        if agent_turn:  # most optimistic first, then the better worst case
            keys = [(-(k.hi - p), -(k.lo - p), r)
                    for k, p, r in zip(kids, pens, noise, strict=True)]
        else:
            keys = [((k.lo - p), (k.hi - p), r)
                    for k, p, r in zip(kids, pens, noise, strict=True)]
        return sorted(range(len(kids)), key=keys.__getitem__)

    def _refresh(self, node: Node) -> None:
        """Back up the children's intervals into ``node`` (only ever tightens it)."""
        kids, pens = node.kids, node.pens
        if node.agent_turn:
            lo = max(k.lo - p for k, p in zip(kids, pens, strict=True))
            hi = max(k.hi - p for k, p in zip(kids, pens, strict=True))
        else:
            lo = min(k.lo - p for k, p in zip(kids, pens, strict=True))
            hi = min(k.hi - p for k, p in zip(kids, pens, strict=True))
        if lo > node.lo:
            node.lo = lo
        if hi < node.hi:
            node.hi = hi

    def proven(self, node: Node) -> bool:
        return node.hi - node.lo <= self.eps

    # ----------------------------------------------------------------- one iteration
    def iterate(self) -> None:
        """One selection - expansion - evaluation - backpropagation pass."""
        self.iterations += 1
        node = self.root
        path = [node]
        pens = [0.0]  # pens[i]: detection penalty on the edge path[i-1] -> path[i]
        alpha, beta = -math.inf, math.inf  # window, relative to the current node
        eps = self.eps
        while True:
            if self.proven(node):
                value = node.lo
                break
            if node.kids is None:
                self._expand(node)
                if self._backup:
                    self._refresh(node)
                    if self.proven(node):
                        value = node.lo
                        break
            child, pen = self._select(node, alpha, beta, eps)
            if child is None:
                # Every child is settled or outside the window: back the bounds up; if that
                # proves the node, it counts as an evaluation, else the ancestors now exclude it.
                for done in reversed(path):
                    if done.kids is not None:
                        self._refresh(done)
                if not self.proven(node):
                    return
                value = node.lo
                break
            if self._window:
                if node.agent_turn:
                    alpha = max(alpha, node.lo)
                else:
                    beta = min(beta, node.hi)
                alpha, beta = alpha + pen, beta + pen
            path.append(child)
            pens.append(pen)
            node = child
            if child.n == 0:
                value = child.lo if self.proven(child) else self._rollout(child)
                break
        self._backprop(path, pens, value)

    def _select(self, node: Node, alpha: float, beta: float, eps: float):
        kids, pens = node.kids, node.pens
        agent_turn = node.agent_turn
        # The exclusion threshold: the node's own interval (siblings) and/or the ancestors' window.
        if agent_turn:
            cut = -math.inf
            if self._sibling or self._backup:
                cut = max(k.lo - p for k, p in zip(kids, pens, strict=True))
            if self._window and alpha > cut:
                cut = alpha
        else:
            cut = math.inf
            if self._sibling or self._backup:
                cut = min(k.hi - p for k, p in zip(kids, pens, strict=True))
            if self._window and beta < cut:
                cut = beta
        pruning = self._sibling or self._backup or self._window
        log_n = math.log(node.n) if node.n > 1 else 0.0
        c2 = self.c * self.c * 2.0 * log_n
        best, best_pen, best_score = None, 0.0, -math.inf
        for k, p in zip(kids, pens, strict=True):
            if pruning:
                if agent_turn:
                    if k.hi - p <= cut + eps:
                        continue
                elif k.lo - p >= cut - eps:
                    continue
            if k.n == 0:
                return k, p
            mean = (k.mean() if self._backup else k.w / k.n) - p
            bonus = math.sqrt(c2 / k.n)
            score = mean + bonus if agent_turn else -(mean - bonus)
            if score > best_score:
                best, best_pen, best_score = k, p, score
        return best, best_pen

    def _backprop(self, path: list[Node], pens: list[float], value: float) -> None:
        backup = self._backup
        for i in range(len(path) - 1, -1, -1):
            node = path[i]
            node.n += 1
            node.w += value
            if backup and node.kids is not None:
                self._refresh(node)
            value -= pens[i]

    # ----------------------------------------------------------------- rollouts
    def _rollout(self, node: Node) -> float:
        """Play to the horizon from ``node``; return the future-relative value."""
        self.rollouts += 1
        tb = self.tables
        T, P = tb.horizon, tb.penalty
        amoves, gmoves, vis, detect = tb.agent_moves, tb.guard_moves, tb.vis, tb.detect
        if self._ui + 2 * T + 2 > len(self._uniforms):
            self._refill()
        u, i = self._uniforms, self._ui
        t, a, g, seen = node.t, node.a, node.g, node.seen
        hits = 0
        if self.options.rollout == "random":
            if not node.agent_turn:
                moves = gmoves[g]
                g = moves[int(u[i] * len(moves))]
                i += 1
                hits += (detect[g] >> a) & 1
            while t < T:
                moves = amoves[a]
                a = moves[int(u[i] * len(moves))]
                seen |= vis[a]
                moves = gmoves[g]
                g = moves[int(u[i + 1] * len(moves))]
                i += 2
                hits += (detect[g] >> a) & 1
                t += 1
            self._ui = i
            return tb.area(seen) - P * hits
        return self._greedy_rollout(node)

    def _greedy_rollout(self, node: Node) -> float:
        tb = self.tables
        T, P, eps = tb.horizon, tb.penalty, self.options.epsilon
        amoves, gmoves, vis, detect, can_hit = (
            tb.agent_moves, tb.guard_moves, tb.vis, tb.detect, tb.can_hit)
        uniform = self._uniform
        t, a, g, seen = node.t, node.a, node.g, node.seen
        hits = 0
        guard_first = not node.agent_turn
        while True:
            if guard_first:
                moves = gmoves[g]
                if uniform() >= eps:
                    hitting = [h for h in moves if (detect[h] >> a) & 1]
                    if hitting:
                        moves = hitting
                g = moves[int(uniform() * len(moves))]
                hits += (detect[g] >> a) & 1
            if t >= T:
                break
            moves = amoves[a]
            if uniform() >= eps:
                danger = can_hit[g] if P > 0 else 0
                safe = [b for b in moves if not (danger >> b) & 1] or list(moves)
                fresh = [b for b in safe if vis[b] & ~seen]
                moves = fresh or safe
            a = moves[int(uniform() * len(moves))]
            seen |= vis[a]
            t += 1
            guard_first = True
        return tb.area(seen) - P * hits
