"""Sweeps against a team of guards: placement of one more guard beside fixed ones, exposure
against a whole team, and the greedy placement of K guards. Every row is checked against the
brute force over joint guard moves (``roadmap_stealth.testing.joint_minimax_value``) or against
a game built from scratch for its starts; the executors agree byte for byte."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_game, load_plan, solve
from roadmap_stealth.errors import InputError, SolverError
from roadmap_stealth.executors import LocalExecutor
from roadmap_stealth.export import sweep_collection
from roadmap_stealth.game import GameOptions
from roadmap_stealth.game.instances import random_team_game
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import SOLVERS
from roadmap_stealth.search.bruteforce import BruteForceSolver
from roadmap_stealth.sweeps import SweepSpec, place, sweep, sweep_game
from roadmap_stealth.testing import joint_minimax_value

GRID10 = str(bundled_map("grid_10x10.txt"))
IN_PROCESS = LocalExecutor(1)
BRUTE = {"method": "bruteforce"}


def load_grid10():
    plan = load_plan(GRID10)
    return plan, build_roadmap(plan, "grid")


@pytest.fixture(scope="module")
def grid10():
    return load_grid10()


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), guards=st.integers(2, 3), kinds=st.integers(1, 2),
       horizon=st.integers(1, 2), vary=st.sampled_from(["guard", "agent"]))
def test_team_rows_equal_the_joint_brute_force(seed, guards, kinds, horizon, vary):
    """Placement varies the last guard (the others fixed), exposure the agent (the team
    fixed); each row is the value of the game from its starts, by joint guard moves."""
    game = random_team_game(seed, guards=guards, n=5, horizon=horizon, kinds=kinds)
    result = sweep(game, SweepSpec(vary, **BRUTE), executor=IN_PROCESS)
    assert [r.node for r in result.rows] == result.candidates
    fixed = list(game.guard_starts[:-1] if vary == "guard" else game.guard_starts)
    assert [g["node"] for g in result.fixed["guards"]] == fixed
    for row in result.rows:
        started = (game.with_starts(guard=[*fixed, row.node]) if vary == "guard"
                   else game.with_starts(agent=row.node))
        assert row.value == pytest.approx(joint_minimax_value(started), abs=1e-9)
        assert row.area - game.penalty * row.detections == pytest.approx(row.value, abs=1e-9)
        assert row.optimal
    values = [r.value for r in result.rows]
    extreme = min(values) if vary == "guard" else max(values)
    assert result.best.value == extreme
    assert result.best.node == min(r.node for r in result.rows if r.value == extreme)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 2))
def test_the_next_guard_never_raises_the_value(seed, horizon):
    """Against two fixed guards every post of a third is worth at most the two alone."""
    team = random_team_game(seed, guards=3, n=5, horizon=horizon)
    two = random_team_game(seed, guards=3, n=5, horizon=horizon)
    result = sweep(team, SweepSpec("guard", **BRUTE), executor=IN_PROCESS)
    pair = two.__class__(two.graph, [two.kind_detect_matrix[c] for c in two.guard_kinds[:2]],
                         two.node_ids[two.agent_start], list(two.guard_starts[:2]), horizon,
                         two.penalty, visibility=two.cover or two.arrangement)
    alone = joint_minimax_value(pair)
    assert all(r.value <= alone + 1e-9 for r in result.rows)


def test_placement_beside_fixed_guards_equals_direct_builds(grid10):
    plan, graph = grid10
    game = sweep_game(plan, graph, "guard", (4.5, 4.5), 2, 4.0, guards=[(8.5, 1.5)])
    assert game.team_size == 2 and list(game.build_info.snaps) == ["agent", "guard 1"]
    result = sweep(game, SweepSpec("guard", candidates=6, seed=1, **BRUTE),
                   executor=IN_PROCESS)
    assert result.fixed["player"] == "agent" and result.fixed["position"] == [4.5, 4.5]
    assert result.fixed["guards"] == [{"node": game.guard_starts[0], "position": [8.5, 1.5]}]
    for row in result.rows:
        direct = build_game(plan, graph, (4.5, 4.5), [(8.5, 1.5), (row.x, row.y)], 2, 4.0)
        assert row.value == pytest.approx(solve(direct, "bruteforce").value, abs=1e-9)


def test_exposure_against_a_team_equals_direct_builds(grid10):
    plan, graph = grid10
    team = [(0.5, 9.5), (9.5, 0.5)]
    game = sweep_game(plan, graph, "agent", team, 2, 4.0)
    assert game.team_size == 2 and list(game.build_info.snaps) == ["guard 1", "guard 2"]
    result = sweep(game, SweepSpec("agent", candidates=5, seed=2, **BRUTE),
                   executor=IN_PROCESS)
    assert result.fixed["player"] == "guards" and "position" not in result.fixed
    assert [g["position"] for g in result.fixed["guards"]] == [list(p) for p in team]
    for row in result.rows:
        direct = build_game(plan, graph, (row.x, row.y), team, 2, 4.0)
        assert row.value == pytest.approx(solve(direct, "bruteforce").value, abs=1e-9)
    points = sweep_collection(plan, result)["features"]
    assert [f["properties"]["guard"] for f in points
            if f["properties"]["role"] == "fixed guard"] == [1, 2]


def test_exposure_against_guards_in_two_parts_of_the_roadmap(grid10):
    """A roadmap cut in two at x = 5, one guard in each part: every node is a candidate start,
    each against the team (the guard of the other part can never reach it)."""
    plan, graph = grid10
    split = graph.copy()
    split.remove_edges_from([(u, v) for u, v in graph.edges
                             if (graph.nodes[u]["pos"][0] < 5) != (graph.nodes[v]["pos"][0] < 5)])
    team = [(1.5, 1.5), (8.5, 1.5)]
    game = sweep_game(plan, split, "agent", team, 1, 4.0)
    result = sweep(game, SweepSpec("agent", **BRUTE), executor=IN_PROCESS)
    assert len(result.rows) == split.number_of_nodes()
    apart = GameOptions(allow_disconnected=True)
    for row in result.rows[::15]:
        direct = build_game(plan, split, (row.x, row.y), team, 1, 4.0, apart)
        assert row.value == pytest.approx(solve(direct, "bruteforce").value, abs=1e-9)


def test_one_and_two_workers_write_the_same_team_table(grid10):
    plan, graph = grid10
    game = sweep_game(plan, graph, "agent", [(0.5, 9.5), (9.5, 0.5)], 2, 3.0)
    spec = SweepSpec("agent", candidates=6, **BRUTE)
    one = sweep(game, spec, executor=IN_PROCESS)
    two = sweep(game, spec, executor=LocalExecutor(2))
    assert one.csv_text() == two.csv_text() and one.to_json() == two.to_json()


def test_greedy_placement_posts_the_best_of_each_round(grid10):
    """Round k's best post is its lowest row, each row is the game built from scratch with the
    posts before it, and the value after each post never rises."""
    plan, graph = grid10
    spec = SweepSpec("guard", candidates=6, seed=4, **BRUTE)
    result, game = place(plan, graph, (4.5, 4.5), 2, 2, 4.0, spec, executor=IN_PROCESS)
    assert result.complete and len(result.posts) == len(result.rounds) == 2
    assert game.team_size == 2
    assert "guards" not in result.fixed  # nothing was posted before the first round
    before: list = []
    for post, round_ in zip(result.posts, result.rounds, strict=True):
        assert post == round_.best == min(round_.rows, key=lambda r: (r.value, r.node))
        for row in round_.rows[:3]:
            direct = build_game(plan, graph, (4.5, 4.5), [*before, (row.x, row.y)], 2, 4.0)
            assert row.value == pytest.approx(solve(direct, "bruteforce").value, abs=1e-9)
        before.append((post.x, post.y))
    assert result.posts[1].value <= result.posts[0].value + 1e-9
    assert result.rows == result.rounds[-1].rows
    text = result.posts_csv_text().splitlines()
    assert text[0] == "post,node,x,y,value,area,detections,optimal" and len(text) == 3
    data = json.loads(json.dumps(result.to_json()))
    assert [p["node"] for p in data["posts"]] == [p.node for p in result.posts]
    assert len(data["rounds"]) == 2 and "posts" not in data["rounds"][0]


def test_greedy_placement_keeps_given_guards_and_their_ranges(grid10):
    plan, graph = grid10
    spec = SweepSpec("guard", candidates=4, **BRUTE)
    options = GameOptions(guard_range=(3.0, 2.0))  # the given guard's, then the posted ones'
    result, game = place(plan, graph, (4.5, 4.5), 1, 1, 4.0, spec, options,
                         guards=[(8.5, 1.5)], executor=IN_PROCESS)
    assert game.team_size == 2 and len(result.posts) == 1
    assert result.fixed["guards"][0]["position"] == [8.5, 1.5]
    post = result.posts[0]
    direct = build_game(plan, graph, (4.5, 4.5), [(8.5, 1.5), (post.x, post.y)], 1, 4.0,
                        options)
    assert post.value == pytest.approx(solve(direct, "bruteforce").value, abs=1e-9)
    with pytest.raises(InputError, match="3 guard ranges for 1 given guard"):
        place(plan, graph, (4.5, 4.5), 1, 1, 4.0, spec, GameOptions(guard_range=(3, 2, 1)),
              guards=[(8.5, 1.5)], executor=IN_PROCESS)


@pytest.mark.parametrize("kwargs, message", [
    ({"count": 0}, "place: must be a positive integer"),
    ({"spec": SweepSpec("agent")}, "it varies the guard"),
])
def test_bad_placement_is_refused(grid10, kwargs, message):
    plan, graph = grid10
    args = {"count": 1, "spec": SweepSpec("guard", **BRUTE)} | kwargs
    with pytest.raises(InputError, match=message):
        place(plan, graph, (4.5, 4.5), args["count"], 1, 1.0, args["spec"],
              executor=IN_PROCESS)
    with pytest.raises(InputError, match="guards already posted apply to guard placement"):
        sweep_game(plan, graph, "agent", (4.5, 4.5), 1, 1.0, guards=[(8.5, 1.5)])


def test_interrupted_placement_keeps_the_finished_posts(grid10):
    plan, graph = grid10

    class StopsInRoundTwo:
        rounds = 0

        def map(self, fn, trials, *, on_result, shared, **_):
            self.rounds += 1
            for i, trial in enumerate(trials):
                if self.rounds == 2 and i == 2:
                    raise KeyboardInterrupt
                on_result(i, fn(trial, shared))

    spec = SweepSpec("guard", candidates=4, **BRUTE)
    result, _ = place(plan, graph, (4.5, 4.5), 3, 1, 4.0, spec, executor=StopsInRoundTwo())
    assert not result.complete and len(result.posts) == 1 and len(result.rounds) == 2
    assert len(result.rows) == 2 and result.posts_csv_text().startswith("# incomplete")
    assert math.isfinite(result.posts[0].value)


# ----- the command --------------------------------------------------------------------------
def _run(run_cli, tmp_path, *args):
    out_dir = tmp_path / "out"
    code, out, err = run_cli("sweep", GRID10, *args, "-T", "2", "-P", "4", "--method",
                             "bruteforce", "--workers", "1", "--no-progress", "-o", str(out_dir))
    return code, out, err, out_dir


def _features(out_dir, role):
    doc = json.loads((out_dir / "sweep.geojson").read_text())
    return [f for f in doc["features"] if f["properties"]["role"] == role]


def test_command_places_one_more_guard_beside_the_fixed_ones(run_cli, tmp_path):
    code, out, err, out_dir = _run(run_cli, tmp_path, "--agent", "4.5,4.5", "--guard", "8.5,1.5",
                                   "--candidates", "5", "--json")
    assert code == 0, err
    assert "agent start (4.5, 4.5) snapped" in err and "guard 1 start (8.5, 1.5) snapped" in err
    data = json.loads(out)
    assert data["fixed"]["guards"][0]["position"] == [8.5, 1.5] and len(data["rows"]) == 5
    assert [f["geometry"]["coordinates"] for f in _features(out_dir, "fixed guard")] == \
        [[8.5, 1.5]]
    assert len(_features(out_dir, "candidate guard")) == 5
    assert sorted(p.name for p in out_dir.iterdir()) == [
        "sweep.csv", "sweep.geojson", "sweep.html", "sweep.png"]
    assert '"marks"' in (out_dir / "sweep.html").read_text()  # the page shows the fixed guard


def test_command_rates_exposure_against_the_team(run_cli, tmp_path):
    code, out, err, out_dir = _run(run_cli, tmp_path, "--guard", "0.5,9.5", "--guard",
                                   "9.5,0.5", "--candidates", "4")
    assert code == 0, err
    assert out.startswith("safest agent start: node ") and "4 of 4 candidates solved" in out
    assert "guard 2 start (9.5, 0.5) snapped" in err
    assert [f["properties"]["guard"] for f in _features(out_dir, "fixed guard")] == [1, 2]


def test_command_posts_guards_greedily(run_cli, tmp_path):
    code, out, err, out_dir = _run(run_cli, tmp_path, "--agent", "4.5,4.5", "--place", "2",
                                   "--candidates", "4")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("post 1: node ") and lines[1].startswith("post 2: node ")
    posts = (out_dir / "placement.csv").read_text().splitlines()
    assert posts[0] == "post,node,x,y,value,area,detections,optimal" and len(posts) == 3
    values = [float(line.split(",")[4]) for line in posts[1:]]
    assert values[1] <= values[0] + 1e-9
    assert [f["properties"]["post"] for f in _features(out_dir, "post")] == [1, 2]
    assert "placement.csv" in {p.name for p in out_dir.iterdir()}


@pytest.mark.parametrize("args, message", [
    (["--agent", "4.5,4.5", "--guard", "8.5,1.5", "--guard-range", "3", "--guard-range", "2",
      "--guard-range", "1"], "--guard-range: given 3 times for 1 --guard guard and once for"),
    (["--guard", "4.5,4.5", "--guard", "8.5,1.5", "--guard-range", "3", "--guard-range", "2",
      "--guard-range", "1"], "--guard-range: given 3 times for 2 --guard guards: give it"),
    (["--guard", "4.5,4.5", "--guard", "8.5,1.5", "--place", "2"], "--place: posts guards"),
])
def test_command_team_errors_are_one_line_and_exit_2(run_cli, tmp_path, args, message):
    code, out, err, out_dir = _run(run_cli, tmp_path, *args)
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert not out_dir.exists()


class OneGuardOnly(BruteForceSolver):
    """A solver that plays one guard only, as a new method might."""

    name = "oneguard"
    supports_teams = False


def test_a_method_that_cannot_solve_a_team_is_refused_before_the_work(run_cli, tmp_path,
                                                                      monkeypatch):
    monkeypatch.setitem(SOLVERS, "oneguard", OneGuardOnly)
    for args in (["--agent", "4.5,4.5", "--place", "2"], ["--guard", "1.5,1.5", "--guard",
                                                          "8.5,1.5"]):
        code, out, err = run_cli("sweep", GRID10, *args, "-T", "1", "-P", "1", "--method",
                                 "oneguard", "-o", str(tmp_path / "o"))
        assert code == 2 and "--method: oneguard does not solve games against a team" in err, err
        assert not (tmp_path / "o").exists()
    class Counting(LocalExecutor):
        maps = 0

        def map(self, *args, **kwargs):
            Counting.maps += 1
            return super().map(*args, **kwargs)

    spec = SweepSpec("guard", candidates=3, method="oneguard")
    with pytest.raises(SolverError, match="oneguard does not solve games against a team"):
        place(*load_grid10(), (4.5, 4.5), 2, 1, 1.0, spec, executor=Counting(1))
    assert Counting.maps == 0  # refused before round 1, not at round 2
    one, _ = place(*load_grid10(), (4.5, 4.5), 1, 1, 1.0, spec, executor=Counting(1))
    assert len(one.posts) == 1 and Counting.maps == 1  # one posted guard: a one-guard game
