"""Sweeps on a local 2-CPU Ray instance write the local executor's table byte for byte, and the
built game goes into the object store once per sweep, not once per candidate."""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")

from roadmap_stealth import load_plan  # noqa: E402
from roadmap_stealth.cli import main  # noqa: E402
from roadmap_stealth.executors import LocalExecutor, RayExecutor  # noqa: E402
from roadmap_stealth.loaders import bundled_map  # noqa: E402
from roadmap_stealth.roadmaps import build_roadmap  # noqa: E402
from roadmap_stealth.sweeps import SweepSpec, sweep, sweep_game  # noqa: E402

pytestmark = pytest.mark.ray

GRID10 = str(bundled_map("grid_10x10.txt"))


@pytest.fixture(scope="module")
def ray_executor():
    executor = RayExecutor(workers=2)
    yield executor
    executor.close()


@pytest.mark.parametrize("vary", ["guard", "agent"])
def test_ray_sweep_table_is_the_local_one_byte_for_byte(ray_executor, monkeypatch, vary):
    plan = load_plan(GRID10)
    game = sweep_game(plan, build_roadmap(plan, "grid"), vary, (4.5, 4.5), 3, 2.0)
    puts = []
    real_put = ray.put
    monkeypatch.setattr(ray, "put", lambda obj, **kw: puts.append(obj) or real_put(obj, **kw))
    remote = sweep(game, SweepSpec(vary, candidates=16), executor=ray_executor)
    assert len(puts) == 1 and type(puts[0]).__name__ == "StealthGame"
    local = sweep(game, SweepSpec(vary, candidates=16), executor=LocalExecutor(2))
    assert remote.complete and len(remote.rows) == 16
    assert remote.csv_text() == local.csv_text()


@pytest.mark.parametrize("vary, fixed, guards", [
    ("guard", (4.5, 4.5), [(8.5, 1.5)]),  # one more guard beside a fixed one
    ("agent", [(0.5, 9.5), (9.5, 0.5)], []),  # exposure against a team
])
def test_ray_team_sweep_table_is_the_local_one_byte_for_byte(ray_executor, monkeypatch, vary,
                                                             fixed, guards):
    plan = load_plan(GRID10)
    game = sweep_game(plan, build_roadmap(plan, "grid"), vary, fixed, 2, 2.0, guards=guards)
    puts = []
    real_put = ray.put
    monkeypatch.setattr(ray, "put", lambda obj, **kw: puts.append(obj) or real_put(obj, **kw))
    spec = SweepSpec(vary, candidates=6, method="bruteforce")
    remote = sweep(game, spec, executor=ray_executor)
    assert len(puts) == 1 and type(puts[0]).__name__ == "TeamGame"
    local = sweep(game, spec, executor=LocalExecutor(2))
    assert remote.complete and len(remote.rows) == 6
    assert remote.csv_text() == local.csv_text() and remote.fixed == local.fixed


def test_command_through_ray_writes_the_local_csv(ray_executor, tmp_path):
    common = [GRID10, "--guard", "8.5,1.5", "-T", "3", "-P", "2", "--candidates", "10",
              "--no-progress"]
    assert main(["sweep", *common, "--executor", "ray", "-o", str(tmp_path / "ray")]) == 0
    assert main(["sweep", *common, "--workers", "2", "-o", str(tmp_path / "local")]) == 0
    assert (tmp_path / "ray" / "sweep.csv").read_bytes() == \
        (tmp_path / "local" / "sweep.csv").read_bytes()
    assert ray.is_initialized()  # the command leaves a Ray instance it did not start running
