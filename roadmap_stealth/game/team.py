"""The stealth game against a team of k guards (docs/semantics.md "Several guards").

A :class:`TeamGame` is a :class:`~.core.StealthGame` whose guard side is a tuple of k nodes. The
joint guard move is played as k sub-moves in team order: ``state.turn`` is ``GUARD + i`` while
guard i (0-based) moves, and the step's detection (at most one, whoever sees the agent) is
counted at the last sub-move from every guard's new node. The minimum over the product of the
guards' moves is the nested minimum, so a solver's minimax value is the joint move's.

Each guard has its own detection table (its own range); guards whose tables are the same
object share a *kind* (:attr:`TeamGame.guard_kinds`) and are interchangeable. The one-guard
tables (``detect``, ``detect_matrix``, ``guard_start``) do not exist on a team game: code
written for one guard fails loudly instead of silently using guard 1's detections.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Any

import networkx as nx
import numpy as np

from ..errors import GameError
from .core import (
    AGENT,
    GUARD,
    MAX_EVASION_ENTRIES,
    MAX_EVASION_NODES,
    EvasionTables,
    State,
    StealthGame,
)


class NotOnATeam(GameError, AttributeError):
    """A one-guard attribute asked of a team game: an error that names what to use instead,
    and an AttributeError, so ``hasattr`` and ``getattr(game, name, default)`` see it absent."""


class TeamGame(StealthGame):
    """The stealth game on a graph against ``len(guards)`` guards (see the module docstring).

    ``guards``: the guards' start nodes (labels), in team order. ``detect``: one n x n table for
    every guard, or a sequence of one table per guard (``detect[i][g][a]``: guard i on g detects
    an agent on a; the diagonal is forced True). ``full_detections``, with a ``sighted`` node set,
    returns the whole table(s) in the same form. Every other argument is
    :class:`~.core.StealthGame`'s.
    """

    def __init__(
        self,
        graph: nx.Graph,
        detect: Any,
        agent: Hashable,
        guards: Sequence[Hashable],
        horizon: int,
        penalty: float,
        **options: Any,
    ) -> None:
        guards = tuple(guards)
        if not guards:
            raise GameError("a team needs at least one guard start")
        self.team_size = len(guards)
        #: the order of the guards' sub-moves within a step (team order)
        self.turn_order: tuple[int, ...] = tuple(range(len(guards)))
        super().__init__(graph, detect, agent, guards, horizon, penalty, **options)

    # ----- construction hooks (see StealthGame.__init__) ---------------------------------
    def _set_detections(self, detect: Any) -> None:
        """One table per guard, stored once per distinct table (equal tables: one kind)."""
        n, k = self.n, self.team_size
        per_guard = isinstance(detect, list | tuple) and len(detect) > 0 and np.ndim(detect[0]) == 2
        tables = list(detect) if per_guard else [detect] * k
        if len(tables) != k:
            raise GameError(f"need one detection table per guard ({k}), got {len(tables)}")
        kinds: list[int] = []
        matrices: list[np.ndarray] = []
        for table in tables:
            det = np.asarray(table, dtype=bool)
            if det.shape != (n, n):
                raise GameError(f"detection matrix must be {n} x {n}, got shape {det.shape}")
            det = det.copy()
            np.fill_diagonal(det, True)
            same = next((c for c, m in enumerate(matrices) if np.array_equal(m, det)), None)
            if same is None:
                same = len(matrices)
                matrices.append(det)
            kinds.append(same)
        rows = [tuple(row.tobytes() for row in det.view(np.uint8)) for det in matrices]
        #: guard i's detection table is kind ``guard_kinds[i]``; equal kinds: interchangeable
        self.guard_kinds: tuple[int, ...] = tuple(kinds)
        #: ``kind_detect[c][g][a]``: 0/1 byte rows of each distinct table
        self.kind_detect: tuple[tuple[bytes, ...], ...] = tuple(rows)
        self.kind_detect_matrix: tuple[np.ndarray, ...] = tuple(matrices)
        #: ``guard_detect[i][g][a]``: guard i's table (shared objects for equal kinds)
        self.guard_detect = tuple(rows[c] for c in kinds)

    def _set_starts(self, agent: Any, guard: Any, visited: Sequence[Any]) -> None:
        """Check and set the agent's start, the guards' starts and the visited nodes."""
        guards = tuple(guard)
        if len(guards) != self.team_size:
            raise GameError(f"need {self.team_size} guard starts, got {len(guards)}")
        starts = [("agent", agent)] + [(f"guard {i + 1}", g) for i, g in enumerate(guards)]
        self.agent_start, *nodes = self._checked_starts(starts, visited)
        self._guard_starts: tuple[int, ...] = tuple(nodes)

    @property
    def guard_starts(self) -> tuple[int, ...]:
        """Every guard's start node, in team order."""
        return self._guard_starts

    # ----- what a team game does not have ---------------------------------------------------
    @property
    def guard_start(self) -> int:  # type: ignore[override]
        raise NotOnATeam("a team game has one start per guard: use guard_starts")

    @property
    def detect(self) -> Any:  # type: ignore[override]
        raise NotOnATeam("a team game has one detection table per guard: use guard_detect")

    @property
    def detect_matrix(self) -> Any:  # type: ignore[override]
        raise NotOnATeam("a team game has one detection table per guard: use "
                         "kind_detect_matrix and guard_kinds")

    # ----- other starts ---------------------------------------------------------------------
    _DETECTION_FIELDS = ("guard_kinds", "kind_detect", "kind_detect_matrix", "guard_detect")

    def guards_reach(self, horizon: int | None = None) -> set[int]:
        """Nodes some guard can reach within ``horizon`` moves (default: the game's)."""
        return self._guards_reach(self.horizon if horizon is None else horizon)

    def _guards_reach(self, horizon: int) -> set[int]:
        return set().union(*(self.balls[horizon][g] for g in self.guard_starts))

    def with_starts(
        self,
        agent: Hashable | None = None,
        guard: Sequence[Hashable] | None = None,
        *,
        visited: Sequence[Hashable] | None = None,
        horizon: int | None = None,
    ) -> TeamGame:
        """The same game from other starts (``guard``: one label per guard), other visited
        nodes, or a shorter horizon; shares every table, as :meth:`StealthGame.with_starts`."""
        ids = self.node_ids
        return self._restarted(  # type: ignore[return-value]
            [ids[g] for g in self.guard_starts] if guard is None else guard, agent, visited,
            horizon)

    # ----- the play interface ---------------------------------------------------------------
    def initial_state(self) -> State:
        return State(0, AGENT, self.agent_start, self.guard_starts, self.initial_token(), 0)

    def legal_moves(self, state: State) -> tuple[int, ...]:
        if state.turn == AGENT:
            return () if state.t >= self.horizon else self.moves[state.agent]
        return self.moves[state.guard[state.turn - GUARD]]

    def apply(self, state: State, move: int) -> State:
        t, turn, a, g, token, det = state
        if turn == AGENT:
            if t >= self.horizon:
                raise GameError(f"the game is over at t = {t}; no more moves")
            return State(t, GUARD, move, g, self.reward.advance(token, move), det)
        i = turn - GUARD
        guards = (*g[:i], move, *g[i + 1:])
        if i + 1 < self.team_size:
            return State(t, turn + 1, a, guards, token, det)
        return State(t + 1, AGENT, a, guards, token, det + self.detected(a, guards))

    def current_player(self, state: State) -> int:
        return AGENT if state.turn == AGENT else GUARD

    def mover(self, state: State) -> int | None:
        """The guard (0-based) whose sub-move is next, None when the agent moves."""
        return None if state.turn == AGENT else state.turn - GUARD

    def detected(self, a: int, guards: Sequence[int]) -> int:
        """1 when some guard, on its node in ``guards``, detects an agent on ``a``."""
        return int(any(rows[g][a] for rows, g in zip(self.guard_detect, guards, strict=True)))

    # ----- bounds ---------------------------------------------------------------------------
    def evasion_tables(self, levels: int | None = None,
                       stop: Callable[[], bool] | None = None) -> tuple[list, list] | None:
        """Guard 1's hide-and-seek tables (see :meth:`kind_evasion_tables`)."""
        return self.kind_evasion_tables(self.guard_kinds[0], levels, stop)

    def kind_evasion_tables(self, kind: int, levels: int | None = None,
                            stop: Callable[[], bool] | None = None) -> tuple[list, list] | None:
        """The one-guard hide-and-seek tables (:meth:`StealthGame.evasion_tables`) of a guard
        of ``kind`` alone; None when the graph is too large for them."""
        if not self._evasion_fits():
            return None
        key = ("evasion", kind)
        tables = self.shared.get(key)
        want = self.horizon if levels is None else min(levels, self.horizon)
        if tables is not None and len(tables.agent_first) > want:
            return tables.agent_first, tables.guard_first
        if tables is None:
            tables = self.shared[key] = EvasionTables(self.moves, self.kind_detect_matrix[kind])
        tables.extend(want, stop)
        return tables.agent_first, tables.guard_first

    def joint_evasion_tables(self) -> JointEvasion | None:
        """The team's hide-and-seek tables over joint positions (:class:`JointEvasion`), for
        every level up to the horizon; None when they do not fit (see there). Shared with the
        games :meth:`with_starts` makes from the same starts."""
        key = ("joint evasion", self.agent_start, self.guard_starts, self.horizon)
        if key not in self.shared:
            self.shared[key] = JointEvasion.build(self)
        return self.shared[key]

    def forced_detections(self, k: int, a: int, g: Any, turn: int) -> int:
        """Detections the team can surely force in the last ``k`` steps: the most any one guard
        forces alone (the team can let that guard play its hide-and-seek strategy; another
        guard's sight only adds). ``g`` is the guards' nodes, ``turn`` the state's turn: the
        guards before the mover have made this step's move (their detection of it counts), the
        others have not. A lower bound on the team's forced detections, not the exact count."""
        if k <= 0:
            return 0
        mover = self.team_size if turn == AGENT else turn - GUARD
        best = 0
        for i, (kind, gi) in enumerate(zip(self.guard_kinds, g, strict=True)):
            tables = self.kind_evasion_tables(kind, k)
            if tables is None:
                return 0
            agent_first, guard_first = tables
            if turn == AGENT:
                forced = agent_first[k][a][gi]
            elif i < mover:  # guard i has moved this step
                forced = self.kind_detect[kind][gi][a] + agent_first[k - 1][a][gi]
            else:
                forced = guard_first[k][a][gi]
            best = max(best, forced)
        return best

    def bounds(self, state: State, tight: bool = True, evasion: bool = True) -> tuple[float, float]:
        """Admissible (lower, upper) bounds on the final value from ``state``.

        Upper: the reward bound minus the detections some single guard forces
        (:meth:`forced_detections`). Lower: collect nothing more and be detected at every step
        still to come (a team's forced detections have no cheap upper estimate)."""
        t, turn, a, g, token, det = state
        now = self.reward.value(token) - self.penalty * det
        steps = self.horizon - t
        gain = self.reward.gain_bound(token, a, steps if turn == AGENT else steps - 1, tight)
        forced = self.forced_detections(steps, a, g, turn) if evasion else 0
        return now - self.penalty * steps, now + gain - self.penalty * forced

    def _evasion_fits(self) -> bool:
        return (self.n <= MAX_EVASION_NODES
                and self.n * self.n * (self.horizon + 2) <= MAX_EVASION_ENTRIES)

    # ----- helpers --------------------------------------------------------------------------
    def play_value(self, agent_path: Sequence[int],  # type: ignore[override]
                   guard_paths: Sequence[Sequence[int]]) -> tuple[float, int]:
        """(value, detections) of a complete play: the agent's T+1 nodes and one path of T+1
        nodes per guard (t = 0 included)."""
        T = self.horizon
        if len(guard_paths) != self.team_size:
            raise GameError(f"need one path per guard ({self.team_size}), got {len(guard_paths)}")
        if len(agent_path) != T + 1 or any(len(p) != T + 1 for p in guard_paths):
            raise GameError(f"paths must have T+1 = {T + 1} nodes")
        state = self.initial_state()
        for t in range(1, T + 1):
            for who, move in (("agent", agent_path[t]), *(
                    (f"guard {i + 1}", guard_paths[i][t]) for i in self.turn_order)):
                if move not in self.legal_moves(state):
                    raise GameError(f"{who} move to {move} is not legal at t = {state.t}")
                state = self.apply(state, move)
        return self.returns(state), state.detections


#: Most joint (agent, guards) positions the team's hide-and-seek tables cover per level.
MAX_JOINT_ENTRIES = 4_000_000


class JointEvasion:
    """The pure hide-and-seek game of the agent against the whole team (the agent minimises
    detections, the team maximises them), solved by value iteration over joint positions
    within the players' reach: ``agent_first[k]`` (agent to move, k steps to go) and
    ``phase[k][i]`` (the agent has moved, guards 0..i-1 have moved, guard i moves next), each
    a flat ``bytes`` table indexed by :meth:`index`. The maximum over the team's joint move is
    taken one guard (one array axis) at a time: the nested maximum. Exact values: the team can
    force that many detections against any agent play, and the agent can hold them to it.
    """

    def __init__(self, nodes: list[int], n: int, agent_first: list[bytes],
                 phase: list[list[bytes]]) -> None:
        self.loc = [-1] * n
        for i, v in enumerate(nodes):
            self.loc[v] = i
        self.size = len(nodes)
        self.agent_first, self.phase = agent_first, phase

    @classmethod
    def build(cls, game: TeamGame) -> JointEvasion | None:
        """None when the joint positions (the union of every player's reach, to the power
        k + 1) exceed :data:`MAX_JOINT_ENTRIES` or the horizon a byte per entry holds."""
        T, k = game.horizon, game.team_size
        reach = set(game.balls[T][game.agent_start]) | game.guards_reach()
        nodes = sorted(reach)
        m = len(nodes)
        if m ** (k + 1) > MAX_JOINT_ENTRIES or T > 120:  # (one byte per entry)
            return None
        where = {v: i for i, v in enumerate(nodes)}
        rows = [[where.get(w, i) for w in game.moves[v]] for i, v in enumerate(nodes)]
        width = max(len(r) for r in rows)
        pad = np.array([r + [r[0]] * (width - len(r)) for r in rows], dtype=np.int64)
        seen = np.zeros((m,) * (k + 1), dtype=np.int8)
        for i, c in enumerate(game.guard_kinds):
            shape = [1] * (k + 1)
            shape[0], shape[1 + i] = m, m
            det = game.kind_detect_matrix[c][np.ix_(nodes, nodes)].T  # [agent][guard]
            seen |= det.astype(np.int8).reshape(shape)
        level = np.zeros((m,) * (k + 1), dtype=np.int8)
        agent_first, phase = [level.tobytes()], [[level.tobytes()] * k]
        for _ in range(T):
            total = seen + level  # every guard has moved: the step's detection and the rest
            phases = [b""] * k
            for i in range(k - 1, -1, -1):  # the last guard's sub-move first
                total = total.take(pad, axis=1 + i).max(axis=2 + i)
                phases[i] = total.tobytes()
            level = total.take(pad, axis=0).min(axis=1)
            agent_first.append(level.tobytes())
            phase.append(phases)
        return cls(nodes, game.n, agent_first, phase)

    def index(self, a: int, guards: Sequence[int]) -> int:
        """The flat index of (agent on a, the guards on ``guards``)."""
        loc, m = self.loc, self.size
        out = loc[a]
        for g in guards:
            out = out * m + loc[g]
        return out
