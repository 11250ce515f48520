"""The expectimax rules that read the guards' behaviours (docs/pruning.md "Chance nodes"): the
dodge tables' detection floor, the transposition keys over guard memories, identical behaving
guards sharing table entries; each against a brute force."""

from __future__ import annotations

import functools
import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game.behaviours import (
    CHANCE,
    Adversary,
    BehaviourGame,
    Patrol,
    RandomWalk,
)
from roadmap_stealth.game.core import AGENT
from roadmap_stealth.game.instances import random_behaviour_game, random_team_game
from roadmap_stealth.search import solve
from roadmap_stealth.search.chance_keys import ChanceKeys
from roadmap_stealth.search.expectimax import RULES, ExpectimaxSolver
from roadmap_stealth.search.termination import Termination
from roadmap_stealth.testing import BEHAVIOUR_MIXES, exact_values, expectimax_value

SMALL = settings(max_examples=30, deadline=None)
MIXES = st.sampled_from(BEHAVIOUR_MIXES)


def _states(game):
    """Every state of the game's tree (deduplicated)."""
    seen, frontier = set(), [game.initial_state()]
    while frontier:
        state = frontier.pop()
        if state in seen:
            continue
        seen.add(state)
        if not game.is_terminal(state):
            frontier.extend(game.apply(state, m) for m in game.legal_moves(state))
    return seen


def _fewest_detections(game):
    """E[detections still to come] when the agent *and* the adversaries both avoid detections
    (the least any play of theirs can expect): a brute force over the play interface."""

    @functools.cache
    def fewest(state) -> float:
        if game.is_terminal(state):
            return 0.0
        def after(move) -> float:
            kid = game.apply(state, move)
            return kid.detections - state.detections + fewest(kid)

        if game.current_player(state) == CHANCE:
            return sum(float(p) * after(m) for m, p in game.chance_outcomes(state))
        return min(after(m) for m in game.legal_moves(state))

    return fewest


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3),
       stay=st.booleans())
def test_the_detection_floor_is_below_the_fewest_detections(seed, mix, horizon, stay):
    """Whatever the agent and the adversaries do, the behaving guards' expected detections are
    at least the floor; and the upper bound with the floor still holds the exact value."""
    game = random_behaviour_game(seed, mix, n=5, horizon=horizon if len(mix) < 3 else 2,
                                 allow_stay=stay)
    fewest, value = _fewest_detections(game), exact_values(game)
    for state in _states(game):
        if game.is_terminal(state):
            continue
        assert game.chance_detections(state, dodge=True) <= fewest(state) + 1e-9
        for tight, evasion, dodge in itertools.product((False, True), repeat=3):
            lo, hi = game.bounds(state, tight, evasion, dodge)
            assert lo - 1e-9 <= value(state) <= hi + 1e-9


@SMALL
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 4), patrol=st.booleans(),
       stay=st.booleans())
def test_the_floor_is_exact_against_one_guard_that_does_not_chase(seed, horizon, patrol, stay):
    """Against one behaving guard without alert, with the agent to move, the dodge table is the
    agent's least expected detection count itself (within the starts' reach)."""
    mix = ("patrol",) if patrol else ("random",)
    game = random_behaviour_game(seed, mix, n=6, horizon=horizon, alert=False, allow_stay=stay)
    fewest = _fewest_detections(game)
    for state in _states(game):
        if state.turn == AGENT and not game.is_terminal(state):
            assert game.chance_detections(state, dodge=True) == pytest.approx(fewest(state),
                                                                             abs=1e-9)


def _identical_team(seed, names, horizon, stay, alert):
    """Guards of one detection table (interchangeable) with the behaviours ``names``; the
    patrollers share one route."""
    team = random_team_game(seed, guards=len(names), n=5, horizon=horizon, kinds=1,
                            allow_stay=stay)
    route = (team.guard_starts[0], (team.guard_starts[0] + 2) % 5)
    behaviours = [Adversary() if name == "adversary" else
                  RandomWalk(alert=alert) if name == "random" else Patrol(route, alert=alert)
                  for name in names]
    return BehaviourGame(team.graph, team.kind_detect_matrix[0], team.agent_start,
                         team.guard_starts, horizon, team.penalty, behaviours=behaviours,
                         visibility=team.cover, allow_stay=stay)


TEAMS = st.sampled_from([("random", "random"), ("patrol", "patrol"),
                         ("random", "random", "adversary"), ("patrol", "random", "patrol"),
                         ("random", "adversary", "random")])
RULE_SETS = st.one_of(
    st.just(None), st.just(("tt",)),
    st.sampled_from(RULES).map(lambda r: tuple(x for x in RULES if x != r)),
    st.sampled_from(RULES).map(lambda r: (r,) if r == "tt" else ("tt", r)))


@SMALL
@given(seed=st.integers(0, 10_000), names=TEAMS, horizon=st.integers(1, 3),
       stay=st.booleans(), alert=st.booleans(), prune=RULE_SETS)
def test_identical_guards_share_entries_and_keep_the_value(seed, names, horizon, stay, alert,
                                                           prune):
    game = _identical_team(seed, names, horizon if len(names) < 3 else min(horizon, 2), stay,
                           alert)
    result = solve(game, "minimax", prune=prune)
    assert result.optimal and result.value == pytest.approx(expectimax_value(game), abs=1e-9)
    # the line is a legal play along the behaving guards' first outcomes, worth its detections
    state, paths = game.initial_state(), result.guard_paths
    for t in range(1, game.horizon + 1):
        state = game.apply(state, result.agent_path[t])
        while state.turn != AGENT:
            i = game.mover(state)
            if game.current_player(state) == CHANCE:
                assert paths[i][t] == game.chance_outcomes(state)[0][0]
            assert paths[i][t] in game.legal_moves(state)
            state = game.apply(state, paths[i][t])
    assert state.detections == result.detections


@SMALL
@given(seed=st.integers(0, 10_000), names=TEAMS, horizon=st.integers(1, 3),
       stay=st.booleans(), alert=st.booleans())
def test_states_that_share_a_key_share_their_value(seed, names, horizon, stay, alert):
    """Permuted identical guards and memories that act alike give one key: every state under
    a key has the same future value (value minus the detections so far)."""
    game = _identical_team(seed, names, min(horizon, 2), stay, alert)
    keys, value = ChanceKeys(game), exact_values(game)
    futures: dict = {}
    for state in _states(game):
        if game.is_terminal(state):
            continue
        key, _ = keys.key(state)
        futures.setdefault(key, []).append(value(state) + game.penalty * state.detections)
    merged = [v for v in futures.values() if len(v) > 1]
    for group in merged:
        assert max(group) - min(group) <= 1e-9


def test_swapped_identical_walkers_share_one_key():
    game = _identical_team(3, ("random", "random"), 2, True, False)
    keys = ChanceKeys(game)
    state = game.initial_state()._replace(guard=(0, 1))
    swapped = state._replace(guard=(1, 0))
    assert keys.key(state)[0] == keys.key(swapped)[0]
    assert keys.key(swapped)[1] == (1, 0)
    line = (4, 1, 2, 4, 3, 0)  # agent, guard 1, guard 2; twice
    assert keys.renumber(keys.renumber(line, (1, 0), True), (1, 0), False) == line
    assert keys.renumber(line, (1, 0), True) == (4, 2, 1, 4, 0, 3)


def test_a_patroller_on_its_route_point_keys_as_heading_for_the_next():
    game = _identical_team(5, ("patrol",), 2, True, False)
    route = game.routes[0]
    assert route[0] != route[1]
    keys = ChanceKeys(game)
    on_point = game.initial_state()._replace(guard=(route[0],), memory=((0, -1),))
    advanced = on_point._replace(memory=((1, -1),))
    assert keys.key(on_point)[0] == keys.key(advanced)[0]


@SMALL
@given(seed=st.integers(0, 10_000), names=TEAMS, stay=st.booleans(), alert=st.booleans())
def test_every_line_read_from_the_table_is_legal_from_its_own_state(seed, names, stay, alert):
    """After a solve, searching any state again answers from the table (entries shared by
    permuted identical guards among them): its line must be a legal play from that state,
    the behaving guards on their first outcomes."""
    game = _identical_team(seed, names, 2, stay, alert)
    solver = ExpectimaxSolver(game, readout=False)
    solver.solve()
    search = solver._recursion(Termination())
    for state in _states(game):
        if state.turn != AGENT or game.is_terminal(state):
            continue
        _, line = search(state, -math.inf, math.inf)
        here = state
        for move in line:
            if game.current_player(here) == CHANCE:
                assert move == game.chance_outcomes(here)[0][0]
            assert move in game.legal_moves(here)
            here = game.apply(here, move)
        assert game.is_terminal(here)
