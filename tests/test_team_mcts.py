"""MCTS against a team of guards (docs/mcts.md "Teams"): the joint guard move searched as one
sub-ply per guard, checked against the brute force over joint guard moves that reads only the
raw tables (``joint_minimax_value``) and the exact values of every state (``exact_values``):
intervals always hold the exact value, ``optimal`` only when proven, convergence to the exact
value given enough iterations, and the same answer for the same seed."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game import State
from roadmap_stealth.game.instances import random_graph_game, random_team_game
from roadmap_stealth.game.regions import PolygonCover
from roadmap_stealth.game.team import TeamGame
from roadmap_stealth.search import solve
from roadmap_stealth.search.mcts import MCTSSolver, open_loop_floors
from roadmap_stealth.search.mcts_tree import SearchTree, open_loop_value
from roadmap_stealth.testing import exact_values, joint_minimax_value, tree_nodes

TOL = 1e-7


@st.composite
def team_games(draw, horizons=(1, 3)):
    """A random 5-7 node game against 2 or 3 guards with 1-3 kinds of detection table."""
    return random_team_game(draw(st.integers(0, 10**6)), guards=draw(st.integers(2, 3)),
                            n=draw(st.integers(5, 7)), horizon=draw(st.integers(*horizons)),
                            kinds=draw(st.integers(1, 3)), allow_stay=draw(st.booleans()))


def _close(x: float, y: float) -> bool:
    return math.isclose(x, y, abs_tol=TOL * max(1.0, abs(y)))


@settings(max_examples=40, deadline=None)
@given(team_games(), st.integers(1, 800), st.integers(0, 2**16),
       st.sampled_from(["default", "paper", "uct", "macro"]))
def test_interval_value_and_move_agree_with_the_joint_move_brute_force(game, iterations, seed,
                                                                      preset):
    exact = joint_minimax_value(game)
    value = exact_values(game)
    s0 = game.initial_state()
    result = solve(game, "mcts", seed=seed, iterations=iterations, preset=preset)
    scale = TOL * max(1.0, abs(exact))
    lo = -math.inf if result.value_lower is None else result.value_lower
    hi = math.inf if result.value_upper is None else result.value_upper
    assert lo - scale <= exact <= hi + scale
    assert lo - scale <= result.value <= hi + scale
    if result.optimal:
        assert _close(result.value, exact)
    first = game.node_ids.index(result.agent_path[1])
    if result.stats["move_proven"]:
        assert _close(value(game.apply(s0, first)), exact)
    for kid in result.stats["root_children"]:  # each first move's interval holds its value
        move_value = value(game.apply(s0, game.node_ids.index(kid["move"])))
        assert kid["lower"] is None or kid["lower"] <= move_value + scale
        if kid["option"] is None:  # an option's upper bound is the committed walk's
            assert kid["upper"] is None or move_value <= kid["upper"] + scale
    assert len(result.guard_paths) == game.team_size
    assert all(len(path) == game.horizon + 1 for path in result.guard_paths)


@settings(max_examples=25, deadline=None)
@given(team_games(), st.integers(1, 400), st.integers(0, 2**16),
       st.sampled_from(["default", "paper", "macro"]))
def test_every_node_interval_holds(game, iterations, seed, preset):
    value = exact_values(game)
    tree = SearchTree(game, MCTSSolver(game, preset=preset).options, seed)
    for _ in range(iterations):
        tree.iterate()
    for node in tree_nodes(tree.root):
        if node.option >= 0:  # committed to a walk (macro): its value is the walk's, not free
            continue
        exact = value(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        assert node.lower - TOL * max(1.0, abs(exact)) <= exact
        assert exact <= node.upper + TOL * max(1.0, abs(exact))
    for kid, floor in open_loop_floors(tree).items():
        exact = value(State(kid.t, kid.turn, kid.agent, kid.guard, kid.token, 0))
        assert floor <= exact + TOL * max(1.0, abs(exact))


@pytest.mark.parametrize("guards", [2, 3])
@pytest.mark.parametrize("seed", range(6))
def test_enough_iterations_prove_the_exact_value(guards, seed):
    game = random_team_game(seed, guards=guards, n=7, horizon=3, kinds=1 + seed % 2)
    exact = joint_minimax_value(game)
    result = solve(game, "mcts", seed=seed, iterations=50_000)
    assert result.optimal and result.stats["move_proven"]
    assert _close(result.value, exact)
    assert result.value_lower == result.value_upper == result.value
    # the proven principal variation plays to the value
    agent = [game.node_ids.index(v) for v in result.agent_path]
    guard_paths = [[game.node_ids.index(v) for v in p] for p in result.guard_paths]
    assert _close(game.play_value(agent, guard_paths)[0], exact)


def test_the_estimate_converges_without_proofs():
    """Plain UCT (no bounds at all) on a small 2-guard game: its estimate approaches the
    exact value as the iterations grow."""
    game = random_team_game(11, guards=2, n=5, horizon=2)
    exact = joint_minimax_value(game)
    errors = [abs(solve(game, "mcts", preset="uct", seed=3, iterations=n).value - exact)
              for n in (200, 20_000)]
    assert errors[1] <= max(0.5, 0.2 * errors[0])


@settings(max_examples=15, deadline=None)
@given(team_games(), st.integers(1, 300), st.integers(0, 2**16),
       st.sampled_from(["default", "paper", "macro"]))
def test_the_same_seed_gives_the_same_answer(game, iterations, seed, preset):
    runs = [solve(game, "mcts", seed=seed, iterations=iterations, preset=preset).to_json()
            for _ in range(2)]
    for run in runs:
        run.pop("seconds")
    assert runs[0] == runs[1]


@settings(max_examples=30, deadline=None)
@given(team_games(horizons=(1, 3)), st.randoms(use_true_random=False))
def test_a_walks_open_loop_value_bounds_every_joint_guard_play_from_below(game, rnd):
    walk = [game.agent_start]
    for _ in range(game.horizon):
        walk.append(rnd.choice(list(game.moves[walk[-1]])))
    tree = SearchTree(game, MCTSSolver(game).options, 0)
    floor = open_loop_value(tree, walk, game.guard_starts, game.initial_token())
    # the worst joint guard reply to the fixed walk, by brute force over sub-moves
    state, best = game.initial_state(), [math.inf]

    def worst(state, t):
        if game.is_terminal(state):
            best[0] = min(best[0], game.returns(state))
            return
        if game.current_player(state) == 0:
            worst(game.apply(state, walk[t + 1]), t + 1)
            return
        for move in game.legal_moves(state):
            worst(game.apply(state, move), t)

    worst(state, 0)
    assert floor <= best[0] + TOL * max(1.0, abs(best[0]))


def test_a_team_of_one_is_the_one_guard_game():
    one = random_graph_game(5, n=7, horizon=3)
    team = TeamGame(one.graph, one.detect_matrix, one.node_ids[one.agent_start],
                    [one.node_ids[one.guard_start]], one.horizon, one.penalty,
                    visibility=PolygonCover(list(one.polygons)))
    roots = []
    for game in (one, team):
        tree = SearchTree(game, MCTSSolver(one).options, 0)  # solvers send a team of one away
        while not tree.settled():
            tree.iterate()
        roots.append(tree.root.lower)
    assert tree.team is not None and _close(roots[1], roots[0])


def test_a_time_budget_holds_against_a_team():
    game = random_team_game(2, guards=3, n=7, horizon=4, kinds=3)
    result = solve(game, "mcts", max_seconds=0.3, seed=0, iterations=10**9)
    assert result.seconds < 1.5
    exact = joint_minimax_value(game)
    assert result.value_lower - 1e-7 <= exact <= result.value_upper + 1e-7


@pytest.mark.parametrize("seed", range(4))
def test_macro_actions_prove_the_exact_value_against_a_team(seed):
    """Options are walks the agent could make move by move and the guards keep every reply,
    so the free root's value is the game's."""
    game = random_team_game(seed, guards=2, n=9, horizon=4, extra_edges=2)
    exact = joint_minimax_value(game)
    result = solve(game, "mcts", preset="macro", seed=seed, iterations=60_000,
                   macro_spacing=1)
    assert result.value_lower - 1e-7 <= exact <= result.value_upper + 1e-7
    assert result.optimal and _close(result.value, exact)


@pytest.mark.parametrize("horizon, iterations", [(1, 2), (2, 1), (3, 1)])
def test_uct_reports_a_finite_value_when_it_recommends_an_unvisited_move(horizon, iterations):
    """UCT keeps no bounds, so an unvisited first move has no mean (the midpoint of an infinite
    interval); recommended for its proven floor, the floor is what is reported."""
    game = random_team_game(0, guards=3, n=5, horizon=horizon, kinds=1, allow_stay=True)
    result = solve(game, "mcts", seed=0, iterations=iterations, preset="uct")
    exact = joint_minimax_value(game)
    assert math.isfinite(result.value)
    assert result.value_lower <= exact + TOL * max(1.0, abs(exact))
    assert result.value_lower <= result.value <= result.value_upper
    assert result.stats["value_estimate"] == result.value
