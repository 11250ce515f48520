"""What all solvers share: the Solver interface, budget handling, fallback answers, results.

A solver is built on a game (``Solver(game, prune=..., order=..., seed=..., **options)``) and
asked ``solve(termination)``. Subclasses implement ``_search(termination)`` and keep
``self.best`` (value, principal variation) up to date with the best *proven* agent strategy found
so far, so that a tripped budget or Ctrl-C still yields an answer (``optimal=False``).
"""

from __future__ import annotations

import math
import operator
import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ..errors import SolverError
from .result import SolveDrawing, SolveResult
from .teams import detection_rows, joint_pv, split_pv, team_best_response
from .termination import BudgetExhausted, Termination

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol


def check_seed(seed: Any, source: str = "seed") -> None:
    """Refuse a seed numpy's generators cannot take (they need None or an integer >= 0), before
    any work, naming ``source``."""
    try:
        ok = seed is None or (not isinstance(seed, bool) and operator.index(seed) >= 0)
    except TypeError:
        ok = False
    if not ok:
        raise SolverError(f"a seed must be a non-negative integer, got {seed!r}", source)


def has_behaviours(game: Any) -> bool:
    """Whether ``game`` is a game with guard behaviours (a BehaviourGame, chance nodes or not:
    even an all-adversary one keeps its guards' memories in its states), which only solvers
    with ``supports_chance`` read."""
    return getattr(game, "has_chance", False) or getattr(game, "behaviours", None) is not None


class Solver:
    """Base class: one game, one set of options, ``solve(termination) -> SolveResult``."""

    name = "solver"
    #: Pruning rules this solver understands (its own names; minimax's are search.RULES).
    rules: tuple[str, ...] = ()
    default_rules: tuple[str, ...] = ()
    #: whether the solver plays a team game's guard sub-moves (docs/semantics.md "Several
    #: guards"); one that does not is refused a team game rather than misreading it
    supports_teams = False
    #: whether the solver reads chance nodes (guards with behaviours, docs/semantics.md
    #: "Guards with behaviours"); one that does not is refused such a game
    supports_chance = False

    def __init__(
        self,
        game: GameProtocol,
        *,
        prune: Sequence[str] | str | None = None,
        order: str = "given",
        seed: int | None = None,
        policy: bool = True,
        **options: Any,
    ) -> None:
        if options:
            raise SolverError(
                f"{self.name}: unknown option(s) {', '.join(sorted(options))}"
            )
        if order not in ("given", "random"):
            raise SolverError(f"unknown child order {order!r}; choose given or random")
        self.check_team(getattr(game, "team_size", 1), source=None)
        if getattr(game, "team_size", 1) == 1 and not hasattr(game, "detect"):
            # a TeamGame of one guard has no one-guard tables, and the team engines serve k >= 2
            raise SolverError(f"{self.name}: a team game of one guard is solved as the one-guard "
                              "game (StealthGame; build_game makes one for a single guard start)")
        if has_behaviours(game) and not self.supports_chance:
            raise SolverError(f"{self.name} does not solve games with guard behaviours "
                              "(random, patrol); method minimax solves them by expectimax")
        self.game = game
        self.prune = self.check_rules(prune)
        self.order = order
        check_seed(seed)
        self.seed = seed
        self.want_policy = policy
        self.nodes = 0
        self.best: tuple[float, tuple[int, ...]] | None = None
        self.stats: dict[str, Any] = {}
        #: set when Ctrl-C arrived after the value was proven (only extras are incomplete)
        self.late_interrupt = False

    @classmethod
    def check_team(cls, guards: int, source: str | None = "method") -> None:
        """Refuse (SolverError naming ``source``) a game against ``guards`` guards this solver
        does not play, so that callers can refuse it before any work."""
        if guards > 1 and not cls.supports_teams:
            raise SolverError(f"{cls.name} does not solve games against a team of guards",
                              source)

    @classmethod
    def check_rules(cls, prune: Sequence[str] | str | None) -> tuple[str, ...]:
        """The rule names ``prune`` asks for (None: the defaults); SolverError if unknown."""
        if prune is None:
            return cls.default_rules
        if isinstance(prune, str):
            prune = [r for r in prune.split(",") if r.strip()]
        names = tuple(dict.fromkeys(r.strip() for r in prune))
        bad = [r for r in names if r not in cls.rules]
        if bad:
            known = ", ".join(cls.rules) or "none"
            raise SolverError(f"{cls.name}: unknown pruning rule(s) {', '.join(bad)}; "
                              f"this solver knows: {known}")
        return names

    def offer(self, value: float, pv: tuple[int, ...]) -> None:
        """Record a proven agent strategy worth ``value`` if it beats the best so far."""
        if self.best is None or value > self.best[0]:
            self.best = (value, pv)

    def _search(self, termination: Termination) -> tuple[float, tuple[int, ...], dict[int, int]]:
        raise NotImplementedError

    def solve(self, termination: Termination | None = None) -> SolveResult:
        term = termination or Termination()
        t0 = time.perf_counter()
        self.nodes = 0
        self.best = None
        self.late_interrupt = False
        interrupted = False
        optimal = True
        policy: dict[int, int] = {}
        depth = sys.getrecursionlimit()
        # depth-first search recurses twice per step (k + 1 times against k guards);
        # Python-level calls are cheap in 3.11
        per_step = getattr(self.game, "team_size", 1) + 2
        sys.setrecursionlimit(max(depth, per_step * int(self.game.horizon) + 200))
        try:
            value, pv, policy = self._search(term)
            interval = (value, value)
        except (BudgetExhausted, KeyboardInterrupt) as exc:
            interrupted = isinstance(exc, KeyboardInterrupt)
            optimal = False
            if self.best is None:
                self.offer(*fallback_strategy(self.game))
            value, pv = self.best
            interval = (value, self.stopped_upper(getattr(exc, "upper", math.inf)))
        finally:
            sys.setrecursionlimit(depth)
        interrupted = interrupted or self.late_interrupt
        seconds = time.perf_counter() - t0
        return build_result(self.game, value, pv, self.nodes, seconds, optimal, self.name,
                            self.prune, policy, interrupted, dict(self.stats), interval)

    def stopped_upper(self, searched: float) -> float:
        """A proven upper bound on the game's value after a stopped search: the smaller of
        ``searched`` (what the search proved on its way out, inf if nothing) and the root's
        admissible bound (docs/pruning.md, Lemma 1; hide-and-seek detections only when the
        solver uses them, so that a plain search never pays for the tables)."""
        game = self.game
        _, upper = game.bounds(game.initial_state(), evasion="evasion" in self.prune)
        return min(searched, upper)


def build_result(
    game: GameProtocol, value: float, pv: Sequence[int], nodes: int, seconds: float, optimal: bool,
    method: str, prune: tuple[str, ...], policy: dict[int, int], interrupted: bool,
    stats: dict[str, Any], interval: tuple[float, float] | None = None,
) -> SolveResult:
    """Turn a principal variation (a1, g1, a2, g2, ...; against k guards a1, g1_1..g1_k, a2,
    ...) into a :class:`SolveResult`; ``policy``: guard reply (a tuple of nodes against a team)
    -> agent move; ``interval``: the proven (lower, upper) bounds on the game's value (None: the
    point ``value`` when ``optimal``, else unknown)."""
    agent, guards = split_pv(game, pv)
    team = game.team_size > 1
    play, detections = game.play_value(agent, guards if team else guards[0])
    ids = game.node_ids
    paths = [[ids[v] for v in path] for path in guards]
    positions = [[game.positions[v] for v in path] for path in guards]
    return SolveResult(
        value=float(value),
        agent_path=[ids[v] for v in agent],
        guard_path=paths[0],
        detections=detections,
        area=game.seen_area(agent),
        nodes=nodes,
        seconds=seconds,
        optimal=optimal,
        method=method,
        prune=prune,
        policy={(tuple(ids[x] for x in g) if team else ids[g]): ids[a]
                for g, a in policy.items()},
        agent_positions=[game.positions[v] for v in agent],
        guard_positions=positions[0],
        interrupted=interrupted,
        reward=play + game.penalty * detections,
        stats=stats,
        drawing=SolveDrawing(game, agent, guards[0], guards),
        value_lower=None if interval is None else float(interval[0]),
        value_upper=None if interval is None else float(interval[1]),
        guard_paths=paths,
        guard_paths_positions=positions,
    )


def guard_best_response(game: GameProtocol, agent_path: Sequence[int]) -> tuple[int, list[int]]:
    """Most detections the guard can score against a fixed agent path, and a guard path doing it.

    Backward dynamic programme over (t, guard node): D_t(g) = max over g' of det + D_{t+1}(g').
    """
    T, moves, det = game.horizon, game.moves, game.detect
    future = [0] * game.n
    choice: list[list[int]] = []
    for t in range(T, 0, -1):
        a = agent_path[t]
        best_next = []
        now = []
        for g in range(game.n):
            top, arg = -1, g
            for g2 in moves[g]:
                s = det[g2][a] + future[g2]
                if s > top:
                    top, arg = s, g2
            now.append(top)
            best_next.append(arg)
        future = now
        choice.append(best_next)
    choice.reverse()
    path = [game.guard_start]
    for t in range(T):
        path.append(choice[t][path[-1]])
    return future[game.guard_start], path


def fallback_strategy(game: GameProtocol) -> tuple[float, tuple[int, ...]]:
    """A cheap proven lower bound: the best of a few open-loop agent paths against the guards'
    best response (greedy on new reward, and greedy on reward minus the detection risk: the
    share of the nodes each guard reaches by then that detect the move, averaged over the
    guards)."""
    best: tuple[float, tuple[int, ...]] | None = None
    reward, P, T = game.reward, game.penalty, game.horizon
    rows, starts, k = detection_rows(game), game.guard_starts, game.team_size
    for risk in (0.0, 1.0):
        a, token = game.agent_start, game.initial_token()
        path = [a]
        base = reward.value(token)
        for t in range(T):
            reach = [game.balls[min(t + 1, T)][g] for g in starts]
            top, arg, arg_tok = None, None, None
            for a2 in game.moves[a]:
                tok2 = reward.advance(token, a2)
                exposure = sum(sum(det[g][a2] for g in g_opts) / len(g_opts)
                               for det, g_opts in zip(rows, reach, strict=True)) / k
                score = reward.value(tok2) - base - risk * P * exposure
                if top is None or score > top:
                    top, arg, arg_tok = score, a2, tok2
            a, token = arg, arg_tok
            base = reward.value(token)
            path.append(a)
        if k == 1:
            detections, guard = guard_best_response(game, path)
            guards = [guard]
        else:
            detections, guards = team_best_response(game, path)
        value = reward.value(token) - P * detections
        pv = joint_pv(path, guards)
        if best is None or value > best[0]:
            best = (value, pv)
    assert best is not None
    return best
