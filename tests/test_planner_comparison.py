"""The planner comparison (scripts/compare_planners.py): its per-mission totals are exactly what
``simulate`` returns for the same mission, it is deterministic for a seed, and its starts are
what it says (distinct, the agent hidden from the guard)."""

from __future__ import annotations

import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from roadmap_stealth.experiments.planner_comparison import (
    COLUMNS,
    PlanSetup,
    mission_starts,
    run_comparison,
    summary_table,
)
from roadmap_stealth.game import build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap

ROOT = Path(__file__).resolve().parents[1]
SMALL = PlanSetup("grid_10x10.txt", "grid")
TIMING = ("planning_seconds", "mission_seconds")


def _small_run(planners=("mcts", "cautious", "random"), guards=("random", "chase"),
               seeds=(0, 1)) -> list[dict]:
    return run_comparison([SMALL], planners, guards, seeds, steps=4, horizon=2, penalty=3.0,
                          iterations=40)


@pytest.fixture(scope="module")
def small_rows() -> list[dict]:
    return _small_run()


def test_totals_equal_simulate(small_rows):
    plan = load_plan(bundled_map(SMALL.map))
    graph = build_roadmap(plan, "grid")
    assert len(small_rows) == 3 * 2 * 2
    for row in small_rows:
        options = {"iterations": 40} if row["planner"] == "mcts" else {}
        mission = simulate(plan, graph, MissionSpec(
            row["agent_start"], row["guard_start"], 4, 2, 3.0, planner=row["planner"],
            planner_options=options, guard_policy=row["guard_policy"], seed=row["seed"]))
        assert row["area"] == mission.area
        assert row["detections"] == mission.detections
        assert row["value"] == pytest.approx(mission.area - 3.0 * mission.detections)
        assert row["initial_area"] == mission.initial_area
        assert set(COLUMNS) <= set(row)


def test_deterministic_for_a_seed(small_rows):
    """The seeded parts (MCTS, random walk, random guard) repeat exactly in a fresh run."""
    again = _small_run(("mcts", "random"), ("random",), (1,))
    first = [r for r in small_rows if r["planner"] in ("mcts", "random")
             and r["guard_policy"] == "random" and r["seed"] == 1]
    strip = [{k: v for k, v in r.items() if k not in TIMING} for r in first]
    assert len(strip) == 2
    assert strip == [{k: v for k, v in r.items() if k not in TIMING} for r in again]


def test_starts_distinct_and_hidden_and_paired(small_rows):
    plan = load_plan(bundled_map(SMALL.map))
    graph = build_roadmap(plan, "grid")
    for seed in range(6):
        a, g = mission_starts(plan, graph, seed)
        assert a != g
        game = build_game(plan, graph, agent=a, guard=g, horizon=1, penalty=1.0)
        assert not game.detect[game.guard_start][game.agent_start]
    # every planner and guard meets the same starts for the same seed
    starts = {(r["seed"], r["agent_start"], r["guard_start"]) for r in small_rows}
    assert len(starts) == 2


def test_summary_spread(small_rows):
    table = summary_table(small_rows)
    assert table.count("\n") == 2 + 3 * 2 - 1  # header, rule, one line per planner x guard
    assert "±" in table


def test_script_writes_outputs(tmp_path):
    out = tmp_path / "cmp"
    cmd = [sys.executable, str(ROOT / "scripts" / "compare_planners.py"), "-o", str(out),
           "--steps", "2", "--horizon", "1", "--seeds", "0", "--planners", "greedy",
           "--guards", "patrol", "--plans", "paper_25x15"]
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
    with open(out / "planners.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1 and list(rows[0]) == COLUMNS
    assert (out / "planners.png").stat().st_size > 0


def test_script_refuses_unknown_plan(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("compare_planners",
                                                  ROOT / "scripts" / "compare_planners.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["-o", str(tmp_path / "x"), "--plans", "nowhere"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nowhere" in err
    assert not (tmp_path / "x").exists()


def test_starts_share_a_component_on_a_disconnected_roadmap():
    import networkx as nx

    plan = load_plan(bundled_map("building_100m.geojson"))
    graph = build_roadmap(plan, "grid", cell=4.0)
    assert not nx.is_connected(graph)  # the case the rule exists for
    for seed in range(8):
        a, g = mission_starts(plan, graph, seed)
        assert nx.has_path(graph, a, g)


def test_csv_round_trip(small_rows, tmp_path):
    from roadmap_stealth.experiments.planner_comparison import read_results, write_results

    half = len(small_rows) // 2
    a = write_results(small_rows[:half], tmp_path / "a.csv")
    b = write_results(small_rows[half:], tmp_path / "b.csv")
    assert read_results([a, b]) == [{k: r[k] for k in COLUMNS} for r in small_rows]
