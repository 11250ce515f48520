"""What the exact solvers need to read a game against a team of guards (docs/semantics.md
"Several guards"): each guard's detection rows, principal variations as per-step joint moves,
and the team's best response to a fixed agent path (the proven value of an open-loop path, as
:func:`~.base.guard_best_response` is for one guard).

A team game's principal variation lists sub-moves in play order: per step the agent's move,
then guard 1's, guard 2's, ... guard k's (k + 1 entries per step).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Most joint guard positions (over the guards' reachable nodes) the team's best response
#: tabulates; beyond it a fixed path is only credited with "detected at every step".
MAX_JOINT_POSITIONS = 4_000_000


def detection_rows(game: Any) -> tuple[Any, ...]:
    """``rows[i][g][a]``: guard i on g detects an agent on a (one entry for one guard)."""
    return tuple(game.guard_detect) if game.team_size > 1 else (game.detect,)


def split_pv(game: Any, pv: Sequence[int]) -> tuple[list[int], list[list[int]]]:
    """The agent's path and every guard's path (node indices, T+1 or fewer nodes each, t = 0
    included) of a principal variation in play order."""
    step = game.team_size + 1
    agent = [game.agent_start, *pv[0::step]]
    guards = [[start, *pv[1 + i::step]] for i, start in enumerate(game.guard_starts)]
    return agent, guards


def joint_pv(agent_path: Sequence[int], guard_paths: Sequence[Sequence[int]]) -> tuple[int, ...]:
    """The play-order principal variation of an agent path and the guards' paths."""
    steps = zip(agent_path[1:], *(p[1:] for p in guard_paths), strict=True)
    return tuple(x for step in steps for x in step)


def team_best_response(game: Any, agent_path: Sequence[int]) -> tuple[int, list[list[int]]]:
    """Most detections the team can score against a fixed agent path, and the guards' paths
    doing it. When the joint positions do not fit in :data:`MAX_JOINT_POSITIONS` every step is
    counted detected (a proven bound, not a play) and the paths are only a legal walk.

    Backward dynamic programme over joint positions within each guard's reach:
    ``D_t(g_1..g_k) = max over joint moves of [seen + D_{t+1}]``; the maximum over the product of
    the guards' moves is taken one guard (one array axis) at a time."""
    T = len(agent_path) - 1
    reach = [sorted(game.balls[T][g]) for g in game.guard_starts]
    if int(np.prod([len(r) for r in reach], dtype=object)) > MAX_JOINT_POSITIONS:
        walks = [[g] for g in game.guard_starts]
        for _ in range(T):
            for walk in walks:
                walk.append(game.moves[walk[-1]][0])
        return T, walks
    local = [{v: j for j, v in enumerate(r)} for r in reach]
    pads = []
    for r, where in zip(reach, local, strict=True):
        rows = [[where.get(w, j) for w in game.moves[v]] for j, v in enumerate(r)]
        width = max(len(m) for m in rows)
        pads.append(np.array([m + [m[0]] * (width - len(m)) for m in rows], dtype=np.int64))
    detects = detection_rows(game)
    future = np.zeros([len(r) for r in reach], dtype=np.int32)
    tables = [future]
    for t in range(T, 0, -1):
        a = agent_path[t]
        seen = np.zeros(future.shape, dtype=bool)
        for i, (rows, r) in enumerate(zip(detects, reach, strict=True)):
            shape = [1] * len(reach)
            shape[i] = len(r)
            seen = seen | np.array([rows[g][a] for g in r], dtype=bool).reshape(shape)
        total = future + seen
        for i, pad in enumerate(pads):
            total = total.take(pad, axis=i).max(axis=i + 1)
        future = total
        tables.append(future)
    tables.reverse()  # tables[t]: detections still to come from the joint position at time t
    paths = [[g] for g in game.guard_starts]
    for t in range(1, T + 1):
        a = agent_path[t]
        best, best_joint = -1, None
        for joint in itertools.product(*(game.moves[p[-1]] for p in paths)):
            spot = tuple(where[g] for where, g in zip(local, joint, strict=True))
            hit = any(rows[g][a] for rows, g in zip(detects, joint, strict=True))
            score = hit + int(tables[t][spot])
            if score > best:
                best, best_joint = score, joint
        for path, g in zip(paths, best_joint, strict=True):
            path.append(g)
    start = tuple(where[g] for where, g in zip(local, game.guard_starts, strict=True))
    return int(tables[0][start]), paths
