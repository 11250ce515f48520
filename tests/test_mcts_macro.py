"""MCTS with macro-actions against independent exact references: the coarse structure's
invariants, sound intervals at every node (free nodes hold the game's value, committed nodes the
value of the agent that finishes its walk), exact answers when a proof is claimed, legal plays,
seeding. The references are plain memoised minimax sharing no code with the search."""

import functools
import math

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.game import AGENT, GUARD, State
from roadmap_stealth.game.core import hop_distances
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import solve
from roadmap_stealth.search.macro import build_coarse_structure, coarse_structure
from roadmap_stealth.search.mcts import RULES, MCTSOptions, MCTSSolver
from roadmap_stealth.search.mcts_node import COARSE
from roadmap_stealth.search.mcts_tree import SearchTree
from roadmap_stealth.testing import exact_values, first_move_values, tree_nodes

TOL = 1e-9


def committed_values(game, coarse):
    """W(t, turn, a, g, token, w): the minimax value (future detections only) when the agent
    must walk to waypoint index w (the lowest-id shortest path) before it moves freely again;
    w = -1 is the free agent, whose value is the game's (options are walks it could make)."""
    T, P, moves, detect, reward = (game.horizon, game.penalty, game.moves, game.detect,
                                   game.reward)

    @functools.cache
    def w_value(t, turn, a, g, token, w):
        if turn == AGENT and t == T:
            return reward.value(token)
        if turn == AGENT:
            if w >= 0:
                dist = hop_distances(moves, coarse.waypoints[w])
                b = min(m for m in moves[a] if dist.get(m, -1) == dist[a] - 1)
                after = -1 if b == coarse.waypoints[w] else w
                return w_value(t, GUARD, b, g, reward.advance(token, b), after)
            return max(w_value(t, GUARD, b, g, reward.advance(token, b), -1) for b in moves[a])
        nxt = w if t + 1 < T else -1
        return min(w_value(t + 1, AGENT, a, h, token, nxt) - P * detect[h][a] for h in moves[g])

    return w_value


def _game(seed, horizon, stay):
    n = 8 if horizon <= 3 else 6
    return random_graph_game(seed, n=n, horizon=horizon, extra_edges=2, allow_stay=stay)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 40))
def test_coarse_structure_invariants(seed, spacing):
    graph = nx.connected_watts_strogatz_graph(30, 4, 0.3, seed=seed)
    moves = tuple(tuple(sorted(graph[v])) for v in range(30))
    coarse = build_coarse_structure(moves, spacing)
    again = build_coarse_structure(moves, spacing)
    assert coarse.waypoints == again.waypoints  # deterministic
    assert len(set(coarse.waypoints)) == len(coarse.waypoints)
    rooms = coarse.waypoints[:coarse.rooms]
    hops = {w: hop_distances(moves, w) for w in coarse.waypoints}
    for v in range(30):
        d_room = [hops[w][v] for w in rooms]
        assert min(d_room) <= spacing  # every node is near a room
        assert coarse.cluster[v] == d_room.index(min(d_room))
        for i, w in enumerate(coarse.waypoints):
            assert coarse.dist[i][v] == hops[w][v]
            b = coarse.next_hop(i, v)
            assert b == v if v == w else (b in moves[v] and hops[w][b] == hops[w][v] - 1)
    for door in coarse.waypoints[coarse.rooms:]:  # a door touches another room
        assert any(coarse.cluster[w] != coarse.cluster[door] for w in moves[door])
    near = coarse.nearest(0, 3, 4)
    assert len(near) <= 3 and all(2 <= coarse.dist[i][0] <= 4 for i in near)


options_strategy = st.builds(
    MCTSOptions,
    prune=st.frozensets(st.sampled_from(RULES)),
    transpositions=st.booleans(),
    tail=st.integers(0, 2),
    rollout=st.sampled_from(["random", "greedy"]),
    order=st.sampled_from(["given", "random"]),
    ordering=st.booleans(),
    macro=st.integers(1, 4),
    macro_spacing=st.integers(1, 3),
    macro_choice=st.sampled_from(["reveal", "nearest"]),
    macro_fine_steps=st.one_of(st.none(), st.integers(1, 3)),
)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.booleans(), options_strategy,
       st.integers(1, 400), st.integers(0, 2**32 - 1))
def test_every_interval_holds_the_exact_value_with_macro_actions(
        game_seed, horizon, stay, options, iters, seed):
    game = _game(game_seed, horizon, stay)
    free = exact_values(game)
    tree = SearchTree(game, options, seed)
    committed = committed_values(game, tree.coarse)
    for _ in range(iters):
        tree.iterate()
    for node in tree_nodes(tree.root):
        if node.option < 0:
            exact = free(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        else:
            exact = committed(node.t, node.turn, node.agent, node.guard, node.token, node.option)
        scale = TOL * max(1.0, abs(exact))
        assert node.lower - scale <= exact <= node.upper + scale, (node.t, node.turn, options)
    if tree.proven(tree.root):
        assert math.isclose(tree.root.lower, free(game.initial_state()), rel_tol=0, abs_tol=1e-7)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.booleans(), st.integers(0, 1000),
       st.integers(1, 4), st.sampled_from(["reveal", "nearest"]),
       st.one_of(st.none(), st.integers(1, 3)))
def test_macro_search_proves_small_games_and_its_answer_is_a_real_play(
        game_seed, horizon, stay, seed, macro, choice, fine):
    game = _game(game_seed, horizon, stay)
    firsts, root_value = first_move_values(game)
    result = solve(game, "mcts", seed=seed, iterations=20_000, macro=macro, macro_spacing=1,
                   macro_choice=choice, macro_fine_steps=fine)
    assert result.optimal
    assert math.isclose(result.value, root_value, abs_tol=1e-7)
    assert math.isclose(firsts[result.agent_path[1]], root_value, abs_tol=1e-7)
    value, detections = game.play_value(result.agent_path, result.guard_path)
    assert math.isclose(value, result.value, abs_tol=1e-7)  # the principal variation's value
    assert detections == result.detections
    _assert_legal(game, result)


def test_principal_variation_of_proven_macro_trees_plays_to_the_value():
    for seed in range(20):
        game = _game(seed, 3, True)
        result = solve(game, "mcts", seed=seed, iterations=20_000, preset="macro",
                       macro_spacing=1)
        value, _ = game.play_value(result.agent_path, result.guard_path)
        assert result.optimal and math.isclose(value, result.value, abs_tol=1e-7), seed


@pytest.mark.parametrize("macro", [0, 1])
def test_principal_variation_past_nodes_proven_by_bounds_alone(macro):
    # found by the hypothesis test above: the path went through a guard node proven by its
    # bounds (nothing left to see), completed by the greedy playout, not the optimal guard
    game = _game(510510, 4, True)
    result = solve(game, "mcts", seed=0, iterations=20_000, macro=macro, macro_spacing=1)
    value, _ = game.play_value(result.agent_path, result.guard_path)
    assert result.optimal and math.isclose(value, result.value, abs_tol=1e-7)


def _assert_legal(game, result):
    for path in (result.agent_path, result.guard_path):
        assert len(path) == game.horizon + 1
        for u, v in zip(path, path[1:], strict=False):
            assert v in game.moves[u]


@pytest.fixture(scope="module")
def long_grid_game():
    agent, guard = S.random_start_pairs(S.SMALL_GRID, 1, 4)[0]
    return S.game(S.SMALL_GRID, agent, guard, 16, 3.0)


def test_long_horizon_answers_are_legal_and_seeded(long_grid_game):
    game = long_grid_game
    runs = [solve(game, "mcts", seed=s, iterations=300, preset="macro") for s in (5, 5, 6)]
    for r in runs:
        _assert_legal(game, r)
        assert r.stats["value_lower"] - 1e-9 <= r.value <= r.stats["value_upper"] + 1e-9
        assert any(k["option"] is not None for k in r.stats["root_children"])
    a, b, _ = runs
    assert (a.value, a.agent_path, a.guard_path, a.nodes) == (b.value, b.agent_path,
                                                              b.guard_path, b.nodes)


def test_coarse_structure_is_shared_by_games_of_the_same_graph(long_grid_game):
    game = long_grid_game
    moved = game.with_starts(game.node_ids[game.guard_start], game.node_ids[game.agent_start])
    assert coarse_structure(moved, 3) is coarse_structure(game, 3)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.integers(1, 3), st.integers(2, 8))
def test_revealing_options_are_the_walks_that_gain_most_per_hop(game_seed, count, spacing,
                                                                 steps):
    # independent of the search: every waypoint's walk scored by the areas the game reports
    game = random_graph_game(game_seed, n=9, horizon=8, extra_edges=2)
    tree = SearchTree(game, MCTSOptions(macro=count, macro_spacing=spacing), 0)
    coarse = tree.coarse
    for a in range(game.n):
        token = game.reward.advance(game.initial_token(), a)
        expected = []
        for i, w in enumerate(coarse.waypoints):
            hops = nx.shortest_path_length(game.graph, game.node_ids[a], game.node_ids[w]) \
                if nx.has_path(game.graph, game.node_ids[a], game.node_ids[w]) else -1
            if not 2 <= hops <= steps:
                continue
            walk = coarse.path(i, a)
            assert len(walk) == hops and walk[-1] == w
            assert all(v in game.moves[u] for u, v in zip((a, *walk), walk, strict=False))
            seen = token
            for v in walk:
                seen = game.reward.advance(seen, v)
            gain = game.reward.value(seen) - game.reward.value(token)
            if gain > tree.eps:
                expected.append((-gain / hops, hops, i))
        assert tree.macro.options(a, token, steps) == [i for *_, i in sorted(expected)[:count]]


@pytest.mark.parametrize("kwargs", [{"macro": -1}, {"macro": 1.5}, {"macro": True},
                                    {"macro": 2, "macro_spacing": 0},
                                    {"macro": 2, "macro_choice": "farthest"},
                                    {"macro": 2, "macro_fine_steps": 0}])
def test_bad_macro_options_raise_solver_error(kwargs):
    with pytest.raises(SolverError, match="macro"):
        solve(_game(1, 2, True), "mcts", iterations=10, **kwargs)


def test_coarse_nodes_are_refined_and_proofs_stay_exact():
    # variable resolution: free agent nodes from t = 1 on start with their options only; the
    # search adds their moves once the options are exhausted, and every proof is the optimum
    coarse = refined = 0
    for seed in range(12):
        game = _game(seed, 4, True)
        _, root_value = first_move_values(game)
        solver = MCTSSolver(game, seed=0, iterations=20_000, macro=3, macro_spacing=1,
                            macro_fine_steps=1, keep_tree=True)
        result = solver.solve()
        assert result.optimal and math.isclose(result.value, root_value, abs_tol=1e-7)
        _assert_legal(game, result)
        for node in tree_nodes(result.tree.root):
            if node.turn != AGENT or node.t < 1 or not node.children:
                continue
            coarse += node.option == COARSE
            refined += node.option == -1 and len(node.children) > len(game.moves[node.agent])
    assert coarse > 0 and refined > 0
