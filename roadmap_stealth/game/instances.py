"""Small random games, for tests, benchmarks and examples (every choice takes a seed).

``random_graph_game``: a random connected geometric graph whose "visibility polygons" are random
boxes and whose detection table is random: geometry-free, so solvers are exercised on patterns
no floor plan would produce; ``random_team_game`` the same against a team of guards,
``random_behaviour_game`` against guards with behaviours.
``grid_game``: a real ASCII floor plan with exact visibility.
"""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx
import numpy as np
from shapely.geometry import box

from .behaviours import BehaviourGame, make_behaviour
from .build import GameOptions, build_game
from .core import StealthGame
from .regions import PolygonCover
from .team import TeamGame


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
    graph = _random_graph(rng, n, extra_edges)
    polys = _random_boxes(rng, n)
    det = rng.random((n, n)) < detect_density
    det = det | det.T
    if penalty is None:
        penalty = float(rng.integers(0, 51))
    agent, guard = (int(x) for x in rng.integers(n, size=2))
    return StealthGame(graph, det, agent, guard, horizon, penalty,
                       visibility=PolygonCover(polys),
                       allow_stay=allow_stay)


def random_team_game(
    seed: int,
    guards: int = 2,
    n: int = 6,
    horizon: int = 2,
    penalty: float | None = None,
    kinds: int = 1,
    extra_edges: int = 3,
    allow_stay: bool = True,
    detect_density: float = 0.3,
) -> TeamGame:
    """A :func:`random_graph_game`-like game against ``guards`` guards with ``kinds`` distinct
    random detection tables among them (1: every guard alike, interchangeable)."""
    rng = np.random.default_rng(seed)
    graph = _random_graph(rng, n, extra_edges)
    polys = _random_boxes(rng, n)
    tables = []
    for _ in range(min(kinds, guards)):
        det = rng.random((n, n)) < detect_density
        tables.append(det | det.T)
    per_guard = [tables[i % len(tables)] for i in range(guards)]
    if penalty is None:
        penalty = float(rng.integers(0, 51))
    agent = int(rng.integers(n))
    starts = [int(x) for x in rng.integers(n, size=guards)]
    return TeamGame(graph, per_guard, agent, starts, horizon, penalty,
                    visibility=PolygonCover(polys), allow_stay=allow_stay)


def random_behaviour_game(
    seed: int,
    behaviours: Sequence[str] = ("random", "adversary"),
    n: int = 6,
    horizon: int = 2,
    penalty: float | None = None,
    alert: bool | None = None,
    allow_stay: bool = True,
) -> BehaviourGame:
    """A :func:`random_team_game` whose guards follow ``behaviours`` (names: adversary, random,
    patrol; a patrol gets a random route of 1 to 3 nodes); ``alert`` None: drawn per guard."""
    rng = np.random.default_rng(seed)
    team = random_team_game(int(rng.integers(2**31)), guards=len(behaviours), n=n,
                            horizon=horizon, penalty=penalty, kinds=len(behaviours),
                            extra_edges=int(rng.integers(0, 4)), allow_stay=allow_stay)
    chosen = []
    for name in behaviours:
        route = None
        if name == "patrol":
            route = [int(v) for v in rng.integers(n, size=int(rng.integers(1, 4)))]
        loud = bool(rng.integers(2)) if alert is None else alert
        chosen.append(make_behaviour(name, route, alert=loud and name != "adversary"))
    tables = [team.kind_detect_matrix[c] for c in team.guard_kinds]
    return BehaviourGame(team.graph, tables, team.agent_start, team.guard_starts, horizon,
                         team.penalty, behaviours=chosen, visibility=team.cover,
                         allow_stay=allow_stay)


def _random_graph(rng: np.random.Generator, n: int, extra_edges: int) -> nx.Graph:
    """A random tree on n nodes at random positions, plus ``extra_edges`` random chords."""
    graph = nx.Graph()
    for v in range(n):
        graph.add_node(v, pos=(float(rng.uniform(0, 10)), float(rng.uniform(0, 10))))
        if v:
            graph.add_edge(v, int(rng.integers(v)))
    for _ in range(extra_edges):
        u, v = (int(x) for x in rng.integers(n, size=2))
        if u != v:
            graph.add_edge(u, v)
    return graph


def _random_boxes(rng: np.random.Generator, n: int) -> list:
    """n random boxes in [0, 10]^2 standing for visibility polygons."""
    polys = []
    for _ in range(n):
        x0, x1 = sorted(rng.uniform(0, 10, 2))
        y0, y1 = sorted(rng.uniform(0, 10, 2))
        polys.append(box(x0, y0, x1 + 0.1, y1 + 0.1))
    return polys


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
