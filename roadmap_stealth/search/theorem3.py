"""The paper's Theorem 3 ("pruning on history") read literally, to show it is unsound.

Not a solver: :func:`literal_theorem3_value` runs the full minimax tree but drops every MAX-level
node B (agent to move, 0 < t2 < T) for which an earlier-created MAX-level node A at 0 < t1 < t2
has the same agent and guard positions, a seen region containing B's (``reading="statement"``:
S^A ⊇ S^B, as printed in the theorem; ``reading="proof"``: S^A ⊆ S^B, as its proof says) and
``R^A > R^B + (t2 - t1) * P`` (R = reward so far minus penalties so far). A MIN node whose
children are all dropped is dropped as well. docs/pruning.md explains why this changes values.
The sound replacement is the ``history`` rule of :mod:`roadmap_stealth.search.minimax`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..errors import SolverError

if TYPE_CHECKING:
    from ..game.protocol import GameProtocol


def literal_theorem3_value(
    game: GameProtocol, reading: str = "statement", record: list | None = None
) -> tuple[float, int]:
    """(root value with the literal rule applied, number of nodes it dropped).

    ``record``: if given, each drop is appended as ((t1, R^A), (t2, agent, guard, R^B, path))
    where path is B's (agent, guard) history.
    """
    if reading not in ("statement", "proof"):
        raise SolverError(f"unknown reading {reading!r}; choose statement or proof")
    reward, P, T = game.reward, game.penalty, game.horizon
    seen_bits = getattr(reward, "seen_bits", None)
    if seen_bits is None:
        raise SolverError("the literal Theorem 3 needs the exploration reward (seen sets)")
    earlier: dict[tuple[int, int], list[tuple[int, int, float]]] = {}
    dropped = 0

    def prunable(t2: int, a: int, g: int, bits: int, r: float) -> tuple[int, float] | None:
        for t1, bits_a, r_a in earlier.get((a, g), ()):
            if t1 >= t2:
                continue
            contains = (bits & ~bits_a) == 0 if reading == "statement" else (bits_a & ~bits) == 0
            if contains and r_a > r + (t2 - t1) * P:
                return t1, r_a
        return None

    def visit(state, path) -> float | None:
        nonlocal dropped
        if game.is_terminal(state):
            return game.returns(state)
        maximise = game.current_player(state) == 0
        if maximise and 0 < state.t < T:
            bits = seen_bits(state.token)
            r = game.returns(state)
            why = prunable(state.t, state.agent, state.guard, bits, r)
            if why is not None:
                dropped += 1
                if record is not None:
                    record.append((why, (state.t, state.agent, state.guard, r, path)))
                return None
            earlier.setdefault((state.agent, state.guard), []).append((state.t, bits, r))
        values = [v for m in game.legal_moves(state)
                  if (v := visit(game.apply(state, m), (*path, m))) is not None]
        if not values:
            return None
        return max(values) if maximise else min(values)

    value = visit(game.initial_state(), ())
    return (-math.inf if value is None else value), dropped
