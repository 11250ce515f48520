"""What a user reads of a game with guard behaviours (expected area, expected detections, the
probability of at least one detection, the most likely line and its first move), checked
against an enumeration of every outcome sequence of the solved strategy, each with its
probability, and against the brute-force expectimax value of ``roadmap_stealth.testing``."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.ops import unary_union

from roadmap_stealth.game.behaviours import CHANCE
from roadmap_stealth.game.instances import random_behaviour_game
from roadmap_stealth.search.expectimax import ExpectimaxSolver, _key
from roadmap_stealth.search.termination import Termination
from roadmap_stealth.testing import expectimax_value

SMALL = settings(max_examples=40, deadline=None)
MIXES = st.sampled_from([("random",), ("patrol",), ("random", "adversary"),
                         ("patrol", "adversary"), ("random", "patrol"), ("adversary", "random")])


def _solved(seed: int, mix: tuple[str, ...], horizon: int, stay: bool = True):
    game = random_behaviour_game(seed, mix, n=5, horizon=horizon, allow_stay=stay)
    solver = ExpectimaxSolver(game)
    return game, solver, solver.solve(Termination())


def _outcome_sequences(game, strategy):
    """Every play of the solved strategy: (probability, agent path, guard paths), the
    behaving guards through every outcome, the agent and the adversaries on the strategy's
    move (no memo: each sequence is walked on its own)."""
    k = game.team_size
    plays = []

    def walk(state, p, agent, guards):
        if game.is_terminal(state):
            plays.append((p, agent, guards))
            return
        if game.current_player(state) == CHANCE:
            i = game.mover(state)
            for m, q in game.chance_outcomes(state):
                walk(game.apply(state, m), p * float(q), agent,
                     [*guards[:i], [*guards[i], m], *guards[i + 1:]])
            return
        m = strategy[_key(state)]
        if state.turn == 0:
            walk(game.apply(state, m), p, [*agent, m], guards)
        else:
            i = game.mover(state)
            walk(game.apply(state, m), p, agent,
                 [*guards[:i], [*guards[i], m], *guards[i + 1:]])

    walk(game.initial_state(), 1.0, [game.agent_start], [[g] for g in game.guard_starts][:k])
    return plays


def _area(game, agent_path) -> float:
    """The union of the agent's visibility polygons along its path (shapely)."""
    return unary_union([game.cover.polygons[v] for v in agent_path]).area


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3), stay=st.booleans())
def test_the_read_out_is_the_enumeration_of_the_solved_strategy(seed, mix, horizon, stay):
    game, solver, result = _solved(seed, mix, horizon, stay)
    plays = _outcome_sequences(game, solver.strategy)
    assert math.fsum(p for p, _, _ in plays) == pytest.approx(1.0, abs=1e-12)
    values, areas, dets, caught = [], [], [], []
    for p, agent, guards in plays:
        value, detections = game.play_value(agent, guards)
        area = _area(game, agent)
        assert value == pytest.approx(area - game.penalty * detections, abs=1e-9)
        values.append(p * value)
        areas.append(p * area)
        dets.append(p * detections)
        caught.append(p * (detections > 0))
    # the strategy is optimal: its expected value is the brute force's expectimax value
    assert math.fsum(values) == pytest.approx(expectimax_value(game), abs=1e-9)
    assert result.value == pytest.approx(math.fsum(values), abs=1e-9)
    stats = result.stats
    assert stats["expected_area"] == pytest.approx(math.fsum(areas), abs=1e-9)
    assert stats["expected_detections"] == pytest.approx(math.fsum(dets), abs=1e-9)
    assert stats["detection_probability"] == pytest.approx(math.fsum(caught), abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3))
def test_the_most_likely_line_is_a_play_of_the_strategy(seed, mix, horizon):
    """The line is the strategy's play in which each behaving guard takes its first outcome
    (every outcome of a uniform choice is equally likely); its first move is the result's, its
    probability is that play's, its area and detections are the play's own."""
    game, solver, result = _solved(seed, mix, horizon)
    ids = game.node_ids
    plays = _outcome_sequences(game, solver.strategy)
    line = [ids.index(v) for v in result.agent_path]
    paths = [[ids.index(v) for v in path] for path in result.guard_paths]
    first = [p for p in plays if p[1] == line and p[2] == paths]
    assert len(first) == 1, "the line is one play of the solved strategy"
    assert result.stats["line_probability"] == pytest.approx(first[0][0], abs=1e-12)
    assert result.first_move == result.agent_path[1]
    value, detections = game.play_value(line, paths)
    assert result.detections == detections
    assert result.area == pytest.approx(_area(game, line), abs=1e-9)
    # each behaving guard's step on the line is its first outcome
    state = game.initial_state()
    for t in range(1, game.horizon + 1):
        state = game.apply(state, line[t])
        while state.turn != 0:
            i = game.mover(state)
            if game.current_player(state) == CHANCE:
                assert paths[i][t] == game.chance_outcomes(state)[0][0]
            else:
                assert paths[i][t] == solver.strategy[_key(state)]
            state = game.apply(state, paths[i][t])


def test_a_stopped_read_out_reports_no_line_probability():
    game = random_behaviour_game(3, ("random", "adversary"), n=5, horizon=3)
    solver = ExpectimaxSolver(game, readout=False)
    result = solver.solve(Termination())
    assert solver.strategy is None and "line_probability" not in result.stats
