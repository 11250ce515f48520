"""The search shared with a forked worker (search/split.py) answers as the sequential search:
the same value, principal variation, step-2 policy and optimality on random games (the node
counts may differ); budgets, stops and failing workers keep working."""

from __future__ import annotations

import os
import time

import pytest
from conftest import close
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.game.instances import grid_game, random_graph_game
from roadmap_stealth.search import RULES, Termination, minimax, solve, split
from roadmap_stealth.search.termination import BudgetExhausted

pytestmark = pytest.mark.skipif(not split.can_split(Termination()),
                                reason="no fork or fewer than two CPUs here")

TOL = 1e-9


def _answer(result):
    return (result.value, result.agent_path, result.guard_path, list(result.policy.items()),
            result.optimal)


def _sequential(game, **kwargs):
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(minimax, "can_split", lambda termination: False)
        return solve(game, **kwargs)


def _shared(game, **kwargs):
    """Solved with every root and policy search shared; this process waits a little before
    each of its jobs, so that the worker takes some however small they are."""
    home = os.getpid()

    def split_jobs(count, job, poll, **options):
        def slower_here(i, board):
            if os.getpid() == home:
                time.sleep(0.005)
            return job(i, board)

        return split.split_jobs(count, slower_here, poll, **options)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(minimax, "SPLIT_MIN_NODES", 0)
        patch.setattr(minimax, "split_jobs", split_jobs)
        return solve(game, **kwargs)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(3, 5), st.booleans(),
       st.sets(st.sampled_from(RULES)))
def test_shared_search_answers_as_the_sequential_one(seed, horizon, stay, drop):
    n = 8 if horizon <= 4 else 6
    game = random_graph_game(seed, n=n, horizon=horizon, extra_edges=4, allow_stay=stay)
    rules = [r for r in RULES if r not in drop or r in ("alphabeta", "ordering")]
    alone = _sequential(game, prune=rules)
    shared = _shared(game, prune=rules)
    assert _answer(shared) == _answer(alone)
    assert close(shared.value, solve(game, "bruteforce").value)


def test_shared_search_on_a_floor_plan_answers_as_the_sequential_one():
    text = ("#########\n"
            "#...#...#\n"
            "#.#...#.#\n"
            "#...#...#\n"
            "#########\n")
    game = grid_game(text, (1, 1), (7, 3), 6, 1.0)
    alone = _sequential(game)
    shared = _shared(game)
    assert _answer(shared) == _answer(alone)
    assert shared.stats["split_jobs"] > 0 and shared.stats["split_worker_nodes"] > 0


def test_below_the_threshold_the_root_search_is_the_sequential_one():
    """The root's own loop (split_root, nothing shared) creates the same nodes as the
    recursion's."""
    for seed in range(20):
        game = random_graph_game(seed, n=8, horizon=4, extra_edges=4)
        alone = _sequential(game)
        here = solve(game)
        assert _answer(here) == _answer(alone)
        assert here.nodes == alone.nodes and here.stats == alone.stats


def test_a_node_budget_is_kept_by_the_sequential_search(monkeypatch):
    game = random_graph_game(3, n=8, horizon=4, extra_edges=4)
    with monkeypatch.context() as patch:
        patch.setattr(minimax, "SPLIT_MIN_NODES", 0)
        result = solve(game, max_nodes=10**6)
    assert "split_jobs" not in result.stats and result.optimal


@pytest.mark.parametrize("stop_after", [1, 3, 8, 20])
def test_a_time_budget_stops_both_processes_with_proven_bounds(monkeypatch, stop_after):
    """A clock that runs out after ``stop_after`` polls (in each process: the worker's copy
    counts on its own): the answer is a proven lower bound, the interval holds the value."""
    game = random_graph_game(5, n=8, horizon=5, extra_edges=4)
    exact = solve(game, "bruteforce").value
    ticks = [0]

    def clock():
        ticks[0] += 1
        return 0.0 if ticks[0] <= stop_after else 100.0

    monkeypatch.setattr(minimax, "SPLIT_MIN_NODES", 0)
    monkeypatch.setattr("roadmap_stealth.search.termination.CHECK_EVERY", 4)
    solver = minimax.MinimaxSolver(game)
    result = solver.solve(Termination(max_seconds=1.0, clock=clock, started=0.0))
    assert result.value <= exact + TOL
    assert result.value_lower - TOL <= exact <= result.value_upper + TOL
    value, _ = game.play_value(result.agent_path, result.guard_path)
    assert value >= result.value - TOL or not result.optimal


def _squares(i, board):
    board[i] = float(i * i)
    return i * i, {}, 0, {}


def test_split_jobs_runs_every_job_once():
    got = split.split_jobs(12, _squares, lambda: None, start=2, board=[5.0, 7.0])
    assert got == {i: (i * i, {}, 0, {}) for i in range(2, 12)}


def test_a_failing_worker_leaves_its_jobs_to_this_process():
    home = os.getpid()

    def job(i, board):
        if os.getpid() != home:
            raise RuntimeError("worker trouble")
        return i

    assert split.split_jobs(6, job, lambda: None) == {i: i for i in range(6)}


def test_a_dying_worker_leaves_its_jobs_to_this_process():
    home = os.getpid()

    def job(i, board):
        if os.getpid() != home:
            os._exit(3)
        return -i

    assert split.split_jobs(5, job, lambda: None) == {i: -i for i in range(5)}


def test_a_stop_while_waiting_ends_the_worker_and_keeps_the_finished_jobs():
    home = os.getpid()

    def job(i, board):
        if os.getpid() != home:
            time.sleep(30)  # ended by the stop, long before this
        return i

    def poll():
        raise BudgetExhausted

    with pytest.raises(BudgetExhausted) as caught:
        split.split_jobs(3, job, poll)
    assert set(caught.value.finished) <= {0, 1, 2} and caught.value.running is None
    assert all(caught.value.finished[i] == i for i in caught.value.finished)
