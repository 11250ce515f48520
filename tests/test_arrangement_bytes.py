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


def test_arrangement_takes_the_byte_path_above_the_threshold(monkeypatch):
    rng = np.random.default_rng(5)
    n = 300
    areas = rng.lognormal(0.0, 3.0, n)
    nodes = [bits_of(rng.random(n) < 0.3) for _ in range(6)]
    arr = make_arrangement(areas, nodes)
    sets = [arr.union_bits(rng.choice(6, size=k, replace=False)) for k in (1, 2, 4, 6)]
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 10**9)
    by_planes = [(arr.area(b), arr.area_upper(b)) for b in sets]
    assert "_fine_bytes" not in arr.__dict__
    monkeypatch.setattr(arrangement_module, "BYTE_SUM_MIN_REGIONS", 1)
    by_bytes = [(arr.area(b), arr.area_upper(b)) for b in sets]
    assert "_fine_bytes" in arr.__dict__ and "_coarse_bytes" in arr.__dict__
    assert by_bytes == by_planes  # bit-identical floats


def test_byte_tables_are_not_pickled():
    import pickle

    arr = make_arrangement(np.arange(1.0, 201.0), [(1 << 200) - 1])
    arr._fine_bytes  # noqa: B018 (builds the cached table)
    copy = pickle.loads(pickle.dumps(arr))
    assert "_fine_bytes" not in copy.__dict__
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
        game = grid_game(ROOMS, (0.5, 0.5), (8.5, 4.5), 5, 2.0)
        assert not game.arrangement.uniform_units and game.arrangement.n_regions > 64
        options = {"seed": 3, "iterations": 400} if method == "mcts" else {}
        result = solve(game, method, **options)
        results.append((result.value, result.agent_path, result.stats.get("iterations"),
                        first_move_values(game, "minimax") if method == "minimax" else None))
    assert results[0] == results[1]
