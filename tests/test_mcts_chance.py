"""MCTS through chance nodes (search/mcts_chance.py, docs/mcts.md "Guards with behaviours"):
sampled outcomes, proven intervals through chance nodes, against the brute-force joint
expectimax of ``roadmap_stealth.testing`` on small random games with random, patrol, alert and
mixed teams."""

from __future__ import annotations

import functools
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import InputError, SolverError
from roadmap_stealth.game import build_game
from roadmap_stealth.game.behaviours import CHANCE, Adversary, Patrol, RandomWalk, with_behaviours
from roadmap_stealth.game.instances import random_behaviour_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.search.mcts_chance_readout import walk_floor
from roadmap_stealth.testing import (
    BEHAVIOUR_MIXES,
    exact_values,
    expectimax_value,
    first_move_values,
    joint_minimax_value,
    tree_nodes,
)

SMALL = settings(max_examples=40, deadline=None)
MIXES = st.sampled_from(BEHAVIOUR_MIXES)
#: option sets: the presets and single switches flipped (bounds, transpositions, tail, rollout)
OPTIONS = st.sampled_from([
    {}, {"preset": "paper"}, {"preset": "uct"}, {"transpositions": False}, {"tail": 0},
    {"tail": 1}, {"rollout": "random"}, {"ordering": False, "order": "random"},
    {"prune": ["backup"]}, {"prune": ["sibling", "reach", "evasion"]},
])
GRID = str(bundled_map("grid_10x10.txt"))


def _game(seed, mix, horizon, stay=True):
    return random_behaviour_game(seed, mix, n=5, horizon=horizon if len(mix) < 3 else 2,
                                 allow_stay=stay)


def _close(x, y):
    return abs(x - y) <= 1e-7 * max(1.0, abs(y))


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3),
       iterations=st.integers(1, 300), options=OPTIONS, stay=st.booleans())
def test_the_interval_holds_the_exact_expected_value(seed, mix, horizon, iterations, options,
                                                      stay):
    game = _game(seed, mix, horizon, stay)
    exact = expectimax_value(game)
    result = solve(game, "mcts", iterations=iterations, seed=seed, **options)
    assert result.method == "mcts"
    assert result.value_lower - 1e-7 <= exact <= result.value_upper + 1e-7
    assert result.value_lower - 1e-9 <= result.value <= result.value_upper + 1e-9
    if result.optimal:
        assert _close(result.value, exact)
        assert result.stats["move_proven"]


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3),
       iterations=st.integers(1, 200), options=OPTIONS)
def test_every_node_of_the_tree_holds_its_exact_value(seed, mix, horizon, iterations, options):
    """Each node's interval holds the exact future value of its state (past detections are
    zeroed in a node's state), chance nodes and unvisited outcomes included."""
    game = _game(seed, mix, horizon)
    result = solve(game, "mcts", iterations=iterations, seed=seed, keep_tree=True, **options)
    value = exact_values(game)
    for node in tree_nodes(result.tree.root):
        v = value(node.state)
        assert node.lower - 1e-7 <= v <= node.upper + 1e-7
        if node.player == CHANCE and node.children is not None:
            assert sum(node.probs) == pytest.approx(1.0)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(2, 4))
def test_a_generous_budget_chooses_an_optimal_first_move(seed, mix, horizon):
    """The default search with 2,000 iterations on games of 7 nodes: the chosen first move's
    exact expected value is the optimum (proofs may stop the search earlier)."""
    game = random_behaviour_game(seed, mix, n=7, horizon=horizon if len(mix) < 3 else 2)
    values, best = first_move_values(game)
    result = solve(game, "mcts", iterations=2000, seed=seed)
    assert _close(values[result.agent_path[1]], best)


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3))
def test_the_line_is_a_legal_most_likely_play(seed, mix, horizon):
    """Along the reported line every behaving guard takes its most probable outcome (the first
    among equals) and every move is legal; the detections are the line's."""
    game = _game(seed, mix, horizon)
    result = solve(game, "mcts", iterations=200, seed=seed)
    state = game.initial_state()
    for t in range(1, game.horizon + 1):
        state = game.apply(state, result.agent_path[t])
        while state.turn != 0:
            i = game.mover(state)
            if game.current_player(state) == CHANCE:
                assert result.guard_paths[i][t] == game.chance_outcomes(state)[0][0]
            state = game.apply(state, result.guard_paths[i][t])
    assert state.detections == result.detections


def _walk_value(game, walk):
    """The expected value of the agent walking ``walk`` whatever happens: chance nodes
    weighed, adversaries minimising, through the play interface."""
    def value(state):
        if game.is_terminal(state):
            return game.returns(state)
        if state.turn == 0:
            return value(game.apply(state, walk[state.t + 1]))
        if game.current_player(state) == CHANCE:
            return sum(float(p) * value(game.apply(state, m))
                       for m, p in game.chance_outcomes(state))
        return min(value(game.apply(state, m)) for m in game.legal_moves(state))

    return value(game.initial_state())


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, horizon=st.integers(1, 3),
       data=st.data())
def test_a_walks_floor_is_a_proven_lower_bound(seed, mix, horizon, data):
    """A fixed walk's floor never exceeds what the walk secures (equals it without
    adversaries: the behaving guards' chains are exact), nor the first move's exact value."""
    game = _game(seed, mix, horizon)
    walk = [game.agent_start]
    for _ in range(game.horizon):
        walk.append(data.draw(st.sampled_from(game.moves[walk[-1]])))
    tree = solve(game, "mcts", iterations=1, keep_tree=True).tree
    floor, secured = walk_floor(tree, walk), _walk_value(game, walk)
    assert floor <= secured + 1e-9
    if not game.adversaries:
        assert _close(floor, secured)
    s1 = game.apply(game.initial_state(), walk[1])
    assert floor <= exact_values(game)(s1) + 1e-9


@SMALL
@given(seed=st.integers(0, 10_000), mix=MIXES, iterations=st.integers(1, 400))
def test_same_seed_same_answer(seed, mix, iterations):
    game = _game(seed, mix, 3)
    runs = [solve(game, "mcts", iterations=iterations, seed=seed, preset="paper").to_json()
            for _ in range(2)]
    for run in runs:
        run.pop("seconds")
    assert runs[0] == runs[1]


@SMALL
@given(seed=st.integers(0, 10_000), guards=st.integers(1, 2), horizon=st.integers(1, 3),
       iterations=st.integers(1, 300))
def test_an_all_adversary_behaviour_game_is_the_team_game(seed, guards, horizon, iterations):
    game = random_behaviour_game(seed, ("adversary",) * guards, n=5, horizon=horizon)
    exact = joint_minimax_value(game)
    result = solve(game, "mcts", iterations=iterations, seed=seed)
    assert result.value_lower - 1e-7 <= exact <= result.value_upper + 1e-7
    if result.optimal:
        assert _close(result.value, exact)


@functools.cache
def _grid():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


@pytest.mark.parametrize(("guards", "expected"), [
    ([(9.5, 9.5)], (53.283911135302446, 539, [79, 80, 70, 69, 63, 53], True)),
    ([(9.5, 9.5), (0.5, 9.5)], (52.19743589744019, 2124, [79, 80, 81, 82, 83, 84], False)),
])
def test_games_without_behaviours_are_searched_as_before(guards, expected):
    """One guard and an adversary team: the plain tree, the same values, paths and nodes."""
    plan, graph = _grid()
    game = build_game(plan, graph, agent=(0.5, 0.5),
                      guard=guards if len(guards) > 1 else guards[0], horizon=5, penalty=5.0)
    result = solve(game, "mcts", iterations=1500, seed=3)
    assert (result.value, result.nodes, result.agent_path, result.optimal) == expected
    assert "chance_nodes" not in result.stats


def test_a_random_guard_on_a_grid_keeps_an_honest_interval():
    plan, graph = _grid()
    base = build_game(plan, graph, agent=(0.5, 0.5), guard=(4.5, 4.5), horizon=4, penalty=5.0)
    game = with_behaviours(base, RandomWalk(alert=True))
    exact = solve(game, "minimax").value
    result = solve(game, "mcts", iterations=500, seed=0)
    assert result.value_lower - 1e-7 <= exact <= result.value_upper + 1e-7
    assert result.stats["chance_nodes"] == "sampled"
    assert set(result.policy) <= set(game.moves[game.guard_starts[0]])


def test_options_the_chance_tree_does_not_play_are_refused():
    game = _game(1, ("random",), 2)
    with pytest.raises(SolverError, match="macro-actions are not available"):
        solve(game, "mcts", macro=4)
    plan, graph = _grid()
    plain = build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=2, penalty=5.0)
    tree = solve(plain, "mcts", iterations=5, keep_tree=True).tree
    with pytest.raises(SolverError, match="subtree reuse"):
        solve(with_behaviours(plain, RandomWalk()), "mcts", warm_start=tree)
    with pytest.raises(InputError, match="subtree reuse"):
        simulate(plan, graph, MissionSpec((0.5, 0.5), (9.5, 9.5), 2, 2, 5.0, planner="mcts",
                                          behaviours=RandomWalk(), reuse=True))


def test_missions_plan_against_behaviours_with_mcts():
    plan, graph = _grid()
    spec = MissionSpec((0.5, 0.5), [(9.5, 9.5), (0.5, 9.5)], 4, 3, 5.0, planner="mcts",
                       planner_options={"iterations": 300},
                       behaviours=[RandomWalk(), Patrol(((5.5, 5.5), (9.5, 0.5)), alert=True)],
                       seed=4)
    runs = [simulate(plan, graph, spec).to_json() for _ in range(2)]
    for run in runs:
        for key in [k for k in run if "seconds" in k]:
            run.pop(key)
        for step in run["steps"]:
            step.pop("planning_seconds")
    assert runs[0] == runs[1]
    assert runs[0]["plan_against"] == "behaviour" and runs[0]["planner"] == "mcts"
    adversary = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), (9.5, 9.5), 3, 2, 5.0, planner="mcts", behaviours=[Adversary()], seed=4))
    assert len(adversary.agent_path) == 4


def test_solve_reports_the_interval_in_json_and_text(run_cli):
    common = ("solve", GRID, "--agent", "0.5,0.5", "--guard", "4.5,4.5", "-T", "4", "-P", "5",
              "--guard-behaviour", "random", "--method", "mcts", "--iterations", "50")
    code, out, err = run_cli(*common, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["method"] == "mcts" and data["guard_behaviours"] == ["random"]
    assert data["value_lower"] <= data["value"] <= data["value_upper"]
    assert data["optimal"] is False
    code, out, err = run_cli(*common)
    assert code == 0, err
    assert "proven value interval [" in out and "estimated by sampling" in out
