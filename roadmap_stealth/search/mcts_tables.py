"""Per-game tables of the Monte-Carlo search, computed once per game (or once for all the
games that share their tables, ``game.shared``): one-ply detection reach (per guard kind in a
team game) and pick tables."""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np

from ..game.protocol import GameProtocol

#: Widest pick table (see :func:`pick_tables`); beyond it random rollouts draw floats.
PICK_WIDTH_LIMIT = 5040

#: per-game tables of games without shared tables, by table name (weak references to the games)
_BY_GAME: dict[str, weakref.WeakKeyDictionary] = {}


def _per_game(name: str, game: GameProtocol, build: Callable[[GameProtocol], Any]) -> Any:
    """``build(game)``, computed once per game, or once for all the games that share their
    tables (kept in ``game.shared``, see ``StealthGame.with_starts``, under ``name``); games
    without shared tables are cached by a weak reference to the game (not at all when they
    cannot be weakly referenced)."""
    shared = getattr(game, "shared", None)
    if isinstance(shared, dict):
        key = ("mcts_tables", name)
        out = shared.get(key)
        if out is None:
            out = shared[key] = build(game)
        return out
    cache = _BY_GAME.setdefault(name, weakref.WeakKeyDictionary())
    try:
        return cache[game]
    except (KeyError, TypeError):
        pass
    out = build(game)
    try:
        cache[game] = out
    except TypeError:
        pass
    return out


def can_hit(game: GameProtocol) -> list[int]:
    """``can_hit[g]``: bit set of agent nodes some guard move from g detects (one-ply lookahead)."""
    return _per_game("can_hit", game, _build_can_hit)


def _build_can_hit(game: GameProtocol) -> list[int]:
    return _hit_bits(game.detect_matrix, game.moves)


def kind_can_hit(game: GameProtocol, kind: int) -> list[int]:
    """:func:`can_hit` of a team game's guards of ``kind`` (``game.kind_detect_matrix[kind]``),
    computed once per kind for the games sharing their tables."""
    per_kind = _per_game("kind_can_hit", game, _kinds_can_hit)
    out = per_kind.get(kind)
    if out is None:
        out = per_kind[kind] = _hit_bits(game.kind_detect_matrix[kind], game.moves)
    return out


def _kinds_can_hit(game: GameProtocol) -> dict[int, list[int]]:
    return {}  # filled kind by kind


def _hit_bits(matrix: Any, moves: Any) -> list[int]:
    """``out[g]``: the union of the detection rows (as bit sets) of every move from g."""
    packed = np.packbits(np.asarray(matrix, dtype=bool), axis=1, bitorder="little")
    rows = [int.from_bytes(row.tobytes(), "little") for row in packed]
    out = []
    for g in range(len(moves)):
        bits = 0
        for h in moves[g]:
            bits |= rows[h]
        out.append(bits)
    return out


def pick_tables(game: GameProtocol) -> tuple[int, list[tuple[int, ...]]] | None:
    """(L, pick): ``pick[v]`` is ``moves[v]`` repeated to the common length L, the least common
    multiple of the move lists' lengths, so a uniform integer r in [0, L) makes ``pick[v][r]`` a
    uniformly random move (exactly) at the cost of two subscripts. None when L would exceed
    :data:`PICK_WIDTH_LIMIT` (very irregular graphs)."""
    return _per_game("pick", game, _build_pick_tables)


def _build_pick_tables(game: GameProtocol) -> tuple[int, list[tuple[int, ...]]] | None:
    width = math.lcm(*{len(m) for m in game.moves if m})
    if width > PICK_WIDTH_LIMIT:
        return None
    return width, [m * (width // len(m)) if m else m for m in game.moves]
