"""The stealth game itself: a graph, who-detects-whom, a reward model, starts, horizon, penalty.

Once built, a :class:`StealthGame` knows nothing about geometry: solvers see integer nodes
``0..n-1``, move lists, a detection table and a reward model (see the package docstring for the
interface). :func:`roadmap_stealth.game.build.build_game` is the bridge from a floor plan and a
roadmap (it records how in :attr:`StealthGame.build_info`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import networkx as nx
import numpy as np

from ..errors import GameError
from .arrangement import Arrangement
from .rewards import ExplorationReward, RewardModel
from .tables import Balls, EvasionTables, hop_distances, move_lists

__all__ = ["AGENT", "GUARD", "Balls", "BuildInfo", "EvasionTables", "SharedTables", "Snap",
           "State", "StealthGame", "VisibilityCover", "check_horizon_penalty", "hop_distances",
           "move_lists", "node_labels"]

if TYPE_CHECKING:
    from .estimate import BuildEstimate

AGENT = 0
GUARD = 1

#: Longest horizon accepted (game trees grow exponentially in T; this only bounds memory).
MAX_HORIZON = 2000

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


@dataclass(frozen=True)
class BuildInfo:
    """How :func:`~roadmap_stealth.game.build.build_game` made a game: where the start points
    went (``snaps``: agent, guard, or "guard 1".. "guard k" for a team; only the fixed player's
    in a sweep's game), the cost estimate made before the heavy work (``estimate``, a
    :class:`~.estimate.BuildEstimate`), each stage's wall and CPU seconds, whether the build was
    announced over its budget (``over_budget``: the search then gets a budget of its own) and
    the notes it gave; the plan and the :class:`~.build.GameOptions` it was built on (pictures
    of its results draw them)."""

    snaps: dict[str, Snap] = field(default_factory=dict)
    estimate: BuildEstimate | None = None
    seconds: dict[str, float] = field(default_factory=dict)
    cpu_seconds: dict[str, float] = field(default_factory=dict)
    over_budget: bool = False
    notes: tuple[str, ...] = ()
    plan: Any = field(default=None, repr=False)
    options: Any = None


class VisibilityCover(Protocol):
    """The agent's visibility polygons, seen by the game only through bit sets.

    ``polygons[v]``: node v's polygon (None until computed); ``arrangement(nodes)``: the
    :class:`Arrangement` of the polygons of ``nodes`` (computing missing ones; other nodes get
    no regions). Implemented by :class:`roadmap_stealth.game.regions.PolygonCover`.
    """

    polygons: Sequence[Any]

    def arrangement(self, nodes: Sequence[int]) -> Arrangement: ...

    def area_error_bound(self, arrangement: Arrangement, nodes: Sequence[int]) -> float: ...


class SharedTables(dict):
    """Tables that depend on the graph, the moves and the detections only (not on the starts or
    the horizon), shared by a game and every game :meth:`StealthGame.with_starts` makes from it.
    Solvers may cache their own per-graph tables here (it is weakly referenceable)."""


class StealthGame:
    """Two-player zero-sum stealth game on a graph (docs/semantics.md "The game").

    ``graph``: networkx graph (node attribute ``pos`` optional; nodes are renumbered 0..n-1 in
    ``sorted`` order when they are not already 0..n-1; ``node_ids[i]`` is the original name).
    ``detect[g][a]``: the guard standing on g detects an agent on a (the diagonal is forced True);
    rows and columns, like ``visibility``, follow ``node_ids``.
    ``reward``: a reward model; or pass ``visibility`` for the default exploration reward: an
    :class:`Arrangement`, or a :class:`VisibilityCover` (the agent's visibility polygons, e.g.
    :class:`~roadmap_stealth.game.regions.PolygonCover`), asked for the arrangement of the nodes
    the agent can reach only (:meth:`with_starts` asks for more). Both can be given:
    ``visibility`` then still serves area reporting and plots. ``covered``: node indices a
    cover's arrangement includes besides the agent's reach and the ``visited`` (a mission's whole
    reach: every :meth:`with_starts` game within it then shares one arrangement).
    Games on a floor plan are built by :func:`roadmap_stealth.game.build.build_game`.
    A game against several guards is a :class:`~roadmap_stealth.game.team.TeamGame`.
    """

    #: guards on the guard side (a :class:`~roadmap_stealth.game.team.TeamGame` has more)
    team_size = 1
    #: each guard's behaviour (a :class:`~roadmap_stealth.game.behaviours.BehaviourGame`'s);
    #: None: every guard plays against the agent
    behaviours: tuple | None = None
    #: whether some guard follows a behaviour (chance nodes; see game/behaviours.py)
    has_chance = False
    #: the order of the guards' sub-moves within a step
    turn_order = (0,)

    def __init__(
        self,
        graph: nx.Graph,
        detect: Any,
        agent: int,
        guard: int,
        horizon: int,
        penalty: float,
        *,
        visibility: Arrangement | VisibilityCover | None = None,
        reward: RewardModel | None = None,
        allow_stay: bool = True,
        visited: Sequence[int] = (),
        covered: Sequence[int] = (),
        sighted: Sequence[int] | None = None,
        full_detections: Callable[[], Any] | None = None,
    ) -> None:
        check_horizon_penalty(horizon, penalty)
        if graph.number_of_nodes() == 0:
            raise GameError("the graph has no nodes")
        self.graph = graph
        self.node_ids = node_labels(graph)
        self._index = {v: i for i, v in enumerate(self.node_ids)}
        self.n = len(self.node_ids)
        self.horizon = int(horizon)
        self.penalty = float(penalty)
        self.allow_stay = bool(allow_stay)
        #: ``moves[v]``: the nodes a player on v may go to (v itself first when staying is on).
        self.moves = move_lists(graph, self._index, self.allow_stay)
        self._set_starts(agent, guard, visited)
        self.positions = [
            tuple(map(float, graph.nodes[v]["pos"])) if "pos" in graph.nodes[v] else None
            for v in self.node_ids
        ]
        self._set_detections(detect)
        #: nodes among which ``detect`` holds the true detections (None: all); outside them it
        #: is False, and ``full_detections()`` gives the whole table when a game needs it
        self.sighted = None if sighted is None else frozenset(sighted)
        self.full_detections = full_detections
        if self.sighted is not None and full_detections is None:
            raise GameError("a detection table over some nodes needs full_detections")
        #: the whole table and its shared tables once computed (one dict for every game
        #: with_starts makes, so it is computed once)
        self._whole: dict[str, Any] = {}
        self.balls = Balls(self.moves, self.horizon)
        self.agent_reachable = sorted(self.balls[self.horizon][self.agent_start])
        #: tables every game made by :meth:`with_starts` shares (they do not depend on starts)
        self.shared = SharedTables()
        self._set_visibility(visibility, covered)
        self._exploration = reward is None
        self._set_reward(reward)
        #: how a floor-plan build made this game (None for a game made from tables)
        self.build_info: BuildInfo | None = None

    def _set_detections(self, detect: Any) -> None:
        """The n x n detection table (the diagonal forced True), as an array and as byte rows."""
        n = self.n
        det = np.asarray(detect, dtype=bool)
        if det.shape != (n, n):
            raise GameError(f"detection matrix must be {n} x {n}, got shape {det.shape}")
        det = det.copy()
        np.fill_diagonal(det, True)
        self.detect_matrix = det
        #: ``detect[g][a]``: 0/1, one ``bytes`` row per guard node (indexing gives an int as fast
        #: as a tuple does, at one byte per entry instead of an 8-byte pointer).
        self.detect: tuple[bytes, ...] = tuple(row.tobytes() for row in det.view(np.uint8))

    def _set_visibility(self, visibility: Arrangement | VisibilityCover | None,
                        covered: Sequence[int]) -> None:
        """The seen-area model: a given arrangement, or a cover's arrangement of the nodes the
        reward needs and the ``covered`` ones."""
        n = self.n
        self.arrangement: Arrangement | None = None
        self.cover: VisibilityCover | None = None
        self._covered: frozenset[int] = frozenset()
        if isinstance(visibility, Arrangement):
            self.arrangement = visibility
        elif visibility is not None:
            if not callable(getattr(visibility, "arrangement", None)):
                raise GameError("visibility must be an Arrangement or a visibility cover "
                                "(e.g. PolygonCover(polygons)), got "
                                f"{type(visibility).__name__}")
            if len(visibility.polygons) != n:
                raise GameError(f"need one visibility polygon per node ({n}), got "
                                f"{len(visibility.polygons)}")
            self.cover = visibility
            bad = [v for v in covered if not 0 <= v < n]
            if bad:
                raise GameError(f"covered nodes {bad[:5]} are not node indices 0..{n - 1}")
            # a wider cover (a mission's whole reach) lets every with_starts game share it
            self._cover(self._needed() | set(covered))

    def _set_reward(self, reward: RewardModel | None) -> None:
        """The reward model (None: the exploration reward of the arrangement), checked for the
        methods solvers call and prepared with the game's balls."""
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

    def _set_starts(self, agent: Any, guard: Any, visited: Sequence[Any]) -> None:
        """Check and set the starts (node labels) and the previously visited nodes."""
        self.agent_start, self.guard_start = self._checked_starts(
            [("agent", agent), ("guard", guard)], visited)

    def _checked_starts(self, starts: Sequence[tuple[str, Any]],
                        visited: Sequence[Any]) -> list[int]:
        """The node indices of the named ``starts`` (labels), each a node with a legal move;
        sets ``visited`` (GameError naming the start or the visited node that is not)."""
        index = self._index
        for name, start in starts:
            if start not in index:
                raise GameError(f"{name} start {start!r} is not a node of the graph")
        for v in visited:
            if v not in index:
                raise GameError(f"visited node {v!r} is not a node of the graph")
        nodes = [index[start] for _, start in starts]
        self.visited = tuple(index[v] for v in visited)
        for (who, _), i in zip(starts, nodes, strict=True):
            if not self.moves[i]:
                raise GameError(
                    f"the {who} starts on node {self.node_ids[i]!r}, which has no edges, and "
                    "staying is off: it has no legal move"
                )
        return nodes

    @property
    def guard_starts(self) -> tuple[int, ...]:
        """Every guard's start node, in team order (here the one guard's)."""
        return (self.guard_start,)

    def _needed(self) -> set[int]:
        """Nodes whose visibility the reward needs: those the agent reaches, and the visited."""
        return set(self.agent_reachable) | set(self.visited)

    @property
    def polygons(self) -> Sequence[Any] | None:
        """``polygons[v]``: the agent's visibility polygon at v (None where never computed)."""
        return self.cover.polygons if self.cover is not None else None

    def _cover(self, nodes: set[int]) -> None:
        """The arrangement over the visibility polygons of ``nodes``."""
        self.arrangement = self.cover.arrangement(sorted(nodes))
        self._covered = frozenset(nodes)

    def with_starts(
        self,
        agent: Hashable | None = None,
        guard: Hashable | None = None,
        *,
        visited: Sequence[Hashable] | None = None,
        horizon: int | None = None,
    ) -> StealthGame:
        """The same game from other starts (node labels; None keeps the current one), other
        previously ``visited`` nodes, or a horizon no longer than this one's.

        Move lists, detections, distances, evasion tables and (when the new reach is covered)
        the arrangement and reward caches are shared, not rebuilt; only polygons of nodes the new
        agent reaches for the first time are computed. Costs far less than a new game.
        """
        ids = self.node_ids
        return self._restarted(
            ids[self.guard_start] if guard is None else guard, agent, visited, horizon)

    #: the attributes holding the detection tables (what a whole table replaces)
    _DETECTION_FIELDS: tuple[str, ...] = ("detect_matrix", "detect")

    def _guards_reach(self, horizon: int) -> set[int]:
        """Nodes the guard side can reach within ``horizon`` moves."""
        return set(self.balls[horizon][self.guard_start])

    def _restarted(self, guard: Any, agent: Hashable | None,
                   visited: Sequence[Hashable] | None, horizon: int | None) -> StealthGame:
        """:meth:`with_starts`'s work, for any guard side (``guard``: what :meth:`_set_starts`
        takes): a shallow copy with new starts, sharing every table it can."""
        T = self.horizon if horizon is None else horizon
        check_horizon_penalty(T, self.penalty)
        if T > self.horizon:
            raise GameError(f"with_starts: horizon {T} is longer than the game's {self.horizon}; "
                            "build the game with the longer horizon")
        ids = self.node_ids
        new = copy.copy(self)
        new.horizon = T
        new._set_starts(ids[self.agent_start] if agent is None else agent, guard,
                        [ids[v] for v in self.visited] if visited is None else visited)
        new.balls = self.balls.limited(T)
        new.agent_reachable = sorted(new.balls[T][new.agent_start])
        if self.sighted is not None and not (
                set(new.agent_reachable) | new._guards_reach(T)) <= self.sighted:
            # the players reach nodes the table has no detections for: the whole table (once),
            # and shared tables of its own (the partial table's were made from it)
            if not self._whole:
                new._set_detections(self.full_detections())
                self._whole.update(
                    tables={name: getattr(new, name) for name in self._DETECTION_FIELDS},
                    shared=SharedTables())
            for name, table in self._whole["tables"].items():
                setattr(new, name, table)
            new.sighted, new.shared = None, self._whole["shared"]
        if self.build_info is not None:  # new starts are nodes: nothing was snapped
            new.build_info = replace(self.build_info, snaps={})
        needed = new._needed()
        if self.cover is not None and not needed <= self._covered:
            new._cover(needed)
            if self._exploration:
                new.reward = ExplorationReward(new.arrangement)
                new.reward.prepare(new.balls)
        return new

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
        steps = self.horizon - t  # steps still to come, this one's detection included
        gain = self.reward.gain_bound(token, a, steps if turn == AGENT else steps - 1, tight)
        # without the tables (graph too large) nothing is known about detections: the lower
        # bound must then assume every remaining step detected
        tables = self.evasion_tables(steps) if evasion else None
        if tables is None:
            return now - self.penalty * steps, now + gain
        forced = tables[0 if turn == AGENT else 1][steps][a][g]
        return now - self.penalty * forced, now + gain - self.penalty * forced

    def forced_detections(self, k: int, a: int, g: int, turn: int) -> int:
        """Detections the guard can force in the last ``k`` steps against any agent play.

        ``turn == AGENT``: the agent on a is about to move; ``turn == GUARD``: the agent has moved
        to a and the guard on g moves next (that step's detection included). 0 when the graph is
        too large for the tables.
        """
        tables = self.evasion_tables(k) if k > 0 else None
        if tables is None:
            return 0
        agent_first, guard_first = tables
        return (agent_first if turn == AGENT else guard_first)[k][a][g]

    def evasion_tables(self, levels: int | None = None,
                       stop: Callable[[], bool] | None = None) -> tuple[list, list] | None:
        """E[k][a][g] (agent to move) and G[k][a][g] (guard to move), k = 0..T, by value
        iteration of the pure hide-and-seek game (agent minimises detections, guard maximises).

        ``levels``: compute only k = 0..levels (default: the horizon); ``stop``: asked before
        each new level, computing ends early when it says yes (then fewer levels are there:
        ``len(E) - 1`` is the highest, each one exact; a later call goes on from it). The tables
        are shared with the games of with_starts and may hold more levels than asked for.

        None (callers fall back to the paper's detection bounds) when the graph is too large or
        all T + 1 tables would not fit in memory: a truncated table is too small for the lower
        bound on the value (the agent can keep detections to E_k, not to a smaller number)."""
        fits = self.n * self.n * (self.horizon + 2) <= MAX_EVASION_ENTRIES
        if self.n > MAX_EVASION_NODES or not fits:
            return None
        tables = self.shared.get("evasion")
        want = self.horizon if levels is None else min(levels, self.horizon)
        if tables is not None and len(tables.agent_first) > want:  # the common case: made
            return tables.agent_first, tables.guard_first
        if tables is None:
            tables = self.shared["evasion"] = EvasionTables(self.moves, self.detect_matrix)
        tables.extend(want, stop)
        return tables.agent_first, tables.guard_first

    # ----- helpers ----------------------------------------------------------------------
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

    @property
    def area_model(self) -> str | None:
        """How seen areas are computed: "exact", "raster" (estimates within
        :meth:`area_error_bound`), or None when the game has no visibility."""
        return self.arrangement.area_model if self.arrangement is not None else None

    def area_error_bound(self, agent_path: Sequence[int]) -> float | None:
        """Bound on the error of :meth:`seen_area` along ``agent_path`` (previously visited
        nodes included); None without visibility polygons."""
        if self.cover is None or self.arrangement is None:
            return None
        return self.cover.area_error_bound(self.arrangement, [*self.visited, *agent_path])

    def seen_area(self, agent_path: Sequence[int]) -> float | None:
        """Area of the union of the agent's visibility polygons along ``agent_path``."""
        if self.arrangement is None:
            return None
        return self.arrangement.area(self.arrangement.union_bits([*self.visited, *agent_path]))


def node_labels(graph: nx.Graph) -> list[Hashable]:
    """The graph's node labels in index order: 0..n-1 when they are those integers, whatever
    order they were added in (build_game and user tables index detections and polygons by
    label), else sorted by ``repr``."""
    labels = list(graph.nodes)
    if set(labels) == set(range(len(labels))):
        return list(range(len(labels)))
    return sorted(labels, key=repr)


def check_horizon_penalty(horizon: Any, penalty: Any) -> None:
    """GameError unless ``horizon`` is an integer in 1..MAX_HORIZON and ``penalty`` finite >= 0."""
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
