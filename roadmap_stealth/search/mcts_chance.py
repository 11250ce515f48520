"""Monte-Carlo tree search through chance nodes: games with guard behaviours (docs/semantics.md
"Guards with behaviours", docs/mcts.md "Guards with behaviours").

The tree walks the :class:`~roadmap_stealth.game.behaviours.BehaviourGame`'s play interface:
agent nodes maximise, adversaries' sub-plies minimise (as against a team), and at a chance
node (a behaving guard's move) selection *samples* an outcome by its probability from the
search's seeded stream, among the outcomes not proven yet. What the tree keeps:

* each node's value is *future-relative* (final reward minus P times the detections still to
  come; the detection on the edge into a node is ``edge_penalty``), so transpositions over
  (t, turn, positions, guard memories, reward token) share statistics exactly;
* a decision node's estimate is the mean of the values backed up through it; a chance node's
  is the probability-weighted mean of its visited (or proven) outcomes' estimates, renormalised
  over them, and that estimate is what it backs up to its parent (not the sampled value, which
  would over-weight the outcomes still open);
* every node keeps a proven interval (MCTS-Solver through chance nodes): a fresh node's is the
  game's admissible bounds (:meth:`BehaviourGame.bounds`), exact in the solved tail; a decision
  node's is backed up by max / min of its children's, a chance node's is the weighted sum of
  its outcomes' (every outcome is created at expansion with the game's bounds, so an unvisited
  one counts with them). A chance node is proven when every outcome is, at the weighted sum.

Selection at decision nodes is UCB among the children whose interval can still change the
parent's answer (as :mod:`.mcts_tree`); rollouts play the agent (safe moves first, with
``greedy``), the behaving guards by their behaviours and the adversaries (detecting when they
can, with ``greedy``) to the horizon. :mod:`.mcts_chance_readout` reads the tree out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..errors import SolverError
from ..game.behaviours import CHANCE, Adversary, BehaviourGame, BehaviourState, with_behaviours
from ..game.core import AGENT, GUARD
from .mcts_streams import RandomStreams
from .mcts_tables import kind_can_hit
from .termination import Termination

INF = math.inf
#: seconds a time-budgeted search keeps for its read-out (the root children's walks and
#: lines: about 15 ms on a 25 x 15 grid at T = 8)
READ_OUT_SECONDS = 0.05


def chance_game(game: Any) -> BehaviourGame:
    """``game`` as a behaviour game (an all-adversary one when it has no behaviours)."""
    return game if isinstance(game, BehaviourGame) else with_behaviours(game, Adversary())


def check_chance_options(options: Any, warm_start: Any) -> None:
    """Refuse, before any work, the MCTS options the chance tree does not play."""
    if options.macro:
        raise SolverError("mcts: macro-actions are not available against guard behaviours")
    if warm_start is not None:
        raise SolverError("mcts: subtree reuse (warm_start) is not available against guard "
                          "behaviours")


class ChanceNode:
    """One node: ``state`` (past detections zeroed), ``player`` (AGENT, GUARD for an
    adversary, CHANCE), ``edge_penalty`` (the detection on the edge into it), visit statistics
    (``explore_count``, ``total_reward``, ``estimate``), the proven interval
    [``lower``, ``upper``] of its future-relative value, ``children`` and, at a chance node,
    ``probs`` (each outcome's probability, in children order)."""

    __slots__ = ("state", "player", "edge_penalty", "explore_count", "total_reward", "estimate",
                 "lower", "upper", "children", "probs")

    def __init__(self, state: BehaviourState, player: int, edge_penalty: float,
                 lower: float, upper: float) -> None:
        self.state = state
        self.player = player
        self.edge_penalty = edge_penalty
        self.explore_count = 0
        self.total_reward = 0.0
        self.estimate = 0.0
        self.lower = lower
        self.upper = upper
        self.children: list[ChanceNode] | None = None
        self.probs: list[float] | None = None

    def mean(self) -> float:
        """The estimate clipped into the proven interval (while unvisited: its midpoint, or
        its finite end, 0 when it has none)."""
        lo, hi = self.lower, self.upper
        if self.explore_count == 0:
            if math.isfinite(lo) and math.isfinite(hi):
                return 0.5 * (lo + hi)
            return lo if math.isfinite(lo) else hi if math.isfinite(hi) else 0.0
        m = self.estimate
        return lo if m < lo else hi if m > hi else m


class ChanceTree:
    """The search tree over a behaviour game (see the module docstring); the same driving
    interface as :class:`~.mcts_tree.SearchTree` (``iterate``, ``settled``, ``root``,
    ``iterations``, ``nodes``, ``reserve``)."""

    def __init__(self, game: Any, options: Any, seed: int | None = None,
                 termination: Termination | None = None) -> None:
        game = self.game = chance_game(game)
        self.options = options
        self.streams = RandomStreams(seed)
        self.T, self.P = game.horizon, game.penalty
        prune = options.prune
        self.backup = "backup" in prune
        self._bounded = self.backup or "sibling" in prune or "window" in prune
        self._tight, self._evasion = "reach" in prune, "evasion" in prune
        #: rules of :data:`.mcts_options.RULES` this tree does not apply
        self.skipped = ["window"] if "window" in prune else []
        self.greedy = options.rollout == "greedy"
        self.epsilon = options.epsilon
        self.table: dict | None = {} if options.transpositions else None
        self._bounds: dict = {}
        self.nodes = self.iterations = self.rollouts = 0
        #: seconds kept for the read-out under a time budget (its walks: milliseconds)
        self.reserve = 0.0
        if termination is not None and termination.max_seconds is not None:
            self.reserve = min(READ_OUT_SECONDS, 0.5 * termination.remaining())
        #: bit set of agent nodes guard i's next move may detect (rollouts' safe moves)
        self.hits = tuple(kind_can_hit(game, c) for c in game.guard_kinds)
        s0 = game.initial_state()
        lower, upper = self.fresh_bounds(s0, always=True)
        self.eps = 1e-9 * max(1.0, abs(lower), abs(upper))
        self.root = ChanceNode(s0, AGENT, 0.0, lower, upper)
        if self.table is not None:
            self.table[s0] = self.root
        spread = upper - lower if math.isfinite(upper - lower) else 1.0
        self.c = options.c if options.c is not None else options.c_scale * max(spread, 1e-9)

    # ----------------------------------------------------------------- bounds
    def step_chance(self, state: BehaviourState) -> float:
        """The probability that the step under way (the agent moved, ``state.turn`` a guard's
        sub-move) is detected when every adversary still to move detects the agent if it can
        (the exact expected detection of a last step)."""
        game = self.game
        a, g, rank = state.agent, state.guard, game.rank
        mover = rank[state.turn - GUARD]
        for i in game.adversaries:
            rows = game.guard_detect[i]
            if rank[i] < mover:
                if rows[g[i]][a]:
                    return 1.0
            elif (self.hits[i][g[i]] >> a) & 1:
                return 1.0
        return game.step_detection(a, g, state.memory, state.turn)

    def exact_tail(self, state: BehaviourState) -> float | None:
        """The exact future value of a state in the solved tail (``tail`` plies before the
        horizon: the adversaries' and behaving guards' last sub-moves, then the agent's last
        move); None elsewhere."""
        k, tail, value = self.T - state.t, self.options.tail, self.game.reward.value
        if state.turn == AGENT:
            if k == 0:
                return value(state.token)
            if k == 1 and tail >= 2:
                apply = self.game.apply
                return max(value(after.token) - self.P * self.step_chance(after)
                           for after in (apply(state, b) for b in self.game.moves[state.agent]))
            return None
        if k == 1 and tail >= 1:
            return value(state.token) - self.P * self.step_chance(state)
        return None

    def fresh_bounds(self, state: BehaviourState, always: bool = False) -> tuple[float, float]:
        """Admissible interval of a fresh node (exact in the solved tail); unbounded when no
        rule reads bounds, unless ``always``."""
        exact = self.exact_tail(state)
        if exact is not None:
            return exact, exact
        if not (self._bounded or always):
            return -INF, INF
        got = self._bounds.get(state)
        if got is None:
            got = self._bounds[state] = self.game.bounds(state, self._tight, self._evasion)
        return got

    # ----------------------------------------------------------------- nodes
    def child(self, state: BehaviourState, move: int) -> ChanceNode:
        """The node after ``move`` from ``state`` (a transposition's when shared)."""
        game = self.game
        after = game.apply(state, move)
        penalty = self.P * after.detections
        if after.detections:
            after = after._replace(detections=0)
        table = self.table
        if table is not None:
            node = table.get(after)
            if node is not None:
                return node
        self.nodes += 1
        player = AGENT if after.turn == AGENT else game.current_player(after)
        node = ChanceNode(after, player, penalty, *self.fresh_bounds(after))
        if table is not None:
            table[after] = node
        return node

    def expand(self, node: ChanceNode) -> list[ChanceNode]:
        game, state = self.game, node.state
        if node.player == CHANCE:
            outcomes = game.chance_outcomes(state)
            kids = [self.child(state, m) for m, _ in outcomes]
            node.probs = [float(p) for _, p in outcomes]
        else:
            kids = [self.child(state, m) for m in game.legal_moves(state)]
            if self.options.order == "random":
                kids = [kids[i] for i in self.streams.shuffled(len(kids))]
            if self.options.ordering:  # stable: ties keep the base order
                if node.player == AGENT:
                    kids.sort(key=lambda k: (-k.upper, -k.lower))
                else:
                    kids.sort(key=lambda k: (k.lower - k.edge_penalty, k.upper - k.edge_penalty))
        node.children = kids
        return kids

    def backed_up(self, node: ChanceNode) -> tuple[float, float]:
        """The interval its children's intervals give ``node``."""
        kids = node.children
        if node.player == CHANCE:
            lo = hi = 0.0
            for k, p in zip(kids, node.probs, strict=True):
                lo += p * (k.lower - k.edge_penalty)
                hi += p * (k.upper - k.edge_penalty)
            return lo, hi
        pick = max if node.player == AGENT else min
        return (pick(k.lower - k.edge_penalty for k in kids),
                pick(k.upper - k.edge_penalty for k in kids))

    def refresh(self, node: ChanceNode) -> None:
        """Intersect ``node``'s interval with its children's (only ever tightens it)."""
        lo, hi = self.backed_up(node)
        if lo > node.lower:
            node.lower = lo
        if hi < node.upper:
            node.upper = hi
        if node.lower > node.upper:  # rounding of the weighted sums: one point
            node.lower = node.upper = 0.5 * (node.lower + node.upper)

    def proven(self, node: ChanceNode) -> bool:
        return node.upper - node.lower <= self.eps

    def reaches(self, node: ChanceNode, kid: ChanceNode) -> bool:
        """``kid`` is proven to reach ``node``'s proven value (a best move there)."""
        if node.player == AGENT:
            return kid.lower - kid.edge_penalty >= node.lower - self.eps
        return kid.upper - kid.edge_penalty <= node.upper + self.eps

    def settled(self) -> bool:
        """The root's expected value is proven and so is a first move reaching it."""
        root = self.root
        return (self.proven(root) and root.children is not None
                and any(self.reaches(root, k) for k in root.children))

    # ----------------------------------------------------------------- one iteration
    def iterate(self) -> None:
        """One selection - expansion - evaluation - backpropagation pass."""
        self.iterations += 1
        node, path = self.root, [self.root]
        while True:
            if self.proven(node):
                value = node.lower
                break
            if node.children is None:
                if node.explore_count == 0 and node is not self.root:
                    value = self.rollout(node.state)
                    break
                self.expand(node)
                if self.backup:
                    self.refresh(node)
                    if self.proven(node):
                        value = node.lower
                        break
            child = self.select(node)
            if child is None:  # the bounds settle the node: its value is their best
                value = self.settled_value(node)
                break
            path.append(child)
            node = child
        self.backprop(path, value)

    def select(self, node: ChanceNode) -> ChanceNode | None:
        """The child to descend to: UCB among the open children at a decision node, a draw
        by probability among the unproven outcomes at a chance node; None when none is."""
        kids, eps = node.children, self.eps
        if node.player == CHANCE:
            open_kids = [(k, p) for k, p in zip(kids, node.probs, strict=True)
                         if not self.proven(k)]
            if not open_kids:
                return None
            s = self.streams
            if s.ui >= len(s.uniforms):
                s.refill(1)
            u = s.uniforms[s.ui] * sum(p for _, p in open_kids)
            s.ui += 1
            for k, p in open_kids:
                u -= p
                if u < 0:
                    return k
            return open_kids[-1][0]
        sign = 1.0 if node.player == AGENT else -1.0
        bonus = self.c * math.sqrt(2.0 * math.log(max(node.explore_count, 1)))
        if self._bounded:  # the best proven bound among the children (Theorems 1-2, backup)
            if sign > 0:
                cut = max(k.lower - k.edge_penalty for k in kids) + eps
            else:
                cut = -(min(k.upper - k.edge_penalty for k in kids) - eps)
        else:
            cut = -INF
        best, best_score = None, -INF
        for k in kids:
            optimistic = k.upper - k.edge_penalty if sign > 0 else -(k.lower - k.edge_penalty)
            if optimistic <= cut:
                continue
            if k.explore_count == 0:
                return k
            score = sign * (k.mean() - k.edge_penalty) + bonus / math.sqrt(k.explore_count)
            if score > best_score:
                best, best_score = k, score
        return best

    def settled_value(self, node: ChanceNode) -> float:
        """The value of a node none of whose children is open: the best proven bound (within
        eps of the node's value), the weighted sum at a chance node."""
        lo, hi = self.backed_up(node)
        return lo if node.player != GUARD else hi

    def backprop(self, path: list[ChanceNode], value: float) -> None:
        for node in reversed(path):
            node.explore_count += 1
            if node.player == CHANCE and node.children is not None:
                value = self.chance_estimate(node, value)
                node.estimate = value
            else:
                node.total_reward += value
                node.estimate = node.total_reward / node.explore_count
            if self.backup and node.children is not None:
                self.refresh(node)
            value -= node.edge_penalty

    def chance_estimate(self, node: ChanceNode, value: float) -> float:
        """The probability-weighted mean of the visited or proven outcomes' estimates,
        renormalised over them (``value`` when none is)."""
        total = weight = 0.0
        for k, p in zip(node.children, node.probs, strict=True):
            if k.explore_count or self.proven(k):
                total += p * (k.mean() - k.edge_penalty)
                weight += p
        return total / weight if weight > 0 else value

    # ----------------------------------------------------------------- rollouts
    def rollout(self, state: BehaviourState) -> float:
        """Play to the horizon from ``state`` by the rollout policy; the future-relative
        value."""
        self.rollouts += 1
        game, s = self.game, self.streams
        need = 3 * (game.team_size + 1) * (self.T - state.t + 1)
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        apply, legal, player_of = game.apply, game.legal_moves, game.current_player
        greedy, eps, rows = self.greedy, self.epsilon, game.guard_detect
        while not (state.turn == AGENT and state.t >= self.T):
            moves = legal(state)
            player = player_of(state)
            if player == AGENT:
                if greedy and u[i + 2] >= eps:
                    moves = self.safe_moves(state)
            elif player == GUARD and greedy and u[i + 2] >= eps:
                guard = state.turn - GUARD
                seen = [h for h in moves if rows[guard][h][state.agent]]
                moves = seen or moves
            state = apply(state, moves[int(u[i] * len(moves))])  # chance: uniform outcomes
            i += 3
        s.ui = i
        return game.reward.value(state.token) - self.P * state.detections

    def safe_moves(self, state: BehaviourState) -> Sequence[int]:
        """The agent's moves no guard's next move can detect (all when none is)."""
        moves = self.game.moves[state.agent]
        if self.P <= 0:
            return moves
        danger = 0
        for hits, g in zip(self.hits, state.guard, strict=True):
            danger |= hits[g]
        return [b for b in moves if not (danger >> b) & 1] or moves

