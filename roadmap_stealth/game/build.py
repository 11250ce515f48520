"""Building a :class:`~roadmap_stealth.game.core.StealthGame` from a floor plan and a roadmap.

This is the one place where the game meets geometry: start points are snapped to roadmap nodes
(:func:`snap_point`), the guard's detections come from the plan's visibility matrix and the
agent's visibility polygons feed the exploration reward. Visibility goes through the plan
(:mod:`roadmap_stealth.visibility`), motion checks through ``plan.free``. The game itself
(:mod:`.core`) only ever sees node indices, move lists and tables.

:func:`build_game` is the one way to build a game on a floor plan (a plain function, as in
networkx and shapely, so the game's class needs no geometry and :mod:`.core` imports nothing of
this module). :class:`GameOptions` gathers every choice besides the starts, horizon and penalty
(online missions, :func:`roadmap_stealth.online.simulate`, take the same object);
:class:`BuildBudget` the build's time budget and callbacks; the game records how it was built in
``game.build_info`` (:class:`~.core.BuildInfo`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import shapely

from .. import visibility as vis
from ..errors import GameError, GraphError
from ..roadmaps.checks import largest_clearance
from .core import BuildInfo, Snap, StealthGame, check_horizon_penalty
from .estimate import (
    BuildClock,
    BuildEstimate,
    check_build_budget,
    estimate_build,
    is_lattice,
    polygon_sizes,
    sample_nodes,
)
from .regions import EXACT_POLYGON_LIMIT, PolygonCover
from .rewards import GoalReward, RewardModel
from .team import TeamGame

#: Arc tolerance (relative to the range) of range-clipped polygons in the game: fine enough that
#: union areas stay exact to 1e-9 relative (measured: 2e-10 on two overlapping discs, against
#: 2e-7 at the visibility module's default 1e-4), at about three times the build time.
RANGE_ARC_TOLERANCE = 1e-6

#: Largest graph a game may be built on: the detection tables are n x n bytes (two of them,
#: 0.8 GB at 20,000 nodes), so larger graphs are refused before anything is allocated.
MAX_GAME_NODES = 20_000


@dataclass(frozen=True)
class GameOptions:
    """Everything about a game on a plan besides its starts, horizon and penalty.

    ``agent_range``/``guard_range``: sight ranges (None: unlimited); ``guard_range`` may also be
    a sequence of one range per guard, in team order (:meth:`guard_ranges`).
    ``snap_tolerance``: how far a start point may lie from its node (None: the larger of the
    longest edge and the plan's largest clearance). ``reward``: None/"exploration" (seen
    area), "goal" (needs ``goal``, a node or a point) or a reward model.
    ``allow_disconnected``: let the players start in different components of the graph.
    ``area_model``: how seen areas are computed, "exact" (atomic regions), "raster" (cell
    centres of side ``raster_cell``, an estimate with a stated error bound; results never claim
    optimality) or "auto" (exact up to
    :data:`~roadmap_stealth.game.regions.EXACT_POLYGON_LIMIT` polygons), see
    :class:`~roadmap_stealth.game.regions.PolygonCover`.
    """

    allow_stay: bool = True
    agent_range: float | None = None
    guard_range: float | Sequence[float | None] | None = None
    snap_tolerance: float | None = None
    reward: RewardModel | str | None = None
    goal: int | tuple[float, float] | None = None
    goal_weight: float = 100.0
    allow_disconnected: bool = False
    area_model: str = "auto"
    raster_cell: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.guard_range, Sequence | np.ndarray) and not isinstance(
                self.guard_range, str):
            if not len(self.guard_range):
                raise GameError("guard_range must be a range or one range per guard, got none",
                                "guard_range")
            ranges = tuple(self.guard_range)
            for value in ranges:
                _check_range("guard_range", value)
            object.__setattr__(self, "guard_range", ranges)  # frozen: hashable, and no aliasing
        for name in ("agent_range", "guard_range", "snap_tolerance"):
            if not isinstance(getattr(self, name), tuple):
                _check_range(name, getattr(self, name))

    def guard_ranges(self, guards: int) -> tuple[float | None, ...]:
        """One sight range per guard of a team of ``guards``: the one range for all, or the
        ranges given per guard (GameError when their count is not ``guards``)."""
        ranges = self.guard_range
        if not isinstance(ranges, tuple):
            return (ranges,) * guards
        if len(ranges) != guards:
            raise GameError(f"{len(ranges)} guard ranges for {guards} guard"
                            f"{'s' if guards != 1 else ''}: give one range for every guard or "
                            "one per guard", "guard_range")
        return ranges


def _check_range(name: str, value: Any) -> None:
    """GameError unless ``value`` is None or a positive finite number."""
    if value is not None and not (isinstance(value, int | float | np.number)
                                  and math.isfinite(value) and value > 0):
        raise GameError(f"{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class BuildBudget:
    """A build's time budget and who hears of it (see :func:`build_game`).

    ``max_seconds``: the build's budget (None: no limit); ``spent_seconds``: seconds of it used
    before the build (a command's reading of the plan and its roadmap), counted by the build's
    clock. ``on_estimate``: called with the cost estimate before any heavy work (to announce a
    long build); ``notify``: called with each of the build's notes as it arises (the budget's
    at once).
    """

    max_seconds: float | None = None
    spent_seconds: float = 0.0
    on_estimate: Callable[[BuildEstimate], None] | None = None
    notify: Callable[[str], None] | None = None


def build_game(
    plan: Any,
    graph: nx.Graph,
    agent: int | tuple[float, float],
    guard: int | tuple[float, float] | Sequence[int | tuple[float, float]],
    horizon: int,
    penalty: float,
    options: GameOptions | None = None,
    *,
    visited: Sequence[int] = (),
    reach_moves: int | None = None,
    budget: BuildBudget | None = None,
) -> StealthGame:
    """The stealth game on ``plan`` over the roadmap ``graph``.

    ``guard``: the guard's start, or a sequence of starts, one per guard of a team in team
    order (:func:`guard_start_list`): a team of k >= 2 guards makes a
    :class:`~.team.TeamGame`, one guard (also a sequence of one) the one-guard
    :class:`~.core.StealthGame`. Every guard snaps and is checked like the one guard; its range
    is ``options.guard_range``, one for all or one per guard; guards of one range share one
    detection table (the same object), so they are interchangeable.

    Start points (x, y) snap to the nearest node *in sight of the point* (never through a wall
    into the next room), see :func:`snap_point`. A point outside the free space, with no node in
    sight, or farther than the tolerance from the nearest node in sight, is a GameError. Agent and
    guard must start in the same connected component unless ``options.allow_disconnected``.
    ``visited``: node ids already visited (their visibility counts as seen). Visibility polygons
    are computed only for nodes the agent can reach within the horizon (and the visited ones),
    and the guard's detection table only among the nodes either player can reach (unless that
    is most of the graph); :meth:`StealthGame.with_starts` computes more on demand (the whole
    detection table the first time its players reach beyond it).

    ``reach_moves`` (at least ``horizon``; a mission of L steps passes L + H - 1): the seen-area
    model covers every node the agent can reach within that many moves, so every
    :meth:`StealthGame.with_starts` game within it shares one arrangement instead of rebuilding
    it. The ``auto`` area model decides exact or raster on that wider count; an ``exact`` model
    whose wider reach exceeds :data:`~.regions.EXACT_POLYGON_LIMIT` polygons keeps the
    horizon's reach (and rebuilds as it moves), with a note.

    ``budget`` (a :class:`BuildBudget`): the build's time budget and who hears of it. The cost
    is estimated first (:mod:`.estimate`, also without a budget: ``game.build_info.estimate``).
    A build estimated to fit is held to ``budget.max_seconds``; one estimated over it but within
    :func:`~.estimate.build_limit` is announced (a note; ``game.build_info.over_budget``: the
    search should get a budget of its own) and held to that limit; one estimated beyond is
    refused with :class:`~roadmap_stealth.errors.BudgetError` before any heavy work. One that
    would overrun by far stops before the overlay (at the pace the build has had so far), and
    one that overruns stops between stages with the same error. ``game.build_info``
    (:class:`~.core.BuildInfo`) holds the snaps, the estimate, the stages' measured times and
    the notes.
    """
    options = options or GameOptions()
    budget = budget or BuildBudget()
    check_horizon_penalty(horizon, penalty)
    guards = guard_start_list(guard)
    ranges = options.guard_ranges(len(guards))
    graph, pts, tol, snaps = _placed_starts(plan, graph, agent, guards, visited, options)
    n = graph.number_of_nodes()
    points = [tuple(p) for p in pts]

    agent_polygons = AgentPolygons(plan, points, options.agent_range)
    clock = BuildClock(budget.max_seconds, spent=budget.spent_seconds)
    reach, wider_note = _cover_reach(graph, snaps["agent"].node, int(horizon), reach_moves,
                                     visited, options.area_model)
    sample = sample_nodes(reach)
    sample_polygons = agent_polygons(sample)
    walls = plan.sight_space.boundary
    sighted = _sighted_nodes(graph, snaps, int(horizon), reach_moves)
    clock.estimate = estimate_build(
        nodes=n, sighted=n if sighted is None else len(sighted), reachable=len(reach),
        plan_vertices=shapely.get_num_coordinates(plan.sight_space),
        **polygon_sizes(sample_polygons, walls), horizon=int(horizon),
        area_model=options.area_model, exact_limit=EXACT_POLYGON_LIMIT,
        detection_tables=len(set(ranges)),
        lattice=is_lattice(pts, [(u, v) for u, v in graph.edges if u != v]))
    build_note = _hold_to_budget(clock, budget)
    clock.lap("estimate")
    guard_sight = team_sight(plan, points, ranges)
    cover = PolygonCover(n=n, source=agent_polygons, walls=walls,
                         area_model=options.area_model, cell=options.raster_cell,
                         centres=points)
    with vis.sharing_stars(plan):  # a node's one sweep gives its detections and its polygon
        det = guard_sight(sighted)
        clock.lap("detection table")
        _fill_cover(cover, reach, dict(zip(sample, sample_polygons, strict=True)))
    clock.lap("visibility polygons")
    parts = clock.estimate.parts
    clock.check_ahead("region overlay", parts.get("overlay", parts.get("raster", 0.0)))
    cover.check = clock.lap  # the overlay's stages report in (and stop an overrun)
    starts = [snaps[name].node for name in guard_names(len(guards))]
    game = (StealthGame if len(starts) == 1 else TeamGame)(
        graph, det, snaps["agent"].node, starts[0] if len(starts) == 1 else starts, horizon,
        penalty, visibility=cover, reward=_reward_model(plan, graph, pts, tol, options),
        allow_stay=options.allow_stay, visited=visited, covered=sorted(reach),
        sighted=sighted, full_detections=None if sighted is None else guard_sight,
    )
    clock.lap("region overlay", check=False)  # built: a search budget of 0 s still answers
    cover.check = None  # later requests (with_starts) are not the build's; and the game pickles
    later = _later_notes(options, wider_note)
    for text in later:
        if budget.notify is not None:
            budget.notify(text)
    # over_budget: the build was estimated over its budget and announced
    game.build_info = BuildInfo(
        snaps=snaps, estimate=clock.estimate, seconds=clock.stages,
        cpu_seconds=clock.cpu_stages, over_budget=build_note is not None,
        notes=(*([build_note] if build_note else []), *later), plan=plan, options=options)
    return game


def guard_start_list(guard: Any) -> list[Any]:
    """The guards' starts, in team order, from :func:`build_game`'s ``guard``: a node id or a
    point (a pair of numbers) is one guard; any other sequence holds one start per guard. A
    pair of numbers is always a point, also of integers: ``(3, 5)`` is the point (3, 5), so
    two guards on nodes are given by their points (or by
    :meth:`~.team.TeamGame.with_starts`, which takes nodes)."""
    if _is_one_start(guard):
        return [guard]
    try:
        starts = list(guard)
    except TypeError:
        raise GameError(f"guard start must be a node id, an (x, y) point or a sequence of "
                        f"them, got {guard!r}") from None
    if not starts:
        raise GameError("no guard start given: a game needs at least one guard")
    return starts


def _is_one_start(where: Any) -> bool:
    """A node id, or a pair of numbers (a point); not a sequence of starts."""
    if isinstance(where, int | np.integer) or isinstance(where, str):
        return True
    try:
        items = list(where)
    except TypeError:
        return True  # not a sequence: snap_point names what is wrong with it
    return len(items) == 2 and all(isinstance(c, int | float | np.number) for c in items)


def guard_names(guards: int) -> list[str]:
    """The guards' names in snaps and messages: "guard" for one guard, else "guard 1" ..."""
    return ["guard"] if guards == 1 else [f"guard {i + 1}" for i in range(guards)]


def _placed_starts(plan: Any, graph: nx.Graph, agent: Any, guards: Sequence[Any],
                   visited: Sequence[int], options: GameOptions
                   ) -> tuple[nx.Graph, np.ndarray, float, dict[str, Snap]]:
    """The graph with nodes 0..n-1, its node positions, the snap tolerance and every start
    snapped (:func:`_snap_starts`); GameError for visited nodes that are not node ids."""
    graph = _integer_graph(graph)
    n = graph.number_of_nodes()
    pts = node_positions(graph, n)
    tol = (options.snap_tolerance if options.snap_tolerance is not None
           else default_snap_tolerance(plan, graph, pts))
    snaps = _snap_starts(plan, graph, pts, agent, guards, tol, options.allow_disconnected)
    bad = [v for v in visited if not (isinstance(v, int | np.integer) and 0 <= v < n)]
    if bad:
        raise GameError(f"visited nodes {bad} are not node ids 0..{n - 1}")
    return graph, pts, tol, snaps


def _hold_to_budget(clock: BuildClock, budget: BuildBudget) -> str | None:
    """Refuse a hopeless build; announce, and give more time to, one over its budget (the
    note, before the heavy work); tell ``on_estimate``. The budget's note, if any."""
    build_note, clock.max_seconds = check_build_budget(clock.estimate, budget.max_seconds,
                                                       clock.elapsed())
    if build_note and budget.notify is not None:
        budget.notify(build_note)
    if budget.on_estimate is not None:
        budget.on_estimate(clock.estimate)
    return build_note


def _fill_cover(cover: PolygonCover, reach: set[int], known: dict[int, Any]) -> None:
    """The agent's polygons of every node in ``reach``: the ``known`` ones (the estimate's
    sample), the rest computed in one batch."""
    for v, poly in known.items():
        cover.polygons[v] = poly
    rest = [v for v in sorted(reach) if cover.polygons[v] is None]
    for v, poly in zip(rest, cover.source(rest), strict=True):
        cover.polygons[v] = poly


def _snap_starts(plan: Any, graph: nx.Graph, pts: np.ndarray, agent: Any,
                 guards: Sequence[Any], tol: float, allow_disconnected: bool) -> dict[str, Snap]:
    """Every start snapped (:func:`snap_point`; keys "agent" and :func:`guard_names`), each
    guard in the agent's connected component unless allowed."""
    names = guard_names(len(guards))
    snaps = {name: snap_point(plan, pts, where, tol, name)
             for name, where in (("agent", agent), *zip(names, guards, strict=True))}
    if not allow_disconnected:
        comp = nx.node_connected_component(graph, snaps["agent"].node)
        for name in names:
            if snaps[name].node not in comp:
                _disconnected(plan, snaps["agent"], snaps[name], name)
    return snaps


def _disconnected(plan: Any, agent: Snap, guard: Snap, name: str) -> None:
    """GameError: the guard ``name`` starts in another component of the graph than the agent."""
    nodes = f"(node {agent.node} vs {guard.node})"
    if plan is not None and _one_free_part(plan, agent.point, guard.point):
        raise GameError(
            f"the roadmap is split: agent and {name} start in one connected piece of the "
            "free space, but their nodes lie in different connected components of the "
            f"graph {nodes}; a roadmap joined across that piece (the default grid, a "
            f"finer cell, a PRM) lets the {name} reach the agent")
    raise GameError(
        f"agent and {name} start in different connected components of the graph "
        f"{nodes}; the {name} could never reach the agent"
    )


def _one_free_part(plan: Any, p: tuple[float, float], q: tuple[float, float]) -> bool:
    """p and q lie in one connected part of the plan's free space."""
    parts = shapely.get_parts(plan.free)
    hold = [set(np.nonzero(shapely.intersects_xy(parts, x, y))[0].tolist()) for x, y in (p, q)]
    return bool(hold[0] & hold[1])


def _later_notes(options: GameOptions, wider_note: str | None) -> list[str]:
    """The build's notes besides its budget's: a cover narrower than asked, an unused goal."""
    notes = [wider_note] if wider_note else []
    if options.goal is not None and options.reward != "goal":
        notes.append(f"the goal {options.goal!r} is ignored: only the goal reward uses it "
                     "(`reward=\"goal\"`)")
    return notes


def _cover_reach(graph: nx.Graph, start: int, horizon: int, reach_moves: int | None,
                 visited: Sequence[int], area_model: str) -> tuple[set[int], str | None]:
    """The nodes the seen-area model covers: those within ``reach_moves`` (default: the horizon)
    of ``start``, and the visited; plus a note when an exact model cannot cover that many."""
    moves = horizon if reach_moves is None else max(horizon, int(reach_moves))
    hops = nx.single_source_shortest_path_length(graph, start, cutoff=moves)  # one search
    reach = {v for v, d in hops.items() if d <= horizon} | set(visited)
    if moves == horizon:
        return reach, None
    wider = set(hops) | set(visited)
    if area_model == "exact" and len(wider) > EXACT_POLYGON_LIMIT:
        return reach, (f"exact areas over the {len(wider):,} nodes reachable within "
                       f"{int(reach_moves)} moves would overlay more than "
                       f"{EXACT_POLYGON_LIMIT} polygons: the regions cover the first "
                       "horizon's reach and are rebuilt as the reach moves (slow; the auto "
                       "or raster area model builds once)")
    return wider, None


#: A detection table over fewer nodes than this fraction of the graph is computed for those
#: nodes only (both players' reach); a wider reach computes the whole table at once.
SIGHTED_FRACTION = 0.5


def _sighted_nodes(graph: nx.Graph, snaps: dict[str, Snap], horizon: int,
                   reach_moves: int | None) -> list[int] | None:
    """The nodes the agent or some guard can stand on within the game's moves (``reach_moves``
    when wider): the only ones whose detections a game from these starts reads. None when they
    are most of the graph (the whole table then costs little more)."""
    moves = horizon if reach_moves is None else max(horizon, int(reach_moves))
    nodes: set[int] = set()
    for snap in snaps.values():
        nodes |= set(nx.single_source_shortest_path_length(graph, snap.node, cutoff=moves))
    if len(nodes) > SIGHTED_FRACTION * graph.number_of_nodes():
        return None
    return sorted(nodes)


@dataclass(frozen=True)
class GuardSight:
    """The guard's detection table (``detect[g][a]``: a guard on g sees an agent on a), over
    some nodes or all of them (a plain object, so a built game pickles whole and can still
    compute the whole table after unpickling)."""

    plan: Any
    points: Sequence[tuple[float, float]]
    guard_range: float | None = None

    def __call__(self, nodes: Sequence[int] | None = None) -> np.ndarray:
        """The n x n table, True only among ``nodes`` (None: every node) where sight holds."""
        if nodes is None:
            return np.asarray(vis.visibility_matrix(self.plan, self.points,
                                                    range=self.guard_range), dtype=bool)
        n = len(self.points)
        det = np.zeros((n, n), dtype=bool)
        idx = np.asarray(nodes, dtype=np.int64)
        det[np.ix_(idx, idx)] = vis.visibility_matrix(
            self.plan, [self.points[v] for v in nodes], range=self.guard_range)
        return det


@dataclass(frozen=True)
class TeamSight:
    """Every guard's detection table (:class:`GuardSight` for each distinct range): called like
    a :class:`GuardSight`, it gives the list of the guards' tables, in team order, one object
    for guards of one range (so they are interchangeable, see :class:`~.team.TeamGame`)."""

    sights: tuple[GuardSight, ...]
    kinds: tuple[int, ...]

    def __call__(self, nodes: Sequence[int] | None = None) -> list[np.ndarray]:
        tables = [sight(nodes) for sight in self.sights]
        return [tables[c] for c in self.kinds]


def team_sight(plan: Any, points: Sequence[tuple[float, float]],
               ranges: Sequence[float | None]) -> GuardSight | TeamSight:
    """The detection tables of guards with these ``ranges``: a :class:`GuardSight` for one
    guard, a :class:`TeamSight` (one table per distinct range) for a team."""
    if len(ranges) == 1:
        return GuardSight(plan, points, ranges[0])
    distinct = list(dict.fromkeys(ranges))
    return TeamSight(tuple(GuardSight(plan, points, r) for r in distinct),
                     tuple(distinct.index(r) for r in ranges))


@dataclass(frozen=True)
class AgentPolygons:
    """The agent's visibility polygons of roadmap nodes, computed when a game first needs them
    (a :class:`~.regions.PolygonCover` source). A plain object, not a closure, so a built game
    pickles whole (to sweep workers) and still computes polygons after unpickling."""

    plan: Any
    points: Sequence[tuple[float, float]]
    agent_range: float | None = None

    def __call__(self, nodes: Sequence[int]) -> list[Any]:
        return vis.visibility_polygons(self.plan, [self.points[v] for v in nodes],
                                       range=self.agent_range,
                                       arc_tolerance=RANGE_ARC_TOLERANCE)


def _integer_graph(graph: nx.Graph) -> nx.Graph:
    """``graph`` with nodes 0..n-1 (relabelled in sorted order when they are not), size-checked."""
    n = graph.number_of_nodes()
    if not n:
        raise GameError("the graph has no nodes")
    if n > MAX_GAME_NODES:
        raise GameError(
            f"the graph has {n:,} nodes, more than the game's limit of {MAX_GAME_NODES:,} "
            "(its detection tables are n x n); use a coarser roadmap")
    if set(graph.nodes) != set(range(n)):
        graph = nx.convert_node_labels_to_integers(graph, ordering="sorted")
    return graph


def _reward_model(plan: Any, graph: nx.Graph, pts: np.ndarray, tol: float,
                  options: GameOptions) -> RewardModel | None:
    """The reward model ``options`` ask for (None: the default exploration reward)."""
    reward = options.reward
    if reward is None or reward == "exploration":
        return None
    if reward == "goal":
        goal = options.goal
        if goal is None:
            raise GameError("the goal reward needs a goal (node or point)")
        goal_node = goal if isinstance(goal, int) else snap_point(plan, pts, goal, tol,
                                                                   "goal").node
        lengths = nx.single_source_dijkstra_path_length(
            graph, goal_node, weight=lambda u, v, _d: float(np.hypot(*(pts[u] - pts[v]))))
        return GoalReward([lengths.get(v, math.inf) for v in range(len(pts))],
                          weight=options.goal_weight)
    if isinstance(reward, str):
        raise GameError(f"unknown reward {reward!r}; choose exploration or goal")
    return reward


def node_positions(graph: nx.Graph, n: int) -> np.ndarray:
    """(n, 2) finite node positions from the ``pos`` attributes; GraphError otherwise."""
    missing = [v for v in range(n) if "pos" not in graph.nodes[v]]
    if missing:
        raise GraphError(f"graph nodes {missing[:5]} have no 'pos' attribute (x, y)")
    try:
        pts = np.array([graph.nodes[v]["pos"] for v in range(n)], dtype=float)
    except (TypeError, ValueError):
        raise GraphError("graph node positions must be (x, y) number pairs") from None
    if pts.shape != (n, 2) or not np.isfinite(pts).all():
        raise GraphError("graph node positions must be finite (x, y) pairs")
    return pts


def _longest_edge(graph: nx.Graph, pts: np.ndarray) -> float:
    lengths = [float(np.hypot(*(pts[u] - pts[v]))) for u, v in graph.edges if u != v]
    return max(lengths, default=0.0) or 1e-9


def default_snap_tolerance(plan: Any, graph: nx.Graph, pts: np.ndarray) -> float:
    """The larger of the graph's longest edge and the plan's largest clearance (a medial axis can
    lie that far from a room's corner)."""
    tol = _longest_edge(graph, pts)
    if plan is not None:
        tol = max(tol, largest_clearance(plan))
    return tol


def snap_point(plan: Any, pts: np.ndarray, where: Any, tolerance: float, name: str) -> Snap:
    """The node a start ``where`` (a node id or an (x, y) point) stands on.

    A point goes to the nearest node in sight of it (so never through a wall); ``pts`` are the
    node positions, ``name`` says whose start it is in error messages. GameError when the point is
    outside the free space, sees no node, or its node is farther than ``tolerance``.
    """
    if isinstance(where, int | np.integer) and not isinstance(where, bool):
        if not 0 <= where < len(pts):
            raise GameError(f"{name} start node {where} is not in the graph (0..{len(pts) - 1})")
        return Snap(int(where), 0.0, tuple(map(float, pts[where])))
    try:
        x, y = (float(c) for c in where)
    except (TypeError, ValueError):
        raise GameError(f"{name} start must be a node id or an (x, y) point, got {where!r}") \
            from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise GameError(f"{name} start ({x}, {y}) is not finite")
    if plan is not None and not plan.contains(x, y):
        raise GameError(f"{name} start {plan.point_text(x, y)} is outside the free space")
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    if plan is not None:
        in_sight = shapely.covers(vis.visibility_polygon(plan, (x, y)), shapely.points(pts))
        if not in_sight.any():
            raise GameError(f"{name} start ({x:g}, {y:g}) has no graph node in sight")
        d = np.where(in_sight, d, np.inf)
    node = int(np.argmin(d))
    if d[node] > tolerance:
        raise GameError(
            f"{name} start ({x:g}, {y:g}) is {d[node]:.3g} from the nearest node, "
            f"more than the snap tolerance {tolerance:.3g}"
        )
    return Snap(node, float(d[node]), (x, y))
