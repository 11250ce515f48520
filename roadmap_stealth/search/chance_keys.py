"""Transposition keys of expectimax over games with guard behaviours (docs/pruning.md "Chance
nodes", "Transpositions over guard states").

A key is ``(t, turn, agent, guards, token, memories)``: the state without its detections so far,
with two merges that keep the future value:

* a behaving guard that has not moved yet in the step under way keys on the memory it acts on
  (:meth:`~roadmap_stealth.game.behaviours.BehaviourGame.intent`'s: a chase whose target it
  stands on dropped, a patroller on its route point already heading for the next);
* with the agent to move, *identical* behaving guards (the same behaviour, route, alert flag
  and detection table) are interchangeable: their (node, memory) pairs are sorted, so states
  that only permute them share one key. A principal line stored under such a key is kept in
  the sorted guards' numbering and renumbered on the way in and out.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..game.behaviours import BehaviourGame
from ..game.core import AGENT, GUARD


class ChanceKeys:
    """``key(state) -> (key, order)``: a state's table key and, when identical guards were
    sorted, ``order`` (slot s of the key holds guard ``order[s]`` of the state; None: as is).
    ``merge_guards`` False keeps every guard in its own slot."""

    def __init__(self, behaviour_game: BehaviourGame, merge_guards: bool = True) -> None:
        game = self.behaviour_game = behaviour_game
        #: the behaving guards whose memory can change before their move: a patroller (its
        #: route point) or an alert guard (its chase); a plain random walker's never does
        self.remembering = tuple(i for i in game.behaving
                                 if game.routes[i] or game.alert[i])
        self.rank = game.rank
        self.turn_order = game.turn_order
        groups: dict[tuple, list[int]] = {}
        for i in game.behaving:
            groups.setdefault((game.guard_kinds[i], game.behaviours[i]), []).append(i)
        #: groups of interchangeable behaving guards (two or more), in team order
        self.groups = tuple(tuple(g) for g in groups.values() if len(g) > 1) if merge_guards \
            else ()

    def key(self, state: tuple) -> tuple[tuple, tuple[int, ...] | None]:
        t, turn, a, g, token, _, memory = state
        if self.remembering:
            intent = self.behaviour_game.intent
            moved = self.rank[turn - GUARD] if turn != AGENT else 0
            memory = list(memory)
            for i in self.remembering:
                if self.rank[i] >= moved:
                    memory[i] = intent(i, g[i], memory[i])[1]
            memory = tuple(memory)
        if turn != AGENT or not self.groups:
            return (t, turn, a, g, token, memory), None
        order = list(range(len(g)))
        for group in self.groups:
            for slot, i in zip(group, sorted(group, key=lambda i: (g[i], memory[i])),
                               strict=True):
                order[slot] = i
        if order == sorted(order):
            return (t, turn, a, g, token, memory), None
        order_t = tuple(order)
        guards = tuple(g[i] for i in order_t)
        memories = tuple(memory[i] for i in order_t)
        return (t, turn, a, guards, token, memories), order_t

    def renumber(self, line: Sequence[int], order: tuple[int, ...], into_key: bool
                 ) -> tuple[int, ...]:
        """``line`` (steps of the agent's move, then the guards' in :attr:`turn_order`) with
        the guards renumbered into the key's slots (``into_key``) or back out of them."""
        step = len(self.turn_order) + 1
        out = list(line)
        for s in range(0, len(line) - step + 1, step):
            moves = dict(zip(self.turn_order, line[s + 1:s + step], strict=True))
            for r, slot in enumerate(self.turn_order):
                # slot ``slot`` of the key is guard ``order[slot]`` of the state
                out[s + 1 + r] = moves[order[slot]] if into_key else moves[_inverse(
                    order, slot)]
        return tuple(out)


def _inverse(order: tuple[int, ...], guard: int) -> int:
    """The key slot holding the state's guard ``guard``."""
    return order.index(guard)
