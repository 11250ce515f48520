"""The game-build estimate and the build's time budget (issue 15: budgets that mean the whole
command): the estimate against measured builds, refusals before any heavy work, the clock that
stops an overrunning build between stages, and the command line's spelling of it all."""

from __future__ import annotations

import json
import time

import pytest

from roadmap_stealth import StealthGame, build_roadmap, load_plan, visibility
from roadmap_stealth.cli import main
from roadmap_stealth.errors import BudgetError, RoadmapStealthError
from roadmap_stealth.game.estimate import BuildClock, estimate_build, sample_nodes
from roadmap_stealth.loaders import bundled_map

GRID = str(bundled_map("grid_10x10.txt"))


def _fastest_build(plan, graph, agent, guard, horizon, repeat=2, **options):
    best = None
    for _ in range(repeat):
        game = StealthGame.from_plan(plan, graph, agent=agent, guard=guard, horizon=horizon,
                                     penalty=3, **options)
        total = sum(game.build_cpu_seconds.values())  # what the estimate predicts
        best = total if best is None else min(best, total)
    return game, best


@pytest.mark.parametrize(("name", "roadmap", "agent", "guard", "horizon", "options"), [
    ("grid_10x10.txt", {"method": "grid"}, (0.5, 0.5), (9.5, 9.5), 4, {}),
    ("paper_25x15.txt", {"method": "grid"}, (12.5, 8.5), (3.5, 3.5), 8, {}),
    ("office.geojson", {"method": "prm", "samples": 150}, (2, 2), (25, 15), 3, {}),
    ("office.geojson", {"method": "prm", "samples": 150}, (2, 2), (25, 15), 3,
     {"area_model": "raster"}),
])
def test_the_estimate_is_within_a_factor_of_ten_of_measured_builds(name, roadmap, agent, guard,
                                                                   horizon, options):
    plan = load_plan(bundled_map(name))
    graph = build_roadmap(plan, **roadmap)
    game, measured = _fastest_build(plan, graph, agent, guard, horizon, **options)
    predicted = game.build_estimate.seconds
    assert measured / 10 <= predicted <= measured * 10, (predicted, measured)
    assert game.build_estimate.bytes > 2 * graph.number_of_nodes() ** 2  # the two tables
    assert set(game.build_seconds) >= {"estimate", "detection table", "region overlay"}


def test_the_estimate_grows_with_what_makes_a_build_expensive():
    base = dict(nodes=300, reachable=100, plan_vertices=200, polygon_vertices=80, horizon=5,
                area_model="exact", exact_limit=600)
    seconds = estimate_build(**base).seconds
    for key, bigger in (("nodes", 3000), ("reachable", 300), ("plan_vertices", 2000),
                        ("polygon_vertices", 800)):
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
    with pytest.raises(BudgetError, match="estimated at .* more than the time budget of 1e-06 s"):
        StealthGame.from_plan(plan, graph, agent=(2, 2), guard=(25, 15), horizon=3, penalty=3,
                              max_seconds=1e-6)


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
        StealthGame.from_plan(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=3,
                              penalty=3, max_seconds=0.2)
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


def test_the_command_line_names_the_budget_option_when_the_build_cannot_fit(capsys):
    code = main(["solve", bundled_map("office.geojson").as_posix(), "--graph", "prm",
                 "--samples", "150", "--agent", "2,2", "--guard", "25,15", "-T", "3", "-P", "3",
                 "--max-seconds", "0.000001"])
    assert code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("roadmap-stealth: error: --max-seconds: building the game is "
                           "estimated at")
    assert "max_seconds" not in last  # spelled as typed
