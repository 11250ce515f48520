"""The game against a team of guards (docs/semantics.md "Several guards").

The team game's sub-move play interface is checked against a brute force over joint guard moves
that reads only the raw tables (``roadmap_stealth.testing.joint_minimax_value``), and the
semantics' properties are pinned: one guard is the one-guard game, a step counts at most one
detection, interchangeable guards can be exchanged, one more guard never helps the agent, and
the bounds are admissible on every state.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import GameError, SolverError
from roadmap_stealth.game import GUARD, StealthGame
from roadmap_stealth.game.instances import (
    random_behaviour_game,
    random_graph_game,
    random_team_game,
)
from roadmap_stealth.game.regions import PolygonCover
from roadmap_stealth.game.team import TeamGame
from roadmap_stealth.search import solve
from roadmap_stealth.testing import exact_values, expectimax_value, joint_minimax_value

SMALL = settings(max_examples=25, deadline=None)


def _team_of(game: StealthGame, guards, detect=None) -> TeamGame:
    """A team game on the one-guard game's graph, polygons and (by default) detections."""
    det = game.detect_matrix if detect is None else detect
    return TeamGame(game.graph, det, game.node_ids[game.agent_start], guards, game.horizon,
                    game.penalty, visibility=PolygonCover(list(game.polygons)),
                    allow_stay=game.allow_stay)


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(2, 3), kinds=st.integers(1, 3),
       horizon=st.integers(1, 2), stay=st.booleans())
def test_sub_moves_give_the_joint_move_value(seed, guards, kinds, horizon, stay):
    game = random_team_game(seed, guards=guards, kinds=kinds, horizon=horizon, n=5,
                            allow_stay=stay)
    assert exact_values(game)(game.initial_state()) == pytest.approx(joint_minimax_value(game),
                                                                     abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 3))
def test_one_guard_team_is_the_one_guard_game(seed, horizon):
    single = random_graph_game(seed, n=6, horizon=horizon)
    team = _team_of(single, [single.node_ids[single.guard_start]])
    assert exact_values(team)(team.initial_state()) == pytest.approx(
        exact_values(single)(single.initial_state()), abs=1e-9)
    assert joint_minimax_value(single) == pytest.approx(
        exact_values(single)(single.initial_state()), abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 2))
def test_another_guard_never_helps_the_agent(seed, horizon):
    single = random_graph_game(seed, n=5, horizon=horizon)
    g = single.node_ids[single.guard_start]
    alone = exact_values(single)(single.initial_state())
    for other in single.node_ids:
        team = _team_of(single, [g, other])
        assert exact_values(team)(team.initial_state()) <= alone + 1e-9


@SMALL
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 2))
def test_interchangeable_guards_can_be_exchanged(seed, horizon):
    game = random_team_game(seed, guards=3, kinds=1, horizon=horizon, n=5)
    assert len(set(game.guard_kinds)) == 1
    value = exact_values(game)(game.initial_state())
    ids = game.node_ids
    for order in itertools.permutations(game.guard_starts):
        other = game.with_starts(guard=[ids[g] for g in order])
        assert exact_values(other)(other.initial_state()) == pytest.approx(value, abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(2, 3), kinds=st.integers(1, 2))
def test_bounds_are_admissible_on_every_state(seed, guards, kinds):
    game = random_team_game(seed, guards=guards, kinds=kinds, horizon=2, n=5)
    value = exact_values(game)
    stack = [game.initial_state()]
    while stack:
        state = stack.pop()
        lower, upper = game.bounds(state)
        assert lower - 1e-9 <= value(state) <= upper + 1e-9
        if not game.is_terminal(state):
            stack.extend(game.apply(state, m) for m in game.legal_moves(state))


def test_a_step_counts_one_detection_however_many_guards_see():
    single = random_graph_game(4, n=5, horizon=2)
    everywhere = np.ones((5, 5), dtype=bool)
    team = _team_of(single, [0, 1, 2], detect=everywhere)
    state = team.initial_state()
    while not team.is_terminal(state):
        state = team.apply(state, team.legal_moves(state)[0])
    assert state.detections == 2  # T = 2 steps, three guards seeing the agent at each


def test_sub_moves_follow_team_order_and_count_at_the_last():
    game = random_team_game(7, guards=3, kinds=3, horizon=1, n=5)
    s = game.apply(game.initial_state(), game.legal_moves(game.initial_state())[0])
    assert (s.turn, game.mover(s)) == (GUARD, 0)
    for i in range(3):
        assert game.legal_moves(s) == game.moves[s.guard[i]]
        s = game.apply(s, game.legal_moves(s)[-1])
    assert s.t == 1 and game.is_terminal(s)
    assert s.detections == game.detected(s.agent, s.guard)
    path = [[game.guard_starts[i], s.guard[i]] for i in range(3)]
    agent_path = [game.agent_start, s.agent]
    assert game.play_value(agent_path, path) == (game.returns(s), s.detections)


def test_kinds_follow_the_tables():
    game = random_team_game(3, guards=4, kinds=2, n=6)
    assert game.guard_kinds == (0, 1, 0, 1)
    assert game.guard_detect[0] is game.guard_detect[2]


def test_one_guard_tables_are_not_there():
    game = random_team_game(3, guards=2)
    for name in ("guard_start", "detect", "detect_matrix"):
        with pytest.raises(GameError, match="team"):
            getattr(game, name)


def test_bad_team_input_names_the_guard():
    single = random_graph_game(4, n=5)
    with pytest.raises(GameError, match="guard 2 start 99"):
        _team_of(single, [0, 99])
    with pytest.raises(GameError, match="at least one guard"):
        _team_of(single, [])
    with pytest.raises(GameError, match="one detection table per guard"):
        _team_of(single, [0, 1], detect=[np.ones((5, 5), dtype=bool)] * 3)
    team = _team_of(single, [0, 1])
    with pytest.raises(GameError, match="need 2 guard starts"):
        team.with_starts(guard=[0])


def test_with_starts_beyond_a_partial_table_takes_the_whole_tables():
    full = random_team_game(11, guards=2, kinds=2, n=8, horizon=1)
    tables = [full.kind_detect_matrix[c] for c in full.guard_kinds]
    near = set(full.agent_reachable) | full.guards_reach()
    partial = [np.where(np.isin(np.arange(8), sorted(near))[:, None]
                        & np.isin(np.arange(8), sorted(near))[None, :], t, False)
               for t in tables]
    game = TeamGame(full.graph, partial, full.agent_start, full.guard_starts, 1, full.penalty,
                    visibility=PolygonCover(list(full.polygons)), sighted=sorted(near),
                    full_detections=lambda: tables)
    far = [v for v in range(8) if v not in near]
    assert far, "the instance must have a node beyond the starts' reach"
    moved = [far[0], game.guard_starts[1]]
    other = game.with_starts(guard=moved)
    assert other.sighted is None
    assert all(np.array_equal(other.kind_detect_matrix[c], full.kind_detect_matrix[c])
               for c in range(2))
    again = game.with_starts(agent=far[0])
    assert again.guard_detect[0] is other.guard_detect[0]  # the whole tables are made once
    reference = full.with_starts(guard=moved)
    assert exact_values(other)(other.initial_state()) == pytest.approx(
        exact_values(reference)(reference.initial_state()), abs=1e-9)


@pytest.mark.parametrize("method", ["minimax", "alphabeta", "bruteforce", "mcts"])
def test_solvers_send_a_team_of_one_to_the_one_guard_game(method):
    single = random_graph_game(3, n=6, horizon=2)
    team = _team_of(single, [single.node_ids[single.guard_start]])
    with pytest.raises(SolverError, match="one guard is solved as the one-guard game"):
        solve(team, method, seed=0)


@pytest.mark.parametrize("guards", [1, 2])
def test_a_game_of_adversary_behaviours_is_refused_by_bruteforce_and_played_by_mcts(guards):
    game = random_behaviour_game(3, ("adversary",) * guards, n=6, horizon=2)
    with pytest.raises(SolverError, match="guard behaviours"):
        solve(game, "bruteforce", seed=0)
    exact = expectimax_value(game)
    assert solve(game, "minimax").value == pytest.approx(exact, abs=1e-9)
    sampled = solve(game, "mcts", seed=0, iterations=2000)  # MCTS plays chance nodes
    low = -math.inf if sampled.value_lower is None else sampled.value_lower
    high = math.inf if sampled.value_upper is None else sampled.value_upper
    assert low - 1e-9 <= exact <= high + 1e-9
