"""Exact minimax against a team of guards: the joint guard move searched as sub-plies.

The guards' joint move is searched one guard at a time (guard 1's sub-move, then guard 2's,
...): the minimum over the product of the guards' moves is the nested minimum, so alpha-beta
cuts inside the joint move. The rules are the one-guard solver's (:mod:`.minimax`), each
extended to teams as docs/pruning.md "Teams" proves:

* ``alphabeta`` at every sub-ply; ``sibling`` with the team's bounds: the team's exact
  hide-and-seek detections over joint positions (:class:`~..game.team.JointEvasion`) when they
  fit, else the most detections any one guard forces alone (upper bound only); the lower bound
  is also the reward of a fixed greedy walk, detected at every remaining step; ``reach`` and
  ``evasion`` feed those bounds; ``leaf`` closes the last step (a final move is worth its
  reward minus P if some guard's reply detects it); ``ordering``, ``aspiration`` (the cheap
  strategy against the team's best response) and ``beam`` (:func:`.teams.team_beam_strategy`)
  as for one guard;
* ``tt`` and ``history`` key agent-to-move states on the guards' nodes with interchangeable
  guards (equal ``guard_kinds``) sorted, so permutations of a team share one entry; principal
  variations are stored in that sorted order and mapped back on a hit.

Search values are future values, as in :mod:`.minimax`. A principal variation lists sub-moves
in play order (per step the agent's move, then every guard's).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from .base import fallback_strategy
from .teams import team_beam_strategy
from .termination import BudgetExhausted, Termination

INF = math.inf


def team_search(solver: Any, termination: Termination, table_store):
    """``(value, pv, policy)`` of ``solver.game`` (a team game) with the rules in
    ``solver.prune``: what :meth:`MinimaxSolver._search` returns for one guard.
    ``table_store``: the one-guard search's table writer (:func:`.minimax._table_store`)."""
    solver.stats = {"tt_hits": 0, "history_cuts": 0, "sibling_cuts": 0, "ab_cuts": 0}
    table: dict = {}
    recursion = _TeamRecursion(solver, termination, table, table_store)
    max_node, nodes_so_far, canonical = recursion.build()
    value, pv = _root_search(solver, max_node, termination)
    main_nodes = solver.nodes = nodes_so_far()
    policy: dict = {}
    if solver.want_policy and solver.game.horizon >= 2:
        policy = _policy_search(solver, max_node, (value, pv), table, canonical,
                                recursion.rollout)
        solver.stats["policy_nodes"] = nodes_so_far() - main_nodes
    solver.stats["table_entries"] = len(table)
    solver.nodes = main_nodes
    return value, pv, policy


def _root_search(solver: Any, max_node, termination: Termination):
    """The value and principal variation inside an aspiration window opened just below the
    cheap strategy's proven value (rule ``aspiration``), which is also the fallback answer."""
    game = solver.game
    tok0 = game.initial_token()
    start = (0, game.agent_start, tuple(game.guard_starts), tok0, game.reward.value(tok0))
    alpha = -INF
    if "beam" in solver.prune:
        found = team_beam_strategy(game, stop=lambda: termination.should_stop(0))
        if found is not None:
            solver.offer(*found)
            solver.stats["beam_value"] = found[0]
    if "aspiration" in solver.prune:
        solver.offer(*fallback_strategy(game))
        seed_value = solver.best[0]
        alpha = seed_value - 1e-9 * max(1.0, abs(seed_value))
    value, pv = max_node(*start, alpha, INF)
    if value <= alpha:  # only by rounding: search again with the full window
        value, pv = max_node(*start, -INF, INF)
    return value, pv


def _policy_search(solver: Any, max_node, proven, table: dict, canonical, rollout) -> dict:
    """The agent's best second move after each joint guard reply to its proven first move;
    replies that only permute interchangeable guards share one search (the best answer does
    not depend on which guard is which). With rule ``aspiration`` each search opens its window
    just below a proven lower bound on the reply's state: the best of the main search's table
    entry, a fixed greedy walk detected at every step, and the game's value plus the reply's
    penalty (the guards' best reply is worth the game's value, ``proven``'s, and no reply is
    worth less). A stop here only shortens the policy."""
    game = solver.game
    root_value, pv = proven
    k, reward = game.team_size, game.reward
    first, best_reply = pv[0], tuple(pv[1:k + 1])
    tok1 = reward.advance(game.initial_token(), first)
    v1 = reward.value(tok1)
    use_window = "aspiration" in solver.prune
    use_beam = use_window and "beam" in solver.prune
    steps = game.horizon - 1
    walked = max(rollout(a2, reward.advance(tok1, a2), steps - 1) for a2 in game.moves[first]) \
        - game.penalty * steps
    policy: dict = {}
    answers: dict = {canonical(best_reply)[0]: pv[k + 1]}
    try:
        for reply in itertools.product(*(game.moves[g] for g in game.guard_starts)):
            key = canonical(reply)[0]
            if key not in answers:
                known = table.get((1, first, key, tok1)) if use_window else None
                floor = max(walked, root_value + game.penalty * game.detected(first, reply))
                if known is not None:
                    floor = max(floor, known[0])
                if use_beam:  # the best open-loop path from the reply's state
                    found = _reply_beam(game, first, reply)
                    if found is not None:
                        floor = max(floor, found)
                alpha = floor - 1e-9 * max(1.0, abs(floor)) if use_window else -INF
                value, sub = max_node(1, first, reply, tok1, v1, alpha, INF)
                if value <= alpha or not sub:  # only by rounding: the full window
                    value, sub = max_node(1, first, reply, tok1, v1, -INF, INF)
                answers[key] = sub[0]
            policy[reply] = answers[key]
    except BudgetExhausted:
        solver.stats["policy_incomplete"] = True
    except KeyboardInterrupt:
        solver.stats["policy_incomplete"] = True
        solver.late_interrupt = True
    return policy


def _reply_beam(game: Any, first: int, reply: tuple) -> float | None:
    """The proven value of the best open-loop path a small beam finds from the state after the
    agent's first move and the guards' joint ``reply`` (the future value W there)."""
    ids = game.node_ids
    sub = game.with_starts(ids[first], [ids[g] for g in reply], horizon=game.horizon - 1,
                           visited=[ids[v] for v in (game.agent_start, *game.visited)])
    found = team_beam_strategy(sub, width=20, finalists=1)
    return None if found is None else found[0]


def canonical_guards(kinds: tuple[int, ...]):
    """``canonical(guards) -> (key, order)``: the guards' nodes with interchangeable guards
    (equal kinds) sorted, and ``order`` (None when already sorted), the guard each key slot
    came from. Guards of distinct kinds keep their slots."""
    k = len(kinds)
    groups = [[i for i in range(k) if kinds[i] == c] for c in sorted(set(kinds))]
    groups = [g for g in groups if len(g) > 1]
    identity = tuple(range(k))
    if not groups:
        return lambda guards: (guards, None)
    if len(groups) == 1 and len(groups[0]) == k:  # every guard alike: sort them all
        def canonical_all(guards):
            key = tuple(sorted(guards))
            if key == guards:
                return guards, None
            return key, tuple(sorted(identity, key=guards.__getitem__))

        return canonical_all

    def canonical(guards):
        order = list(identity)
        for group in groups:
            for slot, i in zip(group, sorted(group, key=guards.__getitem__), strict=True):
                order[slot] = i
        key = tuple(guards[i] for i in order)
        return (guards, None) if key == guards else (key, tuple(order))

    return canonical


def relabel_pv(pv: tuple, order: tuple[int, ...], to_canonical: bool) -> tuple:
    """A principal variation from an agent-to-move state (blocks of the agent's move and one
    move per guard) with its guard moves renumbered: to the canonical slots (slot s plays
    guard ``order[s]``'s moves) or back from them."""
    k = len(order)
    out = list(pv)
    for start in range(1, len(pv), k + 1):
        block = pv[start:start + k]
        if len(block) < k:  # a cut line's last, partial block: nothing to renumber
            break
        for s, i in enumerate(order):
            if to_canonical:
                out[start + s] = block[i]
            else:
                out[start + i] = block[s]
    return tuple(out)


class _TeamRecursion:
    """Builds the closures of the team search (one object per solve; the hot loop reads local
    names only)."""

    def __init__(self, solver: Any, termination: Termination, table: dict,
                 table_store) -> None:
        self.solver, self.game, self.table = solver, solver.game, table
        self.table_store = table_store
        self.rules = set(solver.prune)
        self.tally, self.tick = solver._node_tally(termination)
        self.ordered = solver._child_order()
        game = self.game
        tables = None
        if "evasion" in self.rules:
            tables = [game.kind_evasion_tables(c) for c in game.guard_kinds]
        if tables is None or any(t is None for t in tables):
            zero = [[0] * game.n for _ in range(game.n)]
            tables = [([zero] * (game.horizon + 1),) * 2 for _ in game.guard_kinds]
        #: per guard: the one-guard tables [k][a][g] (agent first, guard first) of its kind
        self.agent_first = [t[0] for t in tables]
        self.guard_first = [t[1] for t in tables]
        self.rollout = self._rollout()
        #: the team's hide-and-seek tables over joint positions (None: too large, or no rule
        #: evasion): exact forced detections for both bounds
        self.joint = game.joint_evasion_tables() if "evasion" in self.rules else None

    def _joint_bounds(self):
        """``joint_bounds(i, k, a2, gs, options, top, v2, walk, seen_before) -> (lowers,
        ceiling)``: per reply of guard i, the lower bound on its child (the better of the
        team's hide-and-seek detections and the fixed walk detected at every step), and the
        smallest upper bound over the replies (Lemma 1 with the team's forced detections)."""
        game, joint = self.game, self.joint
        penalty, dets, last = game.penalty, game.guard_detect, game.team_size - 1
        index, agent_first, phase = joint.index, joint.agent_first, joint.phase

        def joint_bounds(i, k, a2, gs, options, top, v2, walk, seen_before):
            lowers, ceiling = [], INF
            if i < last:  # the child: guard i has moved, the step's detection still to come
                table, crude = phase[k][i + 1], walk - penalty * k
                for x in options:
                    forced = penalty * table[index(a2, (*gs[:i], x, *gs[i + 1:]))]
                    lowers.append(max(v2 - forced, crude))
                    ceiling = min(ceiling, top - forced)
                return lowers, ceiling
            table = agent_first[k - 1]
            for x in options:
                seen = 1 if seen_before or dets[i][x][a2] else 0
                forced = penalty * (seen + table[index(a2, (*gs[:i], x))])
                lowers.append(max(v2 - forced, walk - penalty * (k - 1 + seen)))
                ceiling = min(ceiling, top - forced)
            return lowers, ceiling

        return joint_bounds

    def _rollout(self):
        """``rollout(a, tok, steps)``: the reward of the token after a fixed greedy walk of
        ``steps`` moves from a (each move the one that collects most); the agent can collect
        it whatever the guards do, so minus P per remaining step it is a lower bound on the
        value (docs/pruning.md "Teams"). Cached: the same agent line recurs under every joint
        reply."""
        moves, advance, value_of = self.game.moves, self.game.reward.advance, \
            self.game.reward.value
        cache: dict = {}

        def rollout(a, tok, steps):
            key = (tok, a, steps)
            out = cache.get(key)
            if out is None:
                here, now = a, tok
                for _ in range(steps):
                    best, arg = -INF, None
                    for x in moves[here]:
                        tok2 = advance(now, x)
                        got = value_of(tok2)
                        if got > best:
                            best, arg = got, (x, tok2)
                    here, now = arg
                out = cache[key] = value_of(now)
            return out

        return rollout

    def build(self):
        """``(max_node, nodes_so_far, canonical)``."""
        solver, game, rules, stats = self.solver, self.game, self.rules, self.solver.stats
        horizon, moves = game.horizon, game.moves
        K = game.team_size
        use_alphabeta, use_sibling = "alphabeta" in rules, "sibling" in rules
        use_ordering, use_table = "ordering" in rules, bool({"tt", "history"} & rules)
        use_reach = "reach" in rules
        penalty, advance, value_of = game.penalty, game.reward.advance, game.reward.value
        gain_bound = game.reward.gain_bound
        guard_first = self.guard_first
        guards_range = range(K)
        canonical = canonical_guards(game.guard_kinds)
        bounds = solver._table_lookup(self.table) if use_table else None
        remember = self.table_store(self.table)
        ordered, tally, tick = self.ordered, self.tally, self.tick
        leaf = self._last_step() if "leaf" in rules else None
        rollout = self.rollout
        recurse: list = [None]
        guard_node = self._guard_node(recurse)

        joint = self.joint

        def forced_after(a2, gs, k):
            """Detections the team surely forces after agent move a2 (no guard moved yet)."""
            if joint is not None:
                return joint.phase[k][0][joint.index(a2, gs)]
            return max(guard_first[j][k][a2][gs[j]] for j in guards_range)

        def child_upper(a2, gs, tok2, v2, k):
            """Lemma 1 upper bound after agent move a2 (no guard has moved yet)."""
            return v2 + gain_bound(tok2, a2, k - 1, use_reach) - penalty * forced_after(a2, gs, k)

        def children(options, gs, tok, k, eager):
            out = []
            for a2 in options:
                tok2 = advance(tok, a2)
                v2 = value_of(tok2)
                out.append((child_upper(a2, gs, tok2, v2, k) if eager or use_sibling else INF,
                            a2, tok2, v2))
            return out

        def max_node(t, a, gs, tok, v, alpha, beta):
            """W at an agent-to-move state; fail-soft within (alpha, beta)."""
            if t == horizon:
                return v, ()
            k = horizon - t
            if leaf is not None and k == 1:
                return leaf(t, gs, tok, ordered(moves[a]), alpha, beta)
            lo, hi, order = -INF, INF, None
            if use_table:
                key, order = canonical(gs)
                lo, hi, answer = bounds(t, a, key, tok, alpha, beta)
                if answer is not None:
                    if order is not None and answer[1]:
                        return answer[0], relabel_pv(answer[1], order, False)
                    return answer
            alpha0, beta0 = alpha, beta
            options = ordered(moves[a])
            eager = use_ordering and k >= 3
            while tally[0] + len(options) >= tally[1]:
                tick(tally[1] - tally[0])
            tally[0] += len(options)
            kids = children(options, gs, tok, k, eager)
            floor = -INF
            if eager:
                kids.sort(key=_first, reverse=True)
                floor = max(rollout(kid[1], kid[2], k - 1) - penalty * k for kid in kids)
                if joint is not None:
                    floor = max(floor, max(kid[3] - penalty * forced_after(kid[1], gs, k)
                                           for kid in kids))
            elif use_ordering:
                kids.sort(key=lambda kid: max(guard_first[j][k][kid[1]][gs[j]]
                                              for j in guards_range))
            best, best_pv = -INF, ()
            for upper, a2, tok2, v2 in kids:
                if use_sibling:
                    limit = max(best, alpha) if use_alphabeta else best
                    if upper <= limit or upper < floor:
                        stats["sibling_cuts"] += 1
                        if upper > best:
                            best = upper
                        continue
                m, pv = guard_node(0, t, a2, gs, tok2, v2, alpha, beta)
                if m > best:
                    best, best_pv = m, (a2, *pv)
                    if t == 0 and m > alpha:
                        solver.offer(m, best_pv)
                if use_alphabeta:
                    if m > alpha:
                        alpha = m
                    if alpha >= beta:
                        stats["ab_cuts"] += 1
                        break
            if use_table:
                stored = best_pv if order is None else relabel_pv(best_pv, order, True)
                remember((t, a, key, tok), best, stored, lo, hi, alpha0, beta0)
            return best, best_pv

        recurse[0] = max_node
        return max_node, lambda: tally[0], canonical

    def _guard_node(self, recurse: list):
        """``guard_node(i, t, a2, gs, tok2, v2, alpha, beta) -> (W, pv)``: guard i's sub-move
        after the agent's move t+1 (guards before i have moved); the last guard's sub-move
        counts the step's detection and calls the agent-to-move half (``recurse[0]``)."""
        game, rules, stats = self.game, self.rules, self.solver.stats
        horizon, penalty, moves = game.horizon, game.penalty, game.moves
        dets = game.guard_detect
        K = game.team_size
        last = K - 1
        use_alphabeta, use_sibling = "alphabeta" in rules, "sibling" in rules
        use_ordering, use_reach = "ordering" in rules, "reach" in rules
        gain_bound = game.reward.gain_bound
        agent_first, guard_first = self.agent_first, self.guard_first
        ordered, tally, tick = self.ordered, self.tally, self.tick
        order_replies = self._reply_order()
        rollout = self.rollout
        joint = self.joint
        joint_bounds = self._joint_bounds() if joint is not None else None

        def forced_without(i, a2, gs, k):
            """Most detections one guard other than i forces from this sub-ply on (those
            before i have moved: their detection of this step counts)."""
            best = 0
            for j in range(K):
                if j < i:
                    f = dets[j][gs[j]][a2] + agent_first[j][k - 1][a2][gs[j]]
                elif j > i:
                    f = guard_first[j][k][a2][gs[j]]
                else:
                    continue
                if f > best:
                    best = f
            return best

        def guard_node(i, t, a2, gs, tok2, v2, alpha, beta):
            k = horizon - t  # steps to go, this one included
            k1 = k - 1
            options = ordered(moves[gs[i]])
            det_i, later = dets[i], agent_first[i][k1][a2]
            if use_ordering:
                options = order_replies(i, a2, gs, k1, options)
            seen_before = any(dets[j][gs[j]][a2] for j in range(i))
            ceiling = crude = INF
            lowers = None
            if use_sibling:  # the smallest upper bound over the replies (Lemma 1, teams)
                top = v2 + gain_bound(tok2, a2, k1, use_reach)
                walk = rollout(a2, tok2, k1)  # what a fixed path still collects
                if joint is not None:  # the team's exact hide-and-seek detections
                    lowers, ceiling = joint_bounds(i, k, a2, gs, options, top, v2, walk,
                                                   seen_before)
                elif i < last:
                    crude = walk - penalty * k
                    others = forced_without(i, a2, gs, k)
                    ceiling = top - penalty * max(others, min(det_i[x][a2] + later[x]
                                                              for x in options))
                else:
                    moved = max((agent_first[j][k1][a2][gs[j]] for j in range(last)), default=0)
                    ceiling = min(top - penalty * ((1 if seen_before or det_i[x][a2] else 0)
                                                   + max(moved, later[x])) for x in options)
            best, best_pv = INF, ()
            for n_x, x in enumerate(options):
                tally[0] += 1
                if tally[0] >= tally[1]:
                    tick()
                gs2 = (*gs[:i], x, *gs[i + 1:])
                seen = 1 if i == last and (seen_before or det_i[x][a2]) else 0
                if use_sibling:  # the reply's lower bound: a fixed walk, detected from now on
                    if lowers is not None:
                        lower = lowers[n_x]
                    else:
                        lower = crude if i < last else walk - penalty * (k1 + seen)
                    limit = min(best, beta) if use_alphabeta else best
                    if lower >= limit or lower > ceiling:
                        stats["sibling_cuts"] += 1
                        if lower < best:
                            best = lower
                        continue
                if i < last:
                    c, pv = guard_node(i + 1, t, a2, gs2, tok2, v2, alpha, beta)
                else:
                    caught = penalty * seen
                    low, high = alpha + caught, beta + caught
                    w, pv = recurse[0](t + 1, a2, gs2, tok2, v2, low, high)
                    c = w - caught
                    if w >= high and c < beta:  # a fail-high rounded into the window stays one
                        c = beta
                    elif w <= low and c > alpha:  # and so does a fail-low
                        c = alpha
                if c < best:
                    best, best_pv = c, (x, *pv)
                if use_alphabeta:
                    if c < beta:
                        beta = c
                    if alpha >= beta:
                        stats["ab_cuts"] += 1
                        break
            return best, best_pv

        return guard_node

    def _reply_order(self):
        """``order_replies(i, a2, gs, k1, options)``: guard i's moves, most promising first:
        those that detect the agent now when no guard before i does, then those whose sight
        covers most of the nodes the agent can reach in the ``k1`` steps after this one that
        the guards before i do not see from where they stand. Order never changes a value."""
        game = self.game
        sight = [[int.from_bytes(row, "little") for row in rows] for rows in game.guard_detect]
        # a byte per node: bit 8v of the integer is node v's byte; the masks below use the
        # same layout, so a popcount counts covered nodes
        balls = game.balls
        ball_masks: dict = {}

        def ball_mask(k1, a2):
            mask = ball_masks.get((k1, a2))
            if mask is None:
                mask = 0
                for v in balls[k1][a2]:
                    mask |= 1 << (8 * v)
                ball_masks[(k1, a2)] = mask
            return mask

        def order_replies(i, a2, gs, k1, options):
            reach = ball_mask(k1, a2)
            spot = 1 << (8 * a2)
            seen = 0
            for j in range(i):
                seen |= sight[j][gs[j]]
            fresh = reach & ~seen
            now = 0 if seen & spot else spot
            rows = sight[i]
            return sorted(options,
                          key=lambda x: (-(rows[x] & now), -(rows[x] & fresh).bit_count()))

        return order_replies

    def _last_step(self):
        """``leaf(t, gs, tok, options, alpha, beta) -> (W, pv)``: one step left, in closed
        form (rule ``leaf``): a final agent move is worth its reward minus P if some guard's
        reply detects it; the guards' replies are not created as nodes (the agent's moves
        are counted)."""
        game, solver = self.game, self.solver
        moves, dets, penalty = game.moves, game.guard_detect, game.penalty
        advance, value_of = game.reward.advance, game.reward.value
        use_alphabeta = "alphabeta" in self.rules
        tally, tick = self.tally, self.tick
        exposed_from: dict = {}

        def exposed(j: int, g: int) -> bytes:
            """``exposed(j, g)[a]``: 1 if some reply of guard j from g detects an agent on a."""
            out = exposed_from.get((j, g))
            if out is None:
                rows = [np.frombuffer(dets[j][x], dtype=np.uint8) for x in moves[g]]
                out = exposed_from[(j, g)] = np.bitwise_or.reduce(rows).tobytes()
            return out

        def leaf(t, gs, tok, options, alpha, beta):
            while tally[0] + len(options) >= tally[1]:
                tick(tally[1] - tally[0])
            seen_by = [exposed(j, g) for j, g in enumerate(gs)]
            best, best_pv, made = -INF, (), 0
            for a2 in options:
                made += 1
                hit = next((j for j, row in enumerate(seen_by) if row[a2]), None)
                m = value_of(advance(tok, a2)) - (0.0 if hit is None else penalty)
                if m > best:
                    reply = [moves[g][0] for g in gs]
                    if hit is not None:
                        reply[hit] = next(x for x in moves[gs[hit]] if dets[hit][x][a2])
                    best, best_pv = m, (a2, *reply)
                    if t == 0 and m > alpha:
                        solver.offer(m, best_pv)
                if use_alphabeta and best >= beta:
                    break
            tally[0] += made
            return best, best_pv

        return leaf


def _first(item):
    return item[0]
