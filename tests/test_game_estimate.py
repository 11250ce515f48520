"""The game-build estimate and the build's time budget (budgets that mean the whole command):
the estimate against measured builds, refusals before any heavy work, the clock that
stops an overrunning build between stages, and the command line's spelling of it all."""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from roadmap_stealth import build_roadmap, load_plan, visibility
from roadmap_stealth.cli import main
from roadmap_stealth.errors import BudgetError, RoadmapStealthError
from roadmap_stealth.game import BuildBudget, GameOptions, build_game, regions
from roadmap_stealth.game.estimate import (
    ANNOUNCED_BUILD_SECONDS,
    BuildClock,
    cost_terms,
    estimate_build,
    overlay_size,
    polygon_sizes,
    sample_nodes,
)
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10.txt"))
WRLD = Path(__file__).parent / "data" / "real" / "wrld" / "westport-house-floor-1.geojson"


def _fastest_build(plan, graph, agent, guard, horizon, repeat=2, **options):
    best = None
    for _ in range(repeat):
        game = build_game(plan, graph, agent=agent, guard=guard, horizon=horizon, penalty=3,
                          options=GameOptions(**options))
        total = sum(game.build_info.cpu_seconds.values())  # what the estimate predicts
        best = total if best is None else min(best, total)
    return game, best


@pytest.mark.parametrize(("name", "roadmap", "agent", "guard", "horizon", "options"), [
    ("grid_10x10.txt", {"method": "grid"}, (0.5, 0.5), (9.5, 9.5), 4, {}),
    ("paper_25x15.txt", {"method": "grid"}, (12.5, 8.5), (3.5, 3.5), 8, {}),
    ("office.geojson", {"method": "prm", "samples": 150}, (2, 2), (25, 15), 3, {}),
    ("office.geojson", {"method": "prm", "samples": 150}, (2, 2), (25, 15), 3,
     {"area_model": "raster"}),
    # one open floor: 65 polygons of ~800 vertices that all cross each other (the overlay's
    # cost is in the crossings; estimated at 2.7 s for a 6 s build when they were not counted)
    (WRLD, {"method": "prm", "samples": 80}, (-2.9784, 56.4600), (-2.9781, 56.4603), 3, {}),
])
def test_the_estimate_is_within_a_factor_of_ten_of_measured_builds(name, roadmap, agent, guard,
                                                                   horizon, options):
    plan = load_plan(name if isinstance(name, Path) else bundled_map(name))
    graph = build_roadmap(plan, **roadmap)
    agent, guard = (tuple(plan.from_file([p])[0]) for p in (agent, guard))  # lon/lat for WRLD
    game, measured = _fastest_build(plan, graph, agent, guard, horizon,
                                    repeat=1 if isinstance(name, Path) else 2, **options)
    predicted = game.build_info.estimate.seconds
    assert measured / 10 <= predicted <= measured * 10, (predicted, measured)
    assert game.build_info.estimate.bytes > 2 * graph.number_of_nodes() ** 2  # the two tables
    assert set(game.build_info.seconds) >= {"estimate", "detection table", "region overlay"}


def test_the_estimate_grows_with_what_makes_a_build_expensive():
    base = dict(nodes=300, reachable=100, plan_vertices=200, polygon_vertices=80, window_edges=10,
                horizon=5, area_model="exact", exact_limit=600)
    seconds = estimate_build(**base).seconds
    for key, bigger in (("nodes", 3000), ("reachable", 300), ("plan_vertices", 2000),
                        ("polygon_vertices", 800), ("window_edges", 80), ("pair_crossings", 50),
                        ("pair_overlaps", 50)):
        assert estimate_build(**{**base, key: bigger}).seconds > seconds, key
    auto = estimate_build(**{**base, "reachable": 700, "area_model": "auto"})
    assert auto.sizes["area_model"] == "raster"  # as the cover itself decides


def test_sample_nodes_are_spread_and_deterministic():
    assert sample_nodes(range(100), 4) == [0, 25, 50, 75]
    assert sample_nodes({3, 1, 2}, 4) == [1, 2, 3]


def test_a_build_far_over_its_budget_is_refused_before_the_heavy_work(monkeypatch):
    plan = load_plan(bundled_map("office.geojson"))
    graph = build_roadmap(plan, "prm", samples=150)

    def never(*args, **kwargs):
        raise AssertionError("the detection table was computed for a refused build")

    monkeypatch.setattr("roadmap_stealth.visibility.visibility_matrix", never)
    monkeypatch.setattr("roadmap_stealth.game.estimate.ANNOUNCED_BUILD_SECONDS", 0.0)
    with pytest.raises(BudgetError, match="estimated at .* more than the time budget of 1e-06 s"):
        build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=3, penalty=3,
                   budget=BuildBudget(max_seconds=1e-6))


def test_a_build_over_its_budget_but_within_the_limit_is_announced_and_the_search_gets_the_rest(
        capsys, monkeypatch):
    """The note comes before the build's work (up front), the build is not stopped at the
    budget, and the search gets what is left of the whole command's budget (here none: the
    build alone slept past it), not the budget again; the answer is still printed."""
    import json

    from roadmap_stealth import search

    _slow_visibility_matrix(monkeypatch, 0.5)  # a build well over the 0.01 s budget
    given = []
    real_solve = search.solve

    def recording_solve(game, method, **kwargs):
        given.append(kwargs["max_seconds"])
        return real_solve(game, method, **kwargs)

    monkeypatch.setattr(search, "solve", recording_solve)
    code = main(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "6", "-P", "3",
                 "--method", "mcts", "--max-seconds", "0.01", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    lines = err.splitlines()
    announced = next(i for i, line in enumerate(lines) if "is built anyway" in line)
    assert "more than the time budget of 0.01 s" in lines[announced]
    assert "gets what is left of the budget" in lines[announced]
    assert announced < next(i for i, line in enumerate(lines) if "snapped to node" in line)
    assert given == [0.0]
    assert json.loads(out)["optimal"] is False


def _slow_visibility_matrix(monkeypatch, seconds):
    real_matrix = visibility.visibility_matrix

    def slow_matrix(*args, **kwargs):
        time.sleep(seconds)
        return real_matrix(*args, **kwargs)

    monkeypatch.setattr(visibility, "visibility_matrix", slow_matrix)


def test_an_overrunning_build_stops_between_stages(monkeypatch):
    plan = load_plan(GRID)
    graph = build_roadmap(plan, "grid")
    _slow_visibility_matrix(monkeypatch, 0.5)
    monkeypatch.setattr("roadmap_stealth.game.estimate.REFUSE_FACTOR", 1e9)  # not refused
    with pytest.raises(BudgetError, match="ran out while building the game") as info:
        build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=3, penalty=3,
                   budget=BuildBudget(max_seconds=0.2))
    assert isinstance(info.value, RoadmapStealthError) and info.value.source == "max_seconds"


def test_the_clock_records_stages_and_only_checks_when_asked():
    clock = BuildClock(max_seconds=0.0)
    clock.lap("first", check=False)
    with pytest.raises(BudgetError, match="after the second"):
        clock.lap("second")
    assert set(clock.stages) == {"first", "second"}
    BuildClock().lap("anything")  # no budget, no error


def test_a_budget_covers_the_build_and_the_search(capsys, monkeypatch):
    _slow_visibility_matrix(monkeypatch, 1.0)  # a build of over a second
    code = main(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "40", "-P", "3",
                 "--max-seconds", "3", "--json"])
    assert code == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["optimal"] is False
    assert answer["solve_seconds"] <= 2.5  # what the build left, not another 3 s


def test_the_command_line_names_the_budget_option_when_the_build_cannot_fit(capsys,
                                                                          monkeypatch):
    monkeypatch.setattr("roadmap_stealth.game.estimate.ANNOUNCED_BUILD_SECONDS", 0.0)
    code = main(["solve", bundled_map("office.geojson").as_posix(), "--graph", "prm",
                 "--samples", "150", "--agent", "2,2", "--guard", "25,15", "-T", "3", "-P", "3",
                 "--max-seconds", "0.000001"])
    assert code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("roadmap-stealth: error: --max-seconds: building the game is "
                           "estimated at")
    assert "max_seconds" not in last  # spelled as typed


# ------------------------------------------------------- crossings of the sample's window edges

ROOM = box(0, 0, 10, 10)
coordinate = st.integers(0, 10)


def _segments(poly):
    c = shapely.get_coordinates(poly.exterior)
    return [(tuple(map(int, a)), tuple(map(int, b))) for a, b in itertools.pairwise(c)]


def _on_room_wall(segment):
    (x0, y0), (x1, y1) = segment
    return (x0 == x1 and x0 in (0, 10)) or (y0 == y1 and y0 in (0, 10))


def _orientation(a, b, c):
    value = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (value > 0) - (value < 0)


def _relation(s, t):
    """'cross' (a point inside both), 'line' (a shared piece of line) or None, by orientation
    tests on integer coordinates (exact): the reference for the geometry library's predicates."""
    (a, b), (c, d) = s, t
    o1, o2, o3, o4 = (_orientation(a, b, c), _orientation(a, b, d), _orientation(c, d, a),
                      _orientation(c, d, b))
    if o1 * o2 < 0 and o3 * o4 < 0:
        return "cross"
    if o1 == o2 == o3 == o4 == 0:  # collinear: do they share more than a point?
        axis = 0 if a[0] != b[0] else 1
        lo = max(min(a[axis], b[axis]), min(c[axis], d[axis]))
        hi = min(max(a[axis], b[axis]), max(c[axis], d[axis]))
        return "line" if hi > lo else None
    return None


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coordinate, coordinate, coordinate, coordinate)
                .filter(lambda r: r[0] != r[2] and r[1] != r[3]), min_size=1, max_size=5))
def test_window_edges_and_their_crossings_match_a_brute_force_count(rectangles):
    polygons = [box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))
                for x0, y0, x1, y1 in rectangles]
    sizes = polygon_sizes(polygons, ROOM.boundary)
    windows = [[s for s in _segments(p) if not _on_room_wall(s)] for p in polygons]
    assert sizes["window_edges"] == pytest.approx(sum(map(len, windows)) / len(polygons))
    pairs = len(polygons) * (len(polygons) - 1) / 2
    counts = {"cross": 0, "line": 0, None: 0}
    for i, j in itertools.combinations(range(len(polygons)), 2):
        for s, t in itertools.product(windows[i], windows[j]):
            counts[_relation(s, t)] += 1
    assert sizes["pair_crossings"] == pytest.approx(counts["cross"] / pairs if pairs else 0)
    assert sizes["pair_overlaps"] == pytest.approx(counts["line"] / pairs if pairs else 0)


def test_squares_that_cross_and_squares_that_share_a_wall_piece():
    sizes = polygon_sizes([box(1, 1, 4, 4), box(2, 2, 5, 5), box(0, 0, 3, 3)], ROOM.boundary)
    # the third square lies in the room's corner: two of its edges are walls, not windows
    assert sizes["window_edges"] == pytest.approx((4 + 4 + 2) / 3)
    # each pair's edges cross twice: (2, 4) (4, 2); (2, 3) (3, 2); (1, 3) (3, 1)
    assert sizes["pair_crossings"] == pytest.approx(2.0)
    assert sizes["pair_overlaps"] == 0.0
    # side by side on the floor's edge: the lines x = 3 overlap from y = 0 to 2; the second
    # square's top only touches the first one's side
    side = polygon_sizes([box(0, 0, 3, 3), box(3, 0, 6, 2)], ROOM.boundary)
    assert (side["pair_crossings"], side["pair_overlaps"]) == (0.0, 1.0)


# ------------------------------------------------------------ the overlay's stages and the clock

def _office_polygons(count=12):
    plan = load_plan(bundled_map("office.geojson"))
    graph = build_roadmap(plan, "prm", samples=150)
    points = [tuple(graph.nodes[v]["pos"]) for v in sorted(graph.nodes)][:count]
    return visibility.visibility_polygons(plan, points), plan.sight_space.boundary


def test_the_overlay_reports_its_stages_and_its_result_does_not_change(monkeypatch):
    polygons, walls = _office_polygons()
    plain = regions.build_arrangement(polygons, walls=walls)
    monkeypatch.setattr(regions, "EDGE_CHUNK", 100)  # the walls test in many small calls
    stages = []
    checked = regions.build_arrangement(polygons, walls=walls, check=stages.append)
    assert (checked.region_areas, checked.node_bits) == (plain.region_areas, plain.node_bits)
    assert checked.method == plain.method == "walls"
    # the distance test, then one call per 100 edges it leaves to the band test
    edges = sum(shapely.get_num_coordinates(p) - 1 for p in polygons)
    walls_tests = stages.count("overlay wall-edge test")
    assert 1 <= walls_tests <= 1 + -(-edges // 100)
    assert stages == (["overlay wall-edge test"] * walls_tests
                      + ["overlay noding", "overlay polygonising"]
                      + ["overlay face assignment"] * len(polygons))


def test_a_budget_stops_the_overlay_between_its_stages():
    polygons, walls = _office_polygons()

    def stop_after_polygonising(stage):
        if stage == "overlay polygonising":
            raise BudgetError("spent", "max_seconds")

    with pytest.raises(BudgetError, match="spent"):
        regions.build_arrangement(polygons, walls=walls, check=stop_after_polygonising)


def test_an_overrunning_overlay_stops_the_build_after_its_noding(monkeypatch):
    plan = load_plan(GRID)
    graph = build_roadmap(plan, "grid")
    real_noded = regions._snap_noded

    def slow_noded(*args):  # a union of the lines that takes 1.5 s
        lines = real_noded(*args)
        time.sleep(1.5)
        return lines

    monkeypatch.setattr(regions, "_snap_noded", slow_noded)
    monkeypatch.setattr("roadmap_stealth.game.estimate.REFUSE_FACTOR", 1e9)  # not refused
    with pytest.raises(BudgetError, match="after the overlay noding"):
        build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=3, penalty=3,
                   budget=BuildBudget(max_seconds=1.0))


# ------------------------------------------------------- the budget before and ahead of the build

def test_time_spent_before_the_build_counts_against_its_budget(monkeypatch):
    clock = BuildClock(max_seconds=1.0, spent=5.0)
    with pytest.raises(BudgetError, match="after the estimate, 5 s, 5 s of it before the build"):
        clock.lap("estimate")
    plan = load_plan(GRID)
    graph = build_roadmap(plan, "grid")

    def never(*args, **kwargs):
        raise AssertionError("the detection table was computed for a refused build")

    monkeypatch.setattr("roadmap_stealth.visibility.visibility_matrix", never)
    monkeypatch.setattr("roadmap_stealth.game.estimate.ANNOUNCED_BUILD_SECONDS", 0.0)
    with pytest.raises(BudgetError, match=r"more than the time budget of 1 s \(5 s of it spent "
                                          r"before the build\)"):
        build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=3, penalty=3,
                   budget=BuildBudget(max_seconds=1.0, spent_seconds=5.0))


def test_an_overlay_that_would_overrun_at_the_builds_pace_is_not_started():
    clock = BuildClock(max_seconds=1.0)
    clock.stages, clock.cpu_stages = {"detection table": 0.3}, {"detection table": 0.1}
    assert clock.pace() == pytest.approx(3.0)  # a loaded machine: 3 wall seconds per CPU second
    clock.check_ahead("region overlay", 0.5)  # 1.5 s at that pace: within twice the budget
    with pytest.raises(BudgetError, match=r"would run out while building the game: the region "
                                          r"overlay .* is estimated at 3 s, 3\.0 x its CPU time"):
        clock.check_ahead("region overlay", 1.0)
    BuildClock().check_ahead("region overlay", 1e9)  # no budget, no error


def test_a_build_that_fits_is_not_stopped_ahead_of_its_overlay():
    plan = load_plan(GRID)
    graph = build_roadmap(plan, "grid")
    game = build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=3, penalty=3,
                      budget=BuildBudget(max_seconds=600))
    assert {"visibility polygons", "overlay noding", "region overlay"} <= set(
        game.build_info.seconds)


def test_the_command_budget_counts_reading_the_plan_and_the_roadmap(capsys, monkeypatch):
    from roadmap_stealth.cli import cmd_solve

    real_graph = cmd_solve.graph_from_args

    """A 4 s budget with 1.5 s spent on the roadmap leaves the search at most 2.5 s; a search
    given the whole budget again would report about 4 s. The bound between the two leaves
    room for a loaded machine's late deadline checks."""

    def slow_graph(*args, **kwargs):
        time.sleep(1.5)
        return real_graph(*args, **kwargs)

    monkeypatch.setattr(cmd_solve, "graph_from_args", slow_graph)
    code = main(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "40", "-P", "3",
                 "--max-seconds", "4", "--json"])
    assert code == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["optimal"] is False
    assert answer["solve_seconds"] <= 3.25  # what the roadmap and the build left, plus slack


def test_a_tiled_overlay_is_estimated_per_tile():
    """A large overlay is noded and polygonised in tiles (regions.overlay_tiles): its segments
    cost log2 of their number per tile, not of their total. The sizes are those of the nav2
    depot's default game at T = 10 from the bench's first start points (180 polygons, 81
    tiles; the build measured 29 s CPU), which a 5 s budget announces instead of refusing."""
    depot = dict(nodes=937, sighted=256, reachable=180, plan_vertices=4387,
                 polygon_vertices=3061.5, window_edges=139.33, pair_crossings=36.73,
                 horizon=10, area_model="exact", exact_limit=600, lattice=True)
    small = {**depot, "reachable": 6, "window_edges": 10.0}
    for sizes, tiles in ((depot, 9), (small, 1)):
        estimate = estimate_build(**sizes)
        segments = overlay_size(estimate.sizes)
        assert regions.overlay_tiles(sizes["reachable"] * sizes["window_edges"],
                                     sizes["reachable"]) == tiles
        assert cost_terms(estimate.sizes)["overlay"] == pytest.approx(
            segments * math.log2(segments / tiles**2 + 2))
    assert estimate_build(**depot).seconds < ANNOUNCED_BUILD_SECONDS
