"""One guard, the outputs as before teams existed: ``simulate`` and ``sweep`` against one guard
write the same JSON (timings aside), CSV and GeoJSON, byte for byte, as the files in
``tests/data/one_guard``, which the code before the game had teams wrote for the same commands
as these tests run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roadmap_stealth.loaders import bundled_map

GOLDEN = Path(__file__).parent / "data" / "one_guard"
GRID = str(bundled_map("grid_10x10.txt"))
#: measured times and the files' own paths differ from run to run
TIMING = ("seconds", "written", "files", "planning_seconds", "planning_seconds_total")


def _without_timing(data: dict) -> dict:
    data = {k: v for k, v in data.items() if k not in TIMING}
    if "steps" in data:
        data["steps"] = [{k: v for k, v in s.items() if k != "planning_seconds"}
                         for s in data["steps"]]
    return data


def _same_json(out: str, golden: Path) -> None:
    """``out`` (one JSON line) equals the golden JSON in content and key order."""
    assert json.dumps(_without_timing(json.loads(out))) + "\n" == golden.read_text()


@pytest.mark.parametrize("policy", ["minimax", "chase", "patrol", "random"])
def test_one_guard_mission_json_and_geojson_are_unchanged(run_cli, tmp_path, policy):
    geo = tmp_path / "mission.geojson"
    code, out, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                             "--steps", "4", "-T", "2", "-P", "5", "--planner", "minimax",
                             "--guard-policy", policy, "--seed", "3", "--json",
                             "--geojson", str(geo))
    assert code == 0, err
    _same_json(out, GOLDEN / f"mission_{policy}.json")
    assert geo.read_bytes() == (GOLDEN / f"mission_{policy}.geojson").read_bytes()


def test_one_guard_cautious_mission_is_unchanged(run_cli):
    code, out, err = run_cli("simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5",
                             "--steps", "4", "-T", "2", "-P", "5", "--planner", "cautious",
                             "--guard-policy", "chase", "--seed", "3", "--json")
    assert code == 0, err
    _same_json(out, GOLDEN / "mission_cautious.json")


@pytest.mark.parametrize("fixed, name", [("--agent", "place"), ("--guard", "expo")])
def test_one_guard_sweep_outputs_are_unchanged(run_cli, tmp_path, fixed, name):
    out_dir = tmp_path / name
    code, out, err = run_cli("sweep", GRID, fixed, "4.5,4.5", "-T", "2", "-P", "4",
                             "--candidates", "15", "--workers", "1", "--no-progress", "--json",
                             "-o", str(out_dir))
    assert code == 0, err
    _same_json(out, GOLDEN / f"sweep_{name}.json")
    for suffix in ("csv", "geojson"):
        assert (out_dir / f"sweep.{suffix}").read_bytes() == \
            (GOLDEN / f"sweep_{name}.{suffix}").read_bytes()
    assert sorted(p.name for p in out_dir.iterdir()) == [
        "sweep.csv", "sweep.geojson", "sweep.html", "sweep.png"]
