"""The exact reference the MCTS and mission tests judge against: plain memoised minimax over the
game interface, sharing no code with any solver. Checked here against the brute-force tree."""

import functools

from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game import AGENT
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import solve


def exact_values(game):
    """V(state): the minimax value of ``state`` (its past detections included)."""

    @functools.cache
    def v(state):
        if game.is_terminal(state):
            return game.returns(state)
        vals = [v(game.apply(state, m)) for m in game.legal_moves(state)]
        return max(vals) if game.current_player(state) == AGENT else min(vals)

    return v


def first_move_values(game):
    """Exact value of each agent first move, and of the game."""
    v = exact_values(game)
    s0 = game.initial_state()
    return {m: v(game.apply(s0, m)) for m in game.legal_moves(s0)}, v(s0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3))
def test_reference_agrees_with_the_brute_force_tree(seed, horizon):
    game = random_graph_game(seed, n=6, horizon=horizon)
    firsts, value = first_move_values(game)
    assert abs(value - solve(game, "bruteforce").value) <= 1e-9 * max(1.0, abs(value))
    assert abs(max(firsts.values()) - value) <= 1e-12 * max(1.0, abs(value))
