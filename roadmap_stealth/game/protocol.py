"""The game interface the solvers rely on, written down as a structural type.

:class:`~roadmap_stealth.game.core.StealthGame` implements it; so can any other game (a solver
never looks at geometry). The hot loops read the raw tables (``moves``, ``detect``, ``reward``)
directly; the methods are the OpenSpiel-like interface the slower paths and tests use.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any, Protocol, runtime_checkable

from .core import State
from .rewards import RewardModel


@runtime_checkable
class GameProtocol(Protocol):
    """What :mod:`roadmap_stealth.search` needs from a game (see the package docstring)."""

    n: int
    horizon: int
    penalty: float
    agent_start: int
    guard_start: int
    node_ids: list[Hashable]
    moves: tuple[tuple[int, ...], ...]
    detect: Sequence[Sequence[int]]
    reward: RewardModel
    positions: list[tuple[float, float] | None]
    balls: Sequence[Sequence[Sequence[int]]]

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

    def with_starts(self, agent: Any = None, guard: Any = None, *, visited: Any = None,
                    horizon: int | None = None) -> GameProtocol: ...
