"""``simplify`` / ``--simplify``: pixel-exact outlines simplified on request, with the area change
stated (checked against the areas of the plans themselves) and refused where it does not apply."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import load_plan, plan_from_array
from roadmap_stealth.loaders.vectorise import simplify_plan

REAL = Path(__file__).parent / "data" / "real"
STAIRS = "..........\n.#........\n..##......\n...###....\n....####..\n..........\n"


def _note_numbers(note: str) -> tuple[float, float, int, int]:
    match = re.search(r"free area ([\d.]+) -> ([\d.]+) .*vertices ([\d,]+) -> ([\d,]+)", note)
    assert match, note
    before, after, nb, na = match.groups()
    return float(before), float(after), int(nb.replace(",", "")), int(na.replace(",", ""))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.3, 0.8, 2.0]))
def test_simplified_plan_states_its_true_area_change(seed, tolerance):
    rng = np.random.default_rng(seed)
    free = rng.random((12, 15)) > 0.25
    free[0, :] = True  # keep a connected, non-empty free space
    try:
        plan = plan_from_array(free)
    except FloorPlanError:  # a random grid may be unusable: nothing to simplify
        plan = None
    assume(plan is not None)
    out = simplify_plan(plan, tolerance)
    before, after, nb, na = _note_numbers(out.notes[-1])
    assert before == pytest.approx(plan.area, abs=1e-6)
    assert after == pytest.approx(out.free.area, abs=1e-6)
    assert nb == shapely.get_num_coordinates(plan.free)
    assert na == shapely.get_num_coordinates(out.free) and na <= nb
    assert out.free.is_valid and out.grid is None
    # Douglas-Peucker moves no boundary farther than the tolerance
    assert out.free.symmetric_difference(plan.free).buffer(-tolerance * 1.000001).is_empty


def test_default_is_exact_and_the_cli_notes_the_change(tmp_path, capsys):
    path = tmp_path / "stairs.txt"
    path.write_text(STAIRS)
    assert load_plan(path).area == 50.0 and not load_plan(path).notes
    assert main(["solve", str(path), "--simplify", "0.8", "--agent", "0.5,0.5", "--guard",
                 "9.5,5.5", "-T", "2", "-P", "1", "--json"]) == 0
    err = capsys.readouterr().err
    assert err.count("note: simplified with tolerance 0.8") == 1
    assert "free area 50.000000 -> " in err


def test_real_occupancy_map_simplified():
    path = REAL / "ros" / "nav2_warehouse" / "warehouse.yaml"
    exact = load_plan(path)
    out = load_plan(path, simplify=0.1)
    before, after, nb, na = _note_numbers(out.notes[-1])
    assert before == pytest.approx(exact.area, abs=1e-5) and after == pytest.approx(out.area,
                                                                                     abs=1e-5)
    assert na < nb and abs(after - before) / before < 0.01


@pytest.mark.parametrize("argv, message", [
    (["--simplify", "0"], "positive number"),
    (["--simplify", "nan"], "positive number"),
    (["--simplify", "-1"], "positive number"),
])
def test_bad_tolerances_are_one_line_errors(tmp_path, capsys, argv, message):
    path = tmp_path / "stairs.txt"
    path.write_text(STAIRS)
    assert main(["info", str(path), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and str(path) in err[0]


def test_vector_plans_refuse_simplify(capsys):
    from roadmap_stealth.loaders import bundled_map

    assert main(["info", str(bundled_map("office.geojson")), "--simplify", "0.1"]) == 2
    assert "grids and occupancy maps only" in capsys.readouterr().err
