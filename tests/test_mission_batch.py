"""Several seeded missions of one spec (``simulate_missions``, ``simulate --missions N``): each
is the single mission of its seed, step for step, and the summary is their plain means."""

from __future__ import annotations

import functools
import json
from dataclasses import replace

import pytest

from roadmap_stealth.errors import InputError
from roadmap_stealth.game import GameOptions
from roadmap_stealth.game.behaviours import Patrol, RandomWalk
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate, simulate_missions
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.testing import without_times

PAPER = str(bundled_map("paper_25x15.txt"))


@functools.cache
def paper():
    plan = load_plan(PAPER)
    return plan, build_roadmap(plan, "grid")


SPECS = {
    "behaviours": MissionSpec((10.5, 6.5), [(14.5, 6.5), (3.5, 3.5)], 5, 2, 3.0,
                              planner="minimax", seed=4,
                              behaviours=[RandomWalk(alert=True), Patrol(((3.5, 3.5),
                                                                          (20.5, 3.5)))],
                              options=GameOptions(guard_range=5.0)),
    "policies": MissionSpec((10.5, 6.5), (14.5, 6.5), 5, 2, 3.0, planner="mcts",
                            planner_options={"iterations": 60}, guard_policy="random"),
}


@pytest.mark.parametrize("kind", list(SPECS))
def test_each_mission_is_the_single_mission_of_its_seed(kind):
    plan, graph = paper()
    spec = SPECS[kind]
    batch = simulate_missions(plan, graph, spec, 3)
    first = 0 if spec.seed is None else spec.seed
    assert batch.seeds == [first, first + 1, first + 2]
    for mission, seed in zip(batch.missions, batch.seeds, strict=True):
        alone = simulate(plan, graph, replace(spec, seed=seed))
        assert without_times(mission.to_json()) == without_times(alone.to_json())
    values = [m.value for m in batch.missions]
    summary = batch.summary()
    assert summary["mean_value"] == pytest.approx(sum(values) / 3)
    assert summary["mean_area"] == pytest.approx(sum(m.area for m in batch.missions) / 3)
    assert summary["mean_detections"] == pytest.approx(
        sum(m.detections for m in batch.missions) / 3)
    detected = sum(1 for m in batch.missions if m.detections > 0)
    assert summary["detected"] == detected and summary["detected_share"] == detected / 3


def test_a_bad_count_is_refused():
    plan, graph = paper()
    for count in (0, -1, 1.5, True):
        with pytest.raises(InputError, match="count"):
            simulate_missions(plan, graph, SPECS["policies"], count)


BASE = ["simulate", PAPER, "--agent", "10.5,6.5", "--guard", "14.5,6.5", "--guard-range", "5",
        "--steps", "4", "-H", "2", "-P", "3", "--planner", "minimax", "--guard-behaviour",
        "random", "--alert", "--seed", "2"]


def test_command_prints_every_mission_and_the_means(run_cli, tmp_path):
    code, out, err = run_cli(*BASE, "--missions", "3", "-o", str(tmp_path / "m.png"))
    assert code == 0, err
    lines = out.splitlines()
    assert [line.split(":")[0] for line in lines[:3]] == [
        "mission 1 (seed 2)", "mission 2 (seed 3)", "mission 3 (seed 4)"]
    assert lines[3].startswith("3 missions of 4 steps") and "mean value" in lines[3]
    assert "detected at least once in" in lines[3]
    assert lines[4] == f"wrote {tmp_path / 'm.png'} (mission 1, seed 2)"
    assert "mission 2: step   1:" in err
    code, out, err = run_cli(*BASE, "--missions", "3", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert len(data["missions"]) == 3 and data["summary"]["seeds"] == [2, 3, 4]
    code, single, err = run_cli(*BASE[:-1], "3", "--json")
    alone = {k: v for k, v in json.loads(single).items() if k != "written"}
    assert without_times(alone) == without_times(data["missions"][1])


def test_command_refuses_a_bad_count(capsys):
    from roadmap_stealth.cli import main

    with pytest.raises(SystemExit) as exc:
        main([*BASE, "--missions", "0"])
    out, err = capsys.readouterr()
    assert exc.value.code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "argument --missions: expected an integer >= 1" in err
