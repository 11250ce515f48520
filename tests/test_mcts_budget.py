"""MCTS time budgets, driven by a fake clock (no wall-clock assertion anywhere): the search polls
after every iteration, so it stops within one iteration of its budget whatever an iteration
costs; the one-off tables of the tight bounds get at most a share of the budget, and the
bounds of a search that skipped them stay sound."""

import math

import pytest

from roadmap_stealth.game import State
from roadmap_stealth.game.core import EvasionTables
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.search import Termination
from roadmap_stealth.search.mcts import MCTSSolver, run_iterations
from roadmap_stealth.search.mcts_options import MCTSOptions
from roadmap_stealth.search.mcts_tree import WARM_UP_SHARE, SearchTree
from roadmap_stealth.testing import exact_values, tree_nodes


class FakeClock:
    """Time that moves only when told to."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _charged(tree: SearchTree, clock: FakeClock, cost) -> list[float]:
    """Make every iteration of ``tree`` advance ``clock`` by ``cost(i)`` (i = 1, 2, ...)."""
    iterate, charged = tree.iterate, []

    def costly() -> None:
        iterate()
        charged.append(cost(tree.iterations))
        clock.now += charged[-1]

    tree.iterate = costly
    return charged


def _big_game(seed: int = 1):
    return random_graph_game(seed, n=12, horizon=8, extra_edges=4)


# costs are binary fractions so that the fake clock's sums are exact
@pytest.mark.parametrize("budget, cost", [(1.0, 0.3), (1.0, 2**-7), (2**-3, 2**-13),
                                          (2**-7, 2**-19)])
def test_time_budget_stops_within_one_iteration(budget, cost):
    clock = FakeClock()
    term = Termination(max_seconds=budget, clock=clock)
    tree = SearchTree(_big_game(), MCTSOptions.uct(), 0, termination=term)  # never proven
    _charged(tree, clock, lambda _i: cost)
    run_iterations(tree, term, None)
    assert tree.iterations == math.ceil(budget / cost - 1e-9)
    assert budget <= term.elapsed() < budget + cost + 1e-12


def test_an_iteration_that_turns_expensive_overruns_by_that_iteration_only():
    # a cheap start followed by iterations 10,000 times dearer (a cold table being filled in):
    # a poll every 64 iterations would have overrun by up to 63 of them
    clock = FakeClock()
    term = Termination(max_seconds=1.0, clock=clock)
    tree = SearchTree(_big_game(2), MCTSOptions.uct(), 0, termination=term)
    charged = _charged(tree, clock, lambda i: 2**-17 if i <= 500 else 0.125)
    run_iterations(tree, term, None)
    assert term.elapsed() - 1.0 < charged[-1] + 1e-12
    assert tree.iterations == 500 + math.ceil((1.0 - 500 * 2**-17) / 0.125)


def test_node_and_iteration_budgets_are_exact():
    game = _big_game(3)
    tree = SearchTree(game, MCTSOptions.uct(), 0)
    run_iterations(tree, Termination(max_nodes=37), None)
    nodes = tree.nodes
    assert nodes >= 37
    tree = SearchTree(game, MCTSOptions.uct(), 0)
    run_iterations(tree, Termination(), 123)
    assert tree.iterations == 123


def test_evasion_tables_made_level_by_level_equal_the_whole_table():
    game = random_graph_game(4, n=9, horizon=6, extra_edges=3)
    whole = EvasionTables(game.moves, game.detect_matrix)
    whole.extend(6)
    steps = EvasionTables(game.moves, game.detect_matrix)
    for level in (0, 2, 3, 6):
        assert steps.extend(level, stop=lambda: False) == level
    assert steps.agent_first == whole.agent_first and steps.guard_first == whole.guard_first
    halted = EvasionTables(game.moves, game.detect_matrix)
    calls = iter(range(10))
    assert halted.extend(6, stop=lambda: next(calls) >= 2) == 2  # asked before each new level
    assert halted.agent_first == whole.agent_first[:3]


def _warmed(game, clock_step: float, budget: float = 1.0, options: MCTSOptions | None = None):
    """A tree whose warm-up reads a fake clock that moves ``clock_step`` per read."""
    clock = FakeClock()

    def ticking() -> float:
        clock.now += clock_step
        return clock.now

    term = Termination(max_seconds=budget, clock=ticking)
    return SearchTree(game, options or MCTSOptions(), 0, termination=term), term


@pytest.mark.parametrize("clock_step", [0.0, 0.01, 0.03, 0.1, 10.0])
def test_tables_that_do_not_fit_are_skipped_and_the_bounds_stay_sound(clock_step):
    game = random_graph_game(5, n=8, horizon=6, extra_edges=3)
    tree, term = _warmed(game, clock_step)
    levels = game.shared["evasion"].levels
    assert tree.evasion_levels == levels
    assert ("evasion" in tree.skipped) == (levels < game.horizon)
    assert set(tree.skipped) <= {"evasion", "reach"}
    if clock_step == 0.0:  # time never moves: every table fits
        assert tree.skipped == [] and tree.reserve == 0.0
    if clock_step >= 1.0:  # the first read is past the share: nothing is made
        assert tree.skipped == ["evasion", "reach"] and levels == 0
    # the warm-up keeps to its share of what the read-out reserve leaves, give or take the
    # reads of this clock, which move it (about ten, and six more for the read-out reserve's
    # repeated timings)
    assert term.elapsed() <= tree.reserve + WARM_UP_SHARE * 1.0 + 17 * clock_step
    v = exact_values(game)
    for _ in range(300):
        tree.iterate()
    for node in tree_nodes(tree.root):
        exact = v(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        assert node.lower - 1e-9 <= exact <= node.upper + 1e-9
    if tree.proven(tree.root):
        assert math.isclose(tree.root.lower, v(game.initial_state()), abs_tol=1e-7)


def test_a_later_search_of_the_same_game_goes_on_with_the_tables():
    game = random_graph_game(6, n=8, horizon=6, extra_edges=3)

    def clock() -> float:  # time passes only while evasion levels are made: 0.2 s each
        tables = game.shared.get("evasion")
        return 100.0 + 0.2 * (tables.levels if tables is not None else 0)

    first = SearchTree(game, MCTSOptions(), 0,
                       termination=Termination(max_seconds=1.0, clock=clock))
    # half of the 1 s budget: a second 0.2 s level would end past it
    assert first.evasion_levels == game.shared["evasion"].levels == 2
    second = SearchTree(game.with_starts(), MCTSOptions(), 0,
                        termination=Termination(max_seconds=1.0, clock=clock))
    assert second.evasion_levels == game.shared["evasion"].levels == 4
    assert first.skipped == second.skipped == ["evasion"]
    unbudgeted = SearchTree(game.with_starts(), MCTSOptions(), 0)
    assert unbudgeted.evasion_levels == game.horizon and unbudgeted.skipped == []


def test_solver_reports_the_skipped_tables_and_answers_legally():
    game = random_graph_game(7, n=10, horizon=6, extra_edges=3)
    clock = FakeClock()

    def ticking() -> float:
        clock.now += 0.3
        return clock.now

    # no exact slice: this is about the search's own warm-up
    result = MCTSSolver(game, seed=0, exact_share=0.0).solve(
        Termination(max_seconds=1.0, clock=ticking))
    assert result.stats["skipped_rules"] == ["evasion", "reach"]
    assert result.stats["iterations"] >= 1
    value, detections = game.play_value(result.agent_path, result.guard_path)
    assert detections == result.detections
    assert result.stats["value_lower"] <= result.value <= result.stats["value_upper"] + 1e-9


def test_the_read_out_reserve_ends_the_iterations_early():
    clock = FakeClock()
    term = Termination(max_seconds=1.0, clock=clock)
    tree = SearchTree(_big_game(8), MCTSOptions.uct(), 0, termination=term)
    assert tree.reserve == 0.0  # the fake clock did not move while the greedy move was timed
    _charged(tree, clock, lambda _i: 2**-6)
    run_iterations(tree, term, None, reserve=0.25)
    assert tree.iterations == 48 and term.elapsed() == 0.75
