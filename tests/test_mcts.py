"""MCTS against an independent exact reference: sound intervals at every node, exact answers
when it claims them, the solver interface, seeding and budgets."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.game import State
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import Termination, solve
from roadmap_stealth.search.mcts import RULES, MCTSOptions, MCTSSolver
from roadmap_stealth.search.mcts_tree import SearchTree
from roadmap_stealth.testing import exact_values, first_move_values, tree_nodes

TOL = 1e-9


options_strategy = st.builds(
    MCTSOptions,
    c=st.one_of(st.none(), st.floats(0, 50)),
    c_scale=st.floats(0, 1),
    prune=st.frozensets(st.sampled_from(RULES)),
    transpositions=st.booleans(),
    tail=st.integers(0, 2),
    rollout=st.sampled_from(["random", "greedy"]),
    epsilon=st.floats(0, 1),
    order=st.sampled_from(["given", "random"]),
    ordering=st.booleans(),
)


def _game(seed, horizon, stay):
    n = 7 if horizon <= 2 else 6 if horizon == 3 else 5
    return random_graph_game(seed, n=n, horizon=horizon, extra_edges=3 if horizon < 4 else 1,
                             allow_stay=stay)


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.booleans(), options_strategy,
       st.integers(1, 400), st.integers(0, 2**32 - 1))
def test_every_interval_holds_the_exact_value(game_seed, horizon, stay, options, iters, seed):
    game = _game(game_seed, horizon, stay)
    v = exact_values(game)
    tree = SearchTree(game, options, seed)
    for _ in range(iters):
        tree.iterate()
    for node in tree_nodes(tree.root):
        exact = v(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        scale = TOL * max(1.0, abs(exact))
        assert node.lower - scale <= exact <= node.upper + scale, (node.t, node.turn, options)
    if tree.proven(tree.root):
        assert math.isclose(tree.root.lower, v(game.initial_state()), rel_tol=0, abs_tol=1e-7)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.booleans(), st.integers(0, 1000))
def test_default_search_proves_small_games_and_its_answer_is_a_real_play(
        game_seed, horizon, stay, seed):
    game = _game(game_seed, horizon, stay)
    firsts, root_value = first_move_values(game)
    result = solve(game, "mcts", seed=seed, iterations=20_000)
    assert result.optimal  # tiny games are proven long before 20,000 iterations
    assert math.isclose(result.value, root_value, abs_tol=1e-7)
    assert math.isclose(firsts[result.agent_path[1]], root_value, abs_tol=1e-7)
    value, detections = game.play_value(result.agent_path, result.guard_path)
    assert detections == result.detections
    assert len(result.agent_path) == len(result.guard_path) == game.horizon + 1
    assert result.stats["value_lower"] <= result.value <= result.stats["value_upper"] + 1e-9
    assert result.stats["iterations"] <= 20_000
    if horizon >= 2:
        assert set(result.policy) == set(game.moves[result.guard_path[0]])


def test_principal_variation_of_a_proven_tree_is_optimal_for_both_players():
    for seed in range(20):
        game = _game(seed, 3, True)
        result = solve(game, "mcts", seed=seed, iterations=20_000)
        value, _ = game.play_value(result.agent_path, result.guard_path)
        assert math.isclose(value, result.value, abs_tol=1e-7), seed


def test_same_seed_same_answer_and_iterations_budget():
    game = _game(3, 4, True)
    a = solve(game, "mcts", seed=7, iterations=150, preset="uct")
    b = solve(game, "mcts", seed=7, iterations=150, preset="uct")
    assert (a.value, a.agent_path, a.nodes) == (b.value, b.agent_path, b.nodes)
    assert a.stats["iterations"] == 150 and not a.optimal
    assert a.stats["value_lower"] <= a.value <= a.stats["value_upper"]


def test_time_budget_stops_the_search():
    game = _game(11, 4, True)
    solver = MCTSSolver(game, preset="uct", seed=0)
    result = solver.solve(Termination(max_seconds=0.05))
    assert not result.optimal
    assert 0 < result.stats["iterations"] and result.seconds < 2.0


def test_node_budget_stops_the_search():
    game = _game(12, 4, True)
    result = solve(game, "mcts", preset="uct", seed=0, max_nodes=100)
    assert result.nodes < 100 + 64 * 10  # polled every 64 iterations, <= 10 nodes each


def test_paper_preset_is_the_plain_algorithm():
    game = _game(5, 3, True)
    solver = MCTSSolver(game, preset="paper", seed=1, iterations=10)
    assert solver.prune == ("sibling",)
    opts = solver.options
    assert (opts.transpositions, opts.tail, opts.rollout, opts.order, opts.ordering) == (
        False, 0, "random", "random", False)
    result = solver.solve()
    assert result.method == "mcts" and result.prune == ("sibling",)


@pytest.mark.parametrize("kwargs", [
    {"prune": "sibling,bogus"}, {"rollout": "smart"}, {"tail": 5}, {"c": -1.0},
    {"iterations": 0}, {"preset": "fast"}, {"epsilon": 2.0}, {"order": "sorted"},
    {"unknown_option": 1},
])
def test_bad_options_raise_solver_error(kwargs):
    game = _game(1, 2, True)
    with pytest.raises(SolverError):
        solve(game, "mcts", **kwargs)


def test_default_c_scales_with_the_reward_range():
    game = _game(2, 3, True)
    tree = SearchTree(game, MCTSOptions(c_scale=0.5), 0)
    assert math.isclose(tree.c, 0.5 * (tree.root.upper - tree.root.lower))
    assert SearchTree(game, MCTSOptions(c=3.0), 0).c == 3.0


@pytest.mark.parametrize("preset", ["default", "paper", "uct"])
def test_result_is_strict_json(preset):
    import json

    game = _game(4, 3, True)
    data = solve(game, "mcts", preset=preset, iterations=50, seed=0).to_json()
    text = json.dumps(data, allow_nan=False)
    assert json.loads(text)["method"] == "mcts"


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 87), st.integers(0, 87), st.integers(0, 87),
       st.sampled_from([0.0, 3.0, 30.0]), st.integers(1, 3))
def test_goal_reward_games_are_solved_exactly(agent, guard, goal, penalty, horizon):
    """A reward model other than area (the paper's goal mission) goes through the same search."""
    from roadmap_stealth.game.instances import grid_game
    from roadmap_stealth.loaders import bundled_map

    text = bundled_map("grid_10x10.txt").read_text()
    game = grid_game(text, agent, guard, horizon, penalty, reward="goal", goal=goal)
    firsts, value = first_move_values(game)
    result = solve(game, "mcts", seed=agent, iterations=20_000)
    assert result.optimal and math.isclose(result.value, value, abs_tol=1e-9)
    assert math.isclose(firsts[result.agent_path[1]], value, abs_tol=1e-9)
