"""The fast paths inside the search tree: pick tables for random rollouts (and the float
fallback), draw reservations of long rollouts, and a root proven before any child is."""

import math
from collections import Counter

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game import State
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import mcts_tables, solve
from roadmap_stealth.search.mcts import MCTSSolver
from roadmap_stealth.search.mcts_options import MCTSOptions
from roadmap_stealth.search.mcts_tree import SearchTree
from roadmap_stealth.testing import exact_values, first_move_values, tree_nodes


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(3, 9), st.integers(0, 6), st.booleans())
def test_pick_tables_make_every_move_exactly_equally_likely(seed, n, extra, stay):
    game = random_graph_game(seed, n=n, horizon=2, extra_edges=extra, allow_stay=stay)
    width, pick = mcts_tables.pick_tables(game)
    for v, moves in enumerate(game.moves):
        assert len(pick[v]) == width
        counts = Counter(pick[v])
        assert set(counts) == set(moves)
        assert set(counts.values()) == {width // len(moves)}


def _interval_violations(game, options, seed, iterations):
    v = exact_values(game)
    tree = SearchTree(game, options, seed)
    for _ in range(iterations):
        tree.iterate()
    bad = [node for node in tree_nodes(tree.root)
           if not node.lower - 1e-9
           <= v(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
           <= node.upper + 1e-9]
    return tree, bad


@pytest.mark.parametrize("preset", ["paper", "uct"])
def test_random_rollouts_fall_back_to_floats_on_irregular_graphs(monkeypatch, preset):
    monkeypatch.setattr(mcts_tables, "PICK_WIDTH_LIMIT", 1)  # every graph is "too irregular"
    for seed in range(5):
        game = random_graph_game(seed, n=6, horizon=3)  # a fresh game: no cached tables
        options = MCTSSolver(game, preset=preset).options
        tree, bad = _interval_violations(game, options, seed, 300)
        assert tree.evaluator.pick is None and tree.rollouts > 0 and not bad
        # the fallback's rollouts are real plays: their values lie within the game's range
        lo, hi = game.bounds(game.initial_state(), tight=False, evasion=False)
        assert lo - 1e-9 <= tree._rollout(tree.root) <= hi + 1e-9


def test_same_seed_same_answer_for_every_preset():
    game = random_graph_game(8, n=6, horizon=4)
    for preset in ("default", "paper", "uct"):
        a = solve(game, "mcts", seed=3, iterations=300, preset=preset)
        b = solve(game, "mcts", seed=3, iterations=300, preset=preset)
        assert (a.value, a.agent_path, a.nodes, a.stats["root_children"]) == (
            b.value, b.agent_path, b.nodes, b.stats["root_children"]), preset


@pytest.mark.parametrize("rollout", ["greedy", "random"])
def test_long_rollouts_reserve_enough_draws(rollout):
    """From a guard node at t = 0 a greedy rollout takes 2 + 5 (T - 1) draws; with the stream
    nearly used up it must refill first, not run off its end."""
    game = random_graph_game(4, n=6, horizon=10)
    tree = SearchTree(game, MCTSOptions(rollout=rollout), 0)
    tree.iterate()
    kid = tree.root.children[0]
    assert kid.t == 0
    for left in range(0, 60):
        tree.streams.uniforms, tree.streams.ui = [0.5] * 256, 256 - left
        tree.streams.ints, tree.streams.ri = [0] * 256, 256 - left
        value = tree._rollout(kid)
        assert math.isfinite(value)


def test_a_root_proven_by_its_bounds_still_gets_a_first_move_reaching_its_value():
    """Goal reward, agent on the goal: the root's static bounds close at once (nothing left to
    gain, the forced detections known), but only hiding well achieves that value."""
    from roadmap_stealth.game.instances import grid_game
    from roadmap_stealth.loaders import bundled_map

    text = bundled_map("grid_10x10.txt").read_text()
    game = grid_game(text, 60, 52, 2, 3.0, reward="goal", goal=60)
    tree = SearchTree(game, MCTSOptions(), 0)
    assert tree.proven(tree.root) and tree.root.children is None  # proven before any search
    firsts, value = first_move_values(game)
    assert len(set(firsts.values())) > 1  # some first moves do not reach the value
    for seed in range(5):
        result = solve(game, "mcts", seed=seed, iterations=1000)
        assert result.optimal and math.isclose(result.value, value, abs_tol=1e-9)
        assert math.isclose(firsts[result.agent_path[1]], value, abs_tol=1e-9)
        assert result.stats["move_proven"]
