"""The stealth game as an OpenSpiel game, so OpenSpiel's algorithms run on it unchanged.

``as_openspiel(game)`` wraps a :class:`~roadmap_stealth.game.StealthGame` as a ``pyspiel.Game``
(a Python game: sequential, deterministic, perfect information, zero sum, terminal rewards).
Actions are node ids: the agent (player 0) chooses the node it moves to, then the guard
(player 1); player 0's return is the game value, player 1's its negation. Against a team of k
guards (a :class:`~roadmap_stealth.game.team.TeamGame`) player 1 is the whole team and moves k
times in a row, once per guard in team order (the game's own sub-moves, docs/semantics.md
"Several guards"), so OpenSpiel's two-player algorithms (minimax, alpha-beta, MCTS) solve the
team game unchanged. Games with chance nodes (guards with behaviours) are refused. OpenSpiel is an
optional dependency (``pip install open_spiel``); importing this module without it raises
:class:`~roadmap_stealth.errors.SolverError` from :func:`as_openspiel`.

Used by ``scripts/bench_mcts.py`` to run OpenSpiel's ``MCTSBot`` on exactly our game.
"""

from __future__ import annotations

from typing import Any

from .errors import SolverError
from .game import AGENT

_REGISTERED: dict[str, Any] = {}
#: key -> (StealthGame, its OpenSpiel wrapper). OpenSpiel clones a Python state by pickling it
#: and reloading its game by name and parameters, so the state carries only a key and a tuple.
_GAMES: dict[int, list] = {}


def _pyspiel() -> Any:
    try:
        import pyspiel
    except ImportError:  # pragma: no cover - depends on the installation
        raise SolverError("OpenSpiel is not installed (pip install open_spiel)") from None
    return pyspiel


def as_openspiel(game: Any) -> Any:
    """A ``pyspiel.Game`` playing ``game`` (the same object: no copy of its tables)."""
    if getattr(game, "has_chance", False):
        raise SolverError("the OpenSpiel adapter plays deterministic games only; this game "
                          "has guards with behaviours (chance nodes)")
    pyspiel = _pyspiel()
    if "classes" not in _REGISTERED:
        _REGISTERED["classes"] = _make_classes(pyspiel)
    game_cls, _ = _REGISTERED["classes"]
    for entry in _GAMES.values():
        if entry[0] is game:
            return entry[1]
    key = len(_GAMES) + 1  # a small int: OpenSpiel parameters are C ints
    _GAMES[key] = [game, None]
    _GAMES[key][1] = game_cls({"key": key})
    return _GAMES[key][1]


def _make_classes(pyspiel: Any) -> tuple[type, type]:
    game_type = pyspiel.GameType(
        short_name="python_roadmap_stealth",
        long_name="Python roadmap_stealth reconnaissance game",
        dynamics=pyspiel.GameType.Dynamics.SEQUENTIAL,
        chance_mode=pyspiel.GameType.ChanceMode.DETERMINISTIC,
        information=pyspiel.GameType.Information.PERFECT_INFORMATION,
        utility=pyspiel.GameType.Utility.ZERO_SUM,
        reward_model=pyspiel.GameType.RewardModel.TERMINAL,
        max_num_players=2,
        min_num_players=2,
        provides_information_state_string=True,
        provides_information_state_tensor=False,
        provides_observation_string=True,
        provides_observation_tensor=False,
        parameter_specification={"key": 0},
    )

    class StealthOpenSpielGame(pyspiel.Game):
        """OpenSpiel view of one :class:`StealthGame`."""

        def __init__(self, params: dict | None = None) -> None:
            key = int((params or {}).get("key", 0))
            if key not in _GAMES:
                raise SolverError(f"no stealth game registered under key {key}")
            stealth = _GAMES[key][0]
            lo, hi = stealth.bounds(stealth.initial_state(), tight=False, evasion=False)
            info = pyspiel.GameInfo(
                num_distinct_actions=stealth.n,
                max_chance_outcomes=0,
                num_players=2,
                min_utility=float(min(lo, -hi)),
                max_utility=float(max(hi, -lo)),
                utility_sum=0.0,
                max_game_length=(1 + stealth.team_size) * stealth.horizon,
            )
            super().__init__(game_type, info, {"key": key})
            self.key = key

        def new_initial_state(self) -> Any:
            return StealthOpenSpielState(self, self.key)

        def make_py_observer(self, iig_obs_type=None, params=None) -> Any:
            return _Observer()

    class StealthOpenSpielState(pyspiel.State):
        """A game state; cloning copies only the small immutable state tuple."""

        def __init__(self, os_game: Any, key: int) -> None:
            super().__init__(os_game)
            self._key = key
            self._state = _GAMES[key][0].initial_state()

        @property
        def _stealth(self) -> Any:
            return _GAMES[self._key][0]

        def current_player(self) -> int:
            if self._stealth.is_terminal(self._state):
                return pyspiel.PlayerId.TERMINAL
            return 0 if self._state.turn == AGENT else 1

        def _legal_actions(self, player: int) -> list[int]:
            return sorted(self._stealth.legal_moves(self._state))

        def _apply_action(self, action: int) -> None:
            self._state = self._stealth.apply(self._state, int(action))

        def _action_to_string(self, player: int, action: int) -> str:
            if player == 0:
                return f"agent->{action}"
            mover = self._stealth.mover(self._state) if self._stealth.team_size > 1 else None
            return f"guard->{action}" if mover is None else f"guard {mover + 1}->{action}"

        def is_terminal(self) -> bool:
            return self._stealth.is_terminal(self._state)

        def returns(self) -> list[float]:
            if not self.is_terminal():
                return [0.0, 0.0]
            v = float(self._stealth.returns(self._state))
            return [v, -v]

        def __str__(self) -> str:
            s = self._state
            # the reward token (seen set) is part of the state: without it, states with
            # different returns would share one information-state string
            return (f"t={s.t} turn={s.turn} agent={s.agent} guard={s.guard} "
                    f"det={s.detections} tok={s.token}")

    class _Observer:
        def __init__(self) -> None:
            self.tensor = None
            self.dict: dict = {}

        def set_from(self, state: Any, player: int) -> None:
            pass

        def string_from(self, state: Any, player: int) -> str:
            return str(state)

    pyspiel.register_game(game_type, StealthOpenSpielGame)
    return StealthOpenSpielGame, StealthOpenSpielState
