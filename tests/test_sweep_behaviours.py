"""Sweeps against guards with behaviours: every row is the exact expected value of its start
(checked against the brute-force expectimax of ``roadmap_stealth.testing`` and against a game
built from scratch for that start), the posted guard of a placement takes the last behaviour,
and the executors write the same table byte for byte."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadmap_stealth import build_game, load_plan, solve
from roadmap_stealth.errors import InputError, SolverError
from roadmap_stealth.executors import LocalExecutor
from roadmap_stealth.game.behaviours import Patrol, RandomWalk, with_behaviours
from roadmap_stealth.game.instances import random_behaviour_game
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.sweeps import SweepSpec, place, restart, sweep, sweep_game
from roadmap_stealth.testing import expectimax_value

GRID10 = str(bundled_map("grid_10x10.txt"))
IN_PROCESS = LocalExecutor(1)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 2),
       vary=st.sampled_from(["guard", "agent"]),
       mix=st.sampled_from([("random",), ("patrol", "random"), ("adversary", "random"),
                            ("patrol", "adversary"), ("random", "adversary")]))
def test_rows_are_the_brute_force_expected_values(seed, horizon, vary, mix):
    if vary == "guard" and mix[-1] == "patrol":  # the posted guard does not patrol
        mix = mix[::-1]
    game = random_behaviour_game(seed, mix, n=5, horizon=horizon)
    result = sweep(game, SweepSpec(vary), executor=IN_PROCESS)
    assert result.rows and result.guard_behaviours == [b.name for b in game.behaviours]
    for row in result.rows:
        if vary == "agent":
            started = restart(game, agent=row.node, guard=game.guard_starts)
        else:
            started = restart(game, agent=game.agent_start,
                              guard=(*game.guard_starts[:-1], row.node))
        assert row.value == pytest.approx(expectimax_value(started), abs=1e-9)
        assert row.optimal
        assert row.area - game.penalty * row.detections == pytest.approx(row.value, abs=1e-7)
        assert 0.0 <= row.detection_probability <= 1.0 + 1e-12


def test_exposure_rows_equal_direct_builds(grid10):
    plan, graph = grid10
    behaviours = [RandomWalk(alert=True), Patrol(route=[(0.5, 0.5), (9.5, 0.5)])]
    guards = [(4.5, 4.5), (0.5, 9.5)]
    game = sweep_game(plan, graph, "agent", guards, 2, 3.0, behaviours=behaviours)
    result = sweep(game, SweepSpec("agent", candidates=4), executor=IN_PROCESS)
    assert len(result.rows) == 4
    for row in result.rows:
        direct = build_game(plan, graph, agent=(row.x, row.y), guard=guards, horizon=2,
                            penalty=3.0)
        route = [direct.node_ids.index(v) for v in game.behaviours[1].route]
        direct = with_behaviours(direct, [behaviours[0], Patrol(route=route)])
        answer = solve(direct, "minimax")
        assert row.value == pytest.approx(answer.value, abs=1e-9)
        assert row.area == pytest.approx(answer.stats["expected_area"], abs=1e-9)
        assert row.detections == pytest.approx(answer.stats["expected_detections"], abs=1e-12)
        assert row.detection_probability == pytest.approx(
            answer.stats["detection_probability"], abs=1e-12)


def test_placement_posts_the_last_behaviour(grid10):
    """The posted guard walks at random beside a patrol; each post's value is the game built
    from scratch with that guard there."""
    plan, graph = grid10
    patrol = Patrol(route=[(0.5, 0.5), (9.5, 0.5)])
    spec = SweepSpec("guard", candidates=4)
    result, game = place(plan, graph, (4.5, 4.5), 2, 2, 2.0, spec, guards=[(0.5, 0.5)],
                         behaviours=[patrol, RandomWalk()], executor=IN_PROCESS)
    assert len(result.posts) == 2 and result.guard_behaviours == ["patrol", "random", "random"]
    first = result.rounds[0].best
    direct = build_game(plan, graph, agent=(4.5, 4.5), guard=[(0.5, 0.5), (first.x, first.y)],
                        horizon=2, penalty=2.0)
    route = game.behaviours[0].route  # node labels, as snapped
    assert [game.positions[game.node_ids.index(v)] for v in route] == [(0.5, 0.5), (9.5, 0.5)]
    assert solve(with_behaviours(direct, [Patrol(route=route), RandomWalk()])).value == \
        pytest.approx(first.value, abs=1e-9)


def test_a_posted_patrol_and_a_blind_method_are_refused(grid10):
    plan, graph = grid10
    game = sweep_game(plan, graph, "guard", (4.5, 4.5), 2, 2.0,
                      behaviours=[Patrol(route=[(0.5, 0.5)])])
    with pytest.raises(InputError, match="the posted guard cannot patrol"):
        sweep(game, SweepSpec("guard", candidates=2), executor=IN_PROCESS)
    with pytest.raises(InputError, match="the posted guard cannot patrol"):
        place(plan, graph, (4.5, 4.5), 1, 2, 2.0, SweepSpec("guard"),
              behaviours=Patrol(route=[(0.5, 0.5)]), executor=IN_PROCESS)
    walker = sweep_game(plan, graph, "agent", (4.5, 4.5), 2, 2.0, behaviours=RandomWalk())
    with pytest.raises(SolverError, match="alphabeta does not solve games with guard beh"):
        sweep(walker, SweepSpec("agent", candidates=2, method="alphabeta"), executor=IN_PROCESS)
    with pytest.raises(InputError, match="one per guard"):
        sweep_game(plan, graph, "agent", [(4.5, 4.5), (0.5, 0.5)], 2, 2.0,
                   behaviours=[RandomWalk()] * 3)


def test_one_and_two_workers_write_the_same_table(grid10):
    plan, graph = grid10
    game = sweep_game(plan, graph, "guard", (4.5, 4.5), 2, 2.0, guards=[(0.5, 0.5)],
                      behaviours=[Patrol(route=[(0.5, 0.5), (9.5, 9.5)]), RandomWalk()])
    spec = SweepSpec("guard", candidates=6)
    one = sweep(game, spec, executor=IN_PROCESS)
    two = sweep(game, spec, executor=LocalExecutor(2))
    assert one.csv_text() == two.csv_text()
    assert one.csv_text().splitlines()[0].endswith(",optimal,detection_probability")


@pytest.fixture(scope="module")
def grid10():
    """The bundled 10 x 10 grid on its 4-neighbour roadmap."""
    plan = load_plan(GRID10)
    return plan, build_roadmap(plan, "grid")


@pytest.mark.ray
@pytest.mark.parametrize("vary, fixed, guards, behaviours", [
    ("agent", (4.5, 4.5), [], RandomWalk(alert=True)),
    ("guard", (4.5, 4.5), [(0.5, 0.5)], [Patrol(route=[(0.5, 0.5), (9.5, 0.5)]), RandomWalk()]),
])
def test_ray_writes_the_local_table(grid10, monkeypatch, vary, fixed, guards, behaviours):
    """The behaving game goes into Ray's object store once, and the table is the local one
    byte for byte."""
    ray = pytest.importorskip("ray")
    from roadmap_stealth.executors import RayExecutor

    plan, graph = grid10
    game = sweep_game(plan, graph, vary, fixed, 2, 2.0, guards=guards, behaviours=behaviours)
    spec = SweepSpec(vary, candidates=6)
    puts = []
    real_put = ray.put
    monkeypatch.setattr(ray, "put", lambda obj, **kw: puts.append(obj) or real_put(obj, **kw))
    executor = RayExecutor(workers=2)
    try:
        remote = sweep(game, spec, executor=executor)
    finally:
        executor.close()
    assert len(puts) == 1 and type(puts[0]).__name__ == "BehaviourGame"
    local = sweep(game, spec, executor=LocalExecutor(2))
    assert remote.complete and len(remote.rows) == 6
    assert remote.csv_text() == local.csv_text() and remote.fixed == local.fixed


def _run(run_cli, tmp_path, *args):
    out_dir = tmp_path / "out"
    code, out, err = run_cli("sweep", GRID10, *args, "-T", "2", "-P", "4", "--candidates", "4",
                             "--workers", "1", "--no-progress", "-o", str(out_dir))
    return code, out, err, out_dir


def test_command_rates_exposure_against_a_random_walker(run_cli, tmp_path):
    code, out, err, out_dir = _run(run_cli, tmp_path, "--guard", "4.5,4.5",
                                   "--guard-behaviour", "random", "--alert", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["guard_behaviours"] == ["random"]
    assert all(0 <= r["detection_probability"] <= 1 for r in data["rows"])
    header = (out_dir / "sweep.csv").read_text().splitlines()[0]
    assert header == "node,x,y,value,area,detections,optimal,detection_probability"
    code, out, err, _ = _run(run_cli, tmp_path, "--guard", "4.5,4.5", "--guard-behaviour",
                             "random")
    assert code == 0 and out.startswith("values are the agent's expected values"), err
    assert "probability of at least one detection" in out


def test_command_with_adversaries_only_is_the_plain_sweep(run_cli, tmp_path):
    code, out, err, out_dir = _run(run_cli, tmp_path, "--agent", "4.5,4.5",
                                   "--guard-behaviour", "adversary")
    assert code == 0, err
    given = (out_dir / "sweep.csv").read_text()
    code, out, err, out_dir = _run(run_cli, tmp_path, "--agent", "4.5,4.5")
    assert code == 0 and (out_dir / "sweep.csv").read_text() == given


@pytest.mark.parametrize("args, message", [
    (["--agent", "4.5,4.5", "--guard-behaviour", "patrol", "--patrol", "0.5,0.5"],
     "--guard-behaviour: the posted guard cannot patrol"),
    (["--agent", "4.5,4.5", "--guard", "0.5,0.5", "--guard-behaviour", "random",
      "--guard-behaviour", "patrol", "--patrol", "0.5,0.5", "--place", "2"],
     "--guard-behaviour: the posted guard cannot patrol"),
    (["--agent", "4.5,4.5", "--guard", "0.5,0.5", "--guard-behaviour", "random",
      "--guard-behaviour", "random", "--guard-behaviour", "random"],
     "--guard-behaviour: give one behaviour for every guard or one per guard (2), got 3"),
    (["--guard", "4.5,4.5", "--guard-behaviour", "patrol"], "--patrol: give one route per"),
    (["--guard", "4.5,4.5", "--alert"], "--alert: only a guard with a behaviour"),
    (["--guard", "4.5,4.5", "--guard-behaviour", "random", "--method", "alphabeta"],
     "--method: method alphabeta does not solve games with guard behaviours"),
])
def test_command_errors_are_one_line_and_exit_2(run_cli, tmp_path, args, message):
    code, out, err, out_dir = _run(run_cli, tmp_path, *args)
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert not out_dir.exists()
