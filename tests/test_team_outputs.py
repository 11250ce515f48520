"""A team solve's outputs from the library: the page's scene (every guard's track, its region
per step, who detected the agent), the SVG picture, the matplotlib picture's legend, the GeoJSON
features and the JSON paths in a geographic file's own coordinates."""

import functools
from pathlib import Path

import shapely

from roadmap_stealth.cli.common import file_points, paths_to_file
from roadmap_stealth.export import play_collection
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.plotting import new_figure
from roadmap_stealth.plotting.solutions import draw_solution
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.viewer import solve_page_scene
from roadmap_stealth.visibility import sees, visibility_polygon

RANGES = (5.0, 8.0, 5.0)
WRLD = Path(__file__).parent / "data/real/wrld/westport-house-floor-1.geojson"


@functools.cache
def team_result():
    plan = load_plan(bundled_map("paper_25x15.txt"))
    game = build_game(plan, build_roadmap(plan, "grid"), (2, 2), [(25, 15), (6, 4), (7, 5)],
                      2, 3.0, GameOptions(guard_range=RANGES))
    return game, solve(game, "bruteforce", policy=False)


def drawn_region(scene: dict, index: int):
    """A scene's region back in plan coordinates (its rings read with the even-odd rule)."""
    pts, q, (ox, oy) = scene["pts"], scene["quantum"], scene["origin"]
    out = shapely.Polygon()
    for ring in scene["regions"][index]:
        coords = [(ox + pts[2 * i] * q, oy - pts[2 * i + 1] * q) for i in ring]
        out = out.symmetric_difference(shapely.Polygon(coords))
    return out


def test_the_scene_has_every_guard_its_regions_and_who_detected():
    game, result = team_result()
    plan = game.build_info.plan
    scene = solve_page_scene(result)
    guards = scene["guards"]
    assert [g["name"] for g in guards] == ["guard 1", "guard 2", "guard 3"]
    agent = result.agent_path
    telling = 0  # regions another guard's range would have drawn otherwise
    for k, (track, path) in enumerate(zip(guards, result.guard_paths, strict=True)):
        assert len(track["path"]) == len(path) == game.horizon + 1
        for t, g in enumerate(path):
            # the region drawn at step t is guard k's own polygon at its node, with its range
            area = drawn_region(scene, track["regions"][t]).area
            own, other = (visibility_polygon(plan, game.positions[g], range=r).area
                          for r in (RANGES[k], RANGES[1 - k] if k < 2 else None))
            assert abs(area - own) <= 0.02 * own, (k, t, area, own)
            telling += abs(other - own) > 0.05 * own
    assert telling
    for t in range(1, game.horizon + 1):
        a = agent[t]
        expected = [k for k, path in enumerate(result.guard_paths)
                    if path[t] == a or sees(plan, game.positions[path[t]], game.positions[a],
                                            range=RANGES[k])]
        assert scene["steps"]["detected_by"][t] == expected, t
    assert scene["steps"]["detections"][-1] == result.detections


def test_the_svg_picture_draws_every_guard():
    _, result = team_result()
    svg = result._repr_svg_()
    for name in ("guard 1", "guard 2", "guard 3"):
        assert f"<title>{name}</title>" in svg


def test_the_picture_names_every_guard_in_its_legend():
    game, result = team_result()
    fig, axes = new_figure(game.build_info.plan)
    draw_solution(axes[0, 0], game.build_info.plan, game, result)
    legend = [t.get_text() for t in axes[0, 0].get_legend().get_texts()]
    assert legend == ["agent path", "guard 1 path", "guard 2 path", "guard 3 path"]
    colours = {line.get_color() for line in axes[0, 0].get_lines()}
    assert len(colours) == 4


def test_geojson_has_one_path_and_start_per_guard():
    game, result = team_result()
    plan = game.build_info.plan
    doc = play_collection(plan, result.agent_positions, result.guard_paths_positions, None)
    kinds = [(f["properties"]["kind"], f["properties"].get("guard")) for f in doc["features"]]
    assert kinds == [("agent path", None), ("agent start", None),
                     ("guard path", 1), ("guard start", 1), ("guard path", 2),
                     ("guard start", 2), ("guard path", 3), ("guard start", 3)]
    one = play_collection(plan, result.agent_positions, result.guard_positions, None)
    assert [f["properties"] for f in one["features"]] == [
        {"kind": "agent path", "steps": 2}, {"kind": "agent start"},
        {"kind": "guard path", "steps": 2}, {"kind": "guard start"}]


def test_json_guard_paths_go_back_to_the_files_coordinates():
    plan = load_plan(WRLD)
    assert plan.frame is not None
    inside = shapely.get_coordinates(plan.free.representative_point())[0]
    p, q = tuple(inside), tuple(inside + 0.1)
    data = {"agent_path": [p], "guard_paths": [[p, q], [q, q]]}
    out = paths_to_file(plan, data)
    assert out["guard_paths"] == [file_points(plan, [p, q]), file_points(plan, [q, q])]
    assert -3.0 < out["guard_paths"][0][0][0] < -2.9  # longitudes west of Greenwich
