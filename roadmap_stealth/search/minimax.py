"""Depth-first minimax with every sound pruning rule, each switchable by name.

Rules (``prune=`` names; all on by default, see docs/pruning.md for the proofs):

* ``alphabeta``  classical alpha-beta window cutoffs (fail-soft);
* ``sibling``    the paper's Theorems 1 and 2: a child whose best case cannot beat a sibling's
                 worst case (or proven value), or that falls outside the window, is not expanded;
* ``reach``      tighter gain bound F: reward still collectable from nodes within the remaining
                 moves (off: the paper's "everything not yet collected");
* ``evasion``    detection bounds from the hide-and-seek game on (agent, guard) positions: the
                 detections the guard can force whatever the agent does (off: the paper's worst
                 case "detected at every remaining step", best case "never");
* ``tt``         transposition table over (t, agent, guard, token), storing value bounds;
* ``history``    the sound version of the paper's Theorem 3: states with the same (t, agent,
                 guard) bound each other through the reward's transfer bound
                 (``U(S) <= U(S') + area(S minus S')``);
* ``ordering``   move ordering: agent moves by upper bound, guard moves by forced detections;
* ``aspiration`` root window opened just below a cheap proven lower bound;
* ``leaf``       the last step in closed form (reward minus P if any guard reply detects);
* ``beam``       the cheap proven strategy also tries the best open-loop path a beam search finds
                 (:mod:`.open_loop`): a higher aspiration window, a better answer if stopped;
* ``reply``      a child with one agent move left after the guard's reply is bounded by its
                 replies' closed forms (rule ``leaf``'s formula), most detecting first, until one
                 falls to the cut threshold: the cut needs no node below the child.

Search values are *future* values W(t, a, g, token) = final reward - P * (detections after t);
the detections already suffered are a constant offset and are left out so that transpositions
from different histories share entries.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Solver, fallback_strategy
from .open_loop import beam_strategy
from .team_minimax import team_search
from .termination import BudgetExhausted, Termination

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol

RULES = ("alphabeta", "sibling", "reach", "evasion", "tt", "history", "ordering", "aspiration",
         "leaf", "beam", "reply")

INF = math.inf


class MinimaxSolver(Solver):
    """Exact minimax with the rules in ``self.prune`` (default: all of them).

    ``_search`` runs three searches on one recursion built by :meth:`_recursion`: the root
    search (inside an aspiration window, :meth:`_root_search`), then the step-2 policy
    (:meth:`_policy_search`). The recursion is a pair of closures over local names because
    attribute look-ups in the hot loop cost measurably (see docs/solvers.md).
    """

    name = "minimax"
    rules = RULES
    default_rules = RULES
    supports_teams = True  # a team game is searched by .team_minimax (its sub-plies)

    def __init__(self, game: GameProtocol, *, history_size: int = 4, **kwargs: Any) -> None:
        super().__init__(game, **kwargs)
        self.history_size = int(history_size)
        self._exposed: dict[int, bytes] = {}  # per guard node, see _exposure

    def _search(self, termination: Termination):
        if self.game.team_size > 1:
            return team_search(self, termination, _table_store)
        self.stats = {"tt_hits": 0, "history_cuts": 0, "sibling_cuts": 0, "ab_cuts": 0}
        table: dict = {}
        max_node, nodes_so_far = self._recursion(termination, table)
        value, pv = self._root_search(max_node, termination)
        main_nodes = self.nodes = nodes_so_far()
        policy: dict[int, int] = {}
        if self.want_policy and self.game.horizon >= 2:
            policy = self._policy_search(max_node, pv, table)
            self.stats["policy_nodes"] = nodes_so_far() - main_nodes
        self.stats["table_entries"] = len(table)
        self.nodes = main_nodes
        return value, pv, policy

    def _root_search(self, max_node, termination: Termination) -> tuple[float, tuple[int, ...]]:
        """The game's value and principal variation; inside an aspiration window opened just
        below a proven cheap strategy's value (rule ``aspiration``), which is also offered as
        the fallback answer (with rule ``beam``, the better of the greedy paths and the beam's
        path)."""
        game = self.game
        tok0 = game.initial_token()
        start = (0, game.agent_start, game.guard_start, tok0, game.reward.value(tok0))
        alpha = -INF
        if "beam" in self.prune:
            found = beam_strategy(game, stop=lambda: termination.should_stop(0))
            if found is not None:
                self.offer(*found)
                self.stats["beam_value"] = found[0]
        if "aspiration" in self.prune:
            self.offer(*fallback_strategy(game))
            seed_value = self.best[0]
            alpha = seed_value - 1e-9 * max(1.0, abs(seed_value))
        value, pv = max_node(*start, alpha, INF)
        if value <= alpha:  # only by rounding: search again with the full window
            value, pv = max_node(*start, -INF, INF)
        return value, pv

    def _policy_search(self, max_node, pv: tuple[int, ...], table: dict) -> dict[int, int]:
        """The agent's best second move after each guard reply to its proven first move.

        The value is proven by now: a budget or Ctrl-C here only shortens the policy
        (``stats["policy_incomplete"]``)."""
        game = self.game
        reward, guard_start = game.reward, game.guard_start
        first = pv[0]
        use_window = "aspiration" in self.prune
        tok1 = reward.advance(game.initial_token(), first)
        v1 = reward.value(tok1)
        policy: dict[int, int] = {}
        try:
            for reply in game.moves[guard_start]:
                if reply == pv[1]:
                    policy[reply] = pv[2]
                    continue
                # rule aspiration: the main search left a lower bound on this reply's state,
                # and the best move's value is at least that: the window opens just below it
                known = table.get((1, first, reply, tok1)) if use_window else None
                alpha = -INF if known is None else known[0] - 1e-9 * max(1.0, abs(known[0]))
                value, sub = max_node(1, first, reply, tok1, v1, alpha, INF)
                if value <= alpha or not sub:  # only by rounding: the full window
                    value, sub = max_node(1, first, reply, tok1, v1, -INF, INF)
                policy[reply] = sub[0]
        except BudgetExhausted:
            self.stats["policy_incomplete"] = True
        except KeyboardInterrupt:
            self.stats["policy_incomplete"] = True
            self.late_interrupt = True
        return policy

    def _table_lookup(self, table: dict):
        """``bounds(t, a, g, tok, alpha, beta) -> (lo, hi, answer)``: the value bounds the
        transposition table (rule ``tt``) and the history of same-position states (rule
        ``history``) give; ``answer`` is (value, pv) when they already decide the node."""
        use_table, use_history = "tt" in self.prune, "history" in self.prune
        transfer = self.game.reward.transfer_bound
        recent: dict = {}
        history_size = self.history_size
        stats = self.stats

        def bounds(t, a, g, tok, alpha, beta):
            lo, hi = -INF, INF
            entry = table.get((t, a, g, tok)) if use_table else None
            if entry is not None:
                lo, hi, pv = entry
                if (lo == hi and pv) or lo >= beta or hi <= alpha:
                    stats["tt_hits"] += 1
                    return lo, hi, ((lo, pv) if lo == hi and pv else (lo, ()) if lo >= beta
                                    else (hi, ()))
            if not use_history:
                return lo, hi, None
            others = recent.get((t, a, g))
            if not others:
                recent[(t, a, g)] = [tok]
                return lo, hi, None
            for other in others:
                if other == tok:
                    continue
                known = table.get((t, a, g, other))
                if known is None:
                    continue
                if known[1] < hi:
                    gap = transfer(other, tok)
                    if gap is not None:
                        hi = min(hi, known[1] + gap)
                if known[0] > lo:
                    gap = transfer(tok, other)
                    if gap is not None:
                        lo = max(lo, known[0] - gap)
            if lo >= beta or hi <= alpha:
                stats["history_cuts"] += 1
                return lo, hi, ((lo if lo >= beta else hi), ())
            if tok not in others:
                others.append(tok)
                if len(others) > history_size:
                    others.pop(0)
            return lo, hi, None

        return bounds

    def _recursion(self, termination: Termination, table: dict):
        """``(max_node, nodes_so_far)``: the fail-soft recursion ``max_node(t, a, g, tok, value,
        alpha, beta) -> (W, pv)`` over agent-to-move states with the rules in ``self.prune``, and
        its node count (``tally``, shared with the pieces that create nodes). A budget or Ctrl-C
        unwinds through every open node, which leaves on the exception, as ``upper``, a proven
        upper bound on its W (:meth:`_stopped_bounds`)."""
        game, rules, stats = self.game, set(self.prune), self.stats
        horizon, moves = game.horizon, game.moves
        use_alphabeta, use_sibling = "alphabeta" in rules, "sibling" in rules
        use_ordering, use_table = "ordering" in rules, bool({"tt", "history"} & rules)
        use_evasion, forced_agent_first, forced_guard_first = self._forced_detections()
        bounds = self._table_lookup(table) if use_table else None
        remember = _table_store(table)
        ordered = self._child_order()
        tally, tick = self._node_tally(termination)
        leaf = self._last_step(tally, tick) if "leaf" in rules else None
        agent_child, eager_children, least_exposed = self._agent_children(
            use_evasion, forced_guard_first, tally, tick)
        reply_upper = (self._reply_bound(forced_agent_first)
                       if use_sibling and "reply" in rules else None)
        agent_stopped, guard_stopped = self._stopped_bounds(agent_child)
        recurse: list = [None]  # max_node, once defined (the guard node calls back into it)
        min_node = self._guard_node(recurse, tally, tick, use_evasion, guard_stopped,
                                    self._guard_replies(forced_agent_first, ordered))

        def max_node(t, a, g, tok, v, alpha, beta):
            """W at an agent-to-move state; fail-soft within (alpha, beta)."""
            if t == horizon:
                return v, ()
            k = horizon - t
            if leaf is not None and k == 1:
                return leaf(t, g, tok, ordered(moves[a]), alpha, beta)
            lo, hi = -INF, INF
            if use_table:
                lo, hi, answer = bounds(t, a, g, tok, alpha, beta)
                if answer is not None:
                    return answer
            alpha0, beta0 = alpha, beta
            best, best_pv, floor, kid = -INF, (), -INF, None
            eager = use_ordering and k >= 3
            kids = ordered(moves[a])
            if eager:  # deep subtree: create every child now, best upper bound first
                kids, floor = eager_children(kids, g, tok, k)
            elif use_ordering:  # shallow subtree: children made lazily, least-exposed first
                kids = least_exposed(kids, g, k)
            try:
                for kid in kids:
                    if eager:
                        upper, a2, tok2, v2 = kid
                    else:
                        tally[0] += 1
                        if tally[0] >= tally[1]:
                            tick()
                        upper, a2, tok2, v2 = agent_child(kid, g, tok, k, use_sibling)
                    if use_sibling:
                        limit = max(best, alpha) if use_alphabeta else best
                        if k == 2 and reply_upper is not None and -INF < limit < upper >= floor:
                            upper = min(upper, reply_upper(a2, g, tok2, limit))
                        if upper <= limit or upper < floor:
                            stats["sibling_cuts"] += 1
                            if upper > best:
                                best = upper
                            continue
                    m, pv = min_node(t, a2, g, tok2, v2, alpha, beta)
                    if m > best:
                        best, best_pv = m, (a2, *pv)
                        if t == 0 and m > alpha:
                            self.offer(m, best_pv)
                    if use_alphabeta:
                        if m > alpha:
                            alpha = m
                        if alpha >= beta:
                            stats["ab_cuts"] += 1
                            break
            except (BudgetExhausted, KeyboardInterrupt) as stop:
                stop.upper = min(hi, agent_stopped(stop, best, kid, kids, eager, g, tok, k))
                raise
            if use_table:
                remember((t, a, g, tok), best, best_pv, lo, hi, alpha0, beta0)
            return best, best_pv

        recurse[0] = max_node
        return max_node, lambda: tally[0]

    def _guard_node(self, recurse: list, tally: list, tick, use_evasion: bool, guard_stopped,
                    guard_replies):
        """``min_node(t, a2, g, tok2, v2, alpha, beta) -> (W, pv)``: the guard-to-move half of
        the recursion (``recurse[0]`` is the agent-to-move half); on a stop it leaves the proven
        upper bound of :meth:`_stopped_bounds` on the exception."""
        game, rules, stats = self.game, self.prune, self.stats
        horizon, penalty, detects = game.horizon, game.penalty, game.detect
        use_alphabeta, use_sibling = "alphabeta" in rules, "sibling" in rules

        def min_node(t, a2, g, tok2, v2, alpha, beta):
            """Value of the state after the agent's move t+1, guard to move (fail-soft)."""
            k1 = horizon - t - 1
            forced, options, ceiling = guard_replies(a2, g, tok2, v2, k1)
            best, best_pv, beta0, g2 = INF, (), beta, None
            try:
                for g2 in options:
                    tally[0] += 1
                    if tally[0] >= tally[1]:
                        tick()
                    seen = detects[g2][a2]
                    caught = penalty * seen
                    if use_sibling:  # the same rounding as the ceiling's upper bounds
                        lower = v2 - penalty * ((forced[g2] if use_evasion else k1) + seen)
                        limit = min(best, beta) if use_alphabeta else best
                        if lower >= limit or lower > ceiling:
                            stats["sibling_cuts"] += 1
                            if lower < best:
                                best = lower
                            continue
                    low, high = alpha + caught, beta + caught
                    w, pv = recurse[0](t + 1, a2, g2, tok2, v2, low, high)
                    c = w - caught
                    if w >= high and c < beta:  # a fail-high rounded into the window stays one
                        c = beta
                    elif w <= low and c > alpha:  # and so does a fail-low
                        c = alpha
                    if c < best:
                        best, best_pv = c, (g2, *pv)
                    if use_alphabeta:
                        if c < beta:
                            beta = c
                        if alpha >= beta:
                            stats["ab_cuts"] += 1
                            break
            except (BudgetExhausted, KeyboardInterrupt) as stop:
                searched = (beta if beta < beta0 else INF) if use_alphabeta else best
                stop.upper = min(ceiling, searched,
                                 guard_stopped(stop, g2, a2, tok2, v2, k1, forced))
                raise
            return best, best_pv

        return min_node

    def _node_tally(self, termination: Termination):
        """``(tally, tick)``: ``tally = [nodes created, node count of the next budget poll]``
        and ``tick(pending)``, the poll at ``tally[0] + pending`` nodes (pending: created, not
        yet counted), which raises BudgetExhausted when the budget is spent."""
        tally = [0, termination.next_check(0)]

        def tick(pending: int = 0) -> None:
            now = tally[0] + pending
            self.nodes = now
            if termination.should_stop(now):
                raise BudgetExhausted
            tally[1] = termination.next_check(now)

        return tally, tick

    def _stopped_bounds(self, agent_child):
        """``(agent_stopped, guard_stopped)``: proven upper bounds on W at a node that a budget
        or Ctrl-C stopped (docs/pruning.md, "Anytime bounds"). A child the stop passed through
        left its own bound on the exception (``stop.upper``); a child not searched, or stopped
        before it opened, is bounded by Lemma 1.

        ``agent_stopped(stop, best, kid, kids, eager, g, tok, k)``: at an agent-to-move node,
        the largest of ``best`` (the searched children's fail-soft values and the cut
        children's upper bounds, each an upper bound of its child), the stopped child's bound
        and the bounds of the children still to come. ``guard_stopped(stop, g2, a2, tok2, v2,
        k1, forced)``: the bound of the guard reply ``g2`` the stop fell in, minus its penalty
        (the caller takes the smaller of it and the searched replies' proven bound)."""
        game, penalty, use_reach = self.game, self.game.penalty, "reach" in self.prune
        detects, gain_bound = game.detect, game.reward.gain_bound

        def agent_stopped(stop, best, kid, kids, eager, g, tok, k):
            at = 0 if kid is None else kids.index(kid)
            rest = [x[0] if eager else agent_child(x, g, tok, k, True)[0] for x in kids[at:]]
            upper = max([best, *rest])
            inner = getattr(stop, "upper", None)  # set by the stopped child's guard node
            if inner is not None and rest:
                upper = max([best, min(inner, rest[0]), *rest[1:]])
            return upper

        def guard_stopped(stop, g2, a2, tok2, v2, k1, forced):
            if g2 is None:
                return INF
            upper = v2 + gain_bound(tok2, a2, k1, use_reach) - penalty * forced[g2]
            inner = getattr(stop, "upper", None)  # set by the stopped reply's agent node
            if inner is not None:
                upper = min(upper, inner)
            return upper - penalty * detects[g2][a2]

        return agent_stopped, guard_stopped

    def _forced_detections(self):
        """``(known, forced_agent_first, forced_guard_first)``, tables ``[k][agent][guard]``
        of the detections the guard can force in the last k moves: the hide-and-seek tables
        (rule ``evasion``, when the game has them), else zeros and ``known`` False: the paper's
        worst and best cases."""
        game = self.game
        tables = game.evasion_tables() if "evasion" in self.prune else None
        if tables is not None:
            return True, tables[0], tables[1]
        zero = [[0] * game.n for _ in range(game.n)]
        return False, [zero] * (game.horizon + 1), [zero] * (game.horizon + 1)

    def _child_order(self):
        """``ordered(options)``: the given child order, or with ``order="random"`` a seeded
        permutation of it (seed None: 0, so runs repeat)."""
        if self.order != "random":
            return _given_order
        rng = np.random.default_rng(0 if self.seed is None else self.seed)
        return lambda options: [options[i] for i in rng.permutation(len(options))]

    def _last_step(self, tally, tick):
        """``leaf(t, g, tok, options, alpha, beta) -> (W, pv)``: one step left, in closed form
        (rule ``leaf``): a final move is worth its reward minus P if any guard reply detects it;
        the replies are not created as nodes. The agent moves ``options`` are tried in order
        and counted in ``tally``; where a budget poll falls among them the leaf polls there
        and evaluates again, so polls happen at the same node counts as elsewhere."""
        game = self.game
        moves, detects, penalty = game.moves, game.detect, game.penalty
        advance, value_of = game.reward.advance, game.reward.value
        use_alphabeta = "alphabeta" in self.prune
        exposed = self._exposure()

        def last_step(t, g, tok, options, alpha, beta, room):
            """(W, pv, created), or W None on reaching the ``room``-th move (a poll is due)."""
            best, best_pv = -INF, ()
            seen_by = exposed(g)
            made = 0
            for a2 in options:
                made += 1
                if made >= room:
                    return None, (), made
                hit = seen_by[a2]
                m = value_of(advance(tok, a2)) - (penalty if hit else 0.0)
                if m > best:
                    reply = next(x for x in moves[g] if detects[x][a2]) if hit else moves[g][0]
                    best, best_pv = m, (a2, reply)
                    if t == 0 and m > alpha:
                        self.offer(m, best_pv)
                if use_alphabeta and best >= beta:
                    break
            return best, best_pv, made

        def leaf(t, g, tok, options, alpha, beta):
            best, pv, made = last_step(t, g, tok, options, alpha, beta, tally[1] - tally[0])
            while best is None:
                tick(made)
                best, pv, made = last_step(t, g, tok, options, alpha, beta, tally[1] - tally[0])
            tally[0] += made
            return best, pv

        return leaf

    def _exposure(self):
        """``exposed(g)``: bytes, ``exposed(g)[a]`` 1 if some guard reply from g detects an
        agent on a (cached per g on the solver: rules ``leaf`` and ``reply`` share it)."""
        cache = self._exposed
        moves, detects = self.game.moves, self.game.detect

        def exposed(g: int) -> bytes:
            out = cache.get(g)
            if out is None:
                rows = [np.frombuffer(detects[x], dtype=np.uint8) for x in moves[g]]
                out = cache[g] = np.bitwise_or.reduce(rows).tobytes()
            return out

        return exposed

    def _reply_bound(self, forced_agent_first):
        """``reply_upper(a2, g, tok2, limit)``: an upper bound on the value of the state after
        agent move a2 (token tok2) with one agent move left after the guard's reply (rule
        ``reply``, docs/pruning.md "Lemma 4"): a guard reply's closed form (its detection now,
        then rule ``leaf``'s best final move against it), replies tried in the order
        ``min_node`` tries them until one is at most ``limit``; else their minimum, the value."""
        game = self.game
        moves, detects, penalty = game.moves, game.detect, game.penalty
        advance, value_of = game.reward.advance, game.reward.value
        forced_last = forced_agent_first[1]
        exposed = self._exposure()

        def reply_upper(a2, g, tok2, limit):
            finals = [(a3, value_of(advance(tok2, a3))) for a3 in moves[a2]]
            forced = forced_last[a2]
            upper = INF
            for x in _most_detecting_first(moves[g], detects, a2, forced):
                seen_by = exposed(x)
                after = max([v3 - penalty if seen_by[a3] else v3 for a3, v3 in finals],
                            default=-INF)
                term = after - penalty * detects[x][a2]
                if term < upper:
                    upper = term
                    if upper <= limit:
                        break
            return upper

        return reply_upper

    def _agent_children(self, use_evasion: bool, forced_guard_first, tally, tick):
        """``(agent_child, eager_children, least_exposed)``: the child after agent move a2 as
        (upper bound or INF, a2, token, value), one at a time (the caller counts it), or all of
        them, counted in ``tally``, sorted best bound first with the best proven floor among
        them, and agent moves ordered by the detections the guard can force after them."""
        game, use_reach, penalty = self.game, "reach" in self.prune, self.game.penalty
        advance, value_of = game.reward.advance, game.reward.value
        gain_bound = game.reward.gain_bound

        def agent_child(a2, g, tok, k, bounded):
            tok2 = advance(tok, a2)
            v2 = value_of(tok2)
            if not bounded:
                return INF, a2, tok2, v2
            forced = penalty * forced_guard_first[k][a2][g]
            return v2 + gain_bound(tok2, a2, k - 1, use_reach) - forced, a2, tok2, v2

        def eager_children(options, g, tok, k):
            while tally[0] + len(options) >= tally[1]:
                tick(tally[1] - tally[0])
            tally[0] += len(options)
            kids = sorted([agent_child(a2, g, tok, k, True) for a2 in options], key=_first,
                          reverse=True)
            forced = forced_guard_first[k]
            floor = max(kid[3] - (penalty * forced[kid[1]][g] if use_evasion else penalty * k)
                        for kid in kids)
            return kids, floor

        def least_exposed(options, g, k):
            forced = forced_guard_first[k]
            return sorted(options, key=lambda x: forced[x][g])

        return agent_child, eager_children, least_exposed

    def _guard_replies(self, forced_agent_first, ordered):
        """``guard_replies(a2, g, tok2, v2, k1) -> (forced, options, ceiling)`` after agent move
        a2 with k1 moves left: the forced detections per guard reply, the replies (most
        detecting first with rule ``ordering``) and, for rule ``sibling``, the best any reply
        can leave the agent."""
        game, rules = self.game, self.prune
        moves, detects, penalty = game.moves, game.detect, game.penalty
        gain_bound = game.reward.gain_bound
        use_ordering, use_sibling, use_reach = ("ordering" in rules, "sibling" in rules,
                                                "reach" in rules)

        def guard_replies(a2, g, tok2, v2, k1):
            forced = forced_agent_first[k1][a2]
            options = ordered(moves[g])
            if use_ordering:
                options = _most_detecting_first(options, detects, a2, forced)
            ceiling = INF
            if use_sibling:
                gain = gain_bound(tok2, a2, k1, use_reach)
                ceiling = min(v2 + gain - penalty * (detects[x][a2] + forced[x]) for x in options)
            return forced, options, ceiling

        return guard_replies


def _table_store(table: dict):
    """``remember(key, best, pv, lo, hi, alpha, beta)``: a fail-soft result as table bounds:
    an upper bound if it fell at or below the window, a lower bound at or above it, else
    the exact value with its principal variation."""

    def remember(key, best, best_pv, lo, hi, alpha, beta):
        if best <= alpha:
            table[key] = (lo, min(hi, best), ())
        elif best >= beta:
            table[key] = (max(lo, best), hi, ())
        else:
            table[key] = (best, best, best_pv)

    return remember


def _most_detecting_first(options, detects, a2: int, forced) -> list[int]:
    """Guard moves ordered by the detections they score against an agent on ``a2``: now
    (``detects[x][a2]``) plus those forced later (``forced[x]``), most first, ties in the given
    order; the order the guard node tries its replies in."""
    return sorted(options, key=lambda x: -(detects[x][a2] + forced[x]))


def _given_order(options):
    return options


def _first(item):
    return item[0]
