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
* ``leaf``       the last step in closed form (reward minus P if any guard reply detects).

Search values are *future* values W(t, a, g, token) = final reward - P * (detections after t);
the detections already suffered are a constant offset and are left out so that transpositions
from different histories share entries.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import Solver, fallback_strategy
from .termination import BudgetExhausted, Termination

RULES = ("alphabeta", "sibling", "reach", "evasion", "tt", "history", "ordering", "aspiration",
         "leaf")

INF = math.inf


class MinimaxSolver(Solver):
    """Exact minimax with the rules in ``self.prune`` (default: all of them)."""

    name = "minimax"
    rules = RULES
    default_rules = RULES

    def __init__(self, game: Any, *, history_size: int = 4, **kwargs: Any) -> None:
        super().__init__(game, **kwargs)
        self.history_size = int(history_size)

    def _search(self, termination: Termination):  # one closure-based engine, for speed
        game = self.game
        T, P = game.horizon, game.penalty
        moves, det = game.moves, game.detect
        reward = game.reward
        advance, value_of, gain_bound = reward.advance, reward.value, reward.gain_bound
        transfer = reward.transfer_bound
        rules = set(self.prune)
        AB, SIB, REACH = "alphabeta" in rules, "sibling" in rules, "reach" in rules
        TT, HIST, ORD = "tt" in rules, "history" in rules, "ordering" in rules
        LEAF = "leaf" in rules
        tables = game.evasion_tables() if "evasion" in rules else None
        if tables is None:
            zero = [[0] * game.n for _ in range(game.n)]
            E = G = [zero] * (T + 1)
        else:
            E, G = tables
        EVA = tables is not None
        rng = (np.random.default_rng(0 if self.seed is None else self.seed)
               if self.order == "random" else None)  # seed None: 0, so runs repeat
        table: dict = {}
        recent: dict = {}
        hsize = self.history_size
        count = 0
        check = termination.next_check(0)
        stats = {"tt_hits": 0, "history_cuts": 0, "sibling_cuts": 0, "ab_cuts": 0}

        def tick() -> None:
            nonlocal count, check
            self.nodes = count
            if termination.should_stop(count):
                raise BudgetExhausted
            check = termination.next_check(count)

        def ordered(options):
            if rng is None:
                return options
            return [options[i] for i in rng.permutation(len(options))]

        def max_node(t, a, g, tok, v, alpha, beta):
            """W at an agent-to-move state; fail-soft within (alpha, beta)."""
            nonlocal count
            if t == T:
                return v, ()
            k = T - t
            if LEAF and k == 1:
                # last step in closed form: a final move is worth its reward minus P if any
                # guard reply detects it; the guard's replies are not created as nodes
                best, best_pv = -INF, ()
                stay = moves[g][0]
                for a2 in ordered(moves[a]):
                    count += 1
                    if count >= check:
                        tick()
                    hit = next((x for x in moves[g] if det[x][a2]), None)
                    m = value_of(advance(tok, a2)) - (P if hit is not None else 0.0)
                    if m > best:
                        best, best_pv = m, (a2, stay if hit is None else hit)
                        if t == 0 and m > alpha:
                            self.offer(m, best_pv)
                    if AB and best >= beta:
                        break
                return best, best_pv
            lo, hi = -INF, INF
            key = None
            if TT or HIST:
                key = (t, a, g, tok)
                entry = table.get(key) if TT else None
                if entry is not None:
                    lo, hi, pv = entry
                    if lo == hi and pv:
                        stats["tt_hits"] += 1
                        return lo, pv
                    if lo >= beta:
                        stats["tt_hits"] += 1
                        return lo, ()
                    if hi <= alpha:
                        stats["tt_hits"] += 1
                        return hi, ()
                if HIST:
                    pos = (t, a, g)
                    others = recent.get(pos)
                    if others:
                        for other in others:
                            if other == tok:
                                continue
                            e2 = table.get((t, a, g, other))
                            if e2 is None:
                                continue
                            if e2[1] < hi:
                                gap = transfer(other, tok)
                                if gap is not None:
                                    hi = min(hi, e2[1] + gap)
                            if e2[0] > lo:
                                gap = transfer(tok, other)
                                if gap is not None:
                                    lo = max(lo, e2[0] - gap)
                        if lo >= beta or hi <= alpha:
                            stats["history_cuts"] += 1
                            return (lo if lo >= beta else hi), ()
                        if tok not in others:
                            others.append(tok)
                            if len(others) > hsize:
                                others.pop(0)
                    else:
                        recent[pos] = [tok]
            a_lo, a_hi = alpha, beta
            best, best_pv = -INF, ()
            Gk = G[k]
            if ORD and k >= 3:
                # deep subtree: create every child now and order by its upper bound
                kids = []
                floor = -INF
                for a2 in ordered(moves[a]):
                    count += 1
                    if count >= check:
                        tick()
                    tok2 = advance(tok, a2)
                    v2 = value_of(tok2)
                    forced = P * Gk[a2][g]
                    upper = v2 + gain_bound(tok2, a2, k - 1, REACH) - forced
                    lower = v2 - (forced if EVA else P * k)
                    if lower > floor:
                        floor = lower
                    kids.append((upper, a2, tok2, v2))
                kids.sort(key=_first, reverse=True)
            else:
                # shallow subtree: create children lazily, least-exposed first (table lookups)
                kids = None
                floor = -INF
                options = ordered(moves[a])
                if ORD:
                    options = sorted(options, key=lambda x: Gk[x][g])
            for item in kids if kids is not None else options:
                if kids is None:
                    a2 = item
                    count += 1
                    if count >= check:
                        tick()
                    tok2 = advance(tok, a2)
                    v2 = value_of(tok2)
                    upper = (v2 + gain_bound(tok2, a2, k - 1, REACH) - P * Gk[a2][g]) if SIB \
                        else INF
                else:
                    upper, a2, tok2, v2 = item
                if SIB:
                    limit = max(best, alpha) if AB else best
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
                if AB:
                    if m > alpha:
                        alpha = m
                    if alpha >= beta:
                        stats["ab_cuts"] += 1
                        break
            if key is not None:
                if best <= a_lo:
                    table[key] = (lo, min(hi, best), ())
                elif best >= a_hi:
                    table[key] = (max(lo, best), hi, ())
                else:
                    table[key] = (best, best, best_pv)
            return best, best_pv

        def min_node(t, a2, g, tok2, v2, alpha, beta):
            """Value of the state after the agent's move t+1, guard to move (fail-soft)."""
            nonlocal count
            k1 = T - t - 1
            Ek = E[k1]
            row = Ek[a2]
            options = moves[g]
            if ORD:
                options = sorted(ordered(options), key=lambda x: -(det[x][a2] + row[x]))
            else:
                options = ordered(options)
            if SIB:
                gain = gain_bound(tok2, a2, k1, REACH)
                ceiling = min(v2 + gain - P * (det[x][a2] + row[x]) for x in options)
            best, best_pv = INF, ()
            for g2 in options:
                count += 1
                if count >= check:
                    tick()
                pen = P * det[g2][a2]
                if SIB:
                    lower = v2 - (P * row[g2] if EVA else P * k1) - pen
                    limit = min(best, beta) if AB else best
                    if lower >= limit or lower > ceiling:
                        stats["sibling_cuts"] += 1
                        if lower < best:
                            best = lower
                        continue
                w, pv = max_node(t + 1, a2, g2, tok2, v2, alpha + pen, beta + pen)
                c = w - pen
                if c < best:
                    best, best_pv = c, (g2, *pv)
                if AB:
                    if c < beta:
                        beta = c
                    if alpha >= beta:
                        stats["ab_cuts"] += 1
                        break
            return best, best_pv

        # ----- root: max_node at t = 0 (exact children are offered as fallback answers) -----
        a0, g0 = game.agent_start, game.guard_start
        tok0 = game.initial_token()
        v0 = value_of(tok0)
        alpha = -INF
        if "aspiration" in rules:
            seed_value, seed_pv = fallback_strategy(game)
            self.offer(seed_value, seed_pv)
            alpha = seed_value - 1e-9 * max(1.0, abs(seed_value))
        value, pv = max_node(0, a0, g0, tok0, v0, alpha, INF)
        if value <= alpha:  # only by rounding: search again with the full window
            value, pv = max_node(0, a0, g0, tok0, v0, -INF, INF)
        self.nodes = count
        main_nodes = count
        policy: dict[int, int] = {}
        if self.want_policy and T >= 2:
            # the value is proven now: a budget or Ctrl-C here only shortens the policy
            a1 = pv[0]
            tok1 = advance(tok0, a1)
            v1 = value_of(tok1)
            try:
                for g1 in moves[g0]:
                    if g1 == pv[1]:
                        policy[g1] = pv[2]
                        continue
                    _, sub = max_node(1, a1, g1, tok1, v1, -INF, INF)
                    policy[g1] = sub[0]
            except BudgetExhausted:
                stats["policy_incomplete"] = True
            except KeyboardInterrupt:
                stats["policy_incomplete"] = True
                self.late_interrupt = True
            stats["policy_nodes"] = count - main_nodes
        stats["table_entries"] = len(table)
        self.stats = stats
        self.nodes = main_nodes
        return value, pv, policy


def _first(item):
    return item[0]
