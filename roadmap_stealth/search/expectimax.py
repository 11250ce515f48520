"""Exact expectimax for games with chance nodes (guards with behaviours, docs/semantics.md
"Guards with behaviours"), with the pruning that stays sound there (docs/pruning.md "Chance
nodes").

Rules (``prune=`` names; all on by default):

* ``alphabeta`` window cutoffs at the agent's and the adversaries' nodes (fail-soft);
* ``star1``     Ballard's Star1 at chance nodes: the children still to search are bounded by the
                game's admissible bounds, which gives each child a window and cuts the node as
                soon as the weighted sum cannot reach the parent's window;
* ``star2``     Ballard's Star2 (probing) before Star1 at a chance node whose next mover is an
                adversary: one reply per outcome gives an upper bound on that outcome's value
                (the adversary minimises), and the node fails low on them alone when their sum
                cannot reach alpha;
* ``sibling``   a child whose admissible bound cannot beat the best sibling so far (or the
                window) is not searched;
* ``reach``     the reward's reach-limited gain bound (off: everything not yet collected);
* ``evasion``   the detections the adversaries can force (hide-and-seek tables);
* ``dodge``     the fewest detections in expectation any agent strategy can hold one behaving
                guard to (a dynamic programme over the agent's node and the guard's state,
                :mod:`~roadmap_stealth.game.dodge`), in the upper bounds;
* ``tt``        transpositions over (t, turn, agent, guards, their memories, reward token),
                storing value bounds; identical behaving guards share entries and a guard's
                memory is keyed as it acts on it (:mod:`.chance_keys`);
* ``history``   states at the same time, turn, positions and guard memories bound each other
                through the reward's transfer bound (minimax's rule of that name);
* ``ordering``  agent moves by upper bound, adversary moves by lower bound;
* ``leaf``      the last step in closed form: an agent move's reward minus P times its chance
                of being detected (no guard move is created); a chance node whose outcomes are
                such last steps sums them without Star1's bounds.

Values are searched as final values; the table stores *future* values (past detections added
back) so that states reached with different detection counts share entries. The principal
variation is the *most likely line*: at a chance node the most probable outcome (the first among
equals), elsewhere the optimal move. After the search a read-out walks the optimal strategy
through every chance outcome for the expected area, the expected detections and the probability
of at least one detection (``stats``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from ..game.behaviours import Adversary, BehaviourGame, with_behaviours
from ..game.core import AGENT
from .base import Solver, fallback_strategy
from .chance_keys import ChanceKeys
from .teams import split_pv
from .termination import BudgetExhausted, Termination

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol

CHANCE = -1
RULES = ("alphabeta", "star1", "star2", "sibling", "reach", "evasion", "dodge", "tt",
         "history", "ordering", "leaf")
#: tokens remembered per position for rule ``history`` (as minimax's default)
HISTORY_SIZE = 4
INF = math.inf


def _key(state: tuple) -> tuple:
    """A state's table key: every field but the detections so far (index 5)."""
    return state[:5] + state[6:]


class ExpectimaxSolver(Solver):
    """Exact expectimax with the rules in ``self.prune`` (see the module docstring); reads any
    game of the play interface, chance nodes included (a game without them is plain minimax)."""

    name = "expectimax"
    rules = RULES
    default_rules = RULES
    supports_teams = True
    supports_chance = True

    def __init__(self, game: GameProtocol, *, readout: bool = True, **kwargs: Any) -> None:
        if not isinstance(game, BehaviourGame):  # the search reads guard memories and turn order
            game = with_behaviours(game, Adversary())
        super().__init__(game, **kwargs)
        self.readout = bool(readout)
        #: after a complete read-out, the optimal strategy it followed: the agent's and the
        #: adversaries' move at every state it met (key: the state without its detections)
        self.strategy: dict | None = None

    # ----- the search ---------------------------------------------------------------------
    def _search(self, termination: Termination):
        self.stats = {"tt_hits": 0, "history_cuts": 0, "star1_cuts": 0, "star2_cuts": 0,
                      "sibling_cuts": 0, "ab_cuts": 0}
        self.table: dict = {}
        search = self._recursion(termination)
        game = self.game
        root = game.initial_state()
        self.offer(*self._floor())
        value, line = search(root, -INF, INF)
        self.nodes = self._tally[0]
        self.stats["table_entries"] = len(self.table)
        policy = self._read_out(search, root) if self.readout else {}
        if self.strategy is not None:  # the read-out's exact line, not a windowed search's
            line = self._likely_line(root)
        return value, self.team_order_pv(line), policy if self.want_policy else {}

    def _floor(self) -> tuple[float, tuple[int, ...]]:
        """A proven lower bound before the search (the answer if it is stopped): the cheap
        open-loop agent path of :func:`~.base.fallback_strategy`, worth at least its value
        against adversaries only (every behaving guard's play is one an adversary could make),
        with the line the behaving guards most likely take along it."""
        game = self.game
        value, pv = fallback_strategy(game)
        agent, guards = split_pv(game, pv)
        state, line = game.initial_state(), []
        for t in range(1, game.horizon + 1):
            state = game.apply(state, agent[t])
            line.append(agent[t])
            while state.turn != AGENT:
                i = game.mover(state)
                move = (game.chance_outcomes(state)[0][0]
                        if game.current_player(state) == CHANCE else guards[i][t])
                state = game.apply(state, move)
                line.append(move)
        return value, self.team_order_pv(tuple(line))

    def team_order_pv(self, line: tuple[int, ...]) -> tuple[int, ...]:
        """:func:`team_order_pv` of this game."""
        return team_order_pv(self.game, line)

    def _recursion(self, termination: Termination):
        """``search(state, alpha, beta) -> (value, line)``: the fail-soft expectimax value of
        ``state`` (past detections included) within (alpha, beta), and its most likely line."""
        game, rules, stats, table = self.game, set(self.prune), self.stats, self.table
        player_of, bounds_of = game.current_player, game.bounds
        horizon, penalty, value_of = game.horizon, game.penalty, game.reward.value
        use_tt = "tt" in rules
        tight, evasion, dodge = "reach" in rules, "evasion" in rules, "dodge" in rules
        tally = self._tally = [0, termination.next_check(0)]
        outcomes_cache: dict = {}

        def created(count: int) -> None:
            tally[0] += count
            if tally[0] >= tally[1]:
                self.nodes = tally[0]
                if termination.should_stop(tally[0]):
                    raise BudgetExhausted
                tally[1] = termination.next_check(tally[0])

        def bounds(state):
            return bounds_of(state, tight, evasion, dodge)

        def outcomes(state):
            key = (state.turn, state.guard, state[6:])
            got = outcomes_cache.get(key)
            if got is None:
                got = outcomes_cache[key] = [(m, float(p)) for m, p in
                                             game.chance_outcomes(state)]
            return got

        recurse: list = [None]  # search, once defined (the node kinds call back into it)
        choice_node = self._choice_node(recurse, created, bounds)
        chance_node = self._chance_node(recurse, created, bounds, outcomes)
        last_step = self._last_step(created) if "leaf" in rules else None
        use_history = use_tt and "history" in rules
        history = self._history(table)
        keys = ChanceKeys(game)
        key_of, renumber = keys.key, keys.renumber

        def search(state, alpha, beta):
            t, turn, _, _, tok, det = state[:6]
            if turn == AGENT and t >= horizon:
                return value_of(tok) - penalty * det, ()
            offset = penalty * det
            key, order = key_of(state) if use_tt else (None, None)
            lo, hi = -INF, INF
            if use_tt:
                entry = table.get(key)
                if entry is not None:
                    lo, hi, line = entry[0] - offset, entry[1] - offset, entry[2]
                    if lo == hi and line is not None:
                        stats["tt_hits"] += 1
                        return lo, (line if order is None else renumber(line, order, False))
                    if lo >= beta or hi <= alpha:
                        stats["tt_hits"] += 1
                        return (lo if lo >= beta else hi), ()
                if use_history:
                    lo_w, hi_w = history(key, lo + offset, hi + offset)
                    lo, hi = lo_w - offset, hi_w - offset
                    if lo >= beta or hi <= alpha:
                        stats["history_cuts"] += 1
                        return (lo if lo >= beta else hi), ()
            player = player_of(state)
            if last_step is not None and turn == AGENT and t == horizon - 1:
                value, line = last_step(state)
            elif player == CHANCE:
                value, line = chance_node(state, alpha, beta)
            else:
                value, line = choice_node(state, player == AGENT, alpha, beta)
            if use_tt:
                if value <= alpha:
                    entry = (lo, min(hi, value), None)
                elif value >= beta:
                    entry = (max(lo, value), hi, None)
                else:
                    entry = (value, value,
                             line if order is None else renumber(line, order, True))
                table[key] = (entry[0] + offset, entry[1] + offset, entry[2])
            return value, line

        recurse[0] = search
        return search

    def _choice_node(self, recurse: list, created, bounds):
        """``choice_node(state, maximise, alpha, beta) -> (value, line)``: the agent's (max) or
        an adversary's (min) node, fail-soft, with rules alphabeta, sibling and ordering
        (``recurse[0]`` is the search)."""
        game, rules, stats = self.game, set(self.prune), self.stats
        apply, legal = game.apply, game.legal_moves
        use_ab, use_sibling = "alphabeta" in rules, "sibling" in rules
        use_ordering = "ordering" in rules

        def choice_node(state, maximise, alpha, beta):
            """The agent's (max) or an adversary's (min) node, fail-soft."""
            moves = legal(state)
            created(len(moves))
            kids = [(m, apply(state, m)) for m in moves]
            sign = 1.0 if maximise else -1.0
            graded = None
            if use_sibling or use_ordering:
                # the bound that can cut the child: its upper bound for the agent, lower for
                # an adversary (signed so that both read "the best this child can do")
                graded = [(sign * bounds(kid)[0 if not maximise else 1], m, kid)
                          for m, kid in kids]
                if use_ordering:
                    graded.sort(key=lambda x: -x[0])
            else:
                graded = [(INF, m, kid) for m, kid in kids]
            # in signed terms every node maximises: the window is (sign*alpha, sign*beta)
            a_, b_ = (alpha, beta) if maximise else (-beta, -alpha)
            best, best_line = -INF, ()
            at = 0
            try:
                for at in range(len(graded)):
                    bound, m, kid = graded[at]
                    if use_sibling and bound <= max(best, a_ if use_ab else -INF):
                        stats["sibling_cuts"] += 1
                        best = max(best, bound)
                        continue
                    lo_, hi_ = ((max(a_, best) if use_ab else a_), b_)
                    v, line = recurse[0](kid, lo_, hi_) if maximise else recurse[0](kid, -hi_, -lo_)
                    v *= sign
                    if v > best:
                        best, best_line = v, (m, *line)
                        if maximise and state.t == 0 and v > a_:
                            self.offer(v, self.team_order_pv(best_line))
                    if use_ab and best >= b_:
                        stats["ab_cuts"] += 1
                        break
            except (BudgetExhausted, KeyboardInterrupt) as stop:
                if maximise and state.t == 0:  # the root: its value is at most the largest
                    # searched child's fail-soft value or unsearched child's upper bound
                    stop.upper = max([best, *(b for b, _, _ in graded[at:])])
                raise
            return sign * best, best_line

        return choice_node

    def _chance_node(self, recurse: list, created, bounds, outcomes):
        """``chance_node(state, alpha, beta) -> (value, line)``: a behaving guard's move,
        fail-soft, with rules star1 and star2 (docs/pruning.md "Chance nodes")."""
        game, rules, stats = self.game, set(self.prune), self.stats
        apply = game.apply
        use_star1, use_star2 = "star1" in rules, "star2" in rules
        # with rule leaf, outcomes on the last step are worth their closed form: cheaper to
        # compute than to bound, so their chance node sums them without Star1
        last = game.horizon - 1 if "leaf" in rules else None
        probe = self._probe(recurse, created)

        def chance_node(state, alpha, beta):
            """Star1 (after Star2's probes) at a behaving guard's move; fail-soft."""
            options = outcomes(state)
            created(len(options))
            kids = [(m, p, apply(state, m)) for m, p in options]
            first = kids[0][2]
            if not use_star1 or (first.turn == AGENT and first.t == last):
                done, top_p, top_line = 0.0, -1.0, ()
                for m, p, kid in kids:
                    v, line = recurse[0](kid, -INF, INF)
                    done += p * v
                    if p > top_p:
                        top_p, top_line = p, (m, *line)
                return done, top_line
            limits = [bounds(kid) for _, _, kid in kids]
            cut = window_cut(kids, limits, alpha, beta)
            if cut is None and use_star2:
                limits, cut = probe(kids, limits, alpha, beta)
            if cut is not None:
                return cut, ()
            n = len(kids)
            # rest_lo[j], rest_hi[j]: the weighted bounds of the outcomes after the j-th
            rest_lo, rest_hi = [0.0] * n, [0.0] * n
            for j in range(n - 1, 0, -1):
                p = kids[j][1]
                rest_lo[j - 1] = rest_lo[j] + p * limits[j][0]
                rest_hi[j - 1] = rest_hi[j] + p * limits[j][1]
            done, top_p, top_line = 0.0, -1.0, ()
            for j, ((m, p, kid), (lo, hi)) in enumerate(zip(kids, limits, strict=True)):
                child_alpha = (alpha - done - rest_hi[j]) / p
                child_beta = (beta - done - rest_lo[j]) / p
                if child_alpha >= hi:  # even this outcome's best cannot lift the sum
                    stats["star1_cuts"] += 1
                    return min(done + p * hi + rest_hi[j], alpha), ()
                if child_beta <= lo:
                    stats["star1_cuts"] += 1
                    return max(done + p * lo + rest_lo[j], beta), ()
                v, line = recurse[0](kid, child_alpha, child_beta)
                done += p * v
                if v <= child_alpha:  # the sum cannot reach alpha: fail low
                    stats["star1_cuts"] += 1
                    return min(done + rest_hi[j], alpha), ()
                if v >= child_beta:  # nor stay below beta: fail high
                    stats["star1_cuts"] += 1
                    return max(done + rest_lo[j], beta), ()
                if p > top_p:
                    top_p, top_line = p, (m, *line)
            return done, top_line

        def window_cut(kids, limits, alpha, beta):
            """The fail-soft value when the outcomes' weighted bounds alone leave the window."""
            upper = sum(p * hi for (_, p, _), (_, hi) in zip(kids, limits, strict=True))
            if upper <= alpha:
                stats["star1_cuts"] += 1
                return min(upper, alpha)
            lower = sum(p * lo for (_, p, _), (lo, _) in zip(kids, limits, strict=True))
            if lower >= beta:
                stats["star1_cuts"] += 1
                return max(lower, beta)
            return None

        return chance_node

    def _probe(self, recurse: list, created):
        """``probe(kids, limits, alpha, beta) -> (limits, cut)``: Star2's probes (rule
        ``star2``)."""
        game, stats = self.game, self.stats
        apply, legal, player_of = game.apply, game.legal_moves, game.current_player

        def probe(kids, limits, alpha, beta):
            """Star2: one move probed in each outcome whose next mover is the agent (a lower
            bound on the outcome: the agent maximises) or an adversary (an upper bound: it
            minimises); ``(limits, cut)``, the outcomes' bounds tightened by the probes and the
            fail-soft value when their weighted sum already leaves the window (else None)."""
            kind = player_of(kids[0][2])
            maximise = kind == AGENT
            if kind == CHANCE or (beta == INF if maximise else alpha == -INF):
                return limits, None
            limits = list(limits)
            side = 0 if maximise else 1  # the bound a probe tightens
            total = sum(p * lim[side] for (_, p, _), lim in zip(kids, limits, strict=True))
            for j, (_, p, kid) in enumerate(kids):
                if game.is_terminal(kid):
                    continue
                created(1)
                reply = apply(kid, legal(kid)[0])
                lo, hi = limits[j]
                others = total - p * limits[j][side]
                if maximise:  # need: is the outcome worth at least (beta - others) / p?
                    v, _ = recurse[0](reply, lo, (beta - others) / p)
                    limits[j] = (max(lo, v), hi)
                else:
                    v, _ = recurse[0](reply, (alpha - others) / p, hi)
                    limits[j] = (lo, min(hi, v))
                total = others + p * limits[j][side]
                if maximise and total >= beta:
                    stats["star2_cuts"] += 1
                    return limits, max(total, beta)
                if not maximise and total <= alpha:
                    stats["star2_cuts"] += 1
                    return limits, min(total, alpha)
            return limits, None

        return probe

    def _history(self, table: dict):
        """``history(key, lo, hi) -> (lo, hi)``: the future-value bounds ``lo, hi`` of the
        state of table key ``key`` narrowed by the table's entries for the same time, turn,
        positions and guard memories with other reward tokens (rule ``history``,
        docs/pruning.md Lemma 2): ``W(S) <= hi' + transfer(S', S)`` and ``W(S) >= lo' -
        transfer(S, S')``; the state's token joins the last :attr:`history_size` tokens seen
        there."""
        transfer = self.game.reward.transfer_bound
        recent: dict = {}
        size = HISTORY_SIZE

        def history(key, lo, hi):
            t, turn, a, g, tok, rest = key
            where = (t, turn, a, g, rest)
            others = recent.get(where)
            if others is None:
                recent[where] = [tok]
                return lo, hi
            for other in others:
                if other == tok:
                    continue
                known = table.get((t, turn, a, g, other, rest))
                if known is None:
                    continue
                if known[1] < INF:
                    gap = transfer(other, tok)
                    if gap is not None:
                        hi = min(hi, known[1] + gap)
                if known[0] > -INF:
                    gap = transfer(tok, other)
                    if gap is not None:
                        lo = max(lo, known[0] - gap)
            if tok not in others:
                others.append(tok)
                if len(others) > size:
                    others.pop(0)
            return lo, hi

        return history

    def _last_step(self, created):
        """``last_step(state) -> (value, line)``: the last step in closed form (rule ``leaf``):
        agent move a2 is worth its reward minus P times the chance that it is detected, which
        is 1 when some adversary has a move that detects it, else the chance that some
        behaving guard's move does (they move independently); no guard move is created."""
        game = self.game
        moves, rows, penalty = game.moves, game.guard_detect, game.penalty
        advance, value_of = game.reward.advance, game.reward.value
        behaving = set(getattr(game, "behaving", ()))
        order = game.turn_order

        def last_step(state):
            _, _, a, g, tok, det, memory = state
            options = moves[a]
            created(len(options))
            choices = [game.intent(i, g[i], memory[i])[0] if i in behaving else moves[g[i]]
                       for i in range(len(g))]
            best, best_line = -INF, ()
            for a2 in options:
                sure = any(rows[i][x][a2] for i in range(len(g)) if i not in behaving
                           for x in choices[i])
                if sure:
                    caught = 1.0
                else:
                    missed = 1.0
                    for i in behaving:
                        c = choices[i]
                        missed *= 1.0 - sum(rows[i][x][a2] for x in c) / len(c)
                    caught = 1.0 - missed
                v = value_of(advance(tok, a2)) - penalty * (det + caught)
                if v > best:
                    best, best_line = v, (a2, *(
                        choices[i][0] if i in behaving else
                        next((x for x in choices[i] if rows[i][x][a2]), choices[i][0])
                        for i in order))
                    if state.t == 0:
                        self.offer(v, self.team_order_pv(best_line))
            return best, best_line

        return last_step

    # ----- the read-out -------------------------------------------------------------------
    def _read_out(self, search, root) -> dict:
        """Expected area (reward), expected detections and the probability of at least one
        detection under the optimal strategy (the first optimal move where several tie), by a
        walk over every chance outcome; each agent and adversary choice is read from an exact
        search of its state (mostly answered by the table). Returns the step-2 policy: the
        agent's move after each of the guards' step-1 moves the strategy meets (key: the
        guard's node, or the guards' nodes against a team). Skipped, and said so, when the
        budget runs out."""
        game = self.game
        apply, player_of, value_of = game.apply, game.current_player, game.reward.value
        memo: dict = {}
        policy: dict = {}
        strategy: dict = {}
        before = self._tally[0]

        def walk(state):
            """(E[final reward], E[detections from now on], P[no detection from now on])."""
            if game.is_terminal(state):
                return value_of(state.token), 0.0, 1.0
            key = _key(state)
            got = memo.get(key)
            if got is not None:
                return got
            if player_of(state) == CHANCE:
                area = dets = clear = 0.0
                for m, p in game.chance_outcomes(state):
                    a, d, c = step(state, apply(state, m))
                    p = float(p)
                    area, dets, clear = area + p * a, dets + p * d, clear + p * c
                got = (area, dets, clear)
            else:
                _, line = search(state, -INF, INF)
                if state.t == 1 and state.turn == AGENT:  # the step-2 policy
                    policy[state.guard if len(state.guard) > 1 else state.guard[0]] = line[0]
                strategy[key] = line[0]
                got = step(state, apply(state, line[0]))
            memo[key] = got
            return got

        def step(state, kid):
            seen = kid.detections - state.detections
            a, d, c = walk(kid)
            return a, d + seen, 0.0 if seen else c

        try:
            area, dets, clear = walk(root)
        except BudgetExhausted:
            self.stats["readout"] = "incomplete: the budget ran out"
            return {}
        finally:
            self.stats["readout_nodes"] = self._tally[0] - before
            self._tally[0] = before
        self.stats.update(expected_area=area, expected_detections=dets,
                          detection_probability=1.0 - clear)
        self.strategy = strategy
        return policy

    def _likely_line(self, root) -> tuple[int, ...]:
        """The most likely line under the read-out's strategy: each behaving guard on its
        most probable outcome (the first among equals), the agent and the adversaries on the
        strategy's moves; its probability goes to ``stats["line_probability"]``."""
        game, state, line, chance = self.game, root, [], 1.0
        while not game.is_terminal(state):
            if game.current_player(state) == CHANCE:
                outcomes = game.chance_outcomes(state)
                move, p = max(outcomes, key=lambda o: o[1])  # the first of the most probable
                chance *= float(p)
            else:
                move = self.strategy[_key(state)]
            line.append(move)
            state = game.apply(state, move)
        self.stats["line_probability"] = chance
        return tuple(line)


def team_order_pv(game: Any, line: tuple[int, ...]) -> tuple[int, ...]:
    """The line (sub-moves in play order: agent, behaving guards, adversaries) as the
    principal variation results read: per step the agent's move, then guard 1's, ..."""
    order = game.turn_order
    step = len(order) + 1
    out: list[int] = []
    for s in range(0, len(line) - step + 1, step):
        moves = dict(zip(order, line[s + 1:s + step], strict=True))
        out.extend([line[s], *(moves[i] for i in range(len(order)))])
    return tuple(out)
