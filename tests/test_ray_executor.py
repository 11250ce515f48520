"""The Ray executor on a local 2-CPU instance gives the local executor's results, trial by trial."""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")

from roadmap_stealth.errors import SolverError  # noqa: E402
from roadmap_stealth.executors import LocalExecutor, RayExecutor  # noqa: E402
from roadmap_stealth.experiments import run_experiments  # noqa: E402
from roadmap_stealth.experiments import scenarios as S  # noqa: E402
from roadmap_stealth.experiments.anytime import exact_trial, mcts_trial  # noqa: E402
from roadmap_stealth.experiments.report import read_csv  # noqa: E402

pytestmark = pytest.mark.ray

TIMING = {"seconds", "solve_seconds", "build_seconds"}


@pytest.fixture(scope="module")
def ray_executor():
    executor = RayExecutor(workers=2)
    yield executor
    executor.close()


def _trials():
    pairs = S.random_start_pairs(S.SMALL_GRID, 3, 11)
    return [{"map": S.SMALL_GRID, "agent": a, "guard": g, "T": 2, "P": 10.0, "instance": i,
             "preset": preset, "budgets": [5, 40, 200], "seed": S.trial_seed(3, i, preset)}
            for i, (a, g) in enumerate(pairs) for preset in ("paper", "default")]


def _untimed(rows):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


def test_ray_trials_equal_local_trials(ray_executor):
    trials = _trials()
    local = LocalExecutor(2).map(mcts_trial, trials, progress=False)
    remote = ray_executor.map(mcts_trial, trials, progress=False)
    assert [_untimed(r) for r in remote] == [_untimed(r) for r in local]
    exact_local = LocalExecutor(1).map(exact_trial, trials[:2], progress=False)
    exact_remote = ray_executor.map(exact_trial, trials[:2], progress=False)
    assert _untimed(exact_remote) == _untimed(exact_local)


def test_a_failing_ray_trial_names_itself(ray_executor):
    bad = {**_trials()[0], "map": "no_such_map.txt"}
    with pytest.raises(SolverError, match="no_such_map"):
        ray_executor.map(exact_trial, [bad], progress=False)


def test_reproduce_through_ray_writes_the_local_tables(ray_executor, tmp_path):
    for executor in ("local", "ray"):
        run_experiments(["mcts-success"], tmp_path / executor, size="smoke", executor=executor,
                        workers=2, progress=False, command="test")
    local = read_csv(tmp_path / "local" / "mcts_success.csv")
    remote = read_csv(tmp_path / "ray" / "mcts_success.csv")
    assert _untimed(remote) == _untimed(local)
    assert (tmp_path / "ray" / "REPORT.md").read_text().count("## Figure 7") == 1


def test_local_pools_do_not_fork_a_process_that_has_loaded_ray(ray_executor):
    from roadmap_stealth.executors import _pool_context

    assert _pool_context().get_start_method() == "forkserver"
