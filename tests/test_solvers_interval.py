"""Anytime exact answers: a stopped exact search reports a proven interval around the value,
and the open-loop strategies behind its lower bound are worth what they claim."""

import sys

import pytest
from conftest import close
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import RULES, solve
from roadmap_stealth.search import minimax as minimax_module
from roadmap_stealth.search.open_loop import beam_strategy

TOL = 1e-9


def _game(seed, horizon):
    return random_graph_game(seed, n=5 if horizon >= 4 else 6, horizon=horizon,
                             extra_edges=2)


def _check_interval(result, exact):
    lower, upper = result.value_lower, result.value_upper
    assert lower is not None and upper is not None
    assert lower <= exact + TOL * max(1.0, abs(exact)) <= upper + 2 * TOL * max(1.0, abs(exact))
    assert close(lower, result.value)
    if result.optimal:
        assert close(lower, exact) and close(upper, exact)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.sampled_from(["bruteforce", "alphabeta",
                                                                   "minimax"]),
       st.sets(st.sampled_from(RULES)), st.sampled_from(["given", "random"]),
       st.floats(0.0, 1.2))
def test_a_node_budget_leaves_an_interval_around_the_exact_value(seed, horizon, method, rules,
                                                                  order, share):
    game = _game(seed, horizon)
    exact = solve(game, "bruteforce")
    prune = sorted(rules) if method == "minimax" else None
    full = solve(game, method, prune=prune, order=order, seed=seed)
    result = solve(game, method, prune=prune, order=order, seed=seed,
                   max_nodes=int(share * full.nodes))
    _check_interval(result, exact.value)
    _check_interval(full, exact.value)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(2, 4), st.integers(1, 400),
       st.sets(st.sampled_from(RULES)))
def test_ctrl_c_anywhere_in_the_search_leaves_an_interval_around_the_exact_value(
        seed, horizon, stop_at, rules):
    """Ctrl-C may arrive at any line of the search, handlers included: what it reports is
    still proven (a KeyboardInterrupt raised from a trace function on the n-th line run)."""
    game = _game(seed, horizon)
    exact = solve(game, "bruteforce").value
    lines = {"n": 0}

    def on_line(frame, event, arg):
        if event == "line":
            lines["n"] += 1
            if lines["n"] == stop_at:
                raise KeyboardInterrupt
        return on_line

    def on_call(frame, event, arg):  # the search's frames (not the solver's constructor)
        code = frame.f_code
        return (on_line if code.co_filename == minimax_module.__file__
                and code.co_name != "__init__" else None)

    sys.settrace(on_call)
    try:
        result = solve(game, prune=sorted(rules))
    finally:
        sys.settrace(None)
    _check_interval(result, exact)
    assert result.interrupted == (lines["n"] >= stop_at)


@pytest.mark.parametrize("seed", range(6))
def test_the_search_tightens_the_upper_bound_beyond_the_root_bound(seed):
    """Stopped one node short, the bound the search unwinds is below the root's Lemma 1 bound:
    the open nodes' searched children count, not only the static bound."""
    game = random_graph_game(seed, n=7, horizon=4, extra_edges=4)
    exact = solve(game, "bruteforce").value
    full = solve(game, policy=False)
    result = solve(game, policy=False, max_nodes=full.nodes - 1)
    _, root_upper = game.bounds(game.initial_state())
    _check_interval(result, exact)
    assert not result.optimal and result.value_upper < root_upper


def _open_loop_value(game, path):
    """Brute force: the path's reward minus P times the most detections any guard walk scores."""
    reward, token = game.reward, game.initial_token()
    for a in path[1:]:
        token = reward.advance(token, a)
    walks = [(game.guard_start, 0)]
    for a in path[1:]:
        walks = [(g2, d + game.detect[g2][a]) for g, d in walks for g2 in game.moves[g]]
    most = max(d for _, d in walks)
    return reward.value(token) - game.penalty * most


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.integers(1, 8))
def test_the_beam_path_is_worth_what_it_claims_and_at_most_the_game(seed, horizon, width):
    game = _game(seed, horizon)
    value, pv = beam_strategy(game, width)
    path = [game.agent_start, *pv[0::2]]
    assert len(path) == horizon + 1
    assert all(b in game.moves[a] for a, b in zip(path, path[1:], strict=False))
    assert close(value, _open_loop_value(game, path))
    assert value <= solve(game, "bruteforce").value + TOL
    assert beam_strategy(game, width, stop=lambda: True) is None
