"""The instances the experiments share: bundled maps, their roadmaps, games, random starts, and
exact first-move values (the reference MCTS is judged against).

Everything is cached per process, so a worker that runs many trials on one map builds the plan,
the graph and the visibility model once.
"""

from __future__ import annotations

from collections.abc import Hashable
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InputError
from ..game import StealthGame, build_game
from ..loaders import bundled_map, load_plan
from ..roadmaps import build_roadmap
from ..search import solve
from ..search.first_moves import first_move_values as values

PAPER_GRID = "paper_25x15.txt"
SMALL_GRID = "grid_10x10.txt"

#: Fixed starts per grid (agent, guard): the solver benchmark's for the paper's grid (agent in the
#: centre, guard in the south-west corner), the same idea on the small grid.
BENCH_STARTS = {PAPER_GRID: ((12.5, 8.5), (0.5, 0.5)), SMALL_GRID: ((5.5, 5.5), (0.5, 0.5))}


def paper_map(size: str) -> str:
    """The paper's 25 x 15 grid, or the 10 x 10 grid for smoke runs (seconds, not minutes)."""
    return SMALL_GRID if size == "smoke" else PAPER_GRID


@lru_cache(maxsize=8)
def plan(name: str) -> Any:
    """The bundled floor plan ``name``."""
    return load_plan(bundled_map(name))


@lru_cache(maxsize=16)
def roadmap(name: str, method: str = "grid", options: tuple[tuple[str, Any], ...] = ()) -> Any:
    """The roadmap of bundled plan ``name`` (``options``: sorted (key, value) pairs)."""
    return build_roadmap(plan(name), method, **dict(options))


@lru_cache(maxsize=256)
def game(name: str, agent: Hashable, guard: Hashable, horizon: int, penalty: float,
         method: str = "grid", options: tuple[tuple[str, Any], ...] = ()) -> StealthGame:
    """The stealth game on a bundled plan; starts are node ids or (x, y) points (snapped)."""
    return build_game(plan(name), roadmap(name, method, options), agent=agent, guard=guard,
                      horizon=horizon, penalty=float(penalty))


def random_start_pairs(name: str, count: int, seed: int, method: str = "grid",
                       options: tuple[tuple[str, Any], ...] = ()) -> list[tuple[int, int]]:
    """``count`` (agent, guard) node pairs, distinct nodes, drawn uniformly with ``seed``."""
    graph = roadmap(name, method, options)
    nodes = sorted(graph.nodes)
    if len(nodes) < 2:
        raise InputError(f"{name}: need at least two nodes for random starts")
    rng = np.random.default_rng(seed)
    pairs = []
    for _ in range(count):
        a, g = rng.choice(len(nodes), size=2, replace=False)
        pairs.append((int(nodes[a]), int(nodes[g])))
    return pairs


@lru_cache(maxsize=256)
def exact(name: str, agent: int, guard: int, horizon: int, penalty: float) -> Any:
    """The exact solution (all sound pruning) of a grid game on a bundled plan."""
    return solve(game(name, agent, guard, horizon, penalty), method="minimax")


def first_move_values(g: StealthGame) -> dict[int, float]:
    """Exact value of each agent first move (game node index -> value), through the T - 1
    sub-games (:func:`roadmap_stealth.search.first_moves.first_move_values`)."""
    if g.arrangement is None:
        raise InputError("first-move values need an exploration game (visibility polygons)")
    return values(g)


def trial_seed(base: int, *keys: Any) -> int:
    """A seed for one trial, derived from the run's base seed and the trial's identity."""
    words = [int(base)] + [k if isinstance(k, int) else int.from_bytes(str(k).encode()[:8], "big")
                           for k in keys]
    return int(np.random.SeedSequence(words).generate_state(1)[0])
