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


def team_beam_strategy(game: Any, width: int = 100, finalists: int = 8,
                       stop: Any = None) -> tuple[float, tuple[int, ...]] | None:
    """The best open-loop agent path a beam search finds against a team, as (value, principal
    variation in play order) with the team's exact best response (:func:`team_best_response`);
    None if ``stop`` says yes (asked once per step) first.

    Prefixes are scored by their reward minus P times the most detections any one guard alone
    scores against them (each guard's best response carried as a vector over its reachable
    nodes; the team scores at least that); the ``finalists`` best full paths are then scored
    exactly. The scores only choose the path: the value claimed is the chosen path's exact
    open-loop value, a proven lower bound on the game's (docs/pruning.md, rule ``beam``)."""
    reward, penalty, T = game.reward, game.penalty, game.horizon
    vectors = []
    for rows, start in zip(detection_rows(game), game.guard_starts, strict=True):
        nodes = sorted(game.balls[T][start])
        where = {g: i for i, g in enumerate(nodes)}
        sources: list[list[int]] = [[] for _ in nodes]
        for g in nodes:
            for g2 in game.moves[g]:
                if g2 in where:
                    sources[where[g2]].append(where[g])
        span = max(len(s) for s in sources)
        pad = np.array([s + [s[0]] * (span - len(s)) for s in sources], dtype=np.int64)
        seen = np.array([[rows[g][a] for a in range(game.n)] for g in nodes], dtype=np.int64)
        first = np.full(len(nodes), -(1 << 30), dtype=np.int64)
        first[where[start]] = 0
        vectors.append((pad, seen, first))
    token = game.initial_token()
    layer = [(reward.value(token), game.agent_start, token,
              tuple(v[2] for v in vectors), (game.agent_start,))]
    for _ in range(T):
        if stop is not None and stop():
            return None
        extended: dict = {}
        for _, a, token, detected, path in layer:
            before = [d[pad].max(axis=1) for d, (pad, _, _) in zip(detected, vectors,
                                                                   strict=True)]
            for a2 in game.moves[a]:
                token2 = reward.advance(token, a2)
                after = tuple(b + seen[:, a2] for b, (_, seen, _) in zip(before, vectors,
                                                                         strict=True))
                score = reward.value(token2) - penalty * max(int(x.max()) for x in after)
                old = extended.get((a2, token2))
                if old is None or score > old[0]:
                    extended[a2, token2] = (score, a2, token2, after, (*path, a2))
        layer = sorted(extended.values(), key=lambda entry: entry[0], reverse=True)[:width]
    best = None
    for _, _, token, _, path in layer[:finalists]:
        detections, guards = team_best_response(game, list(path))
        value = reward.value(token) - penalty * detections
        if best is None or value > best[0]:
            best = (value, joint_pv(path, guards))
    return best
