"""The stealth game itself: a graph, who-detects-whom, a reward model, starts, horizon, penalty.

Once built, a :class:`StealthGame` knows nothing about geometry: solvers see integer nodes
``0..n-1``, move lists, a detection table and a reward model (see the package docstring for the
interface). :meth:`StealthGame.from_plan` is the bridge from a floor plan and a roadmap.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Hashable, Sequence
from typing import Any, NamedTuple

import networkx as nx
import numpy as np
import shapely

from ..errors import GameError, GraphError
from .regions import Arrangement, build_arrangement
from .rewards import ExplorationReward, RewardModel

AGENT = 0
GUARD = 1

#: Longest horizon accepted (game trees grow exponentially in T; this only bounds memory).
MAX_HORIZON = 2000

#: Arc tolerance (relative to the range) of range-clipped polygons in the game: fine enough that
#: union areas stay exact to 1e-9 relative (measured: 2e-10 on two overlapping discs, against
#: 2e-7 at the visibility module's default 1e-4), at about three times the build time.
RANGE_ARC_TOLERANCE = 1e-6

#: Largest graph a game may be built on: the detection table is n x n (about 0.2 GB at 5,000
#: nodes), so larger graphs are refused before anything is allocated.
MAX_GAME_NODES = 5_000
#: Largest graph for which the pursuit-evasion detection bounds (n x n per step) are tabulated.
MAX_EVASION_NODES = 600
#: Most (agent, guard) table entries kept for the hide-and-seek bounds (all steps together).
MAX_EVASION_ENTRIES = 6_000_000


class State(NamedTuple):
    """A game state. ``t`` steps are complete; ``turn`` says who moves next (AGENT or GUARD).

    At ``turn == GUARD`` the agent has already made move t+1 (``agent`` is its new node and
    ``token`` includes it); the detection of step t+1 is counted when the guard moves.
    """

    t: int
    turn: int
    agent: int
    guard: int
    token: Hashable
    detections: int


class Snap(NamedTuple):
    """Where a start point went: the node chosen and how far it was."""

    node: int
    distance: float
    point: tuple[float, float]


class StealthGame:
    """Two-player zero-sum stealth game on a graph (ARCHITECTURE "The game, precisely").

    ``graph``: networkx graph (node attribute ``pos`` optional; nodes are renumbered 0..n-1 in
    ``sorted`` order when they are not already 0..n-1; ``node_ids[i]`` is the original name).
    ``detect[g][a]``: the guard standing on g detects an agent on a (the diagonal is forced True);
    rows and columns, like ``visibility``, follow ``node_ids``.
    ``reward``: a reward model; or pass ``visibility`` (one polygon per node, or an
    :class:`Arrangement`) for the default exploration reward. Both can be given: ``visibility``
    then still serves area reporting and plots.
    """

    def __init__(
        self,
        graph: nx.Graph,
        detect: Any,
        agent: int,
        guard: int,
        horizon: int,
        penalty: float,
        *,
        visibility: Sequence[Any] | Arrangement | None = None,
        reward: RewardModel | None = None,
        allow_stay: bool = True,
        polygons: Sequence[Any] | None = None,
        visited: Sequence[int] = (),
        walls: Any = None,
    ) -> None:
        _check_horizon_penalty(horizon, penalty)
        if graph.number_of_nodes() == 0:
            raise GameError("the graph has no nodes")
        self.graph = graph
        self.node_ids = list(graph.nodes)
        if set(self.node_ids) == set(range(len(self.node_ids))):
            # labels 0..n-1 are the indices themselves, whatever order they were added in
            # (from_plan and user tables index detection and polygons by label)
            self.node_ids = list(range(len(self.node_ids)))
        else:
            self.node_ids = sorted(graph.nodes, key=repr)
        index = {v: i for i, v in enumerate(self.node_ids)}
        self.n = n = len(self.node_ids)
        for name, start in (("agent", agent), ("guard", guard)):
            if start not in index:
                raise GameError(f"{name} start {start!r} is not a node of the graph")
        self.agent_start = index[agent]
        self.guard_start = index[guard]
        for v in visited:
            if v not in index:
                raise GameError(f"visited node {v!r} is not a node of the graph")
        self.visited = tuple(index[v] for v in visited)
        self.horizon = int(horizon)
        self.penalty = float(penalty)
        self.allow_stay = bool(allow_stay)
        moves: list[list[int]] = [[] for _ in range(n)]
        for u, v in graph.edges:
            if u != v:
                moves[index[u]].append(index[v])
                moves[index[v]].append(index[u])
        for i in range(n):
            nb = sorted(set(moves[i]))
            if self.allow_stay:
                nb = [i, *nb]
            if not nb and i in (self.agent_start, self.guard_start):
                who = "agent" if i == self.agent_start else "guard"
                raise GameError(
                    f"the {who} starts on node {self.node_ids[i]!r}, which has no edges, and "
                    "staying is off: it has no legal move"
                )
            moves[i] = nb  # an isolated node nobody starts on is never reached
        #: ``moves[v]``: the nodes a player on v may go to (v itself first when staying is on).
        self.moves: tuple[tuple[int, ...], ...] = tuple(tuple(m) for m in moves)
        self.positions = [
            tuple(map(float, graph.nodes[v]["pos"])) if "pos" in graph.nodes[v] else None
            for v in self.node_ids
        ]
        det = np.asarray(detect, dtype=bool)
        if det.shape != (n, n):
            raise GameError(f"detection matrix must be {n} x {n}, got shape {det.shape}")
        det = det.copy()
        np.fill_diagonal(det, True)
        self.detect_matrix = det
        #: ``detect[g][a]`` as nested tuples of 0/1 ints (fast indexing in search).
        self.detect: tuple[tuple[int, ...], ...] = tuple(
            tuple(row) for row in det.astype(int).tolist()
        )
        self.balls = self._balls()
        self.agent_reachable = sorted(self.balls[self.horizon][self.agent_start])
        self.arrangement: Arrangement | None = None
        if isinstance(visibility, Arrangement):
            self.arrangement = visibility
        elif visibility is not None:
            if len(visibility) != n:
                raise GameError(
                    f"need one visibility polygon per node ({n}), got {len(visibility)}"
                )
            reach = set(self.agent_reachable) | set(self.visited)
            self.arrangement = build_arrangement(
                [p if i in reach else None for i, p in enumerate(visibility)], walls=walls
            )
        self.polygons = polygons if polygons is not None else (
            visibility if visibility is not None and not isinstance(visibility, Arrangement)
            else None
        )
        if reward is None:
            if self.arrangement is None:
                raise GameError("give either visibility polygons (exploration) or a reward model")
            reward = ExplorationReward(self.arrangement)
        for method in ("initial", "advance", "value", "gain_bound", "transfer_bound"):
            if not callable(getattr(reward, method, None)):
                raise GameError(f"reward model {type(reward).__name__} has no {method}() method")
        self.reward = reward
        if hasattr(reward, "prepare"):
            reward.prepare(self.balls)
        self._evasion: tuple[list, list] | None = None
        self.snaps: dict[str, Snap] = {}

    # ----- the interface solvers use -------------------------------------------------------
    def initial_token(self) -> Hashable:
        """Reward token at t = 0: the start node plus any previously visited nodes."""
        token = self.reward.initial(self.agent_start)
        for v in self.visited:
            token = self.reward.advance(token, v)
        return token

    def initial_state(self) -> State:
        return State(0, AGENT, self.agent_start, self.guard_start, self.initial_token(), 0)

    def legal_moves(self, state: State) -> tuple[int, ...]:
        if state.t >= self.horizon and state.turn == AGENT:
            return ()
        return self.moves[state.agent if state.turn == AGENT else state.guard]

    def apply(self, state: State, move: int) -> State:
        t, turn, a, g, token, det = state
        if turn == AGENT:
            if t >= self.horizon:
                raise GameError(f"the game is over at t = {t}; no more moves")
            return State(t, GUARD, move, g, self.reward.advance(token, move), det)
        return State(t + 1, AGENT, a, move, token, det + self.detect[move][a])

    def is_terminal(self, state: State) -> bool:
        return state.turn == AGENT and state.t >= self.horizon

    def current_player(self, state: State) -> int:
        return state.turn

    def returns(self, state: State) -> float:
        """Reward collected so far minus penalties so far (the game value at a terminal)."""
        return self.reward.value(state.token) - self.penalty * state.detections

    def steps_left(self, state: State) -> int:
        """Agent moves still to come (the agent's pending move included at GUARD turns)."""
        return self.horizon - state.t

    def bounds(self, state: State, tight: bool = True, evasion: bool = True) -> tuple[float, float]:
        """Admissible (lower, upper) bounds on the final value reachable from ``state``.

        Lower: collect nothing more and suffer the detections the guard can force against an
        agent that only hides; upper: collect the reward bound and suffer only those forced
        detections. ``tight=False, evasion=False`` gives the paper's bounds (all unseen area,
        and every remaining step detected for the lower bound).
        """
        t, turn, a, g, token, det = state
        now = self.reward.value(token) - self.penalty * det
        # without the tables (graph too large) nothing is known about detections: the lower
        # bound must then assume every remaining step detected
        evasion = evasion and self.evasion_tables() is not None
        if turn == AGENT:
            k = self.horizon - t
            gain = self.reward.gain_bound(token, a, k, tight)
            forced = self.forced_detections(k, a, g, AGENT) if evasion else 0
            worst = forced if evasion else k
        else:
            k = self.horizon - t - 1
            gain = self.reward.gain_bound(token, a, k, tight)
            forced = self.forced_detections(k + 1, a, g, GUARD) if evasion else 0
            worst = forced if evasion else k + 1
        return now - self.penalty * worst, now + gain - self.penalty * forced

    def forced_detections(self, k: int, a: int, g: int, turn: int) -> int:
        """Detections the guard can force in the last ``k`` steps against any agent play.

        ``turn == AGENT``: the agent on a is about to move; ``turn == GUARD``: the agent has moved
        to a and the guard on g moves next (that step's detection included). 0 when the graph is
        too large for the tables.
        """
        tables = self.evasion_tables()
        if tables is None or k <= 0:
            return 0
        agent_first, guard_first = tables
        return (agent_first if turn == AGENT else guard_first)[k][a][g]

    def evasion_tables(self) -> tuple[list, list] | None:
        """E[k][a][g] (agent to move) and G[k][a][g] (guard to move), k = 0..T, by value
        iteration of the pure hide-and-seek game (agent minimises detections, guard maximises).

        None (callers fall back to the paper's detection bounds) when the graph is too large or
        all T + 1 tables would not fit in memory: a truncated table is too small for the lower
        bound on the value (the agent can keep detections to E_k, not to a smaller number)."""
        fits = self.n * self.n * (self.horizon + 2) <= MAX_EVASION_ENTRIES
        if self._evasion is None and self.n <= MAX_EVASION_NODES and fits:
            self._evasion = _evasion_tables(self.moves, self.detect_matrix, self.horizon)
        return self._evasion

    # ----- helpers ----------------------------------------------------------------------
    def _balls(self) -> list[list[tuple[int, ...]]]:
        """balls[k][v]: nodes within k moves of v (k = 0..T)."""
        n, T = self.n, self.horizon
        dist = _hop_distances(self.moves, n, T)
        widest = max(max(d.values()) for d in dist.values())
        balls = [[tuple(u for u, d in dist[v].items() if d <= k) for v in range(n)]
                 for k in range(min(T, widest) + 1)]
        # beyond the largest distance every ball is complete: share one list (long horizons)
        return balls + [balls[-1]] * (T + 1 - len(balls))

    def position(self, node: int) -> tuple[float, float] | None:
        return self.positions[node]

    def play_value(self, agent_path: Sequence[int], guard_path: Sequence[int]) -> tuple[float, int]:
        """(value, detections) of a complete play given as T+1 nodes each (t = 0 included)."""
        if len(agent_path) != self.horizon + 1 or len(guard_path) != self.horizon + 1:
            raise GameError(f"paths must have T+1 = {self.horizon + 1} nodes")
        state = self.initial_state()
        for a, g in zip(agent_path[1:], guard_path[1:], strict=True):
            if a not in self.legal_moves(state):
                raise GameError(f"agent move to {a} is not legal at t = {state.t}")
            state = self.apply(state, a)
            if g not in self.legal_moves(state):
                raise GameError(f"guard move to {g} is not legal at t = {state.t}")
            state = self.apply(state, g)
        return self.returns(state), state.detections

    def seen_area(self, agent_path: Sequence[int]) -> float | None:
        """Area of the union of the agent's visibility polygons along ``agent_path``."""
        if self.arrangement is None:
            return None
        return self.arrangement.area(self.arrangement.union_bits([*self.visited, *agent_path]))

    @classmethod
    def from_plan(
        cls,
        plan: Any,
        graph: nx.Graph,
        agent: int | tuple[float, float],
        guard: int | tuple[float, float],
        horizon: int,
        penalty: float,
        *,
        allow_stay: bool = True,
        agent_range: float | None = None,
        guard_range: float | None = None,
        reward: RewardModel | str | None = None,
        goal: int | tuple[float, float] | None = None,
        goal_weight: float = 100.0,
        snap_tolerance: float | None = None,
        allow_disconnected: bool = False,
        visited: Sequence[int] = (),
    ) -> StealthGame:
        """Build the game on a floor plan: visibility from :mod:`roadmap_stealth.visibility`.

        Start points (x, y) snap to the nearest node *in sight of the point* (never through a
        wall into the next room); ``snap_tolerance`` defaults to the larger of the graph's longest
        edge and the plan's largest clearance (a medial axis can lie that far from a room's
        corner). A point outside the free space, with no node in sight, or farther than the
        tolerance from the nearest node in sight, is a GameError. Agent and guard must start in
        the same connected component of the graph unless ``allow_disconnected``.
        ``reward``: None/"exploration" (area), "goal" (needs ``goal``), or a reward model.
        ``visited``: node ids already visited (their visibility counts as seen).
        """
        from .. import visibility as vis

        _check_horizon_penalty(horizon, penalty)
        for name, rng in (("agent_range", agent_range), ("guard_range", guard_range)):
            if rng is not None and not (math.isfinite(rng) and rng > 0):
                raise GameError(f"{name} must be a positive finite number, got {rng}")
        nodes = list(graph.nodes)
        if not nodes:
            raise GameError("the graph has no nodes")
        if len(nodes) > MAX_GAME_NODES:
            raise GameError(
                f"the graph has {len(nodes):,} nodes, more than the game's limit of "
                f"{MAX_GAME_NODES:,} (its detection table is n x n); use a coarser roadmap "
                "(--cell, --samples, --step)")
        if set(nodes) != set(range(len(nodes))):
            graph = nx.convert_node_labels_to_integers(graph, ordering="sorted")
            nodes = list(range(len(nodes)))
        pts = _node_positions(graph, len(nodes))
        tol = snap_tolerance if snap_tolerance is not None else _default_snap_tolerance(
            plan, graph, pts)
        snaps = {}
        for name, where in (("agent", agent), ("guard", guard)):
            snaps[name] = _snap(plan, pts, where, tol, name)
        if not allow_disconnected:
            comp = nx.node_connected_component(graph, snaps["agent"].node)
            if snaps["guard"].node not in comp:
                raise GameError(
                    "agent and guard start in different connected components of the graph "
                    f"(node {snaps['agent'].node} vs {snaps['guard'].node}); "
                    "the guard could never reach the agent"
                )
        points = [tuple(p) for p in pts]
        # visibility_matrix[i][j]: i sees j, so detect[g][a] = guard on g sees agent on a.
        det = np.asarray(vis.visibility_matrix(plan, points, range=guard_range), dtype=bool)
        # Only nodes the agent can reach within T need polygons.
        moves = _move_lists(graph, len(nodes), allow_stay)
        dist = _hop_distances(moves, len(nodes), horizon, sources=[snaps["agent"].node])
        bad = [v for v in visited if not (isinstance(v, int | np.integer) and 0 <= v < len(nodes))]
        if bad:
            raise GameError(f"visited nodes {bad} are not node ids 0..{len(nodes) - 1}")
        reach = sorted(set(dist[snaps["agent"].node]) | {int(v) for v in visited})
        polys_reach = vis.visibility_polygons(plan, [points[v] for v in reach], range=agent_range,
                                              arc_tolerance=RANGE_ARC_TOLERANCE)
        polygons: list[Any] = [None] * len(nodes)
        for v, poly in zip(reach, polys_reach, strict=True):
            polygons[v] = poly
        model: RewardModel | None
        if reward is None or reward == "exploration":
            model = None
        elif reward == "goal":
            if goal is None:
                raise GameError("the goal reward needs a goal (node or point)")
            goal_node = goal if isinstance(goal, int) else _snap(plan, pts, goal, tol, "goal").node
            from .rewards import GoalReward

            lengths = nx.single_source_dijkstra_path_length(
                graph, goal_node,
                weight=lambda u, v, _d: float(np.hypot(*(pts[u] - pts[v]))),
            )
            model = GoalReward([lengths.get(v, math.inf) for v in nodes], weight=goal_weight)
        elif isinstance(reward, str):
            raise GameError(f"unknown reward {reward!r}; choose exploration or goal")
        else:
            model = reward
        game = cls(
            graph, det, snaps["agent"].node, snaps["guard"].node, horizon, penalty,
            visibility=polygons, reward=model, allow_stay=allow_stay, polygons=polygons,
            visited=visited, walls=plan.free.boundary,
        )
        game.snaps = snaps
        game.plan = plan
        game.agent_range = agent_range
        game.guard_range = guard_range
        return game


def _check_horizon_penalty(horizon: Any, penalty: Any) -> None:
    if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer):
        raise GameError(f"horizon T must be an integer, got {horizon!r}")
    if horizon < 1:
        raise GameError(f"horizon T must be at least 1, got {horizon}")
    if horizon > MAX_HORIZON:
        raise GameError(f"horizon T = {horizon} is above the limit of {MAX_HORIZON} steps")
    try:
        p = float(penalty)
    except (TypeError, ValueError):
        raise GameError(f"penalty P must be a number, got {penalty!r}") from None
    if not math.isfinite(p) or p < 0:
        raise GameError(f"penalty P must be finite and >= 0, got {penalty}")


def _node_positions(graph: nx.Graph, n: int) -> np.ndarray:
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


def _move_lists(graph: nx.Graph, n: int, allow_stay: bool) -> tuple[tuple[int, ...], ...]:
    out = []
    for v in range(n):
        nb = sorted(u for u in graph.neighbors(v) if u != v)
        out.append(tuple([v, *nb] if allow_stay else nb))
    return tuple(out)


def _hop_distances(
    moves: Sequence[Sequence[int]], n: int, limit: int, sources: Sequence[int] | None = None
) -> dict[int, dict[int, int]]:
    """BFS hop distances up to ``limit`` from each source (default: every node)."""
    out = {}
    for s in range(n) if sources is None else sources:
        dist = {s: 0}
        queue = deque([s])
        while queue:
            u = queue.popleft()
            if dist[u] >= limit:
                continue
            for w in moves[u]:
                if w not in dist:
                    dist[w] = dist[u] + 1
                    queue.append(w)
        out[s] = dist
    return out


def _longest_edge(graph: nx.Graph, pts: np.ndarray) -> float:
    lengths = [float(np.hypot(*(pts[u] - pts[v]))) for u, v in graph.edges if u != v]
    return max(lengths, default=0.0) or 1e-9


def _default_snap_tolerance(plan: Any, graph: nx.Graph, pts: np.ndarray) -> float:
    tol = _longest_edge(graph, pts)
    if plan is not None:
        from ..roadmaps.checks import largest_clearance

        tol = max(tol, largest_clearance(plan))
    return tol


def _snap(plan: Any, pts: np.ndarray, where: Any, tol: float, name: str) -> Snap:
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
        raise GameError(f"{name} start ({x:g}, {y:g}) is outside the free space")
    d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    if plan is not None:
        from ..visibility import visibility_polygon

        in_sight = shapely.covers(visibility_polygon(plan, (x, y)), shapely.points(pts))
        if not in_sight.any():
            raise GameError(f"{name} start ({x:g}, {y:g}) has no graph node in sight")
        d = np.where(in_sight, d, np.inf)
    node = int(np.argmin(d))
    if d[node] > tol:
        raise GameError(
            f"{name} start ({x:g}, {y:g}) is {d[node]:.3g} from the nearest node, "
            f"more than the snap tolerance {tol:.3g}"
        )
    return Snap(node, float(d[node]), (x, y))


def _evasion_tables(
    moves: Sequence[Sequence[int]], det: np.ndarray, horizon: int
) -> tuple[list, list]:
    """Value iteration of hide-and-seek: E[k][a][g] = min_a' G[k][a'][g],
    G[k][a'][g] = max_g' (det[g'][a'] + E[k-1][a'][g'])."""
    n = len(moves)
    steps = horizon  # the caller checked that all T + 1 tables fit
    width = max(len(m) for m in moves)
    # pad short move lists with a repeat (an isolated, unreachable node pads with itself)
    pad = np.array([list(m) + [m[0] if m else v] * (width - len(m)) for v, m in enumerate(moves)],
                   dtype=np.int64)
    det_ag = det.T.astype(np.int16)  # [a][g]
    e = np.zeros((n, n), dtype=np.int16)
    agent_first: list = [e.tolist()]
    guard_first: list = [e.tolist()]
    for _ in range(steps):
        total = det_ag + e  # [a'][g']
        g_next = total[:, pad].max(axis=2)  # [a'][g] = max over g' in moves[g]
        e = g_next[pad, :].min(axis=1)  # [a][g] = min over a' in moves[a]
        guard_first.append(g_next.tolist())
        agent_first.append(e.tolist())
    return agent_first, guard_first
