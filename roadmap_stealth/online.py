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
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
import shapely

from .errors import GameError, InputError
from .game.core import RANGE_ARC_TOLERANCE

GUARD_POLICIES = ("minimax", "random", "patrol", "chase")
PLANNERS = ("minimax", "mcts")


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
    seen_regions: list[Any] = field(default_factory=list, repr=False)
    guard_regions: list[Any] = field(default_factory=list, repr=False)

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
    allow_stay: bool = True,
    agent_range: float | None = None,
    guard_range: float | None = None,
    snap_tolerance: float | None = None,
    progress: Any = None,
) -> MissionResult:
    """Run an online mission of ``steps`` steps, replanning with horizon ``horizon`` each step.

    ``planner_options`` go to :func:`roadmap_stealth.search.solve` (e.g. ``iterations``, ``c``,
    ``max_seconds`` for mcts); the MCTS seed of step t is drawn from ``seed`` (None: 0).
    ``progress``: an optional callable ``progress(step)`` called after each step.
    """
    from .game import StealthGame
    from .game.regions import build_arrangement
    from .search import solve
    from .visibility import visibility_polygons

    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InputError(f"steps must be a positive integer, got {steps!r}", "--steps")
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r}; choose from {', '.join(PLANNERS)}",
                         "--planner")
    if guard_policy not in GUARD_POLICIES:
        raise InputError(f"unknown guard policy {guard_policy!r}; choose from "
                         f"{', '.join(GUARD_POLICIES)}", "--guard-policy")
    options = dict(planner_options or {})
    rng = np.random.default_rng(0 if seed is None else seed)  # reproducible by default
    # The first game validates everything (starts, T, P, ranges) and snaps the starts.
    first = StealthGame.from_plan(
        plan, graph, agent, guard, horizon, penalty, allow_stay=allow_stay,
        agent_range=agent_range, guard_range=guard_range, snap_tolerance=snap_tolerance,
    )
    # Work in the game's own node indices (labels 0..n-1 in its order); report graph labels.
    labels = list(first.node_ids)
    graph = nx.relabel_nodes(first.graph, {v: i for i, v in enumerate(labels)})
    moves, det = first.moves, first.detect
    positions = list(first.positions)
    detect_matrix = first.detect_matrix
    polygons: dict[int, Any] = {}

    def polygon(v: int) -> Any:
        if v not in polygons:
            polygons[v] = visibility_polygons(plan, [positions[v]], range=agent_range,
                                              arc_tolerance=RANGE_ARC_TOLERANCE)[0]
        return polygons[v]

    guard_polygons: dict[int, Any] = {}

    def guard_polygon(v: int) -> Any:
        if v not in guard_polygons:
            guard_polygons[v] = visibility_polygons(plan, [positions[v]], range=guard_range,
                                                    arc_tolerance=RANGE_ARC_TOLERANCE)[0]
        return guard_polygons[v]

    a, g = first.agent_start, first.guard_start
    route = _patrol_route(first, patrol, plan, snap_tolerance) if guard_policy in (
        "patrol", "chase") else []
    hops = _Hops(moves)
    policy_state = {"leg": 0, "target": None}
    visited: list[int] = []
    seen = polygon(a)
    initial_area = float(seen.area)
    agent_path, guard_path = [a], [g]
    seen_regions, guard_regions = [seen], [guard_polygon(g)]
    log: list[MissionStep] = []
    detections = 0
    walls = plan.free.boundary
    for t in range(steps):
        # --- plan: horizon-H game from the true state, what was seen counts as seen
        # Only nodes within H moves of either player (and the visited ones, for what they saw)
        # matter to the horizon-H game: plan on that induced subgraph (same game, far smaller).
        agent_ball = first_ball(moves, a, horizon)
        local = sorted(set(agent_ball) | set(first_ball(moves, g, horizon)) | set(visited))
        where = {v: i for i, v in enumerate(local)}  # mission node -> planning-game node
        sub = _local_graph(graph, local, where)
        known = set(agent_ball) | set(visited)
        arrangement = build_arrangement(
            [polygon(v) if v in known else None for v in local], walls=walls)
        sub_detect = detect_matrix[np.ix_(local, local)]
        sub_visited = [where[v] for v in visited]
        game = StealthGame(sub, sub_detect, where[a], where[g], horizon, penalty,
                           visibility=arrangement, allow_stay=allow_stay, visited=sub_visited)
        step_options = dict(options)
        if planner == "mcts" and "seed" not in options:
            step_options["seed"] = int(rng.integers(2**31))
        t0 = time.perf_counter()
        result = solve(game, planner, **step_options)
        planning = time.perf_counter() - t0
        if result.interrupted:  # the solver caught Ctrl-C: the mission stops too
            raise KeyboardInterrupt
        a_next = local[result.agent_path[1]]
        # --- the guard's move
        if guard_policy == "minimax":
            g_next = local[_minimax_reply(StealthGame, sub, sub_detect, arrangement, game,
                                          where[a_next], sub_visited, allow_stay, solve)]
        elif guard_policy == "random":
            g_next = moves[g][int(rng.integers(len(moves[g])))]
        elif guard_policy == "patrol":
            g_next = _patrol_step(hops, route, policy_state, g)
        else:
            g_next = _chase_step(hops, route, policy_state, g, a_next, det)
        visited.append(a)
        a, g = a_next, g_next
        hit = bool(det[g][a])
        detections += hit
        before = float(seen.area)
        seen = shapely.union(seen, polygon(a))
        step = MissionStep(
            t=t + 1, agent=a, guard=g, detected=hit, new_area=float(seen.area) - before,
            area=float(seen.area), detections=detections, planning_seconds=planning,
            planned_value=float(result.value), planner_optimal=bool(result.optimal),
        )
        log.append(step)
        agent_path.append(a)
        guard_path.append(g)
        seen_regions.append(seen)
        guard_regions.append(guard_polygon(g))
        if progress is not None:
            progress(step)
    for step in log:
        step.agent, step.guard = labels[step.agent], labels[step.guard]
    return MissionResult(
        agent_path=[labels[v] for v in agent_path], guard_path=[labels[v] for v in guard_path],
        agent_positions=[positions[v] for v in agent_path],
        guard_positions=[positions[v] for v in guard_path],
        steps=log, initial_area=initial_area, penalty=float(penalty), horizon=int(horizon),
        planner=planner, guard_policy=guard_policy, patrol_route=[labels[v] for v in route],
        seen_regions=seen_regions, guard_regions=guard_regions,
    )


def _local_graph(graph: nx.Graph, local: list[int], where: dict[int, int]) -> nx.Graph:
    """The subgraph induced by ``local``, relabelled 0..m-1 *in that order* (so a game built on
    it keeps those labels as its node indices)."""
    sub = nx.Graph()
    sub.add_nodes_from((i, graph.nodes[v]) for i, v in enumerate(local))
    sub.add_edges_from((where[u], where[v]) for u, v in graph.subgraph(local).edges)
    return sub


def first_ball(moves: Sequence[Sequence[int]], start: int, k: int) -> list[int]:
    """Nodes within ``k`` moves of ``start`` (breadth-first)."""
    dist = {start: 0}
    queue = deque([start])
    while queue:
        u = queue.popleft()
        if dist[u] < k:
            for w in moves[u]:
                if w not in dist:
                    dist[w] = dist[u] + 1
                    queue.append(w)
    return list(dist)


def _minimax_reply(game_cls, graph, detect_matrix, arrangement, game, a_next, visited,
                   allow_stay, solve) -> int:
    """The guard's optimal reply to the agent's move: min over guard moves h of
    ``-P * detected(h, a_next) + value of the sub-game from (a_next, h)`` (first on ties).
    Nodes are the planning game's (labels 0..n-1, so its own indices)."""
    T, P = game.horizon, game.penalty
    a = game.agent_start
    best, best_value = None, math.inf
    for h in game.moves[game.guard_start]:
        if T > 1:
            sub = game_cls(graph, detect_matrix, a_next, h, T - 1, P, visibility=arrangement,
                           allow_stay=allow_stay, visited=[*visited, a])
            reply = solve(sub, "minimax")
            if reply.interrupted:  # the solver caught Ctrl-C: the mission stops too
                raise KeyboardInterrupt
            value = reply.value
        else:
            token = game.reward.advance(game.initial_token(), a_next)
            value = game.reward.value(token)
        value -= P * game.detect[h][a_next]
        if value < best_value - 1e-9 * max(1.0, abs(value)):
            best, best_value = h, value
    return best


class _Hops:
    """Breadth-first shortest paths on the move graph, cached per target."""

    def __init__(self, moves: Sequence[Sequence[int]]) -> None:
        self.moves = moves
        self._dist: dict[int, dict[int, int]] = {}

    def dist(self, target: int) -> dict[int, int]:
        if target not in self._dist:
            dist = {target: 0}
            queue = deque([target])
            while queue:
                u = queue.popleft()
                for w in self.moves[u]:
                    if w not in dist:
                        dist[w] = dist[u] + 1
                        queue.append(w)
            self._dist[target] = dist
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
        from .game.core import _default_snap_tolerance, _snap

        pts = np.array(game.positions, dtype=float)
        tol = snap_tolerance if snap_tolerance is not None else _default_snap_tolerance(
            plan, game.graph, pts)
        route = []
        for i, p in enumerate(patrol):
            if isinstance(p, int | np.integer) and not isinstance(p, bool):
                if not 0 <= p < game.n:
                    raise GameError(f"patrol waypoint {i + 1}: node {p} is not in the graph",
                                    "--patrol")
                route.append(int(p))
            else:
                route.append(_snap(plan, pts, p, tol, f"patrol waypoint {i + 1}").node)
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
