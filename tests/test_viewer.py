"""The viewer's pages and pictures, without a browser: what the scene holds is what the results
say, embedded safely, small enough, and the command-line branches behave."""

from __future__ import annotations

import ast
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import shapely
from shapely.geometry import Polygon

from roadmap_stealth import build_game, build_roadmap, load_plan, simulate, solve
from roadmap_stealth.game import GameOptions
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.online import MissionSpec
from roadmap_stealth.viewer import (
    draw_graph,
    mission_scene,
    page_html,
    plan_scene,
    scene_svg,
    solve_page_scene,
    write_page,
)
from roadmap_stealth.viewer.page import embed_json

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = "</script><script>alert(1)</script> & <b>\u2028\u2029 'quote\" <!--"


@pytest.fixture(scope="module")
def office():
    plan = load_plan(bundled_map("office.geojson"))
    return plan, build_roadmap(plan, "grid")


@pytest.fixture(scope="module")
def office_mission(office):
    plan, graph = office
    return simulate(plan, graph, MissionSpec(
        (2, 2), (25, 15), 30, 2, 5, planner="greedy", guard_policy="chase", seed=0))


def scene_of(html: str) -> dict:
    """The scene embedded in a page, read back the way the page's script reads it."""
    match = re.search(r'<script type="application/json" id="scene-data">(.*?)</script>', html,
                      re.S)
    assert match
    return json.loads(match.group(1))


def decode(scene: dict, rings: list) -> Polygon:
    """A scene polygon back in plan coordinates (even-odd rings -> symmetric difference)."""
    pts, q = scene["pts"], scene["quantum"]
    ox, oy = scene["origin"]
    shape = shapely.Polygon()
    for ring in rings:
        coords = [(ox + pts[2 * i] * q, oy - pts[2 * i + 1] * q) for i in ring]
        shape = shape.symmetric_difference(shapely.make_valid(Polygon(coords)))
    return shape


def test_embedded_json_cannot_end_the_script_and_reads_back():
    data = {"name": HOSTILE, "notes": [HOSTILE]}
    text = embed_json(data)
    for bad in ("<", ">", "&", "\u2028", "\u2029"):
        assert bad not in text
    assert json.loads(text) == data


def test_a_hostile_name_and_note_stay_data_in_page_and_picture(office, tmp_path):
    plan, graph = office
    from dataclasses import replace

    hostile = replace(plan, name=HOSTILE, notes=(HOSTILE,))
    html = page_html(plan_scene(hostile, graph))
    assert html.count("<script") == 2 and "alert(1)" not in html.split("scene-data")[0]
    assert scene_of(html)["title"] == HOSTILE and scene_of(html)["notes"] == [HOSTILE]
    svg = scene_svg(plan_scene(hostile))
    assert ET.fromstring(svg).find("{http://www.w3.org/2000/svg}title").text == HOSTILE


def test_the_seen_region_drawn_is_the_missions_seen_area(office, office_mission):
    """Differential: the union of the page's polygons up to step t against the mission's exact
    area at t (the page's polygons are simplified to 1/4000 of the plan, quantised finer)."""
    plan, graph = office
    scene = scene_of(page_html(mission_scene(plan, graph, office_mission)))
    regions = [decode(scene, r) for r in scene["regions"]]
    agent = scene["agent"]["regions"]
    for t in (0, 7, 30):
        union = shapely.union_all([regions[r] for r in agent[: t + 1]])
        assert union.area == pytest.approx(scene["steps"]["area"][t], rel=2e-3)
    assert scene["steps"]["area"][-1] == pytest.approx(office_mission.area)
    assert scene["steps"]["value"][-1] == pytest.approx(office_mission.value)
    # one guard today, as a list; each region stored once however often the guard returns
    assert len(scene["guards"]) == 1
    guard_nodes = len(set(office_mission.guard_path))
    assert len(set(scene["guards"][0]["regions"])) == guard_nodes


def test_the_plan_and_roadmap_drawn_are_the_plans(office):
    plan, graph = office
    scene = plan_scene(plan, graph)
    free = decode(scene, scene["plan"]["free"])
    assert free.symmetric_difference(plan.free).area < 1e-4 * plan.area
    assert len(scene["roadmap"]["nodes"]) == graph.number_of_nodes()
    assert len(scene["roadmap"]["edges"]) == 2 * graph.number_of_edges()


def test_a_solve_page_carries_value_bounds_and_proof(office):
    plan, graph = office
    game = build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=4, penalty=10)
    result = solve(game)
    scene = solve_page_scene(result)
    summary = dict(scene["summary"])
    assert summary["proven optimal"] == "yes"
    assert summary["bounds"] == f"[{result.value:.6g}, {result.value:.6g}]"
    assert scene["steps"]["value"][-1] == pytest.approx(result.value)
    assert scene["steps"]["count"] == 5
    goal = build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=4, penalty=10,
                      options=GameOptions(reward="goal", goal=(25, 2)))
    goal_result = solve(goal)
    assert solve_page_scene(goal_result)["steps"]["value"][-1] == pytest.approx(
        goal_result.value)
    budgeted = solve(game, max_nodes=5)
    assert dict(solve_page_scene(budgeted)["summary"])["proven optimal"] == "no"


def test_geographic_plans_carry_a_lonlat_fit_within_a_millimetre():
    plan = load_plan(ROOT / "tests/data/real/wrld/westport-house-floor-1.geojson")
    scene = plan_scene(plan)
    fit = scene["lonlat"]
    assert fit["crs"] == "OGC:CRS84" and fit["error_deg"] < 1e-8  # 1e-8 degrees: ~1 mm
    assert scene["plan"]["see_through"]  # its windows block motion only


def test_office_mission_page_is_under_2_mb(office, office_mission, tmp_path):
    plan, graph = office
    path = write_page(tmp_path / "mission.html", mission_scene(plan, graph, office_mission))
    assert Path(path).stat().st_size < 2_000_000


def test_a_300_step_mission_page_is_under_5_mb(office, tmp_path):
    """A long wandering mission with sight ranges (arcs of many vertices) on both players."""
    plan, graph = office
    mission = simulate(plan, graph, MissionSpec(
        (2, 2), (25, 15), 300, 1, 5, planner="random", guard_policy="random", seed=3,
        options=GameOptions(agent_range=6.0, guard_range=6.0)))
    path = write_page(tmp_path / "long.html", mission_scene(plan, graph, mission))
    size = Path(path).stat().st_size
    assert size < 5_000_000, size
    assert len(set(mission.agent_path)) > 30  # it did wander: many distinct polygons


def test_reprs_are_svg_pictures(office, office_mission):
    plan, graph = office
    game = build_game(plan, graph, agent=(2, 2), guard=(25, 15), horizon=3, penalty=10)
    pictures = [plan._repr_svg_(), solve(game)._repr_svg_(), office_mission._repr_svg_(),
                str(draw_graph(plan, graph)), draw_graph(plan, graph)._repr_svg_()]
    for svg in pictures:
        root = ET.fromstring(svg)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        assert len(root) > 3


def test_the_viewer_imports_no_stage_and_no_plotting_layer():
    """The stages' reprs call the viewer, so it imports none of them (no import cycle, even
    through function-level imports), nor plotting, experiments, the CLI or matplotlib: only
    ``atomic`` and its own modules."""
    allowed = ("roadmap_stealth.viewer", "roadmap_stealth.atomic")
    for path in (ROOT / "roadmap_stealth/viewer").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                names = {0: [base], 1: ["roadmap_stealth.viewer." + base],
                         2: ["roadmap_stealth." + base]}[node.level]
            else:
                continue
            for name in names:
                assert not name.startswith("matplotlib"), f"{path.name} imports {name}"
                if name.startswith("roadmap_stealth"):
                    assert name.startswith(allowed), f"{path.name} imports {name}"


@pytest.mark.parametrize("argv", [
    ["plot", "{map}", "-o", "{missing}/x.html"],
    ["solve", "{map}", "--agent", "2,2", "--guard", "25,15", "-T", "2", "-P", "1", "-o",
     "{missing}/x.html"],
    ["simulate", "{map}", "--agent", "2,2", "--guard", "25,15", "--steps", "2", "-H", "1",
     "-P", "1", "--planner", "greedy", "-o", "{missing}/x.html"],
])
def test_a_bad_page_path_is_one_line_and_exit_2(run_cli, tmp_path, argv):
    argv = [a.format(map=bundled_map("office.geojson"), missing=tmp_path / "nope")
            for a in argv]
    code, out, err = run_cli(*argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "nope" in err and "Traceback" not in err


def test_cli_pages_are_written_whole(run_cli, tmp_path):
    office_map = str(bundled_map("office.geojson"))
    page = tmp_path / "solve.html"
    code, out, err = run_cli("solve", office_map, "--agent", "2,2", "--guard", "25,15", "-T",
                             "3", "-P", "10", "-o", str(page))
    assert code == 0, err
    scene = scene_of(page.read_text())
    assert scene["kind"] == "solve" and scene["steps"]["count"] == 4
    assert [p.name for p in tmp_path.iterdir()] == ["solve.html"]  # no temporary file left


def test_a_hostile_file_name_is_data_in_the_page(run_cli, tmp_path):
    """A map file whose name is markup (a file name cannot hold '/', so a note or a feature name
    carries the closing tag; see the browser test) reaches the page as a string."""
    name = "<script>alert(1)<!-- & \u2028\"'x"
    source = tmp_path / f"{name}.geojson"
    source.write_bytes(Path(bundled_map("office.geojson")).read_bytes())
    page = tmp_path / "plan.html"
    code, out, err = run_cli("plot", str(source), "-o", str(page))
    assert code == 0, err
    html = page.read_text()
    assert html.count("<script") == 2 and "<!--" not in html
    assert scene_of(html)["plan_name"] == name


@pytest.mark.slow
def test_the_readme_office_mission_page_is_under_2_mb(run_cli, tmp_path):
    """The README's mission, exactly (30 steps, MCTS, chase guard): the page goal."""
    page = tmp_path / "mission.html"
    code, out, err = run_cli("simulate", str(bundled_map("office.geojson")), "--agent", "2,2",
                             "--guard", "25,15", "--steps", "30", "-H", "3", "-P", "5",
                             "--planner", "mcts", "--guard-policy", "chase", "--seed", "0",
                             "-o", str(page))
    assert code == 0, err
    assert page.stat().st_size < 2_000_000


def test_a_team_of_guards_shows_every_guard(office, office_mission):
    """The page's structures are lists of guards: a result holding one path (and one region)
    per guard gives one track per guard, each with its own regions, with no change to the
    page."""
    from dataclasses import replace

    plan, graph = office
    m = office_mission
    mirrored = [(30 - x, y) for x, y in m.guard_positions]
    team = replace(m, guard_positions=[m.guard_positions, mirrored],
                   guard_regions=[m.guard_regions, list(reversed(m.guard_regions))])
    scene = mission_scene(plan, graph, team)
    assert [g["name"] for g in scene["guards"]] == ["guard 1", "guard 2"]
    first, second = scene["guards"]
    assert first["regions"] == list(reversed(second["regions"]))
    assert len(first["path"]) == len(second["path"]) == len(m.guard_positions)
    svg = ET.fromstring(scene_svg(scene))
    tokens = svg.findall("{http://www.w3.org/2000/svg}rect")
    assert len(tokens) == 1 + 1 + 2  # the walls, the caption band, one square per guard


def test_the_same_result_gives_the_same_page(office, office_mission):
    plan, graph = office
    first = page_html(mission_scene(plan, graph, office_mission))
    assert page_html(mission_scene(plan, graph, office_mission)) == first
    assert page_html(plan_scene(plan)) != first
