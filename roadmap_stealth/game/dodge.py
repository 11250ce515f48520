"""How few detections the agent can hold one behaving guard to, in expectation (docs/pruning.md
"Chance nodes", rule ``dodge``).

A guard that follows a behaviour without chasing moves independently of the agent, by a Markov
chain over its *states* (node, memory). The fewest detections any agent strategy can expect
from that guard alone over the last ``m`` steps is a small dynamic programme over (agent node,
guard state), the agent moving first each step, knowing the guard's state:

    LB_m(a, s) = min over a' in moves(a) of  E_{s' | s} [ D(s', a') + w(s', a') LB_{m-1}(a', s') ]

with ``LB_0 = 0`` and ``w = 1``. An *alert* guard follows the same chain until it first detects
the agent, so the same programme with ``w = 1 - D`` (the future counts only while undetected)
gives the least probability of being detected by it at least once: a lower bound on its
expected detections too. Every other guard only adds detections (a step counts one at most),
so each guard's table bounds the whole team's expected detections from below.

The tables cover the agent's nodes within ``horizon`` hops of its start and the guard's states
reachable within ``horizon`` steps of its start; anything outside counts 0 (a smaller minimum,
still a lower bound). They are built with sparse transition matrices, one (states x agent
nodes) array per remaining step count.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .core import hop_distances

#: the largest (guard states x agent nodes x steps) table built (8 bytes an entry)
MAX_DODGE_ENTRIES = 4_000_000


class DodgeTable:
    """``LB_m`` and its one-move expectation for behaving guard ``i`` of ``game`` (see the
    module docstring), from the game's starts and horizon; None from :meth:`build` when the
    tables would exceed :data:`MAX_DODGE_ENTRIES`."""

    def __init__(self, agent_index: dict[int, int], state_index: dict[tuple, int],
                 floor: list[np.ndarray], ahead: list[np.ndarray], alert: bool) -> None:
        #: agent node -> column; guard state (node, memory) -> row
        self.agent_index, self.state_index = agent_index, state_index
        #: ``floor[m][s, a]``: LB_m with the agent to move; ``ahead[m][s, a]``: the expected
        #: future part E[w LB_{m-1}] over the guard's next move, the agent already on a
        self.floor, self.ahead, self.alert = floor, ahead, alert

    @classmethod
    def build(cls, game: Any, i: int) -> DodgeTable | None:
        horizon = game.horizon
        hops = hop_distances(game.moves, game.agent_start)
        agents = sorted(v for v, d in hops.items() if d <= horizon)
        states = _chain_states(game, i, horizon)
        if len(states) * len(agents) * (horizon + 1) > MAX_DODGE_ENTRIES:
            return None
        agent_index = {v: c for c, v in enumerate(agents)}
        state_index = {s: r for r, s in enumerate(states)}
        n_s, n_a = len(states), len(agents)
        rows, cols, probs = [], [], []
        for r, (node, memory) in enumerate(states):
            candidates, after = game.intent(i, node, memory)
            for x in candidates:
                c = state_index.get((x, after))
                if c is not None:  # beyond the horizon's reach: counts 0
                    rows.append(r)
                    cols.append(c)
                    probs.append(1.0 / len(candidates))
        from scipy import sparse  # start-up cost: every command imports the behaviour game

        move = sparse.csr_matrix((probs, (rows, cols)), shape=(n_s, n_s))
        matrix = game.kind_detect_matrix[game.guard_kinds[i]]
        nodes = np.fromiter((node for node, _ in states), dtype=np.intp, count=n_s)
        seen = matrix[np.ix_(nodes, np.asarray(agents, dtype=np.intp))].astype(float)
        alert = bool(game.alert[i])
        keep = 1.0 - seen if alert else np.ones_like(seen)
        step_seen = move @ seen  # E_{s'|s} D(s', a)
        # the agent's moves as columns, n_a (an all-zero column) for a move outside the table
        width = max(len(game.moves[v]) for v in agents)
        targets = np.full((n_a, width), n_a, dtype=np.intp)
        for c, v in enumerate(agents):
            for k, x in enumerate(game.moves[v]):
                targets[c, k] = agent_index.get(x, n_a)
            targets[c, len(game.moves[v]):] = targets[c, 0]
        zeros = np.zeros((n_s, n_a))
        floor, ahead = [zeros], [zeros]
        for _ in range(horizon):
            future = move @ (keep * floor[-1])
            total = np.hstack([step_seen + future, np.zeros((n_s, 1))])
            floor.append(total[:, targets].min(axis=2))
            ahead.append(future)
        return cls(agent_index, state_index, floor, ahead, alert)

    def at_turn(self, m: int, a: int, state: tuple) -> float:
        """LB_m with the agent on ``a`` to move and the guard in ``state`` (0 outside)."""
        c, r = self.agent_index.get(a), self.state_index.get(state)
        if c is None or r is None or m <= 0:
            return 0.0
        return float(self.floor[min(m, len(self.floor) - 1)][r, c])

    def future(self, m: int, a: int, state: tuple, moved: bool, seen: bool) -> float:
        """The expected detections after the step under way (of ``m`` steps left, this one
        included), the agent on ``a``: over the guard's next move from ``state``, or, once it
        has ``moved`` into ``state``, from there (an alert guard that has ``seen`` the agent
        this step: 0)."""
        c, r = self.agent_index.get(a), self.state_index.get(state)
        if c is None or r is None or m <= 1:
            return 0.0
        m = min(m, len(self.floor) - 1)
        if not moved:
            return float(self.ahead[m][r, c])
        if seen and self.alert:
            return 0.0
        return float(self.floor[m - 1][r, c])


def _chain_states(game: Any, i: int, horizon: int) -> list[tuple]:
    """Guard i's states (node, memory) reachable within ``horizon`` steps of its start along
    its behaviour, without a chase (a chase target in the start memory is dropped)."""
    index, _ = game.start_memory[i]
    start = (game.guard_starts[i], (index, -1))
    seen = {start}
    frontier = [start]
    for _ in range(horizon):
        nxt = []
        for node, memory in frontier:
            candidates, after = game.intent(i, node, memory)
            for x in candidates:
                s = (x, after)
                if s not in seen:
                    seen.add(s)
                    nxt.append(s)
        frontier = nxt
    return sorted(seen)
