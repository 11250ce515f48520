"""Exact expectimax on games with guard behaviours (search/expectimax.py, docs/pruning.md
"Chance nodes"), against the brute-force joint expectimax of ``roadmap_stealth.testing``."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth.game.behaviours import (
    CHANCE,
    Adversary,
    BehaviourGame,
    RandomWalk,
    with_behaviours,
)
from roadmap_stealth.game.instances import random_behaviour_game, random_team_game
from roadmap_stealth.game.regions import PolygonCover
from roadmap_stealth.search import solve
from roadmap_stealth.search.expectimax import RULES
from roadmap_stealth.testing import (
    BEHAVIOUR_MIXES,
    exact_values,
    expectimax_value,
    joint_minimax_value,
)

SMALL = settings(max_examples=30, deadline=None)
MIXES = st.sampled_from(BEHAVIOUR_MIXES)
RULE_SETS = st.one_of(
    st.just(None), st.just(()),
    st.sampled_from(RULES).map(lambda r: tuple(x for x in RULES if x != r)),
    st.sampled_from(RULES).map(lambda r: (r,)),
    st.lists(st.sampled_from(RULES), unique=True).map(tuple))


def _game(seed, mix, horizon, stay=True):
    return random_behaviour_game(seed, mix, n=5, horizon=horizon if len(mix) < 3 else 2,
                                 allow_stay=stay)


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3), prune=RULE_SETS,
       stay=st.booleans())
def test_expectimax_matches_the_brute_force(seed, mix, horizon, prune, stay):
    game = _game(seed, mix, horizon, stay)
    result = solve(game, "minimax", prune=prune)
    assert result.method == "expectimax" and result.optimal
    assert result.value == pytest.approx(expectimax_value(game), abs=1e-9)
    assert result.value_lower == result.value_upper == result.value


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(1, 2), horizon=st.integers(1, 3),
       prune=RULE_SETS)
def test_an_all_adversary_team_is_solved_as_the_team_game(seed, guards, horizon, prune):
    game = random_behaviour_game(seed, ("adversary",) * guards, n=5, horizon=horizon)
    result = solve(game, "expectimax", prune=prune)
    assert result.value == pytest.approx(joint_minimax_value(game), abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3))
def test_read_out_is_consistent_with_the_value(seed, mix, horizon):
    game = _game(seed, mix, horizon)
    result = solve(game, "minimax")
    area, dets = result.stats["expected_area"], result.stats["expected_detections"]
    caught = result.stats["detection_probability"]
    assert area - game.penalty * dets == pytest.approx(result.value, abs=1e-7)
    assert -1e-12 <= caught <= 1 + 1e-12
    assert caught - 1e-12 <= dets <= game.horizon * caught + 1e-12


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3))
def test_the_line_is_the_most_likely_one(seed, mix, horizon):
    """Every behaving guard takes its first outcome along the line; the line is a legal play
    worth the reported detections."""
    game = _game(seed, mix, horizon)
    result = solve(game, "minimax")
    state = game.initial_state()
    paths = result.guard_paths
    for t in range(1, game.horizon + 1):
        state = game.apply(state, result.agent_path[t])
        while state.turn != 0:
            i = game.mover(state)
            if game.current_player(state) == CHANCE:
                assert paths[i][t] == game.chance_outcomes(state)[0][0]
            state = game.apply(state, paths[i][t])
    assert state.detections == result.detections


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, budget=st.integers(1, 60))
def test_a_stopped_search_keeps_an_honest_interval(seed, mix, budget):
    game = _game(seed, mix, 3)
    result = solve(game, "minimax", max_nodes=budget)
    exact = expectimax_value(game)
    if result.optimal:
        assert result.value == pytest.approx(exact, abs=1e-9)
    else:
        assert result.value_lower <= exact + 1e-9 <= result.value_upper + 2e-9
        assert result.value <= exact + 1e-9


def test_detection_statistics_by_hand():
    # the agent cannot move (an isolated node 0 without edges, staying on); a random guard on
    # the path 1 - 2 - 3 starts on 3 and sees node 0 only from 1. After two steps it stands on
    # 1 with probability 1/2 * 1/3 = 1/6 (first to 2, then to 1), and only then
    graph = nx.Graph([(1, 2), (2, 3)])
    graph.add_node(0)
    det = np.eye(4, dtype=bool)
    det[1, 0] = True
    game = BehaviourGame(graph, det, 0, [3], 2, 6.0, behaviours=RandomWalk(),
                         visibility=PolygonCover([box(v, 0, v + 1, 1) for v in range(4)]))
    result = solve(game, "minimax")
    assert result.value == pytest.approx(1.0 - 6.0 / 6)
    assert result.stats["expected_detections"] == pytest.approx(1 / 6)
    assert result.stats["detection_probability"] == pytest.approx(1 / 6)
    assert result.stats["expected_area"] == pytest.approx(1.0)
    assert result.guard_path == [3, 3, 3] and result.detections == 0


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(2, 3))
def test_the_step_two_policy_is_optimal(seed, mix, horizon):
    game = _game(seed, mix, horizon)
    result = solve(game, "minimax")
    value = exact_values(game)
    ids = game.node_ids
    first = game.apply(game.initial_state(), ids.index(result.agent_path[1]))
    frontier, seen = [first], 0
    while frontier:
        state = frontier.pop()
        if state.turn != 0:
            frontier.extend(game.apply(state, m) for m in game.legal_moves(state))
            continue
        key = state.guard if game.team_size > 1 else state.guard[0]
        if key in result.policy:
            seen += 1
            assert value(game.apply(state, result.policy[key])) == pytest.approx(value(state),
                                                                                abs=1e-9)
    assert seen >= 1


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(1, 2), horizon=st.integers(1, 3))
def test_expectimax_solves_a_game_without_behaviours(seed, guards, horizon):
    """A team game (one guard included) without behaviours is solved as its minimax game."""
    game = random_team_game(seed, guards=guards, n=5, horizon=horizon)
    assert solve(game, method="expectimax").value == pytest.approx(joint_minimax_value(game))


@SMALL
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 3))
def test_a_one_guard_team_game_takes_a_behaviour(seed, horizon):
    game = random_team_game(seed, guards=1, n=5, horizon=horizon)
    walker = with_behaviours(game, RandomWalk())
    assert solve(walker).value == pytest.approx(expectimax_value(walker))
    hunter = with_behaviours(game, Adversary())
    assert solve(hunter).value == pytest.approx(joint_minimax_value(game))
