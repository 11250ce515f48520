"""Every solver and pruning combination against the brute-force tree (differential tests)."""

import itertools

import pytest
from conftest import VisitedNodesReward, ZeroReward, close
from hypothesis import example, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import SolverError
from roadmap_stealth.game import core
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import RULES, Termination, bruteforce_nodes, solve, solver_class
from roadmap_stealth.search.base import guard_best_response
from roadmap_stealth.testing import exact_values

TOL = 1e-9


def _instance(seed, horizon, stay=True):
    # keep the brute-force tree small: fewer nodes and chords for long horizons
    n = 7 if horizon <= 2 else 6 if horizon == 3 else 5
    return random_graph_game(seed, n=n, horizon=horizon, extra_edges=3 if horizon < 4 else 1,
                             allow_stay=stay)


instances = st.tuples(st.integers(0, 10**6), st.integers(1, 4), st.booleans())


def _check_answer(game, result, reference):
    assert close(result.value, reference.value), (result.method, result.prune)
    assert result.optimal
    # the principal variation is a real play worth the value
    value, detections = game.play_value(result.agent_path, result.guard_path)
    assert close(value, result.value)
    assert detections == result.detections
    assert len(result.agent_path) == game.horizon + 1 == len(result.guard_path)


@settings(max_examples=200, deadline=None)
@given(instances)
def test_all_solvers_match_bruteforce_and_counts_fall(inst):
    seed, horizon, stay = inst
    game = _instance(seed, horizon, stay)
    ref = solve(game, "bruteforce")
    assert ref.nodes == bruteforce_nodes(game)
    ab = solve(game, "alphabeta")
    mm = solve(game, "minimax")
    for result in (ab, mm):
        _check_answer(game, result, ref)
    assert ref.nodes >= ab.nodes >= mm.nodes


@settings(max_examples=150, deadline=None)
@given(instances, st.sets(st.sampled_from(RULES)), st.sampled_from(["given", "random"]))
def test_any_rule_combination_matches_bruteforce(inst, rules, order):
    _differential(inst, rules, order)


def _differential(inst, rules, order):
    """One random instance: the rule set's answer equals brute force, with fewer nodes."""
    seed, horizon, stay = inst
    game = _instance(seed, horizon, stay)
    ref = solve(game, "bruteforce")
    result = solve(game, prune=sorted(rules), order=order, seed=seed)
    _check_answer(game, result, ref)
    assert result.nodes <= ref.nodes
    return game, ref


@pytest.mark.parametrize("rule", RULES)
@settings(max_examples=12, deadline=None)
@given(inst=instances)
def test_each_rule_alone_matches_bruteforce(rule, inst):
    seed, horizon, stay = inst
    game = _instance(seed, horizon, stay)
    ref = solve(game, "bruteforce")
    _check_answer(game, solve(game, prune=[rule]), ref)
    rest = [r for r in RULES if r != rule]
    _check_answer(game, solve(game, prune=rest), ref)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10**6), st.integers(2, 3))
def test_policy_is_the_best_reply_to_each_guard_move(seed, horizon):
    game = _instance(seed, horizon)
    ref = solve(game, "bruteforce")
    mm = solve(game)
    exact = exact_values(game)
    a1 = mm.agent_path[1]
    assert set(mm.policy) == set(game.moves[game.guard_start])
    for g1, a2 in mm.policy.items():
        # value of the subgame after (a1, g1) when the agent answers a2, vs its best answer
        state = game.apply(game.apply(game.initial_state(), a1), g1)
        best = max(exact(game.apply(state, m)) for m in game.legal_moves(state))
        assert close(exact(game.apply(state, a2)), best)
    assert set(ref.policy) == set(mm.policy)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 6))
def test_counting_matches_enumeration_and_walk_identity(seed, horizon):
    game = random_graph_game(seed, n=4, horizon=min(horizon, 3), extra_edges=1)
    assert solve(game, "bruteforce").nodes == bruteforce_nodes(game)
    # with d moves everywhere (complete graph with stay) the tree has sum_{i=1..2T} d^i nodes
    import networkx as nx
    import numpy as np

    d = 3
    full = nx.complete_graph(d)
    from roadmap_stealth.game import StealthGame

    g = StealthGame(full, np.zeros((d, d), bool), 0, 1, horizon, 1.0, reward=ZeroReward())
    assert bruteforce_nodes(g) == sum(d**i for i in range(1, 2 * horizon + 1))


@pytest.mark.parametrize("method", ["bruteforce", "alphabeta", "minimax"])
def test_budget_returns_a_proven_lower_bound(method):
    game = random_graph_game(11, n=7, horizon=4, extra_edges=4)
    exact = solve(game, "bruteforce").value
    for max_nodes in (0, 10, 200):
        result = solve(game, method, max_nodes=max_nodes)
        assert not result.interrupted
        assert result.optimal == close(result.value, exact) or not result.optimal
        assert result.value <= exact + TOL
        assert result.optimal or result.nodes <= max_nodes + 1  # the node that trips counts
        if max_nodes == 0:
            assert not result.optimal
        # the reported value is what its strategy guarantees: the play is consistent
        assert len(result.agent_path) == game.horizon + 1
    assert solve(game, method, max_seconds=60).optimal


def test_keyboard_interrupt_returns_best_so_far(monkeypatch):
    game = random_graph_game(2, n=7, horizon=4, extra_edges=4)
    calls = {"n": 0}

    def stop(self, nodes):
        calls["n"] += 1
        if calls["n"] > 2:
            raise KeyboardInterrupt
        return False

    monkeypatch.setattr(Termination, "should_stop", stop)
    monkeypatch.setattr("roadmap_stealth.search.termination.CHECK_EVERY", 1)
    result = solve(game, "minimax", max_nodes=10**9)
    assert result.interrupted and not result.optimal
    exact = solve(game, "bruteforce").value
    assert result.value <= exact + TOL
    assert result.value_lower == result.value and exact <= result.value_upper + TOL
    data = result.to_json()
    assert (data["value_lower"], data["value_upper"]) == (result.value_lower, result.value_upper)


def test_guard_best_response_is_optimal_against_a_fixed_path():
    game = random_graph_game(4, n=5, horizon=3)
    path = [game.agent_start] * 4
    best, guard = guard_best_response(game, path)
    brute = max(sum(game.detect[g][a] for g, a in zip(gp[1:], path[1:], strict=True))
                for gp in _walks(game, game.guard_start, 3))
    assert best == brute
    assert sum(game.detect[g][a] for g, a in zip(guard[1:], path[1:], strict=True)) == best


def _walks(game, start, steps):
    if steps == 0:
        return [[start]]
    return [w + [v] for w in _walks(game, start, steps - 1) for v in game.moves[w[-1]]]


def test_unknown_names_are_solver_errors():
    game = random_graph_game(0)
    with pytest.raises(SolverError, match="unknown method"):
        solve(game, "nope")
    with pytest.raises(SolverError, match="unknown pruning rule"):
        solve(game, prune=["alphabeta", "magic"])
    with pytest.raises(SolverError, match="unknown pruning rule"):
        solve(game, "alphabeta", prune=["tt"])
    with pytest.raises(SolverError, match="order"):
        solve(game, order="sideways")
    with pytest.raises(SolverError, match="max_nodes"):
        solve(game, max_nodes=-1)
    assert solver_class("minimax").name == "minimax"


def test_random_order_is_seeded():
    game = random_graph_game(9, n=7, horizon=3, extra_edges=4)
    a = [solve(game, "alphabeta", order="random", seed=s).nodes for s in range(4)]
    b = [solve(game, "alphabeta", order="random", seed=s).nodes for s in range(4)]
    assert a == b


def test_result_json_has_the_promised_fields():
    game = random_graph_game(3)
    data = solve(game).to_json()
    for key in ("value", "value_lower", "value_upper", "agent_path", "guard_path", "detections",
                "area", "nodes", "seconds", "optimal", "method", "policy"):
        assert key in data
    assert data["value_lower"] == data["value_upper"] == data["value"]
    assert all(len(p) == 2 for p in data["agent_path"])


def test_rule_combinations_exhaustive_on_one_instance():
    game = random_graph_game(21, n=6, horizon=3)
    ref = solve(game, "bruteforce").value
    for k in range(len(RULES) + 1):
        for rules in itertools.combinations(RULES, k):
            assert close(solve(game, prune=rules, policy=False).value, ref), rules


def test_user_reward_without_transfer_bound_still_solves():
    import networkx as nx
    import numpy as np

    from roadmap_stealth.game import StealthGame

    graph = nx.cycle_graph(5)
    det = np.eye(5, dtype=bool) | np.roll(np.eye(5, dtype=bool), 1, axis=1)
    visits = VisitedNodesReward(worth=sum, step_gain=10.0, transfer=False)
    game = StealthGame(graph, det, 0, 2, 3, 2.0, reward=visits)
    assert close(solve(game).value, solve(game, "bruteforce").value)


@settings(max_examples=40, deadline=None)
@given(instances, st.sets(st.sampled_from(RULES)))
# a guard reply's lower bound rounded an ulp above the replies' smallest upper bound: every
# reply was cut and the principal variation came back short
@example(inst=(233, 3, False), rules={"sibling", "alphabeta", "reach", "evasion"})
def test_goal_reward_games_match_bruteforce(inst, rules):
    import numpy as np

    from roadmap_stealth.game import GoalReward, StealthGame

    seed, horizon, stay = inst
    base = _instance(seed, horizon, stay)
    rng = np.random.default_rng(seed)
    reward = GoalReward(rng.uniform(0, 10, base.n).tolist(), weight=float(rng.uniform(1, 60)))
    game = StealthGame(base.graph, base.detect_matrix, base.agent_start, base.guard_start,
                       horizon, base.penalty, reward=reward, allow_stay=stay)
    ref = solve(game, "bruteforce")
    _check_answer(game, solve(game, prune=sorted(rules)), ref)


def test_long_horizons_run_under_a_budget_without_recursion_errors():
    from roadmap_stealth.errors import GameError

    game = random_graph_game(6, n=6, horizon=1500)
    for method in ("bruteforce", "alphabeta", "minimax"):
        result = solve(game, method, max_nodes=20_000)
        assert not result.optimal and len(result.agent_path) == 1501
    with pytest.raises(GameError, match="above the limit"):
        random_graph_game(6, n=6, horizon=10**6)


@pytest.mark.slow
@settings(max_examples=3000, deadline=None)
@given(instances, st.sets(st.sampled_from(RULES)), st.sampled_from(["given", "random"]))
def test_long_sweep_every_rule_set_matches_bruteforce(inst, rules, order):
    """The same differential check, thousands of times (run by hand: pytest -m slow)."""
    game, ref = _differential(inst, rules, order)
    full = solve(game)
    assert ref.nodes >= solve(game, "alphabeta").nodes >= full.nodes


@pytest.mark.parametrize("seed", range(12))
def test_detection_tables_too_big_to_hold_are_not_truncated(monkeypatch, seed):
    game = random_graph_game(seed, horizon=4)
    monkeypatch.setattr(core, "MAX_EVASION_ENTRIES", game.n * game.n * 3)  # < n^2 (T + 2)
    assert game.evasion_tables() is None
    exact = solve(game, "bruteforce").value
    assert solve(game, "minimax").value == pytest.approx(exact, rel=1e-9, abs=1e-9)
    mcts = solve(game, "mcts", iterations=2_000, seed=seed)
    tol = 1e-9 * max(1.0, abs(exact))
    assert mcts.stats["value_lower"] - tol <= exact <= mcts.stats["value_upper"] + tol
    if mcts.optimal:
        assert mcts.value == pytest.approx(exact, rel=1e-9, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(instances)
def test_capped_reach_bounds_stay_sound(inst):
    """Past its work budget the tight gain bound falls back to the union of every node's
    regions (large raster games): still admissible, so every solver still matches brute force."""
    from roadmap_stealth.game.rewards import ExplorationReward

    seed, horizon, stay = inst
    game = _instance(seed, horizon, stay)
    ref = solve(game, "bruteforce")
    reward = game.reward
    assert isinstance(reward, ExplorationReward)
    reward.REACH_WORK = 1  # every level past the first gives up tightness
    reward.prepare(game.balls)
    reward.clear_caches()
    assert reward._reach_depth == 1
    for k in range(horizon + 1):
        for v in range(game.n):
            seen = 0
            for u in game.balls[k][v]:
                seen |= reward.node_bits[u]
            assert reward.reach_bits(v, k) & seen == seen  # covers what is really reachable
    for method in ("alphabeta", "minimax", "mcts"):
        result = solve(game, method, **({"iterations": 4000} if method == "mcts" else {}))
        if method != "mcts" or result.optimal:
            assert close(result.value, ref.value), method
