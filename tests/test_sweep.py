"""Sweeps: every row is a direct solve of its candidate, the best row is the extreme one, the
executors agree byte for byte, and the command's outputs and errors are what a user expects."""

from __future__ import annotations

import copy
import csv
import io
import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest
from conftest import interrupt, leftovers, start, wait_for
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from roadmap_stealth import StealthGame, build_game, load_plan, solve
from roadmap_stealth.cli import main
from roadmap_stealth.errors import GameError, InputError
from roadmap_stealth.executors import LocalExecutor
from roadmap_stealth.game import random_graph_game
from roadmap_stealth.game.regions import PolygonCover
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.sweeps import (
    SweepSpec,
    best_row,
    choose_candidates,
    covering,
    restart,
    spread_sample,
    sweep,
    sweep_game,
)

PAPER = str(bundled_map("paper_25x15.txt"))
GRID10 = str(bundled_map("grid_10x10.txt"))
OFFICE = str(bundled_map("office.geojson"))
IN_PROCESS = LocalExecutor(1)


@pytest.fixture(scope="module")
def paper():
    plan = load_plan(PAPER)
    return plan, build_roadmap(plan, "grid")


def _direct(plan, graph, agent, guard, T, P, method="minimax"):
    """A solve of a game built from scratch for these starts (its own arrangement)."""
    game = build_game(plan, graph, agent=agent, guard=guard, horizon=T, penalty=P)
    return solve(game, method, policy=False)


def _assert_row_is(row, result, penalty):
    assert math.isclose(row.value, result.value, rel_tol=1e-9, abs_tol=1e-9)
    # the row's own numbers are one play: its area less the penalties is its value
    assert math.isclose(row.area - penalty * row.detections, row.value, abs_tol=1e-9)
    assert row.optimal and result.optimal


@pytest.mark.parametrize("vary", ["guard", "agent"])
def test_sampled_rows_equal_direct_exact_solves(paper, vary):
    plan, graph = paper
    fixed = (12.5, 8.5)
    game = sweep_game(plan, graph, vary, fixed, 4, 3.0)
    result = sweep(game, SweepSpec(vary, candidates=40), executor=IN_PROCESS)
    assert len(result.rows) == 40 and result.complete
    fixed_node = result.fixed["node"]
    rng = np.random.default_rng(5)
    for i in rng.choice(len(result.rows), 6, replace=False):
        row = result.rows[i]
        agent, guard = (fixed_node, row.node) if vary == "guard" else (row.node, fixed_node)
        _assert_row_is(row, _direct(plan, graph, agent, guard, 4, 3.0), 3.0)
        assert (row.x, row.y) == tuple(graph.nodes[row.node]["pos"])


@pytest.mark.parametrize("vary", ["guard", "agent"])
def test_every_row_of_a_small_game_equals_brute_force(vary):
    plan = load_plan(GRID10)
    graph = build_roadmap(plan, "grid")
    game = sweep_game(plan, graph, vary, (4.5, 4.5), 2, 7.0)
    result = sweep(game, SweepSpec(vary, candidates=12, seed=3), executor=IN_PROCESS)
    fixed_node = result.fixed["node"]
    for row in result.rows:
        agent, guard = (fixed_node, row.node) if vary == "guard" else (row.node, fixed_node)
        _assert_row_is(row, _direct(plan, graph, agent, guard, 2, 7.0, "bruteforce"), 7.0)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), vary=st.sampled_from(["guard", "agent"]),
       horizon=st.integers(1, 3), stay=st.booleans())
def test_random_games_rows_equal_brute_force_and_best_is_the_extreme(seed, vary, horizon, stay):
    game = random_graph_game(seed, n=6, horizon=horizon, allow_stay=stay)
    result = sweep(game, SweepSpec(vary), executor=IN_PROCESS)
    assert [r.node for r in result.rows] == result.candidates
    for row in result.rows:
        agent, guard = ((game.agent_start, row.node) if vary == "guard"
                        else (row.node, game.guard_start))
        fresh = StealthGame(game.graph, game.detect_matrix, agent, guard, horizon, game.penalty,
                            visibility=PolygonCover(game.polygons), allow_stay=stay)
        _assert_row_is(row, solve(fresh, "bruteforce", policy=False), game.penalty)
    values = [r.value for r in result.rows]
    extreme = min(values) if vary == "guard" else max(values)
    assert result.best.value == extreme
    assert result.best.node == min(r.node for r in result.rows if r.value == extreme)


def test_best_row_breaks_ties_by_the_lowest_node():
    rows = sweep(random_graph_game(1, n=6, horizon=2), SweepSpec("guard"), executor=IN_PROCESS).rows
    tied = [r.__class__(**{**r.__dict__, "value": 1.0}) for r in rows]
    assert best_row(tied, "guard").node == best_row(tied, "agent").node == tied[0].node
    assert best_row([], "guard") is None


def _without_source(game):
    """``game`` with a polygon cover that cannot compute more polygons."""
    out = copy.copy(game)
    out.cover = PolygonCover(game.cover.polygons, walls=game.cover.walls,
                             area_model=game.cover.area_model, cell=game.cover.cell)
    return out


def test_restart_and_covering_extend_or_refuse_the_seen_area_model(paper):
    plan, graph = paper
    game = build_game(plan, graph, agent=(12.5, 8.5), guard=(3.5, 3.5), horizon=2, penalty=1)
    far = max(range(game.n), key=lambda v: game.positions[v][0])
    assert far not in game.agent_reachable
    # a game holding only the polygons computed so far cannot add more: refused
    with pytest.raises(GameError, match="visibility polygons"):
        restart(_without_source(game), agent=far, guard=game.guard_start)
    # a game on a plan computes the polygons a new start needs
    direct = _direct(plan, graph, far, game.guard_start, 2, 1.0)
    assert math.isclose(solve(restart(game, agent=far, guard=game.guard_start),
                              policy=False).value, direct.value, abs_tol=1e-9)
    covered = _without_source(covering(game, [far]))
    assert math.isclose(solve(restart(covered, agent=far, guard=game.guard_start),
                              policy=False).value, direct.value, abs_tol=1e-9)
    assert covering(covered, [far]) is covered
    # a game given only an arrangement has nothing to add
    bare = StealthGame(game.graph, game.detect_matrix, game.agent_start, game.guard_start, 2,
                       1.0, visibility=game.arrangement)
    with pytest.raises(GameError, match="visibility polygons"):
        sweep(bare, SweepSpec("agent", candidates=[far]), executor=IN_PROCESS)
    exposure = sweep_game(plan, graph, "agent", (3.5, 3.5), 2, 1.0)
    assert set(exposure.build_info.snaps) == {"guard"} and exposure.visited == ()


def test_spread_sample_is_seeded_sized_and_spread(paper):
    _, graph = paper
    pos = [graph.nodes[v]["pos"] for v in range(graph.number_of_nodes())]
    nodes = list(range(len(pos)))
    a, b = spread_sample(pos, nodes, 20, seed=4), spread_sample(pos, nodes, 20, seed=4)
    assert a == b and len(set(a)) == 20 and a == sorted(a)
    assert spread_sample(pos, nodes, 500, seed=4) == nodes

    def closest_pair(sample):
        pts = np.array([pos[v] for v in sample])
        d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
        return d[np.triu_indices(len(sample), 1)].min()

    rng = np.random.default_rng(0)
    random_gaps = [closest_pair(rng.choice(nodes, 20, replace=False)) for _ in range(20)]
    assert closest_pair(a) > max(random_gaps)


def test_candidates_all_stay_in_the_fixed_start_component():
    plan = load_plan(str(bundled_map("office.geojson")))
    graph = build_roadmap(plan, "grid", cell=1.5)
    game = sweep_game(plan, graph, "guard", (2, 2), 1, 1.0)
    nodes, _ = choose_candidates(game, "guard", "all")
    import networkx as nx

    assert set(nodes) <= nx.node_connected_component(graph, game.agent_start)
    with pytest.raises(InputError, match="at least 1"):
        choose_candidates(game, "guard", 0)
    with pytest.raises(InputError, match="not usable"):
        choose_candidates(game, "guard", [game.n + 5])


def test_mcts_sweep_is_reproducible_and_rows_are_lower_bounds(paper):
    plan, graph = paper
    game = sweep_game(plan, graph, "guard", (12.5, 8.5), 3, 3.0)
    spec = SweepSpec("guard", candidates=6, method="mcts", seed=2,
                     solver_options={"iterations": 300})
    runs = [sweep(game, spec, executor=IN_PROCESS) for _ in range(2)]
    assert runs[0].csv_text() == runs[1].csv_text()
    exact = sweep(game, SweepSpec("guard", candidates=6, seed=2), executor=IN_PROCESS)
    for approx, truth in zip(runs[0].rows, exact.rows, strict=True):
        assert approx.node == truth.node
        assert approx.value <= truth.value + 1e-9 or not approx.optimal


def test_one_and_two_workers_write_byte_identical_tables(paper):
    plan, graph = paper
    game = sweep_game(plan, graph, "agent", (3.5, 3.5), 3, 5.0)
    one = sweep(game, SweepSpec("agent", candidates=30), executor=IN_PROCESS)
    two = sweep(game, SweepSpec("agent", candidates=30), executor=LocalExecutor(2))
    assert one.csv_text() == two.csv_text()
    rec = two.records()
    assert rec.value.max() == two.best.value and list(rec.node) == one.candidates


def test_interrupted_sweep_keeps_the_finished_rows(paper, monkeypatch):
    plan, graph = paper
    game = sweep_game(plan, graph, "guard", (12.5, 8.5), 2, 1.0)

    class StopsAfterThree:
        def map(self, fn, trials, *, on_result, shared, **_):
            for i, trial in enumerate(trials[:3]):
                on_result(i, fn(trial, shared))
            raise KeyboardInterrupt

    result = sweep(game, SweepSpec("guard", candidates=10), executor=StopsAfterThree())
    assert not result.complete and len(result.rows) == 3 and len(result.candidates) == 10
    text = result.csv_text()
    assert text.startswith("# incomplete: 3 of 10 candidates")
    assert len(list(csv.DictReader(io.StringIO(text.split("\n", 1)[1])))) == 3
    assert result.best == best_row(result.rows, "guard")


# ----- the command --------------------------------------------------------------------------
def _run(capsys, *args):
    try:
        code = main(["sweep", *args])
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_command_writes_csv_png_geojson_and_json(tmp_path, capsys):
    code, out, err = _run(capsys, GRID10, "--agent", "4.5,4.5", "-T", "2", "-P", "4",
                          "--candidates", "15", "--workers", "1", "--json", "--no-progress",
                          "-o", str(tmp_path / "out"))
    assert code == 0, err
    data = json.loads(out)
    assert data["vary"] == "guard" and len(data["rows"]) == 15 and data["complete"]
    assert data["best"]["value"] == min(r["value"] for r in data["rows"])
    rows = list(csv.DictReader(open(tmp_path / "out" / "sweep.csv")))
    assert list(rows[0]) == ["node", "x", "y", "value", "area", "detections", "optimal"]
    assert [float(r["value"]) for r in rows] == [r["value"] for r in data["rows"]]
    geo = json.loads((tmp_path / "out" / "sweep.geojson").read_text())
    points = [f for f in geo["features"] if f["properties"]["role"] == "candidate guard"]
    assert len(points) == 15 and sum(f["properties"]["best"] for f in points) == 1
    assert [f["geometry"]["coordinates"] for f in points] == \
        [[float(r["x"]), float(r["y"])] for r in rows]
    fixed = [f for f in geo["features"] if f["properties"]["role"] == "fixed agent"]
    assert fixed[0]["geometry"]["coordinates"] == [4.5, 4.5]
    with Image.open(tmp_path / "out" / "sweep.png") as image:
        assert image.size[0] > 400
    assert not [p for p in os.listdir(tmp_path / "out") if p.startswith(".")]


def test_command_exposure_text_output(tmp_path, capsys):
    code, out, err = _run(capsys, GRID10, "--guard", "4.5,4.5", "-T", "2", "-P", "4",
                          "--candidates", "8", "--workers", "2", "-o", str(tmp_path))
    assert code == 0, err
    assert out.startswith("safest agent start: node ") and "8 of 8 candidates solved" in out
    assert "guard start (4.5, 4.5) snapped to node" in err


@pytest.mark.parametrize("args, message", [
    ([], "give --agent X,Y (guard placement"),
    (["--guard", "1.5,1.5", "--place", "2"], "--place: posts guards against a fixed agent"),
    (["--agent", "1.5,1.5", "--place", "0"], "--place"),
    (["--agent", "1.5,1.5", "--candidates", "0"], "--candidates: the candidate count must be"),
    (["--agent", "1.5,1.5", "--candidates", "some"], "--candidates: expected 'all' or a count"),
    (["--agent", "1.5,1.5", "--workers", "0"], "--workers"),
    (["--agent", "1.5,1.5", "--method", "nope"], "unknown method"),
    (["--agent", "1.5,1.5", "--iterations", "5"], "--iterations"),
    (["--agent", "50,50"], "outside the free space"),
    (["--agent", "1.5,1.5", "--method", "bruteforce", "-T", "14"], "brute force would create"),
    (["--agent", "1.5,1.5", "--max-nodes", "-1"], "--max-nodes: must be >= 0"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    code, out, err = _run(capsys, GRID10, "-T", "2", "-P", "1", *args, "-o", str(tmp_path / "o"))
    errors = [line for line in err.splitlines() if not line.endswith(" away")]  # snap info
    assert code == 2 and len(errors) == 1 and message in errors[0], err
    assert not (tmp_path / "o").exists()


def test_unreachable_ray_address_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:9")  # discard port: nothing listens
    code, out, err = _run(capsys, GRID10, "--agent", "1.5,1.5", "-T", "2", "-P", "1",
                          "--executor", "ray", "-o", str(tmp_path / "o"))
    assert code == 2 and "cannot reach the Ray cluster at '127.0.0.1:9'" in err, err
    assert len(err.strip().splitlines()) == 1
    monkeypatch.delenv("RAY_ADDRESS")
    code, out, err = _run(capsys, GRID10, "--agent", "1.5,1.5", "-T", "2", "-P", "1",
                          "--executor", "ray", "--ray-address", "nowhere", "-o", str(tmp_path))
    assert code == 2 and "not of the form host:port" in err


def test_sigint_keeps_finished_rows_marked_incomplete(tmp_path):
    proc = start(["sweep", PAPER, "--agent", "12.5,8.5", "-T", "12", "-P", "3", "--workers",
                  "2", "-o", "out"], tmp_path)
    seen = wait_for(proc, "sweep (guard)")
    code, out, err = interrupt(proc, 4.0, seen=seen)
    assert code == 130, err
    assert "interrupted: the files hold the candidates finished so far" in err
    text = (tmp_path / "out" / "sweep.csv").read_text()
    first, rest = text.split("\n", 1)
    solved = int(first.split()[2])
    assert first.startswith("# incomplete: ") and first.endswith("of 258 candidates solved "
                                                                  "(interrupted)")
    rows = list(csv.DictReader(io.StringIO(rest)))
    assert len(rows) == solved and all(r["optimal"] == "true" for r in rows)
    geo = json.loads((tmp_path / "out" / "sweep.geojson").read_text())
    assert geo["properties"]["complete"] is False
    assert (tmp_path / "out" / "sweep.png").stat().st_size > 0
    assert leftovers(tmp_path) == []
    if rows:  # a finished row is a whole solve, not a partial answer cut by the Ctrl-C
        plan = load_plan(PAPER)
        graph = build_roadmap(plan, "grid")
        row = rows[0]
        game = build_game(plan, graph, agent=(12.5, 8.5), guard=int(row["node"]), horizon=12,
                          penalty=3)
        assert math.isclose(solve(game, policy=False).value, float(row["value"]), abs_tol=1e-9)


def test_sigint_in_process_ignores_rows_cut_short(tmp_path, monkeypatch):
    """A solver that caught the Ctrl-C returns a partial answer: it must not become a row."""
    from roadmap_stealth.sweeps import solve_candidate

    game = random_graph_game(3, n=6, horizon=2)
    calls = []

    def handler_in_trial(trial, shared):
        calls.append(trial["node"])
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return solve_candidate(trial, shared)

    monkeypatch.setattr("roadmap_stealth.sweeps.solve_candidate", handler_in_trial)
    result = sweep(game, SweepSpec("guard"), executor=IN_PROCESS)
    assert not result.complete and len(result.rows) == 1


def test_geographic_file_sweep_speaks_longitude_latitude(tmp_path, capsys):
    """A WRLD floor (longitude/latitude): --agent is typed, and the CSV, GeoJSON and JSON are
    written, in the file's coordinates; the rows are the plan-frame nodes converted back."""
    real = Path(__file__).parent / "data" / "real" / "wrld" / "westport-house-floor-6.geojson"
    code, out, err = _run(capsys, str(real), "--agent", "-2.978123,56.459977", "-T", "1",
                          "-P", "5", "--candidates", "6", "--workers", "1", "--json",
                          "--no-progress", "-o", str(tmp_path))
    assert code == 0, err
    data = json.loads(out)
    plan = load_plan(str(real))
    assert plan.frame is not None
    graph = build_roadmap(plan, "grid")
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    for row, shown in zip(rows, data["rows"], strict=True):
        lon, lat = plan.to_file([graph.nodes[int(row["node"])]["pos"]])[0]
        assert (float(row["x"]), float(row["y"])) == (shown["x"], shown["y"])
        assert math.isclose(float(row["x"]), lon, abs_tol=1e-12)
        assert math.isclose(float(row["y"]), lat, abs_tol=1e-12)
        assert -2.99 < lon < -2.97 and 56.45 < lat < 56.47
    fixed = data["fixed"]["position"]
    assert math.dist(fixed, (-2.978123, 56.459977)) < 1e-3
    geo = json.loads((tmp_path / "sweep.geojson").read_text())
    coords = [f["geometry"]["coordinates"] for f in geo["features"]]
    assert all(-2.99 < x < -2.97 and 56.45 < y < 56.47 for x, y in coords)
