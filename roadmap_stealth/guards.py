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

A new guard is a subclass with a ``name`` and a :meth:`~GuardPolicy.move`, added with
:func:`register_guard_policy`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .errors import GameError, SolverError
from .game.build import GameOptions, default_snap_tolerance, snap_point
from .game.core import hop_distances
from .game.protocol import GameProtocol
from .registry import Registry
from .search import check_tree
from .search.first_moves import best_reply


@dataclass(frozen=True)
class GuardSetup:
    """What a guard policy is made from: the mission's game (its starts are the mission's), the
    plan (waypoints are snapped on it), the game's options (snap tolerance), the ``patrol``
    waypoints (nodes or points; None: the policy's own), the mission's random stream and the
    per-step search ``budget`` (``max_seconds``, ``max_nodes``) of searching policies."""

    game: GameProtocol
    plan: Any
    options: GameOptions
    rng: np.random.Generator
    patrol: Sequence[int | tuple[float, float]] | None = None
    budget: Mapping[str, Any] = field(default_factory=dict)


class GuardPolicy:
    """A mission guard: :meth:`move` gives its next node; ``route`` is the patrol it follows
    (empty for policies that follow none)."""

    name: ClassVar[str]
    #: whether the policy follows a patrol route (``patrol`` waypoints apply to it)
    follows_route: ClassVar[bool] = False

    def __init__(self, setup: GuardSetup) -> None:
        self.route: list[int] = []

    def check(self) -> None:
        """Refuse, before step 1, a policy that could never move in time (a hopeless search)."""

    def move(self, game: GameProtocol, agent_next: int) -> int:
        """Where the guard goes after the agent moved to ``agent_next`` in ``game`` (the
        mission's game re-started at the current positions)."""
        raise NotImplementedError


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

    def __init__(self, setup: GuardSetup) -> None:
        super().__init__(setup)
        self.game = setup.game
        self.budget = dict(setup.budget)

    def check(self) -> None:
        with _as_the_guards():
            check_tree(self.game, "minimax", **self.budget)

    def move(self, game: GameProtocol, agent_next: int) -> int:
        with _as_the_guards():
            return best_reply(game, agent_next, **self.budget)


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
        moves = game.moves[game.guard_start]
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
                                  setup.options.snap_tolerance)
        self.leg = 0  # index of the waypoint the guard is heading for (modulo the route)

    def move(self, game: GameProtocol, agent_next: int) -> int:
        return self.patrol_step(game.guard_start)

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
        g = game.guard_start
        if game.detect[g][agent_next]:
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
                 snap_tolerance: float | None) -> list[int]:
    """Waypoints (node ids): the given points snapped to nodes, or farthest-point sampling of
    four well-spread nodes from the guard's start."""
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
    route = [game.guard_start]
    while len(route) < 4:
        dists = [hops.dist(w) for w in route]
        far = max(range(game.n), key=lambda v: (min(d.get(v, -1) for d in dists), -v))
        if min(d.get(far, -1) for d in dists) <= 0:
            break
        route.append(far)
    return route
