"""The pruning theory: the sound history lemma holds, the paper's literal Theorem 3 does not."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth.game import AGENT, PolygonCover, State, StealthGame
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import solve
from roadmap_stealth.search.theorem3 import literal_theorem3_value


def three_rooms_game(penalty=1.0, horizon=4):
    """Rooms L - M - R in a row; M and R see each other, L is hidden (docs/pruning.md)."""
    graph = nx.Graph([(0, 1), (1, 2)])
    det = np.zeros((3, 3), bool)
    det[1, 2] = det[2, 1] = True
    polys = [box(0, 0, 2, 1), box(1, 0, 4, 1), box(3, 0, 5, 1)]
    return StealthGame(graph, det, 2, 1, horizon, penalty, visibility=PolygonCover(polys))


def _future(game, state):
    """Brute-force minimax value of ``state`` without its past detections."""
    if game.is_terminal(state):
        return game.reward.value(state.token)
    best = None
    for move in game.legal_moves(state):
        child = game.apply(state, move)
        v = _future(game, child) - game.penalty * (child.detections - state.detections)
        if best is None or (v > best if state.turn == AGENT else v < best):
            best = v
    return best


def test_literal_theorem3_changes_the_value_on_three_rooms():
    game = three_rooms_game()
    exact = solve(game, "bruteforce")
    assert exact.value == pytest.approx(1.0)  # sees all 5 m^2, detected 4 times
    record = []
    for reading in ("statement", "proof"):
        value, dropped = literal_theorem3_value(game, reading, record)
        assert value == pytest.approx(2.0) and dropped > 0
    # the first drop: B = (t=3, agent R, guard M) after three detections, cut because of an
    # earlier A = (t=2, same positions) that was detected only once (its guard wasted a move)
    (t1, r_a), (t2, a, g, r_b, _) = record[0]
    assert (t1, t2, a, g) == (2, 3, 2, 1) and r_a > r_b + (t2 - t1) * game.penalty
    # the sound rules keep the exact value
    assert solve(game).value == pytest.approx(1.0)
    assert solve(game, prune=["history", "tt"]).value == pytest.approx(1.0)


@pytest.mark.parametrize("reading", ["statement", "proof"])
def test_random_small_instances_contain_counterexamples(reading):
    found = 0
    for seed in range(40):
        game = random_graph_game(seed, n=3, horizon=4, extra_edges=0)
        value, _ = literal_theorem3_value(game, reading)
        if abs(value - solve(game, "bruteforce").value) > 1e-9:
            found += 1
    assert found > 0


@pytest.mark.parametrize("horizon", [2, 3])
def test_literal_rule_never_fires_below_four_steps(horizon):
    # T = 2: no pair 0 < t1 < t2 < T; T = 3: R^A - R^B <= P always (docs/pruning.md)
    for seed in range(15):
        game = random_graph_game(seed, n=5, horizon=horizon)
        for reading in ("statement", "proof"):
            value, dropped = literal_theorem3_value(game, reading)
            assert dropped == 0 and value == pytest.approx(solve(game, "bruteforce").value)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3))
def test_history_lemma_monotone_and_transfer_bound(seed, horizon):
    """U(S) <= U(S') + area(S minus S'), and S subset of S' implies U(S) <= U(S')."""
    game = random_graph_game(seed, n=5, horizon=horizon)
    rng = np.random.default_rng(seed)
    reward = game.reward
    t = int(rng.integers(0, horizon))
    a, g = (int(x) for x in rng.integers(game.n, size=2))

    def random_token():
        tok = reward.initial(a)
        for v in rng.choice(game.n, size=int(rng.integers(0, 4)), replace=True):
            tok = reward.advance(tok, int(v))
        return tok

    s1, s2 = random_token(), random_token()
    u1 = _future(game, State(t, AGENT, a, g, s1, 0))
    u2 = _future(game, State(t, AGENT, a, g, s2, 0))
    assert u1 <= u2 + reward.transfer_bound(s2, s1) + 1e-9
    assert u2 <= u1 + reward.transfer_bound(s1, s2) + 1e-9
    union = s1 | s2
    assert u1 <= _future(game, State(t, AGENT, a, g, union, 0)) + 1e-9


def test_values_are_not_monotone_in_remaining_steps():
    """Why nodes at different times cannot be compared: one more step can lower the value."""
    values = [solve(three_rooms_game(penalty=3.0, horizon=T), "bruteforce").value
              for T in (1, 2, 3)]
    assert values[1] < values[0] or values[2] < values[1]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.integers(2, 4), st.floats(-20.0, 20.0))
def test_reply_bound_is_an_upper_bound_and_its_minimum_the_value(seed, horizon, limit):
    """Lemma 4 (rule ``reply``): with one agent move left after the guard's reply, each
    reply's closed form bounds the child's value, their minimum is it, and the bound stops
    at the first reply at or below ``limit``."""
    from roadmap_stealth.search.minimax import MinimaxSolver

    game = random_graph_game(seed, n=6, horizon=horizon)
    rng = np.random.default_rng(seed)
    reward = game.reward
    a, g = (int(x) for x in rng.integers(game.n, size=2))
    tok = reward.initial(a)
    for v in rng.choice(game.n, size=int(rng.integers(0, 4)), replace=True):
        tok = reward.advance(tok, int(v))
    state = State(horizon - 2, AGENT, a, g, tok, 0)
    solver = MinimaxSolver(game)
    reply_upper = solver._reply_bound(solver._forced_detections()[1])
    for a2 in game.legal_moves(state):
        child = game.apply(state, a2)
        exact = _future(game, child) - game.penalty * child.detections
        assert reply_upper(a2, g, child.token, -np.inf) == pytest.approx(exact, abs=1e-9)
        upper = reply_upper(a2, g, child.token, limit)
        assert upper >= exact - 1e-9
        assert upper <= limit or upper == pytest.approx(exact, abs=1e-9)
