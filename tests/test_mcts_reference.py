"""The exact reference the MCTS and mission tests judge against
(``roadmap_stealth.testing.exact_values``: plain memoised minimax over the game interface,
sharing no code with any solver), checked here against the brute-force tree."""

from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import solve
from roadmap_stealth.testing import exact_values, first_move_values, memo_minimax_value


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3))
def test_reference_agrees_with_the_brute_force_tree(seed, horizon):
    game = random_graph_game(seed, n=6, horizon=horizon)
    firsts, value = first_move_values(game)
    assert abs(value - solve(game, "bruteforce").value) <= 1e-9 * max(1.0, abs(value))
    assert abs(max(firsts.values()) - value) <= 1e-12 * max(1.0, abs(value))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3))
def test_memo_reference_agrees_with_the_plain_one(seed, horizon):
    """memo_minimax_value (past detections out of the memo key) against exact_values."""
    game = random_graph_game(seed, n=6, horizon=horizon)
    value, entries = memo_minimax_value(game)
    assert abs(value - exact_values(game)(game.initial_state())) <= 1e-9 * max(1.0, abs(value))
    assert entries >= 1
