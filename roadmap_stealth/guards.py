"""Guard policies of online missions: where the guard goes after the agent has moved.

A policy is a small class registered by name in :data:`GUARD_POLICIES` (as solvers are in
:data:`roadmap_stealth.search.SOLVERS`); :func:`roadmap_stealth.online.simulate` makes one per
mission from a :class:`GuardSetup` and calls :meth:`GuardPolicy.move` every step. A policy keeps
its own state (a patrol's next waypoint, a chase's last sighting) in its attributes. The built-in
ones:

``minimax``  the game's optimal reply to the agent's executed move (exact sub-game values), each
             within the mission's per-step planning budget;
``random``   a uniformly random legal move (seeded);
``patrol``   along a cyclic route of waypoints (given, or four well-spread nodes found by
             farthest-point sampling from the guard's start), one edge per step, shortest paths;
``chase``    towards where it last saw the agent (it sees the agent when the agent stands in its
             visibility region or on its node); with no sighting to follow, it patrols.

Against a team (docs/semantics.md "Several guards") every guard has its own policy object
(:attr:`GuardSetup.index` says which guard it is): ``random``, ``patrol`` and ``chase`` guards move
on their own, each from its own node with its own sight; the ``minimax`` guards of a team choose
their moves together (:func:`guard_moves`): the best joint reply of theirs to the agent's move,
the other guards' moves of this step taken as they are, the whole team assumed to play
optimally afterwards. With one guard this is the one guard's optimal reply.

A new guard is a subclass with a ``name`` and a :meth:`~GuardPolicy.move`, added with
:func:`register_guard_policy`.
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .errors import GameError, SolverError
from .game.build import GameOptions, default_snap_tolerance, snap_point
from .game.core import hop_distances
from .game.protocol import GameProtocol
from .registry import Registry
from .search import check_tree, solver_class
from .search.first_moves import best_reply, reply_value
from .search.teams import detection_rows


@dataclass(frozen=True)
class GuardSetup:
    """What a guard policy is made from: the mission's game (its starts are the mission's), the
    plan (waypoints are snapped on it), the game's options (snap tolerance), the ``patrol``
    waypoints (nodes or points; None: the policy's own), the mission's random stream, the
    per-step search ``budget`` (``max_seconds``, ``max_nodes``) of searching policies, and
    ``index``: which guard of the team (0-based, team order) the policy moves."""

    game: GameProtocol
    plan: Any
    options: GameOptions
    rng: np.random.Generator
    patrol: Sequence[int | tuple[float, float]] | None = None
    budget: Mapping[str, Any] = field(default_factory=dict)
    index: int = 0


class GuardPolicy:
    """A mission guard: :meth:`move` gives its next node; ``route`` is the patrol it follows
    (empty for policies that follow none)."""

    name: ClassVar[str]
    #: whether the policy follows a patrol route (``patrol`` waypoints apply to it)
    follows_route: ClassVar[bool] = False
    #: whether the team's guards of this policy choose their moves together
    #: (:meth:`joint_move`), after the others have chosen theirs
    plans_jointly: ClassVar[bool] = False

    def __init__(self, setup: GuardSetup) -> None:
        self.route: list[int] = []
        self.index = setup.index

    def check(self) -> None:
        """Refuse, before step 1, a policy that could never move in time (a hopeless search)."""

    def node(self, game: GameProtocol) -> int:
        """This guard's current node in ``game``."""
        return game.guard_starts[self.index]

    def sees(self, game: GameProtocol, g: int, a: int) -> bool:
        """Whether this guard, on node ``g``, detects an agent on ``a`` (its own sight)."""
        return bool(detection_rows(game)[self.index][g][a])

    def move(self, game: GameProtocol, agent_next: int) -> int:
        """Where the guard goes after the agent moved to ``agent_next`` in ``game`` (the
        mission's game re-started at the current positions)."""
        raise NotImplementedError

    def joint_move(self, game: GameProtocol, agent_next: int, movers: Sequence[int],
                   known: Mapping[int, int]) -> dict[int, int]:
        """The moves of the team's guards ``movers`` (this policy's), the other guards' moves
        of this step ``known``: a ``plans_jointly`` policy's team move."""
        raise NotImplementedError

    def after_step(self, agent: int, guards: Sequence[int]) -> None:
        """Told where everyone stands after the step (an alert guard updates its chase)."""

    @property
    def memory(self) -> tuple[int, int]:
        """(route index, chase target or -1), as a behaving guard's game state holds it."""
        return (0, -1)

    @property
    def chase_target(self) -> int | None:
        """The node an alert guard chases (where it last detected the agent), None when it
        chases nobody (a policy's guard: always None)."""
        return None if self.memory[1] < 0 else self.memory[1]


class BehaviourGuard(GuardPolicy):
    """A guard following its behaviour of a :class:`~.game.behaviours.BehaviourGame`
    (docs/semantics.md "Guards with behaviours"): each step a uniform draw, from the mission's
    random stream, among the moves its behaviour allows; an alert guard chases where it last
    detected the agent. Built by :func:`roadmap_stealth.online.simulate`, not by name."""

    def __init__(self, setup: GuardSetup, behaviour_game: Any) -> None:
        super().__init__(setup)
        self.rng = setup.rng
        self.behaviour_game = behaviour_game
        behaviour = behaviour_game.behaviours[self.index]
        self.name = behaviour.name + (" (alert)" if behaviour.alert else "")
        self.route = list(behaviour_game.routes[self.index])
        self.alert = behaviour.alert
        self._memory = behaviour_game.start_memory[self.index]

    @property
    def memory(self) -> tuple[int, int]:
        return self._memory

    def move(self, game: GameProtocol, agent_next: int) -> int:
        candidates, self._memory = self.behaviour_game.intent(self.index, self.node(game),
                                                              self._memory)
        return candidates[int(self.rng.integers(len(candidates)))]

    def after_step(self, agent: int, guards: Sequence[int]) -> None:
        k = len(guards)
        memory = [(0, -1)] * k
        memory[self.index] = self._memory
        self._memory = self.behaviour_game.alerted(agent, guards, tuple(memory))[self.index]


def guard_moves(policies: Sequence[GuardPolicy], game: GameProtocol,
                agent_next: int) -> tuple[int, ...]:
    """Every guard's next node, in team order: each policy that moves on its own in guard order
    (so a shared random stream is drawn in that order), then the guards whose policy plans
    jointly, together, knowing those moves. One guard: its policy's :meth:`~GuardPolicy.move`."""
    if len(policies) == 1:
        return (policies[0].move(game, agent_next),)
    moves = {i: p.move(game, agent_next) for i, p in enumerate(policies) if not p.plans_jointly}
    joint = [i for i, p in enumerate(policies) if p.plans_jointly]
    if joint:
        moves.update(policies[joint[0]].joint_move(game, agent_next, joint, moves))
    return tuple(moves[i] for i in range(len(policies)))


#: Guard policies by name, built-in ones first (``config.GUARD_POLICY_NAMES``).
GUARD_POLICIES: Registry[type[GuardPolicy]] = Registry("guard policy", "guard_policy")
#: Add a guard policy (a class decorator); the policy class registered under a name.
register_guard_policy = GUARD_POLICIES.register
guard_policy_class = GUARD_POLICIES.lookup


@register_guard_policy
class MinimaxGuard(GuardPolicy):
    """The game's optimal reply to the agent's move: the planning the user waits for, so each
    reply gets the mission's per-step budget."""

    name = "minimax"
    plans_jointly = True

    def __init__(self, setup: GuardSetup) -> None:
        super().__init__(setup)
        self.game = setup.game
        self.budget = dict(setup.budget)

    def check(self) -> None:
        with _as_the_guards():
            solver_class("minimax").check_team(getattr(self.game, "team_size", 1))
            check_tree(self.game, "minimax", **self.budget)

    def move(self, game: GameProtocol, agent_next: int) -> int:
        with _as_the_guards():
            return best_reply(game, agent_next, **self.budget)

    def joint_move(self, game: GameProtocol, agent_next: int, movers: Sequence[int],
                   known: Mapping[int, int]) -> dict[int, int]:
        """The minimax guards' best joint reply: the lowest value of the sub-game after the
        step, over the product of their moves (the first in product order on ties); the
        per-step budget is shared by the replies' sub-games."""
        choices = list(itertools.product(*(game.moves[game.guard_starts[i]] for i in movers)))
        budget: dict[str, Any] = {}
        if "max_seconds" in self.budget:
            budget["max_seconds"] = self.budget["max_seconds"] / len(choices)
        if "max_nodes" in self.budget:
            budget["max_nodes"] = self.budget["max_nodes"] // len(choices)
        best, best_value = choices[0], math.inf
        with _as_the_guards():
            for choice in choices:
                moves = {**known, **dict(zip(movers, choice, strict=True))}
                joint = tuple(moves[i] for i in range(game.team_size))
                value = reply_value(game, agent_next, joint, **budget)
                if value < best_value - 1e-9 * max(1.0, abs(value)):
                    best, best_value = choice, value
        return dict(zip(movers, best, strict=True))


@contextlib.contextmanager
def _as_the_guards() -> Iterator[None]:
    """A refused sub-game's SolverError says whose search it was."""
    try:
        yield
    except SolverError as exc:
        raise SolverError(f"the minimax guard's replies: {exc.message}", "guard_policy") \
            from None


@register_guard_policy
class RandomGuard(GuardPolicy):
    """A uniformly random legal move, from the mission's random stream."""

    name = "random"

    def __init__(self, setup: GuardSetup) -> None:
        super().__init__(setup)
        self.rng = setup.rng

    def move(self, game: GameProtocol, agent_next: int) -> int:
        moves = game.moves[self.node(game)]
        return moves[int(self.rng.integers(len(moves)))]


@register_guard_policy
class PatrolGuard(GuardPolicy):
    """Along a cyclic route of waypoints, one edge per step by shortest paths."""

    name = "patrol"
    follows_route = True

    def __init__(self, setup: GuardSetup) -> None:
        super().__init__(setup)
        self.hops = Hops(setup.game.moves)
        self.route = patrol_route(setup.game, setup.patrol, setup.plan,
                                  setup.options.snap_tolerance,
                                  setup.game.guard_starts[setup.index])
        self.leg = 0  # index of the waypoint the guard is heading for (modulo the route)

    def move(self, game: GameProtocol, agent_next: int) -> int:
        return self.patrol_step(self.node(game))

    def patrol_step(self, g: int) -> int:
        """One edge towards the current waypoint (the next one once this one is reached)."""
        route = self.route
        if not route:
            return g
        target = route[self.leg % len(route)]
        if g == target:
            self.leg += 1
            target = route[self.leg % len(route)]
        return self.hops.step_towards(g, target)


@register_guard_policy
class ChaseGuard(PatrolGuard):
    """Head for the agent's last sighting (updated whenever the guard sees the agent); patrol
    when there is no sighting to follow."""

    name = "chase"

    def __init__(self, setup: GuardSetup) -> None:
        super().__init__(setup)
        self.target: int | None = None  # where the agent was last seen, until reached

    def move(self, game: GameProtocol, agent_next: int) -> int:
        g = self.node(game)
        if self.sees(game, g, agent_next):
            self.target = agent_next
        if self.target is not None and self.target != g:
            return self.hops.step_towards(g, self.target)
        self.target = None
        return self.patrol_step(g)


class Hops:
    """Breadth-first shortest paths on the move graph, cached per target."""

    def __init__(self, moves: Sequence[Sequence[int]]) -> None:
        self.moves = moves
        self._dist: dict[int, dict[int, int]] = {}

    def dist(self, target: int) -> dict[int, int]:
        if target not in self._dist:  # moves are symmetric: distances from = distances to
            self._dist[target] = hop_distances(self.moves, target)
        return self._dist[target]

    def step_towards(self, g: int, target: int) -> int:
        """A move from g that shortens the hop distance to ``target`` (g when already there or
        when ``target`` is unreachable); the lowest node id on ties, for determinism."""
        dist = self.dist(target)
        if g == target or g not in dist:
            return g
        return min((w for w in self.moves[g] if w in dist), key=lambda w: (dist[w], w))


def patrol_route(game: GameProtocol, patrol: Sequence[Any] | None, plan: Any,
                 snap_tolerance: float | None, start: int | None = None) -> list[int]:
    """Waypoints (node ids): the given points snapped to nodes, or farthest-point sampling of
    four well-spread nodes from the guard's ``start`` (None: the first guard's)."""
    if patrol:
        pts = np.array(game.positions, dtype=float)
        tol = snap_tolerance if snap_tolerance is not None else default_snap_tolerance(
            plan, game.graph, pts)
        route = []
        for i, p in enumerate(patrol):
            if isinstance(p, int | np.integer) and not isinstance(p, bool):
                if not 0 <= p < game.n:
                    raise GameError(f"patrol waypoint {i + 1}: node {p} is not in the graph",
                                    "patrol")
                route.append(int(p))
            else:
                route.append(snap_point(plan, pts, p, tol, f"patrol waypoint {i + 1}").node)
        return route
    hops = Hops(game.moves)
    route = [game.guard_starts[0] if start is None else start]
    while len(route) < 4:
        dists = [hops.dist(w) for w in route]
        far = max(range(game.n), key=lambda v: (min(d.get(v, -1) for d in dists), -v))
        if min(d.get(far, -1) for d in dists) <= 0:
            break
        route.append(far)
    return route


def behaving_game(game: GameProtocol, behaviours: Sequence[Any], plan: Any,
                  snap_tolerance: float | None) -> Any:
    """``game`` with its guards following ``behaviours`` (one per guard, team order), each
    patrol's route points (or node indices) snapped to node labels as a start is."""
    from .game.behaviours import Patrol, with_behaviours

    resolved = []
    for i, b in enumerate(behaviours):
        if isinstance(b, Patrol):
            nodes = patrol_route(game, list(b.route), plan, snap_tolerance,
                                 game.guard_starts[i])
            b = Patrol(tuple(game.node_ids[v] for v in nodes), alert=b.alert)
        resolved.append(b)
    return with_behaviours(game, resolved)
