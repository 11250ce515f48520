"""Acceptance: on near-tie instances of the bundled 10 x 10 grid at T = 3 (best and second-best
first moves within 0.25 area units), MCTS recommends an optimal first move in >= 95% of 50 seeded
runs within 2,000 iterations.

The instances were found by scanning random start pairs with the exact solver; the test
recomputes every first move's exact value (plain memoised minimax) and checks the near-tie
property before judging MCTS, so nothing here is a stored answer.
"""

import functools

import pytest

from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.search import solve
from roadmap_stealth.testing import first_move_values

T, ITERATIONS, SEEDS, RATE = 3, 2000, range(50), 0.95

#: (agent, guard, P). The first three defeat textbook UCT (0/50 optimal at 2,000 iterations).
NEAR_TIES = [
    ((1.5, 6.5), (0.5, 7.5), 30.0), ((4.5, 5.5), (6.5, 6.5), 30.0),
    ((1.5, 0.5), (8.5, 2.5), 1.0), ((8.5, 2.5), (9.5, 3.5), 1.0),
    ((4.5, 5.5), (6.5, 4.5), 10.0), ((6.5, 0.5), (7.5, 1.5), 3.0),
    ((4.5, 5.5), (3.5, 5.5), 1.0), ((6.5, 1.5), (1.5, 6.5), 3.0),
    ((4.5, 7.5), (4.5, 9.5), 3.0), ((4.5, 7.5), (8.5, 6.5), 10.0),
    ((6.5, 1.5), (6.5, 7.5), 1.0), ((9.5, 4.5), (1.5, 5.5), 30.0),
    ((8.5, 7.5), (0.5, 3.5), 30.0), ((7.5, 2.5), (5.5, 9.5), 3.0),
    ((4.5, 7.5), (5.5, 7.5), 5.0), ((9.5, 5.5), (0.5, 1.5), 10.0),
    ((4.5, 7.5), (2.5, 5.5), 1.0), ((1.5, 0.5), (0.5, 1.5), 1.0),
    ((4.5, 8.5), (9.5, 0.5), 1.0), ((2.5, 0.5), (8.5, 5.5), 30.0),
    ((7.5, 1.5), (9.5, 6.5), 3.0), ((1.5, 6.5), (4.5, 3.5), 1.0),
    ((6.5, 0.5), (0.5, 5.5), 5.0), ((6.5, 2.5), (1.5, 3.5), 3.0),
    ((4.5, 1.5), (6.5, 7.5), 30.0), ((3.5, 4.5), (2.5, 0.5), 30.0),
    ((7.5, 1.5), (5.5, 2.5), 30.0), ((3.5, 8.5), (6.5, 5.5), 5.0),
    ((6.5, 0.5), (9.5, 4.5), 10.0), ((6.5, 9.5), (1.5, 8.5), 1.0),
    ((1.5, 0.5), (8.5, 4.5), 1.0), ((1.5, 8.5), (8.5, 4.5), 30.0),
    ((2.5, 0.5), (8.5, 5.5), 5.0), ((4.5, 5.5), (7.5, 0.5), 5.0),
    ((1.5, 0.5), (7.5, 0.5), 1.0), ((1.5, 0.5), (6.5, 9.5), 1.0),
]


@functools.cache
def _grid_text():
    return bundled_map("grid_10x10.txt").read_text()


def success_rate(agent, guard, penalty, **options):
    game = grid_game(_grid_text(), agent, guard, T, penalty)
    values, _ = first_move_values(game)
    ranked = sorted(set(values.values()), reverse=True)
    assert len(ranked) >= 2 and 0 < ranked[0] - ranked[1] < 0.25  # a genuine near tie
    best = ranked[0]
    hits = 0
    for seed in SEEDS:
        result = solve(game, "mcts", seed=seed, iterations=ITERATIONS, **options)
        assert result.stats["iterations"] <= ITERATIONS
        hits += abs(values[result.agent_path[1]] - best) <= 1e-9 * max(1.0, abs(best))
    return hits / len(SEEDS)


@pytest.mark.parametrize("agent,guard,penalty", NEAR_TIES[:3])
def test_mcts_finds_an_optimal_first_move_on_near_ties(agent, guard, penalty):
    assert success_rate(agent, guard, penalty) >= RATE


@pytest.mark.slow
@pytest.mark.parametrize("agent,guard,penalty", NEAR_TIES)
def test_mcts_near_tie_sweep(agent, guard, penalty):
    assert success_rate(agent, guard, penalty) >= RATE
