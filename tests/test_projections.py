"""Seen areas summed on projections of the search's subtrees (``game/projections.py``) against
the whole arrangement and a plain per-region sum: the same integers, hence bit-identical floats,
and the exact search unchanged (value, paths, node count, statistics) when every subtree is
projected, checked against brute force too."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth import solve
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.game import projections as projections_module
from roadmap_stealth.game.arrangement import bits_of
from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.game.projections import (
    Projection,
    ProjectionTree,
    narrow,
    weighted_count,
    whole_projection,
)
from roadmap_stealth.game.rewards import ExplorationReward
from roadmap_stealth.roadmaps import grid_graph
from roadmap_stealth.search.first_moves import first_move_values
from roadmap_stealth.testing import (
    cell_centres,
    grid_plan,
    memo_minimax_value,
    random_grid,
)

ROOMS = """\
..........
.##....#..
.#.....#..
....##....
..#.......
"""


def _weights(arr, coarse: bool = False) -> list[int]:
    """Independent reference: the fixed-point region weights as make_arrangement rounds them
    (the coarse ones rounded up by the same shift)."""
    fine = [round(math.ldexp(a, arr.frac_bits)) for a in arr.region_areas]
    if not coarse:
        return fine
    shift = arr.frac_bits - arr.coarse_bits
    return [-((-w) >> shift) for w in fine]


def _region_sum(bits: int, weights: list[int]) -> int:
    return sum(w for r, w in enumerate(weights) if (bits >> r) & 1)


def _projected(patch, on: bool, wait: float = 0.0, sums: str = "planes") -> None:
    """Every announced subtree projected (on; at its first query, or after ``wait`` queries
    per node of its ball), or no projection at all (off); the projections' sums by bit planes
    or densely (``sums``)."""
    patch.setattr(ExplorationReward, "PROJECTION_MIN_REGIONS", 0 if on else 10**9)
    patch.setattr(ExplorationReward, "PROJECTION_SPLIT", 0)
    patch.setattr(ExplorationReward, "PROJECTION_MIN_STEPS", 1)
    patch.setattr(ExplorationReward, "PROJECTION_WAIT", wait)
    _sums_by(patch, sums)


def _sums_by(patch, sums: str) -> None:
    """Every projection's weighted counts by bit planes, or densely (every group times its
    weight)."""
    patch.setattr(projections_module, "DENSE_FIXED_NS", 1e18 if sums == "planes" else -1e18)


@pytest.fixture(scope="module")
def rooms_game():
    game = grid_game(ROOMS, (0.5, 0.5), (8.5, 4.5), 5, 2.0)
    assert not game.arrangement.uniform_units and game.arrangement.n_regions > 64
    return game


def _walk(game, rng, length: int) -> list[int]:
    path = [game.agent_start]
    for _ in range(length):
        moves = game.moves[path[-1]]
        path.append(int(moves[rng.integers(len(moves))]))
    return path


def _token(reward, path) -> int:
    token = reward.initial(path[0])
    for v in path[1:]:
        token = reward.advance(token, v)
    return token


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_chain_of_projections_sums_as_the_regions_do(rooms_game, seed):
    """Projections narrowed along a walk (each from the last): every covered token's units,
    reach groups and differences are the per-region sums of the whole arrangement's sets."""
    rng = np.random.default_rng(seed)
    game, arr = rooms_game, rooms_game.arrangement
    reward = game.reward
    fine, coarse = _weights(arr), _weights(arr, coarse=True)
    path = _walk(game, rng, game.horizon)
    chain = [whole_projection(arr, game.n)]
    for t in range(1, game.horizon):
        steps = game.horizon - t
        ball = tuple(game.balls[steps][path[t]])
        mask = sum(1 << v for v in set(ball))
        chain.append(narrow(chain[-1], _token(reward, path[:t + 1]), ball, mask))
    for t, projection in enumerate(chain):
        steps = game.horizon - t
        for end in range(max(t, 1), game.horizon + 1):
            token = _token(reward, path[:end + 1])
            assert projection.covers(token)
            seen = reward.seen_bits(token)
            assert projection.units(token) == _region_sum(seen, fine)
            node, left = path[end], game.horizon - end
            if t and left:
                ball = tuple(game.balls[left][node])
                reach = arr.union_bits(ball)
                got = projection.coarse_units(projection.reach_groups(node, left, ball)
                                              & ~projection.seen(token))
                assert got == _region_sum(reach & ~seen, coarse)
        if t:
            other = _token(reward, path[:t + 1] + _walk(game, rng, steps)[1:])
            if projection.covers(other):
                token = _token(reward, path)
                extra = reward.seen_bits(other) & ~reward.seen_bits(token)
                got = projection.coarse_units(projection.seen(other) & ~projection.seen(token))
                assert got == _region_sum(extra, coarse)


def test_the_tree_finds_the_deepest_subtree_and_projects_it_once(rooms_game):
    game, arr = rooms_game, rooms_game.arrangement
    reward = game.reward
    tree = ProjectionTree(arr, game.n, split=0, limit=100)
    a0 = game.agent_start
    a1 = game.moves[a0][-1]
    tok1 = _token(reward, [a0, a1])
    ball = tuple(game.balls[game.horizon - 1][a1])
    mask = sum(1 << v for v in ball)
    whole = tree.open(tok1, ball, mask, game.horizon - 1, 1)
    assert whole.size == arr.n_regions  # the announced subtree is not projected yet
    inside = tok1 | (1 << game.moves[a1][0])
    first = tree.find(inside)
    assert first is not whole and first.base == tok1 and first.size < arr.n_regions
    assert tree.find(inside) is first
    assert tree.find(1 << a0) is whole  # outside the subtree: the whole projection


def test_a_subtree_waits_for_its_queries_before_it_is_projected(rooms_game):
    """With ``wait``, the first queries from inside an announced subtree are answered by the
    projection above it, and the subtree is projected at the query that reaches the wait."""
    game, arr = rooms_game, rooms_game.arrangement
    reward = game.reward
    tree = ProjectionTree(arr, game.n, split=0, limit=100, wait=1.0)
    a0 = game.agent_start
    a1 = game.moves[a0][-1]
    tok1 = _token(reward, [a0, a1])
    ball = tuple(game.balls[game.horizon - 1][a1])
    whole = tree.open(tok1, ball, sum(1 << v for v in ball), game.horizon - 1, 1)
    inside = tok1 | (1 << game.moves[a1][0])
    answers = [tree.find(inside) for _ in range(len(ball))]
    assert all(p is whole for p in answers[:-1])
    assert answers[-1] is not whole and answers[-1].base == tok1
    assert answers[-1].units(inside) == whole.units(inside)
    assert tree.find(inside) is answers[-1]


@pytest.mark.parametrize(("method", "sums"),
                         [("minimax", "planes"), ("minimax", "dense"), ("mcts", "planes")])
def test_solvers_unchanged_when_every_subtree_is_projected(monkeypatch, method, sums):
    """The same game solved with every area on projections (summed by bit planes or
    densely) and on the whole arrangement: identical values, paths, node counts, statistics and
    first moves."""
    results = []
    for on in (False, True):
        _projected(monkeypatch, on, sums=sums)
        game = grid_game(ROOMS, (0.5, 0.5), (8.5, 4.5), 6, 2.0)
        options = {"seed": 3, "iterations": 400} if method == "mcts" else {}
        result = solve(game, method, **options)
        stats = {k: v for k, v in result.stats.items() if "seconds" not in k}
        results.append((result.value, result.agent_path, result.guard_path, result.nodes,
                        stats, result.policy,
                        first_move_values(game, "minimax") if method == "minimax" else None))
        if on and method == "minimax":
            assert game.reward._projections is not None
    assert results[0] == results[1]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 5), st.sampled_from([0.5, 2.0, 8.0]),
       st.sampled_from([0.0, 0.25, 2.0]), st.sampled_from(["planes", "dense"]))
def test_projected_search_matches_brute_force_on_random_grids(seed, horizon, penalty, wait,
                                                              sums):
    """Random 5 x 6 grids, every subtree projected (at once or after some queries): the
    search's value is the memoised minimax value, and equal (with the node count) to the
    search on the whole arrangement."""
    rng = np.random.default_rng(seed)
    cells = random_grid(rng, 5, 6, 0.25)
    centres = cell_centres(cells)
    agent, guard = (tuple(centres[i]) for i in rng.choice(len(centres), 2))
    plan = grid_plan(cells)
    graph = grid_graph(plan)
    answers = []
    with pytest.MonkeyPatch.context() as patch:
        for on in (False, True):
            _projected(patch, on, wait, sums)
            game = build_game(plan, graph, agent, guard, horizon, penalty,
                              GameOptions(area_model="exact", allow_disconnected=True))
            result = solve(game, "minimax")
            answers.append((result.value, result.agent_path, result.nodes))
        reference, _ = memo_minimax_value(game)
    assert answers[0] == answers[1]
    assert math.isclose(answers[1][0], reference, rel_tol=1e-12, abs_tol=1e-9)


def test_projections_are_not_pickled(rooms_game, monkeypatch):
    import pickle

    _projected(monkeypatch, True)
    game = grid_game(ROOMS, (0.5, 0.5), (8.5, 4.5), 4, 2.0)
    solve(game, "minimax")
    assert game.reward._projections is not None
    copy = pickle.loads(pickle.dumps(game))
    assert copy.reward._projections is None
    assert solve(copy, "minimax").value == solve(game, "minimax").value


def _random_projection(rng, n_nodes: int, n_groups: int) -> Projection:
    """Groups covered by random nodes, some groups by whole runs of nodes (like neighbouring
    polygons), heavy-tailed integer weights."""
    flags = rng.random((n_nodes, n_groups)) < rng.uniform(0.05, 0.6)
    for _ in range(int(rng.integers(0, 4))):
        lo = int(rng.integers(0, n_nodes))
        flags[lo:lo + int(rng.integers(1, 20)), rng.random(n_groups) < 0.3] = True
    fine = np.minimum(rng.lognormal(20.0, 4.0, n_groups), 2.0**40).astype(np.int64)
    coarse = (fine >> 20) + 1
    packed = np.packbits(flags, axis=1, bitorder="little")
    return Projection(0, (1 << n_nodes) - 1, 0, list(range(n_nodes)), packed, fine, coarse)


def _groups_by_key(projection: Projection) -> dict[frozenset, tuple[int, int]]:
    """Independent reference: the projection's groups as {cover set: (fine, coarse)}."""
    out: dict[frozenset, tuple[int, int]] = {}
    for j in range(projection.size):
        key = frozenset(v for v, bits in projection.bits.items() if (bits >> j) & 1)
        fine, coarse = out.get(key, (0, 0))
        out[key] = (fine + int(projection.fine[j]), coarse + int(projection.coarse[j]))
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([1, 5, 8, 9, 16, 17, 40, 64, 65, 150]),
       st.integers(0, 300))
def test_narrowing_merges_exactly_the_groups_with_equal_cover_sets(seed, n_ball, n_groups):
    """narrow() against a per-group reference: the parent's groups outside base's seen set
    that some ball node covers, one group per distinct cover set within the ball, weighing the
    sum of its members (ball sizes around the key widths of 8, 16, 32 and 64 nodes)."""
    rng = np.random.default_rng(seed)
    n_nodes = n_ball + 3
    parent = _random_projection(rng, n_nodes, n_groups)
    ball = [int(v) for v in rng.permutation(n_nodes)[:n_ball]]
    base = sum(1 << int(v) for v in rng.choice(n_nodes, int(rng.integers(0, 3)), replace=False))
    child = narrow(parent, base, ball, sum(1 << v for v in ball))
    seen = parent.seen(base)
    expected: dict[frozenset, tuple[int, int]] = {}
    for j in range(parent.size):
        key = frozenset(v for v in ball if (parent.bits[v] >> j) & 1)
        if key and not (seen >> j) & 1:
            fine, coarse = expected.get(key, (0, 0))
            expected[key] = (fine + int(parent.fine[j]), coarse + int(parent.coarse[j]))
    assert _groups_by_key(child) == expected and child.size == len(expected)
    assert (np.diff(child.fine) <= 0).all()  # heaviest first (short high bit planes)
    assert child.units_base == sum(int(parent.fine[j]) for j in range(parent.size)
                                   if (seen >> j) & 1)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 3000), st.sampled_from(["planes", "dense"]))
def test_weighted_counts_by_planes_and_densely_are_the_per_group_sum(seed, n, sums):
    """Both ways of weighted_count() give the plain per-group sum of any group set (weights in
    any order): random, runs of ones, beyond the groups, negative."""
    rng = np.random.default_rng(seed)
    weights = np.minimum(rng.lognormal(10.0, 6.0, n), 2.0**40).astype(np.int64)
    with pytest.MonkeyPatch.context() as patch:
        _sums_by(patch, sums)
        count = weighted_count(weights)
    runs = np.zeros(n, dtype=bool)
    for _ in range(int(rng.integers(1, 6))):
        lo = int(rng.integers(0, max(1, n)))
        runs[lo:lo + int(rng.integers(1, 600))] = True
    sets = [0, (1 << n) - 1, bits_of(rng.random(n) < rng.random()), bits_of(runs),
            bits_of(runs) | (1 << (n + int(rng.integers(0, 70)))), -1 - bits_of(runs)]
    for bits in sets:
        expected = sum(int(w) for j, w in enumerate(weights) if (bits >> j) & 1)
        assert count(bits) == expected
