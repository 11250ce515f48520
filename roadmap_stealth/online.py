"""Online missions: the agent replans every step from the true state and executes its first move.

At each step t = 0..L-1 the agent solves the stealth game of horizon H from the current positions
(everything it has already seen counts as seen: the game's ``visited`` nodes), executes the first
move of the answer, then the guard moves by its policy:

``minimax``  the game's optimal reply to the agent's executed move (exact sub-game values);
``random``   a uniformly random legal move (seeded);
``patrol``   along a cyclic route of waypoints (given, or four well-spread nodes found by
             farthest-point sampling from the guard's start), one edge per step, shortest paths;
``chase``    towards where it last saw the agent (it sees the agent when the agent stands in its
             visibility region or on its node); with no sighting to follow, it patrols.

The agent is detected after the guard's move when it lies in the guard's visibility region (or on
its node), as in the game. The mission records both trajectories, the area seen so far and the
detections so far at every step, and the planning time of every step;
:func:`simulate` returns it as a :class:`MissionResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
import shapely

from .errors import GameError, InputError, SolverError
from .game.build import (
    RANGE_ARC_TOLERANCE,
    BuildBudget,
    GameOptions,
    build_game,
    default_snap_tolerance,
    snap_point,
)
from .game.core import hop_distances

GUARD_POLICIES = ("minimax", "random", "patrol", "chase")
#: The guard policies that follow a patrol route (the others ignore one).
ROUTE_POLICIES = ("patrol", "chase")
#: Searches of the horizon-H game, then one-step baselines that ignore the horizon: ``greedy``
#: (most new area next step, guard ignored), ``cautious`` (most new area among the moves no guard
#: reply detects; greedy when every move can be caught), ``random`` (a uniformly random move).
SEARCH_PLANNERS = ("minimax", "mcts")
PLANNERS = (*SEARCH_PLANNERS, "greedy", "cautious", "random")
#: MCTS missions reuse the subtree of the played move and reply by default (docs/mcts.md).
REUSE_DEFAULT = False


@dataclass
class MissionStep:
    """One step of a mission: positions after the step, what was seen and suffered so far."""

    t: int
    agent: int
    guard: int
    detected: bool
    new_area: float
    area: float
    detections: int
    planning_seconds: float
    planned_value: float
    planner_optimal: bool

    def to_json(self) -> dict[str, Any]:
        return {
            "t": self.t, "agent": self.agent, "guard": self.guard, "detected": self.detected,
            "new_area": self.new_area, "area": self.area, "detections": self.detections,
            "planning_seconds": self.planning_seconds, "planned_value": _finite(self.planned_value),
            "planner_optimal": self.planner_optimal,
        }


@dataclass
class MissionResult:
    """A whole mission. ``agent_path``/``guard_path`` have L+1 nodes (t = 0 included);
    ``steps[i]`` is step i+1; ``seen_regions[t]`` is the union of what the agent saw up to t."""

    agent_path: list[int]
    guard_path: list[int]
    agent_positions: list[tuple[float, float]]
    guard_positions: list[tuple[float, float]]
    steps: list[MissionStep]
    initial_area: float
    penalty: float
    horizon: int
    planner: str
    guard_policy: str
    patrol_route: list[int] = field(default_factory=list)
    #: the planner's seen-area model (the mission's own areas are exact unions whatever it is)
    area_model: str | None = None
    notes: list[str] = field(default_factory=list)
    seen_regions: list[Any] = field(default_factory=list, repr=False)
    guard_regions: list[Any] = field(default_factory=list, repr=False)
    #: the agent's own visibility polygon at each step (the seen regions are their unions)
    agent_regions: list[Any] = field(default_factory=list, repr=False)
    #: the plan and roadmap the mission ran on, for pictures
    plan: Any = field(default=None, repr=False, compare=False)
    graph: Any = field(default=None, repr=False, compare=False)

    def _repr_svg_(self) -> str | None:
        """The mission's last step as a picture, for notebooks."""
        from .viewer import mission_svg

        return mission_svg(self)

    @property
    def area(self) -> float:
        return self.steps[-1].area if self.steps else self.initial_area

    @property
    def detections(self) -> int:
        return self.steps[-1].detections if self.steps else 0

    @property
    def value(self) -> float:
        """Area seen minus P times the detections: the game's value of the mission's play."""
        return self.area - self.penalty * self.detections

    @property
    def planning_seconds(self) -> float:
        return float(sum(s.planning_seconds for s in self.steps))

    def to_json(self) -> dict[str, Any]:
        return {
            "agent_path": [list(p) for p in self.agent_positions],
            "guard_path": [list(p) for p in self.guard_positions],
            "agent_nodes": list(self.agent_path),
            "guard_nodes": list(self.guard_path),
            "area": self.area,
            "detections": self.detections,
            "value": self.value,
            "initial_area": self.initial_area,
            "area_over_time": [self.initial_area, *(s.area for s in self.steps)],
            "detections_over_time": [0, *(s.detections for s in self.steps)],
            "planning_seconds": [s.planning_seconds for s in self.steps],
            "planning_seconds_total": self.planning_seconds,
            "steps": [s.to_json() for s in self.steps],
            "penalty": self.penalty,
            "horizon": self.horizon,
            "planner": self.planner,
            "guard_policy": self.guard_policy,
            "patrol_route": list(self.patrol_route),
            "area_model": self.area_model,
            "notes": list(self.notes),
        }


def simulate(
    plan: Any,
    graph: nx.Graph,
    agent: int | tuple[float, float],
    guard: int | tuple[float, float],
    steps: int,
    horizon: int,
    penalty: float,
    *,
    planner: str = "mcts",
    planner_options: dict[str, Any] | None = None,
    guard_policy: str = "minimax",
    patrol: Sequence[int | tuple[float, float]] | None = None,
    seed: int | None = None,
    options: GameOptions | None = None,
    progress: Any = None,
    reuse: bool | None = None,
    notify: Callable[[str], None] | None = None,
) -> MissionResult:
    """Run an online mission of ``steps`` steps, replanning with horizon ``horizon`` each step.

    ``options``: the game's options (staying, ranges, snap tolerance), as for
    :func:`~roadmap_stealth.game.build.build_game`. ``planner_options`` go to
    :func:`roadmap_stealth.search.solve` (e.g. ``iterations``, ``c``, ``max_seconds`` for mcts);
    the MCTS seed of step t is drawn from ``seed`` (None: 0). ``progress``: an optional callable
    ``progress(step)`` called after each step; ``notify(text)``: called with each note as it
    arises (a long build is announced before it starts; ``MissionResult.notes`` keeps them).
    The game is built once, over the whole mission's reach; each step replans on
    :meth:`~roadmap_stealth.game.StealthGame.with_starts` of it (new starts, what was seen counts
    as seen). ``reuse`` (MCTS; None: :data:`REUSE_DEFAULT`): each step's search starts from the
    statistics of the previous step's tree below the move played and the guard's reply.
    """
    from .search.limits import check_mission

    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InputError(f"must be a positive integer, got {steps!r}", "steps")
    check_mission(int(steps))
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r}; choose from {', '.join(PLANNERS)}",
                         "planner")
    if guard_policy not in GUARD_POLICIES:
        raise InputError(f"unknown guard policy {guard_policy!r}; choose from "
                         f"{', '.join(GUARD_POLICIES)}", "guard_policy")
    from .search.base import check_seed

    check_seed(seed)
    options = options or GameOptions()
    rng = np.random.default_rng(0 if seed is None else seed)  # reproducible by default
    # The game validates everything (starts, T, P, ranges) and snaps the starts, once.
    budget = {k: v for k, v in (planner_options or {}).items()
              if k in ("max_seconds", "max_nodes")}
    notes: list[str] = []
    game = _mission_game(plan, graph, agent, guard, steps, horizon, penalty, options,
                         budget.get("max_seconds"), notes, notify)
    _check_searches(game, planner, planner_options, guard_policy, budget)
    guard_move = _GuardPolicy(game, guard_policy, plan, patrol, options, rng)
    # the minimax guard's replies are planning the user waits for: the same per-step budget
    guard_move.budget = budget
    a, g = game.agent_start, game.guard_start
    visited: list[int] = []
    visited_once: set[int] = set()
    seen = game.polygons[a]
    initial_area = float(seen.area)
    agent_path, guard_path = [a], [g]
    seen_regions, guard_regions = [seen], [guard_move.polygon(g)]
    log: list[MissionStep] = []
    carry: dict[str, Any] | None = {} if (REUSE_DEFAULT if reuse is None else reuse) else None
    for t in range(steps):
        # --- plan: horizon-H game from the true state, what was seen counts as seen
        current = game.with_starts(a, g, visited=visited)
        t0 = time.perf_counter()
        a_next, planned, optimal = _plan(current, planner, planner_options, rng, carry)
        planning = time.perf_counter() - t0
        g_next = guard_move(current, a_next)
        if a not in visited_once:  # seen once is seen: repeats would only lengthen every re-start
            visited_once.add(a)
            visited.append(a)
        a, g = a_next, g_next
        hit = bool(game.detect[g][a])
        before = float(seen.area)
        if a not in visited_once:  # a polygon seen once is inside ``seen`` already
            seen = shapely.union(seen, game.polygons[a])
        step = MissionStep(
            t=t + 1, agent=a, guard=g, detected=hit, new_area=float(seen.area) - before,
            area=float(seen.area), detections=(log[-1].detections if log else 0) + hit,
            planning_seconds=planning, planned_value=planned, planner_optimal=optimal,
        )
        log.append(step)
        agent_path.append(a)
        guard_path.append(g)
        seen_regions.append(seen)
        guard_regions.append(guard_move.polygon(g))
        if progress is not None:
            progress(step)
    labels, positions = game.node_ids, game.positions
    for step in log:
        step.agent, step.guard = labels[step.agent], labels[step.guard]
    return MissionResult(
        agent_path=[labels[v] for v in agent_path], guard_path=[labels[v] for v in guard_path],
        agent_positions=[positions[v] for v in agent_path],
        guard_positions=[positions[v] for v in guard_path],
        steps=log, initial_area=initial_area, penalty=float(penalty), horizon=int(horizon),
        planner=planner, guard_policy=guard_policy,
        patrol_route=[labels[v] for v in guard_move.route],
        seen_regions=seen_regions, guard_regions=guard_regions,
        agent_regions=[game.polygons[v] for v in agent_path],
        area_model=game.area_model, notes=notes, plan=plan, graph=graph,
    )


def _mission_game(plan: Any, graph: nx.Graph, agent: Any, guard: Any, steps: int, horizon: int,
                  penalty: float, options: GameOptions, step_budget: float | None,
                  notes: list[str], notify: Callable[[str], None] | None) -> Any:
    """One game for the whole mission: it covers every node the agent can reach in the next
    ``steps - 1`` moves and its horizon, so no step rebuilds the seen-area model. Its build is
    estimated and announced (``notes``, ``notify``) when above the per-step budget, not held to
    it (docs/errors.md)."""
    def announce(text: str) -> None:
        notes.append(text)
        if notify is not None:
            notify(text)

    def announce_estimate(estimate: Any) -> None:
        if step_budget is not None and estimate.seconds > step_budget:
            announce(f"{estimate.describe()}: once, before step 1 (every step shares the "
                     f"game), beyond the per-step budget of {step_budget:g} s")

    return build_game(plan, graph, agent, guard, horizon, penalty, options,
                      reach_moves=steps + horizon - 1,
                      budget=BuildBudget(on_estimate=announce_estimate, notify=announce))


def _check_searches(game: Any, planner: str, planner_options: dict[str, Any] | None,
                    guard_policy: str, budget: dict[str, Any]) -> None:
    """Refuse, before step 1, a planner or minimax guard whose search could never finish."""
    from .search import check_tree

    if planner in SEARCH_PLANNERS:
        options = planner_options or {}
        check_tree(game, planner, max_nodes=options.get("max_nodes"),
                   max_seconds=options.get("max_seconds"), iterations=options.get("iterations"))
    if guard_policy == "minimax":
        try:
            check_tree(game, "minimax", **budget)
        except SolverError as exc:
            raise SolverError(f"the minimax guard's replies: {exc.message}", "guard_policy") \
                from None


def _plan(game: Any, planner: str, options: dict[str, Any] | None,
          rng: np.random.Generator, carry: dict[str, Any] | None = None,
          ) -> tuple[int, float, bool]:
    """The agent's next node, the planned value (NaN for baselines) and whether it is proven.
    ``carry`` (subtree reuse): holds the previous MCTS tree between steps."""
    from .search import solve

    a, g = game.agent_start, game.guard_start
    if planner in SEARCH_PLANNERS:
        step_options = dict(options or {})
        if planner == "mcts" and "seed" not in step_options:
            step_options["seed"] = int(rng.integers(2**31))
        if planner == "mcts" and carry is not None:
            step_options.update(keep_tree=True, warm_start=carry.get("tree"))
        result = solve(game, planner, **step_options)
        if carry is not None:
            carry["tree"] = result.tree
        if result.interrupted:  # the solver caught Ctrl-C: the mission stops too
            raise KeyboardInterrupt
        return result.agent_path[1], float(result.value), bool(result.optimal)
    moves = game.moves[a]
    if planner == "random":
        return moves[int(rng.integers(len(moves)))], math.nan, False
    reward, token = game.reward, game.initial_token()
    now = reward.value(token)
    candidates = moves
    if planner == "cautious":
        safe = [b for b in moves if not any(game.detect[h][b] for h in game.moves[g])]
        candidates = safe or moves
    # most new area; the first in move order on ties (staying comes first)
    best = max(candidates, key=lambda b: reward.value(reward.advance(token, b)) - now)
    return best, math.nan, False


class _GuardPolicy:
    """The mission guard's next move (one of :data:`GUARD_POLICIES`), and its visibility
    polygons for the mission log."""

    def __init__(self, game: Any, policy: str, plan: Any, patrol: Any, options: GameOptions,
                 rng: np.random.Generator) -> None:
        self.game, self.policy, self.plan, self.rng = game, policy, plan, rng
        self.guard_range = options.guard_range
        self.hops = _Hops(game.moves)
        self.route = (_patrol_route(game, patrol, plan, options.snap_tolerance)
                      if policy in ROUTE_POLICIES else [])
        self.state: dict[str, Any] = {"leg": 0, "target": None}
        self._polygons: dict[int, Any] = {}
        self.budget: dict[str, Any] = {}

    def __call__(self, current: Any, a_next: int) -> int:
        """Where the guard goes after the agent moved to ``a_next`` in game ``current``."""
        from .search.first_moves import best_reply

        g, moves = current.guard_start, current.moves
        if self.policy == "minimax":
            try:
                return best_reply(current, a_next, **self.budget)
            except SolverError as exc:  # a refused sub-game: say whose search it was
                raise SolverError(f"the minimax guard's replies: {exc.message}",
                                  "guard_policy") from None
        if self.policy == "random":
            return moves[g][int(self.rng.integers(len(moves[g])))]
        if self.policy == "patrol":
            return _patrol_step(self.hops, self.route, self.state, g)
        return _chase_step(self.hops, self.route, self.state, g, a_next, current.detect)

    def polygon(self, v: int) -> Any:
        """The guard's visibility polygon at node v (its range)."""
        from .visibility import visibility_polygons

        if v not in self._polygons:
            self._polygons[v] = visibility_polygons(
                self.plan, [self.game.positions[v]], range=self.guard_range,
                arc_tolerance=RANGE_ARC_TOLERANCE)[0]
        return self._polygons[v]


class _Hops:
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


def _patrol_route(game: Any, patrol, plan, snap_tolerance) -> list[int]:
    """Waypoints (node ids): the given points snapped to nodes, or farthest-point sampling."""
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
    hops = _Hops(game.moves)
    route = [game.guard_start]
    while len(route) < 4:
        dists = [hops.dist(w) for w in route]
        far = max(range(game.n), key=lambda v: (min(d.get(v, -1) for d in dists), -v))
        if min(d.get(far, -1) for d in dists) <= 0:
            break
        route.append(far)
    return route


def _patrol_step(hops: _Hops, route: list[int], state: dict, g: int) -> int:
    if not route:
        return g
    target = route[state["leg"] % len(route)]
    if g == target:
        state["leg"] += 1
        target = route[state["leg"] % len(route)]
    return hops.step_towards(g, target)


def _chase_step(hops: _Hops, route: list[int], state: dict, g: int, a: int, det) -> int:
    """Head for the agent's last sighting (updated when the guard sees the agent now)."""
    if det[g][a]:
        state["target"] = a
    target = state["target"]
    if target is not None and target != g:
        return hops.step_towards(g, target)
    state["target"] = None
    return _patrol_step(hops, route, state, g)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None
