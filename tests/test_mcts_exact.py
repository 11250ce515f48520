"""The exact slice of a time-budgeted MCTS (docs/mcts.md "The exact slice") and the read-out's
preference for a proven floor: answers checked against an independent exact reference
(memoised minimax over the play interface), never against the minimax solver the slice runs."""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import Termination, solve
from roadmap_stealth.search.limits import tree_size
from roadmap_stealth.search.mcts import MCTSSolver, best_child
from roadmap_stealth.search.mcts_exact import EXACT_ATTEMPT_NODES, attempt_fits, exact_slice
from roadmap_stealth.search.mcts_node import clip
from roadmap_stealth.search.mcts_options import MCTSOptions
from roadmap_stealth.search.mcts_tree import SearchTree
from roadmap_stealth.testing import first_move_values

TOL = 1e-7


def _index(game, node_id):
    return list(game.node_ids).index(node_id)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**16), st.integers(5, 9), st.integers(1, 4), st.integers(0, 2**8))
def test_a_finished_slice_is_the_exact_answer(game_seed, n, horizon, seed):
    game = random_graph_game(game_seed, n=n, horizon=horizon, extra_edges=3)
    firsts, exact = first_move_values(game)
    result = solve(game, "mcts", max_seconds=60.0, seed=seed)
    scale = TOL * max(1.0, abs(exact))
    assert result.stats["exact"]["solved"] and result.optimal and not result.interrupted
    assert result.method == "mcts" and result.stats["iterations"] == 0
    assert math.isclose(result.value, exact, abs_tol=scale)
    assert result.value_lower == result.value_upper == result.value
    assert math.isclose(firsts[_index(game, result.agent_path[1])], exact, abs_tol=scale)
    value, detections = game.play_value(result.agent_path, result.guard_path)
    assert detections == result.detections and math.isclose(value, exact, abs_tol=scale)
    result.to_json()  # serialisable


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**16), st.integers(6, 10), st.integers(2, 5), st.integers(1, 400),
       st.integers(0, 2**8))
def test_an_unfinished_slice_bounds_the_search_soundly(game_seed, n, horizon, nodes, seed):
    # a node budget cuts the exact attempt short (the slice shares it), so the Monte-Carlo
    # search answers with the attempt's interval and line beside its own
    game = random_graph_game(game_seed, n=n, horizon=horizon, extra_edges=4)
    firsts, exact = first_move_values(game)
    result = MCTSSolver(game, seed=seed).solve(Termination(max_seconds=60.0, max_nodes=nodes))
    scale = TOL * max(1.0, abs(exact))
    lo, hi = result.value_lower, result.value_upper
    assert lo - scale <= exact <= hi + scale
    assert lo - scale <= result.value <= hi + scale
    attempt = result.stats["exact"]
    assert attempt["value_lower"] - scale <= exact <= attempt["value_upper"] + scale
    if result.optimal:
        assert math.isclose(result.value, exact, abs_tol=scale)
    if attempt["solved"]:
        assert result.optimal
    else:
        assert lo >= attempt["value_lower"] - scale and hi <= attempt["value_upper"] + scale
        for kid in result.stats["root_children"]:  # every reported floor is a proven one
            assert kid["lower"] <= firsts[_index(game, kid["move"])] + scale


def test_no_slice_without_a_time_budget_or_a_share():
    game = random_graph_game(3, n=8, horizon=4, extra_edges=3)
    assert "exact" not in solve(game, "mcts", iterations=200, seed=0).stats
    assert "exact" not in solve(game, "mcts", max_seconds=30.0, seed=0,
                                exact_share=0.0).stats
    assert "exact" not in solve(game, "mcts", max_seconds=30.0, seed=0, preset="paper").stats
    assert solve(game, "mcts", max_seconds=30.0, seed=0).stats["exact"]["solved"]


def test_the_size_estimate_skips_hopeless_attempts():
    small = random_graph_game(4, n=8, horizon=3, extra_edges=3)
    large = random_graph_game(4, n=30, horizon=30, extra_edges=40)
    assert attempt_fits(small, 1.0) and not attempt_fits(large, 1.0)
    assert not attempt_fits(small, 0.0)
    # the limit scales with the fourth power of the slice
    for horizon in (8, 10, 12, 14):
        game = random_graph_game(7, n=12, horizon=horizon, extra_edges=6)
        nodes, _ = tree_size(game)
        for seconds in (0.1, 0.5, 1.0, 4.0):
            assert attempt_fits(game, seconds) == (nodes <= EXACT_ATTEMPT_NODES * seconds**4)
    assert exact_slice(large, 0.5, Termination(max_seconds=1.0), True) is None
    assert exact_slice(small, 0.5, Termination(max_seconds=1.0), True).optimal


def test_exact_share_is_checked():
    game = random_graph_game(5, n=6, horizon=2)
    for bad in (-0.1, 1.0, 2.0, math.nan):
        try:
            MCTSSolver(game, exact_share=bad)
        except SolverError as exc:
            assert "exact_share" in str(exc)
        else:
            raise AssertionError(f"exact_share={bad} accepted")
    assert MCTSOptions.paper().exact_share == MCTSOptions.uct().exact_share == 0.0


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**16), st.integers(20, 300), st.integers(0, 2**8))
def test_the_read_out_prefers_a_floor_above_the_favourites_estimate(game_seed, iterations,
                                                                     seed):
    game = random_graph_game(game_seed, n=10, horizon=5, extra_edges=4)
    tree = SearchTree(game, MCTSOptions(), seed)
    for _ in range(iterations):
        if tree.settled():
            break
        tree.iterate()
    root = tree.root
    assume(not tree.proven(root) and root.children and len(root.children) >= 2)
    favourite, _ = best_child(tree, root)  # without floors: the most visited open child
    estimate = clip(favourite.mean(), favourite.lower, favourite.upper)
    other = next(k for k in root.children if k is not favourite)
    # a floor above the favourite's estimate and every sibling's lower bound, but below every
    # upper bound (which would decide the move outright): that child is chosen
    floor = max(estimate, *(k.lower for k in root.children)) + 0.5
    if floor + 0.5 < min(k.upper for k in root.children):
        assert best_child(tree, root, {other: floor})[0] is other
    # no floor above the estimate: the favourite stays
    if all(k.lower <= estimate for k in root.children):
        assert best_child(tree, root, {})[0] is favourite


def test_one_slow_timing_does_not_inflate_the_read_out_reserve():
    reads = [0]

    def clock() -> float:  # a wait for the core during the first timing only
        reads[0] += 1
        return 100.0 + (0.4 if reads[0] >= 3 else 0.0)

    game = random_graph_game(6, n=10, horizon=6, extra_edges=3)
    tree = SearchTree(game, MCTSOptions(), 0, termination=Termination(max_seconds=1.0,
                                                                       clock=clock))
    assert tree.reserve == 0.0
