"""The game interface the solvers rely on, written down as a structural type.

:class:`~roadmap_stealth.game.core.StealthGame` implements it; so can any other game (a solver
never looks at geometry). The hot loops read the raw tables (``moves``, ``detect``, ``reward``)
directly; the methods are the OpenSpiel-like interface the slower paths and tests use. The
protocol names every attribute and method that :mod:`roadmap_stealth.search`,
:mod:`roadmap_stealth.online` and :mod:`roadmap_stealth.sweeps` use on a game (a test scans
those modules for uses it does not declare): the tables, the play interface, the seen-area
read-outs a result reports, and the sharing :meth:`with_starts` relies on.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any, Protocol, runtime_checkable

from .arrangement import Arrangement
from .core import BuildInfo, State, VisibilityCover
from .rewards import RewardModel


@runtime_checkable
class GameProtocol(Protocol):
    """What the solvers, missions and sweeps need from a game (see the package docstring)."""

    # --- the tables the hot loops read
    n: int
    horizon: int
    penalty: float
    agent_start: int
    guard_start: int
    #: guards on the guard side, and their starts in team order (docs/semantics.md "Several
    #: guards"); a team game (:class:`~.team.TeamGame`) has no ``guard_start`` or ``detect``
    team_size: int
    guard_starts: tuple[int, ...]
    #: whether some guard follows a behaviour (chance nodes; :mod:`.behaviours`); solvers
    #: read it with ``getattr(game, "has_chance", False)``
    has_chance: bool
    #: each guard's behaviour, or None when every guard is an adversary (the plain game)
    behaviours: tuple | None
    #: the order of the guards' sub-moves within a step (team order; behaving guards first)
    turn_order: tuple[int, ...]
    #: previously visited nodes (their visibility counts as seen)
    visited: tuple[int, ...]
    node_ids: list[Hashable]
    moves: tuple[tuple[int, ...], ...]
    detect: Sequence[Sequence[int]]
    #: the same detections as an n x n boolean array (vectorised tables)
    detect_matrix: Any
    reward: RewardModel
    positions: list[tuple[float, float] | None]
    balls: Sequence[Sequence[Sequence[int]]]
    #: nodes the agent can reach within the horizon
    agent_reachable: list[int]
    #: per-graph tables shared with every :meth:`with_starts` game (solvers cache theirs here)
    shared: dict
    # --- geometry, for missions and read-outs (None when the game has none)
    graph: Any
    polygons: Sequence[Any] | None
    arrangement: Arrangement | None
    cover: VisibilityCover | None
    area_model: str | None
    build_info: BuildInfo | None

    def initial_token(self) -> Hashable: ...

    def initial_state(self) -> State: ...

    def legal_moves(self, state: State) -> tuple[int, ...]: ...

    def apply(self, state: State, move: int) -> State: ...

    def is_terminal(self, state: State) -> bool: ...

    def current_player(self, state: State) -> int: ...

    def returns(self, state: State) -> float: ...

    def steps_left(self, state: State) -> int: ...

    def bounds(self, state: State, tight: bool = True,
               evasion: bool = True) -> tuple[float, float]: ...

    def forced_detections(self, k: int, a: int, g: int, turn: int) -> int: ...

    def evasion_tables(self, levels: int | None = None,
                       stop: Any = None) -> tuple[list, list] | None: ...

    def play_value(self, agent_path: Sequence[int],
                   guard_path: Sequence[int]) -> tuple[float, int]: ...

    def seen_area(self, agent_path: Sequence[int]) -> float | None: ...

    def area_error_bound(self, agent_path: Sequence[int]) -> float | None: ...

    def with_starts(self, agent: Any = None, guard: Any = None, *, visited: Any = None,
                    horizon: int | None = None) -> GameProtocol: ...


@runtime_checkable
class TeamGameProtocol(Protocol):
    """What team-aware code reads on a game against several guards (:class:`~.team.TeamGame`;
    docs/semantics.md "Several guards") besides :class:`GameProtocol`'s members (all but the
    one-guard ``guard_start``, ``detect`` and ``detect_matrix``): each guard's detections
    by its kind (equal kinds: interchangeable guards), the team's detection of a step and the
    one-guard hide-and-seek tables of each kind."""

    #: ``guard_detect[i][g][a]``: guard i's detection rows (shared objects for equal kinds)
    guard_detect: tuple[Sequence[Sequence[int]], ...]
    #: ``guard_kinds[i]``: the kind (distinct table) of guard i
    guard_kinds: tuple[int, ...]
    #: ``kind_detect[c]``, ``kind_detect_matrix[c]``: each distinct table, as rows and array
    kind_detect: tuple[Sequence[Sequence[int]], ...]
    kind_detect_matrix: tuple[Any, ...]

    def detected(self, a: int, guards: Sequence[int]) -> int: ...

    def mover(self, state: State) -> int | None: ...

    def kind_evasion_tables(self, kind: int, levels: int | None = None,
                            stop: Any = None) -> tuple[list, list] | None: ...

    def guards_reach(self, horizon: int | None = None) -> set[int]: ...
