"""The build's threads change no result: the overlay, the visibility polygons and the sight
matrix built with one thread and with several are the same bytes, and ``thread_map`` keeps
order, errors and limits."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import threads_for_build
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_roadmap, load_plan, threads, visibility
from roadmap_stealth.errors import InputError
from roadmap_stealth.game import regions
from roadmap_stealth.testing import grid_plan, random_grid
from roadmap_stealth.visibility import exact, sight

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT / "tests" / "data" / "real"


def _node_points(plan, count: int) -> list[tuple[float, float]]:
    graph = build_roadmap(plan, "grid")
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)]
    return points[:: max(1, len(points) // count)][:count]


def _arrangement_bytes(arrangement) -> tuple:
    return (arrangement.node_bits, np.asarray(arrangement.region_areas).tobytes(),
            arrangement.method)


@pytest.mark.parametrize("where, tiles", [("ros/nav2_depot/depot.yaml", 3),
                                          ("wrld/westport-house-floor-1.geojson", 4)])
def test_threads_build_the_same_polygons_and_overlay_on_real_plans(where, tiles, build_threads,
                                                                   monkeypatch):
    plan = load_plan(REAL / where)
    points = _node_points(plan, 24)
    # every polygon's faces go through the cells, one polygon per piece: the most sharing
    monkeypatch.setattr(regions, "CELL_MIN_FACES", 0)
    monkeypatch.setattr(regions, "ASSIGN_CHUNK", 1)
    monkeypatch.setattr(exact, "_BLOCK", 1)  # one viewpoint per sweep
    monkeypatch.setattr(sight, "_VOTE_ROWS", 1)
    built = {}
    for count in (1, 2, 3):
        build_threads(count)
        polys = visibility.visibility_polygons(plan, points)
        arrangement = regions.build_arrangement(polys, walls=plan.sight_space.boundary,
                                                tiles=tiles)
        seen = visibility.visibility_matrix(plan, np.array(points))
        built[count] = ([shapely.to_wkb(p) for p in polys], _arrangement_bytes(arrangement),
                        seen.tobytes())
    assert built[2] == built[1]
    assert built[3] == built[1]


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), tiles=st.integers(2, 4))
def test_threads_build_the_same_overlay_on_random_grids(seed, tiles):
    plan = grid_plan(random_grid(np.random.default_rng(seed), 12, 15, 0.3))
    points = _node_points(plan, 10)
    built = []
    with threads_for_build() as set_threads:
        for count in (1, 2):
            set_threads(count)
            polys = visibility.visibility_polygons(plan, points)
            built.append(_arrangement_bytes(regions.build_arrangement(
                polys, walls=plan.sight_space.boundary, tiles=tiles)))
    assert built[0] == built[1]


@pytest.mark.parametrize("where", [REAL / "dxf" / "barcelona-pavilion-plan.dxf",
                                   ROOT / "roadmap_stealth" / "maps" / "office.dxf"])
def test_threads_read_the_same_dxf_plan(where, build_threads):
    """The DXF reader closes each layer group's line work on the threads: the same plan."""
    read = {}
    for count in (1, 2):
        build_threads(count)
        plan = load_plan(where)
        read[count] = (shapely.to_wkb(plan.free), shapely.to_wkb(plan.sight_space), plan.notes)
    assert read[2] == read[1]


def test_thread_map_keeps_the_items_order(build_threads):
    build_threads(3)

    def slow_square(k: int) -> int:
        time.sleep(0.001 * (10 - k))  # later items finish first
        return k * k

    assert threads.thread_map(slow_square, range(10)) == [k * k for k in range(10)]


def test_thread_map_raises_the_first_error_after_the_started_pieces_end(build_threads):
    build_threads(2)
    ended = []

    def piece(k: int) -> int:
        if k == 1:
            raise ValueError("piece 1")
        time.sleep(0.01)
        ended.append(k)
        return k

    with pytest.raises(ValueError, match="piece 1"):
        threads.thread_map(piece, range(6))
    running = threads.thread_map(lambda k: k, range(4))  # the pool is free again
    assert running == [0, 1, 2, 3]
    assert set(ended) <= {0, 2, 3, 4, 5}


def test_thread_map_inside_a_piece_runs_in_that_thread(build_threads):
    build_threads(2)

    def outer(k: int) -> list[str]:
        return threads.thread_map(lambda _: threading.current_thread().name, range(3))

    for names in threads.thread_map(outer, range(2)):
        assert len(set(names)) == 1 and names[0].startswith("roadmap-build")


def test_one_thread_runs_in_the_callers_thread(build_threads):
    build_threads(1)
    names = threads.thread_map(lambda _: threading.current_thread().name, range(4))
    assert names == [threading.current_thread().name] * 4


def test_build_threads_come_from_the_environment(monkeypatch):
    monkeypatch.setenv(threads.THREADS_VARIABLE, "3")
    assert threads.build_threads() == 3
    monkeypatch.setenv(threads.THREADS_VARIABLE, "0")
    with pytest.raises(InputError, match="ROADMAP_STEALTH_THREADS: must be a positive integer"):
        threads.build_threads()
    monkeypatch.delenv(threads.THREADS_VARIABLE)
    assert threads.build_threads() >= 1


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_set_build_threads_refuses_non_positive_integers(bad):
    with pytest.raises(InputError, match="build threads: must be a positive integer"):
        threads.set_build_threads(bad)


def test_the_command_exits_after_a_threaded_build():
    """The command joins every thread left before it exits: the pool's idle threads must not
    hold it (the sight votes of 258 nodes use the pool)."""
    env = {**os.environ, threads.THREADS_VARIABLE: "2"}
    proc = subprocess.run(
        [sys.executable, "-m", "roadmap_stealth", "solve", "maps/paper_25x15.txt", "--agent",
         "12.5,8.5", "--guard", "3.5,3.5", "-T", "3", "-P", "3", "--json"],
        capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["optimal"] is True


def test_a_bad_thread_count_is_one_line_and_exit_code_2():
    env = {**os.environ, threads.THREADS_VARIABLE: "many"}
    proc = subprocess.run(
        [sys.executable, "-m", "roadmap_stealth", "solve", "maps/paper_25x15.txt", "--agent",
         "12.5,8.5", "--guard", "3.5,3.5", "-T", "3", "-P", "3"],
        capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "roadmap-stealth: error: ROADMAP_STEALTH_THREADS: must be a positive integer, got 'many'"]
