"""Guards with behaviours (docs/semantics.md "Guards with behaviours").

The play interface's chance nodes are checked against a brute-force expectimax that expands the
behaviours from the raw tables and the semantics (``roadmap_stealth.testing.expectimax_value``);
the rules are pinned by explicit examples on path and cycle graphs: a random guard's value by
hand, a patrol's route, the alert chase and its end.
"""

from __future__ import annotations

from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth.errors import GameError
from roadmap_stealth.game import AGENT, GUARD, TeamGame
from roadmap_stealth.game.behaviours import (
    CHANCE,
    Adversary,
    BehaviourGame,
    Patrol,
    RandomWalk,
    make_behaviour,
)
from roadmap_stealth.game.instances import random_behaviour_game
from roadmap_stealth.game.regions import PolygonCover
from roadmap_stealth.testing import exact_values, expectimax_value, joint_minimax_value

SMALL = settings(max_examples=30, deadline=None)
MIXES = st.sampled_from([("random",), ("patrol",), ("random", "adversary"),
                         ("patrol", "adversary"), ("random", "patrol"),
                         ("adversary", "patrol", "random")])


def strip_game(n: int, behaviours, agent=0, guards=(None,), horizon=2, penalty=1.0,
               detect=None, cycle=False, allow_stay=True, widths=None) -> BehaviourGame:
    """Nodes 0..n-1 on a path (or a cycle); node v sees the box [v, v + width] x [0, 1]."""
    graph = nx.cycle_graph(n) if cycle else nx.path_graph(n)
    widths = widths or [1.0] * n
    polys = [box(3 * v, 0, 3 * v + w, 1) for v, w in enumerate(widths)]
    det = np.eye(n, dtype=bool) if detect is None else detect
    guards = [n - 1 if g is None else g for g in guards]
    return BehaviourGame(graph, det, agent, guards, horizon, penalty, behaviours=behaviours,
                         visibility=PolygonCover(polys), allow_stay=allow_stay)


def line_of(game: BehaviourGame, agent_moves, guard: int = 0) -> list[tuple[int, tuple]]:
    """Guard ``guard``'s (node, memory) after each step when the agent plays ``agent_moves``
    and every chance node has one outcome (asserted)."""
    state, out = game.initial_state(), []
    for a in agent_moves:
        state = game.apply(state, a)
        while state.turn != AGENT:
            outcomes = game.chance_outcomes(state)
            assert len(outcomes) == 1 and outcomes[0][1] == 1
            state = game.apply(state, outcomes[0][0])
        out.append((state.guard[guard], state.memory[guard]))
    return out


# ----------------------------------------------------------------------------- the references
@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3), stay=st.booleans())
def test_play_interface_matches_the_joint_expectimax(seed, mix, horizon, stay):
    game = random_behaviour_game(seed, mix, n=5, horizon=horizon if len(mix) < 3 else 2,
                                 allow_stay=stay)
    assert exact_values(game)(game.initial_state()) == pytest.approx(expectimax_value(game),
                                                                     abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(1, 2), horizon=st.integers(1, 3))
def test_an_all_adversary_team_gives_the_team_game_value(seed, guards, horizon):
    game = random_behaviour_game(seed, ("adversary",) * guards, n=5, horizon=horizon)
    assert not game.has_chance
    tables = [game.kind_detect_matrix[c] for c in game.guard_kinds]
    team = TeamGame(game.graph, tables, game.agent_start, game.guard_starts, horizon,
                    game.penalty, visibility=game.cover)
    value = joint_minimax_value(team)
    assert expectimax_value(game) == pytest.approx(value, abs=1e-9)
    assert exact_values(game)(game.initial_state()) == pytest.approx(value, abs=1e-9)


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES)
def test_chance_outcomes_are_exact_and_sum_to_one(seed, mix):
    game = random_behaviour_game(seed, mix, n=6, horizon=3)
    frontier = [game.initial_state()]
    for _ in range(3 * (1 + len(mix))):
        nxt = []
        for state in frontier:
            if game.is_terminal(state):
                continue
            if game.current_player(state) == CHANCE:
                outcomes = game.chance_outcomes(state)
                assert all(isinstance(p, Fraction) and p > 0 for _, p in outcomes)
                assert sum(p for _, p in outcomes) == 1
                assert tuple(m for m, _ in outcomes) == game.legal_moves(state)
            nxt.extend(game.apply(state, m) for m in game.legal_moves(state))
        frontier = nxt[:200]


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3))
def test_bounds_hold_the_expected_value(seed, mix, horizon):
    game = random_behaviour_game(seed, mix, n=5, horizon=horizon if len(mix) < 3 else 2)
    value = exact_values(game)
    frontier = [game.initial_state()]
    while frontier:
        state = frontier.pop()
        lo, hi = game.bounds(state)
        assert lo - 1e-9 <= value(state) <= hi + 1e-9
        if not game.is_terminal(state) and len(frontier) < 60:
            frontier.extend(game.apply(state, m) for m in game.legal_moves(state))


# ----------------------------------------------------------------------------- random walks
@pytest.mark.parametrize(("penalty", "expected"), [(2.0, 2.0), (6.0, 1.0)])
def test_one_random_guard_by_hand(penalty, expected):
    # path 0 - 1 - 2, agent on 0, random guard on 2, one step; sight only on the same node.
    # Moving to 1 sees 1 + 2 = 3 and is caught with probability 1/2 (the guard goes to 1 or
    # stays on 2): 3 - P/2. Staying sees 1 and is never caught. P = 2: 2; P = 6: 1.
    game = strip_game(3, RandomWalk(), horizon=1, penalty=penalty, widths=[1.0, 2.0, 1.0])
    state = game.apply(game.initial_state(), 1)
    assert game.current_player(state) == CHANCE
    assert game.chance_outcomes(state) == [(2, Fraction(1, 2)), (1, Fraction(1, 2))]
    assert expectimax_value(game) == pytest.approx(expected)
    assert exact_values(game)(game.initial_state()) == pytest.approx(expected)


@pytest.mark.parametrize(("penalty", "expected"), [(1.0, 31 / 12), (4.0, 2.0)])
def test_a_random_guard_over_two_steps_by_hand(penalty, expected):
    # path 0 - 1 - 2 - 3, random guard on 3, agent on 0, area 1 per node, sight only on the
    # same node. The agent goes to 1 (safe: the guard reaches 2 or stays on 3, 1/2 each) and
    # then sees where the guard is. Guard on 2: going to 2 sees 3 and is caught if the guard
    # stays (1/3): 3 - P/3; going back to 0 sees 2, safe. Guard on 3: going to 2 is caught
    # w.p. 1/2: 3 - P/2; staying on 1 sees 2, safe. P = 1: (8/3 + 5/2) / 2 = 31/12; P = 4: 2.
    # Staying on 0 first sees at most 2.
    game = strip_game(4, RandomWalk(), horizon=2, penalty=penalty)
    assert expectimax_value(game) == pytest.approx(expected)
    assert exact_values(game)(game.initial_state()) == pytest.approx(expected)


# ----------------------------------------------------------------------------- patrols
def test_patrol_walks_its_route_on_a_path():
    # path 0..4, the guard on 2 patrols 4, 0: to 3, 4, then (standing on 4) advances to 0
    game = strip_game(5, Patrol((4, 0)), agent=0, guards=(2,), horizon=8)
    line = line_of(game, [0] * 8)
    assert [g for g, _ in line] == [3, 4, 3, 2, 1, 0, 1, 2]
    assert [m[0] for _, m in line] == [0, 0, 1, 1, 1, 1, 0, 0]


def test_patrol_splits_between_shortest_paths_and_stays_on_a_lone_point():
    game = strip_game(4, Patrol((2,)), agent=0, guards=(0,), horizon=3, cycle=True)
    state = game.apply(game.initial_state(), 0)
    assert game.chance_outcomes(state) == [(1, Fraction(1, 2)), (3, Fraction(1, 2))]
    state = game.apply(game.apply(game.apply(state, 1), 0), 2)  # on its route point
    assert game.chance_outcomes(game.apply(state, 0)) == [(2, Fraction(1))]
    no_stay = strip_game(4, Patrol((2,)), agent=0, guards=(2,), horizon=1, cycle=True,
                         allow_stay=False)
    state = no_stay.apply(no_stay.initial_state(), 1)
    assert no_stay.chance_outcomes(state) == [(1, Fraction(1, 2)), (3, Fraction(1, 2))]


def test_patrol_first_target_is_the_first_point():
    # the guard starts on its first point: it advances at once
    game = strip_game(5, Patrol((2, 4)), agent=0, guards=(2,), horizon=2)
    assert [g for g, _ in line_of(game, [0, 0])] == [3, 4]


# ----------------------------------------------------------------------------- alert guards
def _sees_two(n=5):
    det = np.eye(n, dtype=bool)
    det[4, 2] = True  # the guard on 4 sees node 2
    return det


def test_alert_patroller_chases_then_resumes_its_route():
    # the guard patrols (4,) and so stays on 4; it sees the agent step on 2 and chases: 3, 2;
    # standing on 2 it drops the chase and heads back to 4
    game = strip_game(5, Patrol((4,), alert=True), agent=1, guards=(4,), horizon=5,
                      detect=_sees_two())
    line = line_of(game, [2, 1, 0, 0, 0])
    assert line == [(4, (0, 2)), (3, (0, 2)), (2, (0, 2)), (3, (0, -1)), (4, (0, -1))]
    calm = strip_game(5, Patrol((4,)), agent=1, guards=(4,), horizon=5, detect=_sees_two())
    assert [g for g, _ in line_of(calm, [2, 1, 0, 0, 0])] == [4, 4, 4, 4, 4]


def test_alert_target_moves_where_the_guard_detects_again():
    # seen on 2, the agent walks into the chasing guard on 3: the target is now 3; standing
    # on 3 the guard drops the chase and heads back to 4, from where it sees the agent on 2
    # again and chases it once more
    game = strip_game(5, Patrol((4,), alert=True), agent=1, guards=(4,), horizon=4,
                      detect=_sees_two())
    line = line_of(game, [2, 3, 2, 1])
    assert line == [(4, (0, 2)), (3, (0, 3)), (4, (0, 2)), (3, (0, 2))]


def test_alert_random_walker_heads_for_the_sighting():
    game = strip_game(5, RandomWalk(alert=True), agent=1, guards=(4,), horizon=2,
                      detect=_sees_two())
    state = game.apply(game.initial_state(), 2)
    assert len(game.chance_outcomes(state)) == 2  # calm: stay or go to 3
    state = game.apply(state, 4)  # it stayed, and saw the agent on 2
    assert state.memory[0] == (0, 2)
    state = game.apply(state, 1)
    assert game.chance_outcomes(state) == [(3, Fraction(1))]


def test_a_sighting_out_of_reach_is_not_chased():
    graph = nx.Graph([(0, 1), (2, 3)])
    det = np.eye(4, dtype=bool)
    det[3, 1] = True  # the guard on 3 sees node 1 through a window
    game = BehaviourGame(graph, det, 0, [3], 2, 1.0, behaviours=RandomWalk(alert=True),
                         visibility=PolygonCover([box(v, 0, v + 1, 1) for v in range(4)]))
    state = game.apply(game.apply(game.initial_state(), 1), 3)
    assert state.detections == 1 and state.memory[0] == (0, -1)


# ----------------------------------------------------------------------------- the interface
def test_turn_order_behaving_guards_first():
    game = strip_game(5, [Adversary(), RandomWalk()], agent=0, guards=(4, 3))
    assert game.turn_order == (1, 0)
    state = game.apply(game.initial_state(), 0)
    assert state.turn == GUARD + 1 and game.current_player(state) == CHANCE
    state = game.apply(state, 3)
    assert state.turn == GUARD + 0 and game.current_player(state) == GUARD
    state = game.apply(state, 4)
    assert state.turn == AGENT and state.t == 1


def test_bad_behaviours_are_refused():
    with pytest.raises(GameError, match="unknown guard behaviour 'sleepy'"):
        make_behaviour("sleepy")
    with pytest.raises(GameError, match="needs a route"):
        make_behaviour("patrol")
    with pytest.raises(GameError, match="one behaviour per guard"):
        strip_game(4, [RandomWalk(), RandomWalk()])
    with pytest.raises(GameError, match="patrol point 9 is not a node"):
        strip_game(4, Patrol((9,)))
    graph = nx.Graph([(0, 1), (2, 3)])
    with pytest.raises(GameError, match="cannot be reached"):
        BehaviourGame(graph, np.eye(4, dtype=bool), 0, [3], 1, 1.0, behaviours=Patrol((0,)),
                      visibility=PolygonCover([None] * 4))
    game = strip_game(4, RandomWalk())
    state = game.apply(game.initial_state(), 0)
    with pytest.raises(GameError, match="guard 1 \\(random\\) cannot move to 0"):
        game.apply(state, 0)
    with pytest.raises(GameError, match="not a chance node"):
        game.chance_outcomes(game.initial_state())


def test_play_value_follows_the_turn_order():
    game = strip_game(4, [Adversary(), RandomWalk()], agent=0, guards=(3, 3), horizon=2,
                      penalty=5.0)
    value, detections = game.play_value([0, 1, 2], [[3, 2, 2], [3, 3, 3]])
    assert detections == 1 and value == pytest.approx(3 - 5.0)
    with pytest.raises(GameError, match="guard 2 move to 1 is not legal"):
        game.play_value([0, 1, 2], [[3, 2, 2], [3, 1, 1]])


@pytest.mark.parametrize("method", ["bruteforce", "alphabeta"])
def test_solvers_that_cannot_read_chance_nodes_refuse_them(method):
    from roadmap_stealth.errors import SolverError
    from roadmap_stealth.search import solver_class

    game = strip_game(4, RandomWalk())
    with pytest.raises(SolverError, match="does not solve games with guard behaviours"):
        solver_class(method)(game)
