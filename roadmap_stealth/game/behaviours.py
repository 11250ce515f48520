"""Guards with behaviours: random walks, patrols and alert guards (docs/semantics.md "Guards
with behaviours").

A :class:`BehaviourGame` is a :class:`~.team.TeamGame` in which some guards follow a fixed
behaviour (:class:`RandomWalk`, :class:`Patrol`, each optionally ``alert``) instead of playing
against the agent (:class:`Adversary`). Each behaving guard's move is a chance node of the play
interface, in OpenSpiel's style: ``current_player(state) == CHANCE`` and
``chance_outcomes(state) -> [(node, probability), ...]``. Within a step the agent moves, then the
behaving guards (team order), then the adversaries (team order); the step's detection is counted
at the last sub-move, where the alert guards' chase targets are updated too. A state carries
every guard's memory, ``(route index, chase target or -1)``, in :attr:`BehaviourState.memory`.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, NamedTuple

import networkx as nx

from ..errors import GameError
from .core import AGENT, GUARD, hop_distances
from .dodge import DodgeTable
from .team import TeamGame

#: ``current_player`` of a chance node (OpenSpiel's ``kChancePlayerId``)
CHANCE = -1
#: a guard's memory when it chases nobody
NO_TARGET = -1


@dataclass(frozen=True)
class Adversary:
    """The paper's guard: sees everything and minimises the agent's value."""

    name = "adversary"
    alert = False


@dataclass(frozen=True)
class RandomWalk:
    """Each step a uniform choice among the guard's legal moves (staying included if allowed)."""

    alert: bool = False
    name = "random"


@dataclass(frozen=True)
class Patrol:
    """A cyclic route of nodes (labels of the game's graph); the guard heads for one point at a
    time along shortest paths, uniform among the ties."""

    route: tuple[Hashable, ...]
    alert: bool = False
    name = "patrol"

    def __post_init__(self) -> None:
        object.__setattr__(self, "route", tuple(self.route))
        if not self.route:
            raise GameError("a patrol route needs at least one point")


Behaviour = Adversary | RandomWalk | Patrol
BEHAVIOURS = ("adversary", "random", "patrol")


def make_behaviour(name: str, route: Sequence[Hashable] | None = None,
                   alert: bool = False) -> Behaviour:
    """The behaviour called ``name`` (adversary | random | patrol); ``route`` for a patrol,
    ``alert`` for a behaving guard (an adversary already sees everything)."""
    if name == "adversary":
        if route is not None:
            raise GameError("a route is for a patrolling guard, not an adversary")
        return Adversary()
    if name == "random":
        if route is not None:
            raise GameError("a route is for a patrolling guard, not a random one")
        return RandomWalk(alert=alert)
    if name == "patrol":
        if route is None:
            raise GameError("a patrolling guard needs a route")
        return Patrol(tuple(route), alert=alert)
    raise GameError(f"unknown guard behaviour {name!r}; choose from {', '.join(BEHAVIOURS)}")


class BehaviourState(NamedTuple):
    """A :class:`~.core.State` with every guard's memory: ``memory[i]`` = (index of its current
    route point, its chase target or -1)."""

    t: int
    turn: int
    agent: int
    guard: tuple[int, ...]
    token: Hashable
    detections: int
    memory: tuple[tuple[int, int], ...]


class BehaviourGame(TeamGame):
    """The team game in which guard i follows ``behaviours[i]`` (one behaviour: every guard).

    Every other argument is :class:`~.team.TeamGame`'s. ``behaving`` lists the behaving guards
    and ``adversaries`` the others, in team order; ``turn_order`` is the order of the sub-moves
    of a step (behaving guards first). With every guard an adversary the game has no chance node
    and its value is the team game's.
    """

    def __init__(self, graph: nx.Graph, detect: Any, agent: Hashable,
                 guards: Sequence[Hashable], horizon: int, penalty: float,
                 behaviours: Behaviour | Sequence[Behaviour] = Adversary(),
                 **options: Any) -> None:
        super().__init__(graph, detect, agent, guards, horizon, penalty, **options)
        self._set_behaviours(behaviours)

    def _set_behaviours(self, behaviours: Behaviour | Sequence[Behaviour]) -> None:
        """Check the behaviours, resolve the routes to node indices, fix the sub-move order."""
        k = self.team_size
        if isinstance(behaviours, Adversary | RandomWalk | Patrol):
            behaviours = [behaviours] * k
        behaviours = tuple(behaviours)
        if len(behaviours) != k:
            raise GameError(f"need one behaviour per guard ({k}), got {len(behaviours)}")
        for i, b in enumerate(behaviours):
            if not isinstance(b, Adversary | RandomWalk | Patrol):
                raise GameError(f"guard {i + 1}: {b!r} is not a behaviour "
                                "(Adversary, RandomWalk or Patrol)")
        self.behaviours: tuple[Behaviour, ...] = behaviours
        component = {v: c for c, nodes in enumerate(nx.connected_components(self.graph))
                     for v in nodes}
        #: connected component of each node index (a chase needs its target reachable)
        self.component = tuple(component[v] for v in self.node_ids)
        routes: list[tuple[int, ...]] = []
        for i, b in enumerate(behaviours):
            routes.append(self._route_nodes(i, b) if isinstance(b, Patrol) else ())
        #: ``routes[i]``: guard i's patrol route as node indices (empty for the others)
        self.routes = tuple(routes)
        self.behaving = tuple(i for i, b in enumerate(behaviours) if not isinstance(b, Adversary))
        self.adversaries = tuple(i for i, b in enumerate(behaviours) if isinstance(b, Adversary))
        self.turn_order = self.behaving + self.adversaries
        #: ``rank[i]``: guard i's place in :attr:`turn_order`
        self.rank = tuple(self.turn_order.index(i) for i in range(k))
        after = dict(zip(self.turn_order, self.turn_order[1:], strict=False))
        #: ``next_turn[i]``: the turn after guard i's sub-move (AGENT: the step ends)
        self.next_turn = tuple(GUARD + after[i] if i in after else AGENT for i in range(k))
        #: the turn after the agent's move
        self.first_guard_turn = GUARD + self.turn_order[0]
        self.alert = tuple(b.alert for b in behaviours)
        #: every guard's memory at the start (a mission re-starts a game mid-way)
        self.start_memory: tuple[tuple[int, int], ...] = ((0, NO_TARGET),) * k
        self._intents: dict = {}
        #: (guard, node, memory, agent node) -> the chance that the guard's move misses it
        self._misses: dict = {}
        #: each behaving guard's dodge table, made on first use (it depends on the starts)
        self._dodge: dict[int, DodgeTable | None] | None = None
        #: (t, turn, agent, guards, memories) -> :meth:`chance_detections` with the tables
        self._floors: dict = {}

    def _route_nodes(self, i: int, patrol: Patrol) -> tuple[int, ...]:
        index, start = self._index, self.guard_starts[i]
        nodes = []
        for point in patrol.route:
            if point not in index:
                raise GameError(f"guard {i + 1}: patrol point {point!r} is not a node of the "
                                "graph")
            v = index[point]
            if self.component[v] != self.component[start]:
                raise GameError(f"guard {i + 1}: patrol point {point!r} cannot be reached from "
                                f"the guard's start {self.node_ids[start]!r}")
            nodes.append(v)
        return tuple(nodes)

    # ----- one guard: the one-guard tables exist (there is no other guard to confuse) -------
    @property
    def guard_start(self) -> int:  # type: ignore[override]
        if self.team_size == 1:
            return self.guard_starts[0]
        return TeamGame.guard_start.fget(self)

    @property
    def detect(self) -> Any:  # type: ignore[override]
        if self.team_size == 1:
            return self.guard_detect[0]
        return TeamGame.detect.fget(self)

    @property
    def detect_matrix(self) -> Any:  # type: ignore[override]
        if self.team_size == 1:
            return self.kind_detect_matrix[0]
        return TeamGame.detect_matrix.fget(self)

    def play_value(self, agent_path: Sequence[int],  # type: ignore[override]
                   guard_paths: Sequence[Any]) -> tuple[float, int]:
        """:meth:`TeamGame.play_value` (a behaving guard's steps must have positive
        probability); with one guard ``guard_paths`` may be its one path."""
        if self.team_size == 1 and guard_paths and not isinstance(guard_paths[0], Sequence):
            guard_paths = [guard_paths]
        return super().play_value(agent_path, guard_paths)

    @property
    def has_chance(self) -> bool:
        """Whether some guard follows a behaviour (the game then has chance nodes)."""
        return bool(self.behaving)

    def with_starts(self, agent: Hashable | None = None,  # type: ignore[override]
                    guard: Sequence[Hashable] | None = None, *,
                    memory: Sequence[tuple[int, int]] | None = None,
                    **kwargs: Any) -> BehaviourGame:
        """:meth:`TeamGame.with_starts`, the behaviours kept (routes checked from the new
        starts); ``memory``: every guard's (route index, chase target) at the new start."""
        new = super().with_starts(agent, guard, **kwargs)
        new._set_behaviours(self.behaviours)
        if memory is not None:
            new.start_memory = tuple((int(r), int(c)) for r, c in memory)
            new._dodge, new._floors = None, {}
        return new

    # ----- the behaviours' moves -----------------------------------------------------------
    def distances_to(self, target: int) -> dict[int, int]:
        """Hop distances from every node to ``target`` (the graph is undirected), cached with
        the tables every :meth:`with_starts` game shares."""
        cache = self.shared.setdefault("hop_to", {})
        got = cache.get(target)
        if got is None:
            got = cache[target] = hop_distances(self.moves, target)
        return got

    def intent(self, i: int, node: int, memory: tuple[int, int]
               ) -> tuple[tuple[int, ...], tuple[int, int]]:
        """(candidate next nodes, memory after the move) of behaving guard i on ``node`` with
        ``memory`` at the start of a step: it drops a chase whose target it stands on, a
        patroller on its route point advances to the next, then it heads for its target (or,
        a random walker without one, anywhere legal)."""
        key = (i, node, memory)
        got = self._intents.get(key)
        if got is not None:
            return got
        index, chase = memory
        if chase == node:
            chase = NO_TARGET
        target = chase
        route = self.routes[i]
        if target == NO_TARGET and route:
            if node == route[index]:
                index = (index + 1) % len(route)
            target = route[index]
        moves = self.moves[node]
        if target == NO_TARGET:
            candidates = moves
        else:
            dist = self.distances_to(target)
            least = min(dist[m] for m in moves)
            candidates = tuple(m for m in moves if dist[m] == least)
        got = self._intents[key] = (candidates, (index, chase))
        return got

    def chance_outcomes(self, state: BehaviourState) -> list[tuple[int, Fraction]]:
        """The next nodes of the behaving guard to move, each with its probability."""
        i = self.mover(state)
        if i is None or isinstance(self.behaviours[i], Adversary):
            raise GameError("chance_outcomes: the state is not a chance node")
        candidates, _ = self.intent(i, state.guard[i], state.memory[i])
        p = Fraction(1, len(candidates))
        return [(m, p) for m in candidates]

    # ----- the play interface ---------------------------------------------------------------
    def initial_state(self) -> BehaviourState:
        return BehaviourState(0, AGENT, self.agent_start, self.guard_starts,
                              self.initial_token(), 0, self.start_memory)

    def current_player(self, state: BehaviourState) -> int:
        if state.turn == AGENT:
            return AGENT
        return GUARD if isinstance(self.behaviours[state.turn - GUARD], Adversary) else CHANCE

    def legal_moves(self, state: BehaviourState) -> tuple[int, ...]:
        """The mover's moves; at a chance node, the outcomes of positive probability."""
        if state.turn == AGENT:
            return () if state.t >= self.horizon else self.moves[state.agent]
        i = state.turn - GUARD
        if isinstance(self.behaviours[i], Adversary):
            return self.moves[state.guard[i]]
        return self.intent(i, state.guard[i], state.memory[i])[0]

    def apply(self, state: BehaviourState, move: int) -> BehaviourState:
        t, turn, a, g, token, det, memory = state
        if turn == AGENT:
            if t >= self.horizon:
                raise GameError(f"the game is over at t = {t}; no more moves")
            return BehaviourState(t, self.first_guard_turn, move, g,
                                  self.reward.advance(token, move), det, memory)
        i = turn - GUARD
        if not isinstance(self.behaviours[i], Adversary):
            candidates, after = self.intent(i, g[i], memory[i])
            if move not in candidates:
                raise GameError(f"guard {i + 1} ({self.behaviours[i].name}) cannot move to "
                                f"{move} at t = {t}")
            memory = (*memory[:i], after, *memory[i + 1:])
        guards = (*g[:i], move, *g[i + 1:])
        nxt = self.next_turn[i]
        if nxt != AGENT:
            return BehaviourState(t, nxt, a, guards, token, det, memory)
        return BehaviourState(t + 1, AGENT, a, guards, token, det + self.detected(a, guards),
                              self.alerted(a, guards, memory))

    def alerted(self, a: int, guards: Sequence[int],
                memory: tuple[tuple[int, int], ...]) -> tuple[tuple[int, int], ...]:
        """The memories after a step's moves: an alert guard that detects the agent on ``a``
        (a node it can reach) chases it there."""
        out = list(memory)
        for i, g in enumerate(guards):
            if (self.alert[i] and self.guard_detect[i][g][a]
                    and self.component[a] == self.component[g]):
                out[i] = (memory[i][0], a)
        return tuple(out)

    # ----- bounds ---------------------------------------------------------------------------
    def forced_detections(self, k: int, a: int, g: Any, turn: int) -> int:
        """Detections the adversaries can surely force in the last ``k`` steps (the most any
        one adversary forces alone, as :meth:`TeamGame.forced_detections`); behaving guards
        force nothing for sure. A lower bound on the expected detections in every play."""
        if k <= 0 or not self.adversaries:
            return 0
        rank = self.rank
        mover_rank = self.team_size if turn == AGENT else rank[turn - GUARD]
        best = 0
        for i in self.adversaries:
            kind, gi = self.guard_kinds[i], g[i]
            tables = self.kind_evasion_tables(kind, k)
            if tables is None:
                return 0
            agent_first, guard_first = tables
            if turn == AGENT:
                forced = agent_first[k][a][gi]
            elif rank[i] < mover_rank:  # adversary i has moved this step
                forced = self.kind_detect[kind][gi][a] + agent_first[k - 1][a][gi]
            else:
                forced = guard_first[k][a][gi]
            best = max(best, forced)
        return best

    def bounds(self, state: BehaviourState, tight: bool = True,
               evasion: bool = True, dodge: bool = False) -> tuple[float, float]:
        """Admissible (lower, upper) bounds on the final *expected* value from ``state``: the
        upper bound is the reward bound minus the larger of what the adversaries surely force
        and what the behaving guards detect in expectation at least (the chance that the step
        under way is detected; with ``dodge``, plus the fewest detections any agent strategy
        can expect from one behaving guard afterwards, :mod:`.dodge`); the lower one collects
        nothing more and is detected at every step still to come."""
        t, turn, a, g, token, det, memory = state
        now = self.reward.value(token) - self.penalty * det
        steps = self.horizon - t
        gain = self.reward.gain_bound(token, a, steps if turn == AGENT else steps - 1, tight)
        forced = self.forced_detections(steps, a, g, turn) if evasion else 0
        if self.behaving:
            forced = max(forced, self.chance_detections(state, dodge))
        return now - self.penalty * steps, now + gain - self.penalty * forced

    def chance_detections(self, state: BehaviourState, dodge: bool = False) -> float:
        """A lower bound on the expected detections by the behaving guards from ``state`` on,
        whatever the agent and the adversaries do: the chance that the step under way is
        detected (0 with the agent to move) and, with ``dodge``, the most that one behaving
        guard's dodge table (:class:`~.dodge.DodgeTable`) adds after it."""
        t, turn, a, g, _, _, memory = state
        steps = self.horizon - t
        now = 0.0 if turn == AGENT else self.step_detection(a, g, memory, turn)
        if not dodge or steps <= 0:
            return now
        key = (t, turn, a, g, memory)  # the reward token does not matter: many states share it
        got = self._floors.get(key)
        if got is None:
            got = self._floors[key] = now + self._dodge_floor(steps, turn, a, g, memory)
        return got

    def _dodge_floor(self, steps: int, turn: int, a: int, g: Sequence[int],
                     memory: Sequence[tuple[int, int]]) -> float:
        """The most one behaving guard's dodge table adds to :meth:`chance_detections`."""
        tables = self.dodge_tables()
        rank = self.team_size if turn == AGENT else self.rank[turn - GUARD]
        best = 0.0
        for i, table in tables.items():
            if table is None:
                continue
            here = (g[i], memory[i])
            if turn == AGENT:
                best = max(best, table.at_turn(steps, a, here))
            else:
                seen = bool(self.guard_detect[i][g[i]][a])
                best = max(best, table.future(steps, a, here, self.rank[i] < rank, seen))
        return best

    def dodge_tables(self) -> dict[int, DodgeTable | None]:
        """Each behaving guard's :class:`~.dodge.DodgeTable` from this game's starts (None
        where it would be too large), made once per game."""
        got = self._dodge
        if got is None:
            got = self._dodge = {i: DodgeTable.build(self, i) for i in self.behaving}
            self._floors = {}
        return got

    def step_detection(self, a: int, g: Sequence[int], memory: Sequence[tuple[int, int]],
                       turn: int) -> float:
        """The chance that the behaving guards detect the agent on ``a`` in the step under way
        (``turn``: the next sub-move; the guards before it in :attr:`turn_order` have moved):
        independent moves, so one minus the product of each guard's chance to miss."""
        rank = self.rank[turn - GUARD]
        misses = self._misses
        missed = 1.0
        for r, i in enumerate(self.behaving):
            rows = self.guard_detect[i]
            if r < rank:
                if rows[g[i]][a]:
                    return 1.0
                continue
            key = (i, g[i], memory[i], a)
            miss = misses.get(key)
            if miss is None:
                candidates = self.intent(i, g[i], memory[i])[0]
                miss = misses[key] = 1.0 - sum(rows[x][a] for x in candidates) / len(candidates)
            missed *= miss
        return 1.0 - missed


def with_behaviours(game: Any, behaviours: Behaviour | Sequence[Behaviour]) -> BehaviourGame:
    """The game ``game`` (a :class:`~.core.StealthGame` or a :class:`~.team.TeamGame`, e.g.
    from :func:`~.build.build_game`) with its guards following ``behaviours`` (one for all, or
    one per guard in guard order): the same graph, detections, visibility (its polygons and
    their arrangement, shared), reward and starts; routes are node labels of its graph."""
    ids = game.node_ids
    if isinstance(game, TeamGame):
        tables: Any = [game.kind_detect_matrix[c] for c in game.guard_kinds]
    else:
        tables = [game.detect_matrix]
    new = BehaviourGame(
        game.graph, tables, ids[game.agent_start], [ids[g] for g in game.guard_starts],
        game.horizon, game.penalty, behaviours=behaviours, visibility=game.arrangement,
        reward=None if game._exploration else game.reward, allow_stay=game.allow_stay,
        visited=[ids[v] for v in game.visited],
        sighted=game.sighted, full_detections=game.full_detections)
    # the same polygons and the arrangement already made of them (not overlaid again)
    new.cover, new._covered = game.cover, game._covered
    new.build_info = game.build_info
    return new

