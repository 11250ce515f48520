"""Subtree reuse between mission steps: a search warm-started from the previous step's tree
keeps sound intervals and exact proofs (independent memoised minimax of the new game), starts
from the old statistics, and missions with reuse stay seeded, legal and consistent."""

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.game import State
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.search.mcts import MCTSOptions, MCTSSolver
from roadmap_stealth.search.mcts_reuse import WARM_START_VISITS
from roadmap_stealth.search.mcts_tree import SearchTree
from roadmap_stealth.testing import exact_values, tree_nodes


def _next_game(game, result):
    """The game of the next mission step after the result's first move and guard reply."""
    a1, g1 = result.agent_path[1], result.guard_path[1]
    return game.with_starts(a1, g1, visited=[*game.visited, game.agent_start])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(2, 4), st.integers(1, 300), st.integers(1, 300),
       st.integers(0, 3), st.booleans())
def test_warm_started_intervals_hold_the_new_games_exact_values(
        game_seed, horizon, first_iters, iters, macro, transpositions):
    game = random_graph_game(game_seed, n=6, horizon=horizon, extra_edges=2)
    options = MCTSOptions(macro=macro, macro_spacing=1, transpositions=transpositions)
    first = MCTSSolver(game, iterations=first_iters, keep_tree=True, macro=macro,
                       macro_spacing=1, transpositions=transpositions).solve()
    nxt = _next_game(game, first)
    v = exact_values(nxt)
    tree = SearchTree(nxt, options, 1, warm_start=first.tree)
    inherited = tree.root.explore_count
    for _ in range(iters):
        tree.iterate()
    assert tree.root.explore_count >= inherited
    for node in tree_nodes(tree.root):
        if node.option >= 0:
            continue  # committed values: tests/test_mcts_macro.py
        exact = v(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        scale = 1e-9 * max(1.0, abs(exact))
        assert node.lower - scale <= exact <= node.upper + scale
    if tree.proven(tree.root):
        assert math.isclose(tree.root.lower, v(nxt.initial_state()), abs_tol=1e-7)
    assert inherited <= WARM_START_VISITS


def test_the_new_root_inherits_the_played_pairs_statistics():
    game = random_graph_game(11, n=9, horizon=6, extra_edges=4)
    first = solve(game, "mcts", seed=0, iterations=3000, keep_tree=True)
    a1, g1 = first.agent_path[1], first.guard_path[1]
    kid = next(k for k in first.tree.root.children if k.agent == a1 and k.option < 0)
    old = next(k for k in kid.children if k.guard == g1)
    assert old.explore_count > 0
    tree = SearchTree(_next_game(game, first), MCTSOptions(), 0, warm_start=first.tree)
    assert tree.root.explore_count == min(old.explore_count, WARM_START_VISITS)
    assert math.isclose(tree.root.total_reward / tree.root.explore_count,
                        old.total_reward / old.explore_count)


def test_warm_start_proves_the_next_game_exactly():
    for seed in range(10):
        game = random_graph_game(seed, n=7, horizon=4)
        first = solve(game, "mcts", seed=seed, iterations=200, keep_tree=True)
        nxt = _next_game(game, first)
        warm = solve(nxt, "mcts", seed=seed, iterations=20_000, warm_start=first.tree)
        assert warm.optimal
        assert math.isclose(warm.value, solve(nxt, "minimax").value, abs_tol=1e-7)


def test_warm_start_must_be_a_search_tree():
    game = random_graph_game(0, n=5, horizon=2)
    with pytest.raises(SolverError, match="warm_start"):
        solve(game, "mcts", iterations=10, warm_start="tree")
    assert solve(game, "mcts", iterations=10).tree is None  # not kept unless asked for


@pytest.fixture(scope="module")
def grid():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


@pytest.mark.parametrize("policy", ["chase", "random"])
def test_missions_with_reuse_are_seeded_legal_and_consistent(grid, policy):
    plan, graph = grid
    kwargs = dict(planner="mcts", planner_options={"iterations": 300, "macro": 2},
                  guard_policy=policy, seed=3, reuse=True)
    runs = [simulate(plan, graph, MissionSpec((0.5, 0.5), (9.5, 9.5), 4, 6, 5.0, **kwargs))
            for _ in range(2)]
    a, b = runs
    assert (a.agent_path, a.guard_path, a.value) == (b.agent_path, b.guard_path, b.value)
    for path in (a.agent_path, a.guard_path):
        for u, w in zip(path, path[1:], strict=False):
            assert u == w or graph.has_edge(u, w)
    assert a.detections == sum(s.detected for s in a.steps)
    assert a.value == pytest.approx(a.area - 5.0 * a.detections)


def test_simulate_reuse_flags(capsys):
    from roadmap_stealth.cli import main

    argv = ["simulate", str(bundled_map("grid_10x10.txt")), "--agent", "0.5,0.5", "--guard",
            "9.5,9.5", "--steps", "2", "-H", "3", "-P", "5", "--guard-policy", "chase",
            "--seed", "1", "--json"]
    assert main([*argv, "--iterations", "200", "--reuse", "--macro"]) == 0
    assert len(json.loads(capsys.readouterr().out)["steps"]) == 2
    assert main([*argv, "--planner", "greedy", "--no-reuse"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--no-reuse" in err[0] and "--planner mcts" in err[0]
