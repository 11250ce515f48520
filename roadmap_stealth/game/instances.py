"""Small random games, for tests, benchmarks and examples (every choice takes a seed).

``random_graph_game``: a random connected geometric graph whose "visibility polygons" are random
boxes and whose detection table is random: geometry-free, so solvers are exercised on patterns
no floor plan would produce. ``grid_game``: a real ASCII floor plan with exact visibility.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
from shapely.geometry import box

from .build import GameOptions, build_game
from .core import StealthGame
from .regions import PolygonCover


def random_graph_game(
    seed: int,
    n: int = 7,
    horizon: int = 3,
    penalty: float | None = None,
    extra_edges: int = 3,
    allow_stay: bool = True,
    detect_density: float = 0.3,
) -> StealthGame:
    """A random tree plus ``extra_edges`` chords on ``n`` nodes; boxes as visibility regions."""
    rng = np.random.default_rng(seed)
    graph = nx.Graph()
    for v in range(n):
        graph.add_node(v, pos=(float(rng.uniform(0, 10)), float(rng.uniform(0, 10))))
        if v:
            graph.add_edge(v, int(rng.integers(v)))
    for _ in range(extra_edges):
        u, v = (int(x) for x in rng.integers(n, size=2))
        if u != v:
            graph.add_edge(u, v)
    polys = []
    for _ in range(n):
        x0, x1 = sorted(rng.uniform(0, 10, 2))
        y0, y1 = sorted(rng.uniform(0, 10, 2))
        polys.append(box(x0, y0, x1 + 0.1, y1 + 0.1))
    det = rng.random((n, n)) < detect_density
    det = det | det.T
    if penalty is None:
        penalty = float(rng.integers(0, 51))
    agent, guard = (int(x) for x in rng.integers(n, size=2))
    return StealthGame(graph, det, agent, guard, horizon, penalty,
                       visibility=PolygonCover(polys),
                       allow_stay=allow_stay)


def grid_game(
    text: str, agent, guard, horizon: int, penalty: float, **options
) -> StealthGame:
    """A game on an ASCII grid plan (``#`` blocked), nodes at free-cell centres; ``options``:
    :class:`~roadmap_stealth.game.build.GameOptions` fields."""
    from ..loaders.grid_text import plan_from_ascii
    from ..roadmaps import grid_graph

    plan = plan_from_ascii(text)
    return build_game(plan, grid_graph(plan), agent, guard, horizon, penalty,
                      GameOptions(**options))
