"""The exact area of large arrangements byte by byte (``arrangement.ByteWeights``) against the
bit-plane formula it replaces and against a plain per-region sum: the same integers, bit for bit,
and the solvers' results unchanged when every arrangement takes the byte path."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth import solve
from roadmap_stealth.game import arrangement as arrangement_module
from roadmap_stealth.game.arrangement import (
    ByteWeights,
    bits_of,
    make_arrangement,
    plane_units,
    unpack_bits,
)
from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.search.first_moves import first_move_values


def _region_sum(bits: int, weights: list[int]) -> int:
    """Independent reference: the weights of the set bits, one region at a time."""
    return sum(w for r, w in enumerate(weights) if (bits >> r) & 1)


def _weights(arr) -> list[int]:
    """The fixed-point region weights, rounded as make_arrangement rounds them."""
    return [round(math.ldexp(a, arr.frac_bits)) for a in arr.region_areas]


@st.composite
def _bit_set(draw, n: int) -> int:
    """Random, empty, full, sparse or long runs of ones (like the seen sets of large games), so
    the all-ones bytes, the mixed bytes and the fallback to bit planes are all exercised."""
    kind = draw(st.sampled_from(["random", "runs", "empty", "full", "sparse"]))
    if kind == "empty" or n == 0:
        return 0
    if kind == "full":
        return (1 << n) - 1
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "random":
        flags = rng.random(n) < rng.random()
    elif kind == "sparse":
        flags = rng.random(n) < 0.01
    else:
        flags = np.zeros(n, dtype=bool)
        for _ in range(int(rng.integers(1, 6))):
            lo = int(rng.integers(0, n))
            flags[lo:lo + int(rng.integers(1, 400))] = True
    return bits_of(flags)


@settings(max_examples=150, deadline=None)
@given(st.data(), st.integers(0, 700), st.sampled_from([1e-12, 1e-3, 1.0, 1e3, 1e7]))
def test_byte_sums_equal_plane_sums_and_the_region_sum(data, n, scale):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    # heavy-tailed areas, like the slivers and rooms of an overlay
    areas = scale * rng.lognormal(0.0, 4.0, n)
    arr = make_arrangement(areas, [])
    weights = _weights(arr)
    by_bytes = ByteWeights(arr.planes, n)
    coarse = ByteWeights(arr.coarse_planes, n)
    for _ in range(4):
        bits = data.draw(_bit_set(n))
        expected = _region_sum(bits, weights)
        assert plane_units(bits, arr.planes) == expected
        assert by_bytes.units(bits) == expected
        assert coarse.units(bits) == plane_units(bits, arr.coarse_planes)


def test_byte_sums_at_the_top_of_the_fixed_point_range():
    # weights near 2**50 each: the int64 sums must stay exact (the total is kept below 2**52)
    n = 130
    arr = make_arrangement(np.full(n, 1e6) + np.arange(n), [])
    weights = _weights(arr)
    assert max(weights) > 2**40 and sum(weights) < 2**52
    by_bytes = ByteWeights(arr.planes, n)
    for bits in (arr.all_bits, arr.all_bits ^ (1 << 64), 1 << (n - 1), (1 << 64) - 1):
        assert by_bytes.units(bits) == _region_sum(bits, weights) == plane_units(bits, arr.planes)


def test_byte_sums_of_ints_beyond_the_regions_match_the_planes():
    arr = make_arrangement(np.arange(1.0, 101.0), [])
    by_bytes = ByteWeights(arr.planes, 100)
    for bits in (1 << 100, (1 << 130) - 1, -1, -(1 << 50), ~arr.all_bits, arr.all_bits << 3):
        assert by_bytes.units(bits) == plane_units(bits, arr.planes)


def test_arrangement_takes_the_byte_path_above_the_threshold(monkeypatch):
    rng = np.random.default_rng(5)
    n = 300
    areas = rng.lognormal(0.0, 3.0, n)
    nodes = [bits_of(rng.random(n) < 0.3) for _ in range(6)]
    arr = make_arrangement(areas, nodes)
    sets = [arr.union_bits(rng.choice(6, size=k, replace=False)) for k in (1, 2, 4, 6)]
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 10**9)
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS_UPPER", 10**9)
    by_planes = [(arr.area(b), arr.area_upper(b)) for b in sets]
    assert "fine_bytes" not in arr.__dict__
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 1)
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS_UPPER", 1)
    by_bytes = [(arr.area(b), arr.area_upper(b)) for b in sets]
    assert "fine_bytes" in arr.__dict__ and "coarse_bytes" in arr.__dict__
    assert by_bytes == by_planes  # bit-identical floats


def test_byte_tables_are_not_pickled():
    import pickle

    arr = make_arrangement(np.arange(1.0, 201.0), [(1 << 200) - 1])
    arr.fine_bytes  # noqa: B018 (builds the cached table)
    copy = pickle.loads(pickle.dumps(arr))
    assert "fine_bytes" not in copy.__dict__
    assert copy.units(copy.all_bits) == arr.units(arr.all_bits)


def test_unpack_bits_inverts_bits_of():
    rng = np.random.default_rng(0)
    for n in (1, 7, 8, 9, 64, 65, 200):
        flags = rng.random(n) < 0.5
        assert (unpack_bits(bits_of(flags), n) == flags).all()
    assert unpack_bits(0, 0).shape == (0,)


ROOMS = """\
..........
.##....#..
.#.....#..
....##....
..#.......
"""


@pytest.mark.parametrize("method", ["minimax", "mcts"])
def test_solvers_unchanged_on_the_byte_path(monkeypatch, method):
    """The same game solved with every area by bit planes and by bytes: identical values, first
    moves and (MCTS, seeded) statistics."""
    results = []
    for threshold in (10**9, 1):
        monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", threshold)
        monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS_UPPER", threshold)
        game = grid_game(ROOMS, (0.5, 0.5), (8.5, 4.5), 5, 2.0)
        assert not game.arrangement.uniform_units and game.arrangement.n_regions > 64
        options = {"seed": 3, "iterations": 400} if method == "mcts" else {}
        result = solve(game, method, **options)
        results.append((result.value, result.agent_path, result.stats.get("iterations"),
                        first_move_values(game, "minimax") if method == "minimax" else None))
    assert results[0] == results[1]


@pytest.fixture(scope="module")
def rooms_game():
    """An exact game on a PRM of a corridor with rooms (a real overlay of visibility polygons,
    about 470 atomic regions of very unequal areas)."""
    import warnings

    from conftest import corridor_with_rooms

    from roadmap_stealth.game import GameOptions, build_game
    from roadmap_stealth.roadmaps import build_roadmap

    plan = corridor_with_rooms(4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # PRM milestones outside the kept component
        graph = build_roadmap(plan, "prm", samples=120, seed=1)
    nodes = sorted(graph.nodes)
    game = build_game(plan, graph, nodes[0], nodes[-1], 6, 5.0, GameOptions(area_model="exact"))
    assert game.arrangement.n_regions > 200 and not game.arrangement.uniform_units
    return game


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_exploration_reward_identical_on_both_paths(rooms_game, seed):
    """Values, gains, tight and loose gain bounds and transfer bounds of random visited sets:
    the same floats with every area by bit planes and by bytes."""
    rng = np.random.default_rng(seed)
    game, reward = rooms_game, rooms_game.reward
    reach = game.agent_reachable
    tokens = []
    for _ in range(3):
        visited = rng.choice(reach, size=int(rng.integers(1, len(reach) + 1)), replace=False)
        token = reward.initial(int(visited[0]))
        for v in visited[1:]:
            token = reward.advance(token, int(v))
        tokens.append(token)
    node = int(rng.choice(reach))

    def measures():
        reward.clear_caches()
        out = [(reward.value(t), reward.gain(t, node), reward.gain_bound(t, node, k, tight))
               for t in tokens for k in (1, 3, 6) for tight in (True, False)]
        return out + [reward.transfer_bound(tokens[0], tokens[1])]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 10**9)
        patch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS_UPPER", 10**9)
        by_planes = measures()
        patch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 1)
        patch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS_UPPER", 1)
        by_bytes = measures()
    assert by_bytes == by_planes


def test_reach_sets_equal_the_union_over_balls(rooms_game):
    """Reach bit sets (tight gain bounds) are exactly the regions seen from the nodes within k
    moves; saturated ones (every region any node sees) share one int instead of copies."""
    from roadmap_stealth.game.rewards import ExplorationReward

    game = rooms_game
    reward = ExplorationReward(game.arrangement)
    reward.prepare(game.balls)
    for k in range(game.horizon + 1):
        for v in game.agent_reachable:
            expected = game.arrangement.union_bits(game.balls[k][v])
            assert reward.reach_bits(v, k) == expected
    saturated = [b for (k, _), b in reward._reach.items() if k and b == reward._union]
    assert saturated and all(b is reward._union for b in saturated)
