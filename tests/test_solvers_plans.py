"""Solvers against brute force on real floor plans: random grid maps and PRM roadmaps."""

import networkx as nx
import numpy as np
import pytest
from conftest import close
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import RoadmapStealthError
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders.grid_text import plan_from_array
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import RULES, solve


def _random_plan(seed, rows=3, cols=4):
    rng = np.random.default_rng(seed)
    cells = rng.random((rows, cols)) > 0.2
    cells[0, 0] = True
    return plan_from_array(cells), rng


def _check(game, rng):
    ref = solve(game, "bruteforce")
    ab = solve(game, "alphabeta", order="random", seed=int(rng.integers(1000)))
    mm = solve(game)
    rules = [r for r in RULES if rng.random() < 0.5]
    some = solve(game, prune=rules, policy=False)
    for result in (ab, mm, some):
        assert close(result.value, ref.value), result.prune
        assert close(game.play_value(result.agent_path, result.guard_path)[0], result.value)
    assert ref.nodes >= ab.nodes >= mm.nodes or ab.prune != ("alphabeta",)


def _game(plan, graph, rng, horizon, penalty, **options):
    comp = max(nx.connected_components(graph), key=len)
    nodes = sorted(comp)
    a, g = (nodes[int(i)] for i in rng.integers(len(nodes), size=2))
    return build_game(plan, graph, a, g, horizon, penalty, GameOptions(**options))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6), st.integers(1, 3), st.integers(0, 50), st.booleans())
def test_grid_maps_match_bruteforce(seed, horizon, penalty, stay):
    try:
        plan, rng = _random_plan(seed)
    except RoadmapStealthError:  # e.g. a split grid
        plan = None
    assume(plan is not None)
    graph = build_roadmap(plan, "grid")
    game = _game(plan, graph, rng, horizon, float(penalty), allow_stay=stay,
                 allow_disconnected=True)
    _check(game, rng)


@pytest.mark.filterwarnings("ignore::roadmap_stealth.roadmaps.checks.RoadmapWarning")
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6), st.integers(1, 3), st.integers(0, 50))
def test_prm_roadmaps_match_bruteforce(seed, horizon, penalty):
    try:
        plan, rng = _random_plan(seed, rows=4, cols=5)
        graph = build_roadmap(plan, "prm", samples=9, seed=seed % 1000, k=3)
    except RoadmapStealthError:  # a split grid, or too few samples to join it
        graph = None
    assume(graph is not None)
    ranges = {"guard_range": float(rng.uniform(1, 4))} if rng.random() < 0.5 else {}
    game = _game(plan, graph, rng, horizon, float(penalty), allow_disconnected=True, **ranges)
    _check(game, rng)


@pytest.mark.parametrize("agent_range", [None, 1.5])
def test_sensing_ranges_shrink_what_is_seen(agent_range):
    plan, rng = _random_plan(3, rows=4, cols=6)
    graph = build_roadmap(plan, "grid")
    game = _game(plan, graph, np.random.default_rng(1), 2, 3.0, agent_range=agent_range,
                 allow_disconnected=True)
    full = _game(plan, graph, np.random.default_rng(1), 2, 3.0, allow_disconnected=True)
    assert game.seen_area([game.agent_start]) <= full.seen_area([full.agent_start]) + 1e-12
    _check(game, rng)
