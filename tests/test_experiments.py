"""Reproduction building blocks: exact first-move values, anytime MCTS, executors, writers."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import InputError, SolverError
from roadmap_stealth.executors import LocalExecutor, make_executor
from roadmap_stealth.experiments import Context, resolve_names
from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.experiments.anytime import judge, mcts_checkpoints, wilson
from roadmap_stealth.experiments.mcts_horizon import required_iterations
from roadmap_stealth.experiments.report import (
    markdown_table,
    paper_number,
    read_csv,
    write_csv,
    write_report,
    write_section,
)
from roadmap_stealth.search import solve

FEW = settings(max_examples=12, deadline=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def naive_value(game, state) -> float:
    """Plain minimax over the game interface: the independent reference."""
    if game.is_terminal(state):
        return game.returns(state)
    values = [naive_value(game, game.apply(state, m)) for m in game.legal_moves(state)]
    return max(values) if game.current_player(state) == 0 else min(values)


@FEW
@given(seed=st.integers(0, 10_000), horizon=st.integers(1, 2),
       penalty=st.sampled_from([0.0, 3.0, 10.0, 30.0]))
def test_first_move_values_match_plain_minimax(seed, horizon, penalty):
    (agent, guard), = S.random_start_pairs(S.SMALL_GRID, 1, seed)
    game = S.game(S.SMALL_GRID, agent, guard, horizon, penalty)
    values = S.first_move_values(game)
    root = game.initial_state()
    assert set(values) == set(game.legal_moves(root))
    for move, value in values.items():
        assert value == pytest.approx(naive_value(game, game.apply(root, move)), abs=1e-9)
    assert max(values.values()) == pytest.approx(solve(game, method="bruteforce").value,
                                                 abs=1e-9)


def test_first_move_values_at_horizon_three_agree_with_the_exact_value():
    (agent, guard), = S.random_start_pairs(S.SMALL_GRID, 1, 5)
    game = S.game(S.SMALL_GRID, agent, guard, 3, 10.0)
    assert max(S.first_move_values(game).values()) == pytest.approx(
        S.exact(S.SMALL_GRID, agent, guard, 3, 10.0).value, abs=1e-9)


@FEW
@given(seed=st.integers(0, 2**31), preset=st.sampled_from(["paper", "uct", "default"]),
       order=st.sampled_from(["given", "random"]))
def test_anytime_checkpoints_equal_separate_runs(seed, preset, order):
    """Observing one search at budget N is the same as a search stopped at N."""
    (agent, guard), = S.random_start_pairs(S.SMALL_GRID, 1, seed % 97)
    game = S.game(S.SMALL_GRID, agent, guard, 2, 10.0)
    budgets = [3, 17, 60]
    seen = mcts_checkpoints(game, budgets, preset=preset, seed=seed, order=order)
    index = {v: i for i, v in enumerate(game.node_ids)}
    for row, n in zip(seen, budgets, strict=True):
        result = solve(game, method="mcts", iterations=n, seed=seed, preset=preset, order=order)
        assert row["first_move"] == result.agent_path[1]
        assert row["iterations"] == result.stats["iterations"]
        assert row["nodes"] == result.nodes
        assert row["pv_value"] == pytest.approx(game.play_value(
            [game.agent_start, *[index[v] for v in result.agent_path[1:]]],
            [game.guard_start, *[index[v] for v in result.guard_path[1:]]])[0])


class _TickingClock:
    """A clock that advances 1 ms per reading: the checkpoints' time budget then ends after a
    fixed number of iterations, whatever the machine's speed or load."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        self.now += 1e-3
        return self.now


def test_checkpoint_clock_cut_marks_budgets_unreached(monkeypatch):
    from roadmap_stealth.experiments import anytime

    game = S.game(S.SMALL_GRID, *S.BENCH_STARTS[S.SMALL_GRID], 3, 10.0)
    monkeypatch.setattr(anytime, "time", _TickingClock())
    rows = mcts_checkpoints(game, [10, 10**9], preset="uct", seed=1, max_seconds=0.05)
    assert rows[0]["reached"] and not rows[1]["reached"]
    # one reading per iteration: the 50 ms budget ends after about 50 iterations
    assert rows[0]["iterations"] == 10 and 10 < rows[1]["iterations"] <= 60


def test_judge_marks_optimal_moves_and_gaps():
    key = ("m", 1, 2, 3, 4.0)
    exact = {key: {"values": {7: 5.0, 8: 4.0, 9: 5.0}, "optimum": 5.0}}
    rows = [{"map": "m", "agent": 1, "guard": 2, "T": 3, "P": 4.0, "first_move": m,
             "reached": r, "pv_value": v}
            for m, r, v in ((7, True, 4.0), (8, True, 5.0), (9, False, 5.0))]
    judge(rows, exact)
    assert [r["optimal_move"] for r in rows] == [True, False, False]
    assert [r["solution_optimal"] for r in rows] == [False, True, False]
    assert [r["gap"] for r in rows] == [0.0, 1.0, 0.0]


@given(st.integers(0, 200), st.integers(1, 200))
def test_wilson_interval_contains_the_fraction(successes, trials):
    successes = min(successes, trials)
    lo, hi = wilson(successes, trials)
    assert 0.0 <= lo <= successes / trials <= hi <= 1.0


def test_required_iterations_is_the_first_budget_reaching_the_target():
    rows = []
    for budget, wins in ((4, 1), (8, 3), (16, 4), (32, 5)):
        for k in range(5):
            rows.append({"T": 2, "variant": "paper", "budget": budget, "optimal_move": k < wins,
                         "solution_optimal": k < wins - 1})
            rows.append({"T": 2, "variant": "default", "budget": budget, "optimal_move": False,
                         "solution_optimal": True})
    summary = {(s["variant"], s["criterion"]): s
               for s in required_iterations(rows, [2], [4, 8, 16, 32])}
    assert summary["paper", "move"]["required_iterations"] == 16
    assert summary["paper", "move"]["success_at_required"] == 0.8
    assert summary["paper", "solution"]["required_iterations"] == 32
    assert summary["default", "move"]["required_iterations"] is None
    assert summary["default", "solution"]["required_iterations"] == 4


def _square(trial):
    return {"i": trial["i"], "square": trial["i"] ** 2}


def _explode(trial):
    if trial["i"] == 3:
        raise ValueError("boom")
    return trial["i"]


@pytest.mark.parametrize("workers", [1, 2])
def test_local_executor_keeps_trial_order(workers):
    trials = [{"i": i, "cost": (i * 7) % 5} for i in range(9)]
    out = LocalExecutor(workers).map(_square, trials, progress=False)
    assert out == [{"i": i, "square": i * i} for i in range(9)]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_trial_names_itself(workers):
    with pytest.raises(SolverError, match=r"'i': 3.*ValueError: boom"):
        LocalExecutor(workers).map(_explode, [{"i": i} for i in range(5)], progress=False)


def test_executor_options_are_checked():
    with pytest.raises(InputError, match="workers"):
        LocalExecutor(0)
    with pytest.raises(InputError, match="address: only applies to the Ray executor"):
        make_executor("local", address="somewhere:1")
    with pytest.raises(InputError, match="unknown executor"):
        make_executor("dask")


def test_experiment_names_and_sizes():
    assert resolve_names(["all"])[0] == "qualitative"
    assert resolve_names(["time", "table1"]) == ["table1", "time"]
    with pytest.raises(InputError, match="unknown experiment 'table2'"):
        resolve_names(["table2"])
    with pytest.raises(InputError, match="unknown size"):
        Context("x", size="huge")


def test_trial_seeds_are_stable_and_distinct():
    assert S.trial_seed(0, "a", 1) == S.trial_seed(0, "a", 1)
    seeds = {S.trial_seed(b, name, i) for b in (0, 1) for name in ("a", "b") for i in range(20)}
    assert len(seeds) == 80


@given(st.one_of(st.integers(0, 10**12), st.floats(0, 1e12)))
def test_paper_number_reads_back_within_rounding(x):
    text = paper_number(x)
    assert float(text) == pytest.approx(x, rel=5e-3, abs=5e-3)
    if x >= 10_000:
        assert "E" in text


def test_csv_round_trip_and_report_assembly(tmp_path):
    rows = [{"a": 1, "b": 0.5, "c": None, "d": [1, 2]}, {"a": 2, "b": math.inf, "c": "x"}]
    path = write_csv(tmp_path / "t.csv", rows, ["a", "b", "c", "d"])
    assert read_csv(path) == [{"a": "1", "b": "0.5", "c": "", "d": "1 2"},
                              {"a": "2", "b": "", "c": "x", "d": ""}]
    write_section(tmp_path, "time", "## Time\n\nbody")
    write_section(tmp_path, "table1", "## Table\n\nrows")
    report = write_report(tmp_path, ["table1", "time", "online"], "cmd").read_text()
    assert report.index("## Table") < report.index("## Time")
    assert "`cmd`" in report
    table = markdown_table(["x", "y"], [[1, 2.5], ["a", None]])
    assert table.splitlines() == ["| x | y |", "|---|---|", "| 1 | 2.5 |", "| a | - |"]


@pytest.mark.parametrize("method, target", [("grid", 40), ("medial-axis", 40), ("prm", 40)])
def test_sized_roadmaps_come_near_the_target(method, target):
    from roadmap_stealth.experiments.discretisations import sized_roadmap

    graph, option = sized_roadmap(S.plan("office.geojson"), method, target, seed=3)
    assert option.split("=")[0] in ("cell", "step", "samples")
    assert 0.6 * target <= graph.number_of_nodes() <= 1.5 * target


def test_online_mission_totals_agree_with_its_steps():
    from roadmap_stealth.experiments.online import PENALTY, run_trial

    row = run_trial({"planner": "minimax", "guard_policy": "chase", "steps": 4, "horizon": 2,
                     "iterations": 50, "seed": 7})
    steps = row["step_rows"]
    assert [s["t"] for s in steps] == [1, 2, 3, 4]
    assert row["detections"] == sum(s["detected"] for s in steps) == steps[-1]["detections"]
    assert row["area"] == steps[-1]["area"] >= row["initial_area"]
    assert all(a["area"] <= b["area"] for a, b in zip(steps, steps[1:], strict=False))
    assert row["value"] == pytest.approx(row["area"] - PENALTY * row["detections"])
    assert len(row["agent_xy"]) == len(row["guard_xy"]) == 5
