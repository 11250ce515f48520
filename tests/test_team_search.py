"""The exact solvers against teams of 2 and 3 guards, differentially against brute force over
joint guard moves (``joint_minimax_value``, which shares no code with the team game's
sub-moves): every rule alone, every rule left out, random rule combinations and child orders,
as tests/test_solvers.py does for one guard; the results' per-guard paths, joint-reply
policies and JSON keys, tree sizes, the team's best response to a fixed agent path, and the
team search's canonical keys."""

from __future__ import annotations

import functools
import itertools

import networkx as nx
import numpy as np
import pytest
from conftest import ZeroReward, close
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.game.instances import random_graph_game, random_team_game
from roadmap_stealth.game.team import TeamGame
from roadmap_stealth.search import RULES, bruteforce_nodes, solve
from roadmap_stealth.search.base import fallback_strategy
from roadmap_stealth.search.limits import tree_size
from roadmap_stealth.search.team_minimax import canonical_guards, relabel_pv
from roadmap_stealth.search.teams import split_pv, team_best_response
from roadmap_stealth.testing import exact_values, joint_minimax_value

teams = st.tuples(st.integers(0, 10**6), st.integers(2, 3), st.integers(1, 3),
                  st.integers(1, 3), st.booleans())


def _team(inst):
    """A small team game (fewer nodes for 3 guards and long horizons)."""
    seed, guards, kinds, horizon, stay = inst
    if guards == 3:
        horizon = min(horizon, 2)
    n = 6 if horizon <= 2 else 5
    return random_team_game(seed, guards=guards, kinds=kinds, horizon=horizon, n=n,
                            allow_stay=stay)


SMALL = settings(max_examples=25, deadline=None)


def check_team_answer(game, result, value):
    """The result is worth ``value``, its paths are a real play worth it, one per guard."""
    assert close(result.value, value), (result.method, result.prune)
    assert result.optimal
    T = game.horizon
    assert len(result.guard_paths) == game.team_size
    assert all(len(p) == T + 1 for p in [result.agent_path, *result.guard_paths])
    assert result.guard_path == result.guard_paths[0]
    ids = game.node_ids
    index = {v: i for i, v in enumerate(ids)}
    play, detections = game.play_value([index[v] for v in result.agent_path],
                                       [[index[v] for v in p] for p in result.guard_paths])
    assert close(play, result.value)
    assert detections == result.detections


def check_team_policy(game, result):
    """Every joint step-1 reply is in the policy, each with a best agent answer."""
    if game.horizon < 2:
        assert result.policy == {}
        return
    exact = exact_values(game)
    s = game.apply(game.initial_state(), result.agent_path[1])
    replies = set(itertools.product(*(game.moves[g] for g in game.guard_starts)))
    assert set(result.policy) == replies
    for joint, a2 in result.policy.items():
        state = s
        for g in joint:
            state = game.apply(state, g)
        best = max(exact(game.apply(state, m)) for m in game.legal_moves(state))
        assert close(exact(game.apply(state, a2)), best)


@SMALL
@given(teams)
def test_bruteforce_solves_teams_like_the_joint_reference(inst):
    game = _team(inst)
    result = solve(game, "bruteforce")
    check_team_answer(game, result, joint_minimax_value(game))
    check_team_policy(game, result)
    assert result.nodes == bruteforce_nodes(game) == tree_size(game)[0]


def test_team_json_has_one_path_per_guard():
    game = random_team_game(5, guards=3, kinds=2, horizon=2, n=5)
    data = solve(game, "bruteforce").to_json()
    assert "guard_path" not in data
    assert len(data["guard_paths"]) == len(data["guard_nodes"]) == 3
    assert all(len(p) == 3 for p in data["guard_nodes"])
    assert all(len(key.split(",")) == 3 for key in data["policy"])


def test_one_guard_json_keeps_its_keys():
    game = random_graph_game(3)
    result = solve(game)
    data = result.to_json()
    assert "guard_paths" not in data
    assert data["guard_nodes"] == result.guard_path
    assert result.guard_paths == [result.guard_path] and result.team_size == 1
    assert result.first_move == result.agent_path[1]


def test_team_tree_size_counts_every_sub_move():
    # complete graph on d nodes with staying: d moves everywhere, k + 1 levels per step
    d = 3
    for guards, horizon in ((2, 2), (3, 2), (2, 3)):
        game = TeamGame(nx.complete_graph(d), np.zeros((d, d), bool), 0, [1] * guards, horizon,
                        1.0, reward=ZeroReward())
        levels = (guards + 1) * horizon
        assert bruteforce_nodes(game) == sum(d**i for i in range(1, levels + 1))
        assert tree_size(game) == (bruteforce_nodes(game), True)


def _joint_walks(game, steps):
    walks = [[tuple(game.guard_starts)]]
    for _ in range(steps):
        walks = [w + [joint] for w in walks
                 for joint in itertools.product(*(game.moves[g] for g in w[-1]))]
    return walks


@SMALL
@given(seed=st.integers(0, 10**6), guards=st.integers(2, 3), kinds=st.integers(1, 2))
def test_team_best_response_is_optimal_against_a_fixed_path(seed, guards, kinds):
    game = random_team_game(seed, guards=guards, kinds=kinds, horizon=2, n=5)
    path = [game.agent_start]
    for t in range(2):
        path.append(game.moves[path[-1]][(seed >> t) % len(game.moves[path[-1]])])
    best, paths = team_best_response(game, path)

    def hits(walk):
        return sum(game.detected(a, joint) for a, joint in zip(path[1:], walk[1:], strict=True))

    assert best == max(hits(w) for w in _joint_walks(game, 2))
    assert hits([None, *zip(*(p[1:] for p in paths), strict=True)]) == best


@SMALL
@given(teams)
def test_team_fallback_is_a_proven_lower_bound(inst):
    game = _team(inst)
    value, pv = fallback_strategy(game)
    assert value <= joint_minimax_value(game) + 1e-9
    agent, guards = split_pv(game, pv)
    assert game.play_value(agent, guards)[0] == pytest.approx(value, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(teams)
def test_team_solvers_match_the_joint_reference(inst):
    game = _team(inst)
    value = joint_minimax_value(game)
    full = bruteforce_nodes(game)
    for method in ("alphabeta", "minimax"):
        result = solve(game, method)
        check_team_answer(game, result, value)
        assert result.nodes <= full
    check_team_policy(game, solve(game))


@settings(max_examples=80, deadline=None)
@given(teams, st.sets(st.sampled_from(RULES)), st.sampled_from(["given", "random"]))
def test_any_rule_combination_matches_the_joint_reference(inst, rules, order):
    game = _team(inst)
    inst_seed = inst[0]
    result = solve(game, prune=sorted(rules), order=order, seed=inst_seed)
    check_team_answer(game, result, joint_minimax_value(game))


@pytest.mark.parametrize("rule", RULES)
@settings(max_examples=10, deadline=None)
@given(inst=teams)
def test_each_rule_alone_and_left_out_matches_the_joint_reference(rule, inst):
    game = _team(inst)
    value = joint_minimax_value(game)
    check_team_answer(game, solve(game, prune=[rule]), value)
    check_team_answer(game, solve(game, prune=[r for r in RULES if r != rule]), value)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), kinds=st.integers(1, 3))
def test_interchangeable_guards_share_table_entries_and_keep_their_paths(seed, kinds):
    game = random_team_game(seed, guards=3, kinds=kinds, horizon=2, n=6)
    value = joint_minimax_value(game)
    ids = game.node_ids
    kinds_of = game.guard_kinds
    for order in itertools.permutations(range(3)):
        if any(kinds_of[i] != kinds_of[j] for j, i in enumerate(order)):
            continue  # exchanging guards of different ranges makes another game
        other = game.with_starts(guard=[ids[game.guard_starts[i]] for i in order])
        check_team_answer(other, solve(other, prune=["tt", "history"]), value)


@settings(max_examples=100, deadline=None)
@given(kinds=st.lists(st.integers(0, 1), min_size=2, max_size=4),
       nodes=st.lists(st.integers(0, 3), min_size=4, max_size=4), steps=st.integers(1, 3))
def test_canonical_keys_sort_interchangeable_guards_and_map_pvs_back(kinds, nodes, steps):
    k = len(kinds)
    canonical = canonical_guards(tuple(kinds))
    guards = tuple(nodes[:k])
    key, order = canonical(guards)
    if order is None:
        order = tuple(range(k))
    assert tuple(guards[i] for i in order) == key
    assert all(kinds[order[s]] == kinds[s] for s in range(k))  # kinds keep their slots
    for perm in itertools.permutations(range(k)):
        if all(kinds[p] == kinds[i] for i, p in enumerate(perm)):
            assert canonical(tuple(guards[p] for p in perm))[0] == key
    pv = tuple(range(steps * (k + 1)))
    assert relabel_pv(relabel_pv(pv, order, True), order, False) == pv


@pytest.mark.parametrize("method", ["bruteforce", "alphabeta", "minimax"])
def test_a_budget_gives_a_proven_interval_against_a_team(method):
    game = random_team_game(11, guards=2, kinds=2, horizon=3, n=6)
    exact = joint_minimax_value(game)
    for max_nodes in (0, 10, 300):
        result = solve(game, method, max_nodes=max_nodes)
        assert result.value <= exact + 1e-9
        assert result.value_lower <= exact + 1e-9 <= result.value_upper + 2e-9
        assert len(result.guard_paths) == 2
        assert all(len(p) == game.horizon + 1 for p in result.guard_paths)
        if max_nodes == 0:
            assert not result.optimal


def test_a_team_tree_too_big_for_brute_force_is_refused_up_front():
    game = random_team_game(2, guards=3, horizon=8, n=6)
    with pytest.raises(SolverError, match="brute force would create"):
        solve(game, "bruteforce")


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10**6), guards=st.integers(2, 3), kinds=st.integers(1, 2),
       stay=st.booleans())
def test_joint_hide_and_seek_tables_match_a_brute_force_recursion(seed, guards, kinds, stay):
    game = random_team_game(seed, guards=guards, kinds=kinds, horizon=3, n=5, allow_stay=stay)
    joint = game.joint_evasion_tables()
    assert joint is not None
    moves, K = game.moves, guards

    @functools.cache
    def hide(k, a, g, moved):
        """Detections in k steps: agent to move (moved None), or guards before ``moved``
        have moved after the agent's move to a."""
        if moved is None:
            return 0 if k == 0 else min(hide(k, a2, g, 0) for a2 in moves[a])
        if moved == K:
            return game.detected(a, g) + hide(k - 1, a, g, None)
        return max(hide(k, a, (*g[:moved], x, *g[moved + 1:]), moved + 1)
                   for x in moves[g[moved]])

    T = game.horizon
    for t in range(T + 1):
        agents = game.balls[t][game.agent_start]
        teams_at = itertools.product(*(game.balls[t][g] for g in game.guard_starts))
        for a, g in itertools.product(agents, list(teams_at)):
            k = T - t
            assert joint.agent_first[k][joint.index(a, g)] == hide(k, a, g, None)
            if k and t < T:
                for i in range(K):
                    assert joint.phase[k][i][joint.index(a, g)] == hide(k, a, g, i)
