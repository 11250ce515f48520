"""Geographic GeoJSON, feature roles and sight-versus-motion, on real WRLD indoor maps.

Independent references: areas of the file's own polygons measured with ``pyproj.Geod`` on the
WGS84 ellipsoid (never through our projection); wall crossings tested in longitude/latitude on
the file's wall polygons; the bundled maps' numbers as they were before sight spaces existed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from pyproj import Geod
from shapely.geometry import LineString, shape

from roadmap_stealth import build_roadmap, load_plan, visibility_polygon
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import bundled_map, plan_from_geojson
from roadmap_stealth.visibility import sees

REAL = Path(__file__).parent / "data" / "real" / "wrld"
DEV_FLOORS = ["1", "2", "6"]
HELD_OUT_FLOORS = ["gf", "5"]  # not looked at while the loader was written
GEOD = Geod(ellps="WGS84")


def wrld(floor: str) -> Path:
    return REAL / f"westport-house-floor-{floor}.geojson"


def _file_polygons(path: Path) -> dict[str, list]:
    """The file's polygons by WRLD type, in longitude/latitude, read without our loader."""
    out: dict[str, list] = {}
    for feat in json.loads(path.read_text())["features"]:
        out.setdefault(feat["properties"]["type"], []).append(shape(feat["geometry"]))
    return out


def _geodesic_area(geom) -> float:
    return abs(GEOD.geometry_area_perimeter(geom)[0])


def _reference_spaces(path: Path):
    """(motion, sight) in lon/lat, as the WRLD format defines them: the outline and rooms,
    minus walls and inaccessible space (and windows/floor openings for motion), doors cut out."""
    by_type = _file_polygons(path)
    floor = shapely.union_all([g for t, gs in by_type.items() for g in gs
                               if t not in {"wall", "window", "door", "inaccessible_space",
                                            "floor_opening"}])
    doors = shapely.union_all(by_type.get("door", []))
    walls = shapely.union_all(by_type.get("wall", []) + by_type.get("inaccessible_space", []))
    see_through = shapely.union_all(by_type.get("window", []) + by_type.get("floor_opening", []))
    sight = floor.difference(walls.difference(doors))
    motion = sight.difference(see_through.difference(doors))
    return motion, sight


@pytest.mark.parametrize("floor", DEV_FLOORS + HELD_OUT_FLOORS)
def test_areas_are_square_metres_within_a_tenth_of_a_percent(floor):
    plan = load_plan(wrld(floor))
    motion, sight = _reference_spaces(wrld(floor))
    assert plan.crs == "OGC:CRS84" and plan.units == "m" and plan.reading == "WRLD"
    assert plan.area == pytest.approx(_geodesic_area(motion), rel=1e-3)
    assert plan.sight_space.area == pytest.approx(_geodesic_area(sight), rel=1e-3)
    assert plan.sight is not None  # every Westport House floor has windows


@pytest.mark.parametrize("floor", ["1"])
def test_role_counts_match_the_file(floor):
    plan = load_plan(wrld(floor))
    by_type = _file_polygons(wrld(floor))
    assert plan.role_counts["wall"] == len(by_type["wall"]) == 44
    assert plan.role_counts["door"] == len(by_type["door"]) == 11
    assert plan.role_counts["window"] == len(by_type["window"]) == 21
    assert any("read as WRLD" in n for n in plan.notes)


@pytest.mark.parametrize("floor", ["2", "gf"])
def test_sight_never_crosses_a_wall_and_motion_never_crosses_a_window(floor):
    """Random pairs of free points: a segment through a wall (minus doors) in lon/lat is never
    a line of sight; a roadmap edge check refuses segments through windows that sight passes."""
    plan = load_plan(wrld(floor))
    by_type = _file_polygons(wrld(floor))
    doors = shapely.union_all(by_type["door"])
    walls = shapely.union_all(by_type["wall"]).difference(doors)
    windows = shapely.union_all(by_type["window"]).difference(doors).difference(walls)
    rng = np.random.default_rng(12)
    minx, miny, maxx, maxy = plan.bounds
    pts = rng.uniform((minx, miny), (maxx, maxy), size=(4000, 2))
    pts = pts[shapely.contains_xy(plan.free, pts[:, 0], pts[:, 1])][:400]
    geo = plan.to_file(pts)
    crossed_walls = through_windows = 0
    from roadmap_stealth.roadmaps.checks import segments_in_free_space

    for i in range(0, len(pts) - 1, 2):
        p, q = pts[i], pts[i + 1]
        seg = LineString([geo[i], geo[i + 1]])
        seen = sees(plan, tuple(p), tuple(q))
        if seg.intersection(walls).length > 1e-7:  # ~1 cm of wall crossed
            crossed_walls += 1
            assert not seen
        elif seen and seg.intersection(windows).length > 1e-7:
            through_windows += 1
            assert not segments_in_free_space(plan, np.array([p]), np.array([q]))[0]
    assert crossed_walls > 20  # the check had something to check


def test_visibility_from_a_walled_room_stays_in_the_room():
    """Floor 2's women's bathroom, walled all round: its centre sees the room (the file's room
    polygon stops short of the walls, hence ~1 m of slack) and nothing of the 2,200 m2 floor."""
    plan = load_plan(wrld("2"))
    feats = json.loads(wrld("2").read_text())["features"]
    room = next(shape(f["geometry"]) for f in feats
                if f["properties"]["name"] == "Women's Bathroom")
    inside = plan.from_file([room.representative_point().coords[0]])[0]
    seen = plan.geometry_to_file(visibility_polygon(plan, tuple(inside)))
    assert seen.difference(room.buffer(1.6e-5)).is_empty
    assert _geodesic_area(room) < _geodesic_area(seen) < 1.5 * _geodesic_area(room)


def test_cli_visibility_speaks_longitude_latitude(tmp_path, capsys):
    path = wrld("2")
    assert main(["visibility", str(path), "--at=-2.97832,56.46005", "--json",
                 "--geojson", str(tmp_path / "v.geojson")]) == 0
    row = json.loads(capsys.readouterr().out)["results"][0]
    assert (row["x"], row["y"]) == pytest.approx((-2.97832, 56.46005), abs=1e-10)
    poly = shape(row["polygon"])
    minx, miny, maxx, maxy = poly.bounds
    assert -2.98 < minx < maxx < -2.97 and 56.45 < miny < maxy < 56.47
    assert _geodesic_area(poly) == pytest.approx(row["area"], rel=1e-3)
    doc = json.loads((tmp_path / "v.geojson").read_text())
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds == ["viewpoint", "visibility"] and "crs" not in doc
    assert shape(doc["features"][1]["geometry"]).equals_exact(poly, 1e-12)


def test_cli_solve_paths_and_geojson_in_longitude_latitude(tmp_path, capsys):
    out = tmp_path / "play.geojson"
    code = main(["solve", str(wrld("6")), "--agent", "-2.978123,56.459977", "--guard",
                 "-2.978220,56.459995", "-T", "2", "-P", "5", "--json", "--geojson", str(out)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    for x, y in data["agent_path"] + data["guard_path"]:
        assert -2.99 < x < -2.97 and 56.45 < y < 56.47
    doc = json.loads(out.read_text())
    kinds = {f["properties"]["kind"]: f for f in doc["features"]}
    assert {"agent path", "guard path", "agent start", "guard start", "seen"} <= set(kinds)
    assert _geodesic_area(shape(kinds["seen"]["geometry"])) == pytest.approx(data["area"],
                                                                              rel=1e-3)


def test_point_outside_names_file_coordinates(capsys):
    assert main(["visibility", str(wrld("6")), "--at=-2.9,56.4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "(-2.9, 56.4)" in err[0] and "outside the free space" in err[0]


# ---------------------------------------------------------------- roles and sight, synthetic


def _square(x0, y0, x1, y1):
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def _doc(*features, **top):
    return {"type": "FeatureCollection", **top, "features": [
        {"type": "Feature", "properties": props, "geometry": {"type": "Polygon",
                                                              "coordinates": coords}}
        for props, coords in features]}


GLASS_ROOMS = _doc(
    ({"role": "floor"}, _square(0, 0, 10, 4)),
    ({"role": "glass"}, _square(4.9, 0, 5.1, 3)),   # glass partition, open at the top 1 m
    ({"role": "wall"}, _square(4.9, 3, 5.1, 3.2)),
)


def test_glass_blocks_motion_but_not_sight():
    plan = plan_from_geojson(GLASS_ROOMS)
    assert plan.sight is not None
    assert sees(plan, (1, 1), (9, 1))  # through the glass
    assert plan.area == pytest.approx(40 - 0.2 * 3.2)
    assert plan.sight_space.area == pytest.approx(40 - 0.2 * 0.2)
    graph = build_roadmap(plan, "grid", cell=0.5)
    for u, v in graph.edges:
        (x1, y1), (x2, y2) = graph.nodes[u]["pos"], graph.nodes[v]["pos"]
        if min(x1, x2) < 5 < max(x1, x2):
            assert min(y1, y2) > 3.2  # only over the partition's open top
    assert visibility_polygon(plan, (1, 1)).area > 30


def test_doors_cut_walls_and_roles_rules_apply():
    doc = _doc(({"kind": "hall"}, _square(0, 0, 10, 4)),
               ({"kind": "partition"}, _square(4.9, 0, 5.1, 4)),
               ({"kind": "gap"}, _square(4.8, 1, 5.2, 2)))
    with pytest.raises(FloorPlanError, match="names no feature"):
        plan_from_geojson(doc, roles="kind=partition:wall,kind=nothing:door")
    plan = plan_from_geojson(doc, roles="kind=partition:wall,kind=gap:door,kind=hall:floor")
    assert plan.area == pytest.approx(40 - 0.2 * 3)
    assert sees(plan, (1, 1.5), (9, 1.5)) and not sees(plan, (1, 3), (9, 3))
    with pytest.raises(FloorPlanError, match="not KEY=VALUE:ROLE"):
        plan_from_geojson(doc, roles="partition")


def test_plans_without_see_through_obstacles_behave_as_before():
    """Numbers of the bundled maps measured before sight spaces existed (same code path)."""
    office = load_plan(bundled_map("office.geojson"))
    assert office.sight is None and office.motion_plan is office and office.frame is None
    areas = [visibility_polygon(office, p).area for p in [(12, 10), (2, 2), (25, 15)]]
    assert areas == pytest.approx([34.711428571, 74.931666667, 78.398333333], abs=1e-8)
    slanted = load_plan(bundled_map("slanted.geojson"))
    assert visibility_polygon(slanted, (12, 8)).area == pytest.approx(205.112986282, abs=1e-8)
    graph = build_roadmap(office, "grid")
    assert (graph.number_of_nodes(), graph.number_of_edges()) == (1042, 1878)


def test_geographic_guess_and_override():
    lonlat = _doc(({}, [[[x * 1e-4 + 13.4, y * 1e-4 + 52.5] for x, y in
                         [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)]]]))
    plan = plan_from_geojson(lonlat)
    assert plan.crs == "OGC:CRS84" and any("look like longitude/latitude" in n
                                            for n in plan.notes)
    expected = _geodesic_area(shape(lonlat["features"][0]["geometry"]))
    assert plan.area == pytest.approx(expected, rel=1e-6)
    local = plan_from_geojson(lonlat, crs="local")
    assert local.crs is None and local.area == pytest.approx(1e-8)
    with pytest.raises(FloorPlanError, match="unknown coordinate reference system"):
        plan_from_geojson(lonlat, crs="EPSG:999999")
    metric = plan_from_geojson(_doc(({}, _square(0, 0, 0.02, 0.01))))  # tiny but local-looking
    assert metric.crs is None


def test_projected_crs_member_is_honoured():
    """British National Grid metres (EPSG:27700) reprojected to the local frame: same areas."""
    doc = _doc(({}, _square(337000, 730000, 337030, 730020)),
               crs={"type": "name", "properties": {"name": "EPSG:27700"}})
    plan = plan_from_geojson(doc)
    assert plan.crs == "EPSG:27700"
    # grid scale factor near Dundee is ~0.99965: true ground area differs from grid area
    from pyproj import Transformer

    to_geo = Transformer.from_crs("EPSG:27700", "OGC:CRS84", always_xy=True)
    ring = shapely.transform(shape(doc["features"][0]["geometry"]),
                             lambda xy: np.column_stack(to_geo.transform(xy[:, 0], xy[:, 1])))
    assert plan.area == pytest.approx(_geodesic_area(ring), rel=1e-6)


@pytest.mark.parametrize("floor", HELD_OUT_FLOORS)
def test_info_json_reports_square_metres_frame_and_roles(floor, capsys):
    assert main(["info", str(wrld(floor)), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    motion, sight = _reference_spaces(wrld(floor))
    assert info["free_area"] == pytest.approx(_geodesic_area(motion), rel=5e-3)
    assert info["sight_area"] == pytest.approx(_geodesic_area(sight), rel=5e-3)
    assert info["area_units"] == "m^2" and info["crs"] == "OGC:CRS84"
    assert info["frame"]["local"] == "tmerc"
    lon0, lat0, lon1, lat1 = info["bounds"]
    assert -2.98 < lon0 < lon1 < -2.97 and 56.45 < lat0 < lat1 < 56.47
    by_type = _file_polygons(wrld(floor))
    counts = info["roles"]["counts"]
    assert info["roles"]["reading"] == "WRLD"
    assert (counts["wall"], counts["door"], counts["window"]) == (
        len(by_type["wall"]), len(by_type["door"]), len(by_type["window"]))


def test_osm_indoor_tags_are_read():
    """Simple Indoor Tagging as osmtogeojson writes it: rooms and corridors floor, indoor=wall
    walls, door=* doors cutting them; the reading is named in a note."""
    doc = _doc(({"indoor": "corridor", "level": "0"}, _square(0, 0, 10, 2)),
               ({"indoor": "room", "ref": "101", "level": "0"}, _square(0, 2, 10, 6)),
               ({"indoor": "wall", "level": "0"}, _square(0, 1.95, 10, 2.05)),
               ({"door": "hinged", "level": "0"}, _square(4, 1.9, 5, 2.1)),
               ({"amenity": "toilets"}, _square(8, 3, 9, 4)))
    plan = plan_from_geojson(doc, crs="local")
    assert plan.reading == "OSM indoor"
    assert plan.role_counts == {"floor": 2, "wall": 1, "door": 1, "ignore": 1}
    assert plan.area == pytest.approx(60 - 9 * 0.1)
    assert sees(plan, (4.5, 1), (4.5, 5)) and not sees(plan, (1, 1), (1, 5))
    assert any("read as OSM indoor" in n for n in plan.notes)


def test_cli_simulate_writes_its_paths_in_longitude_latitude(tmp_path, capsys):
    out = tmp_path / "mission.geojson"
    code = main(["simulate", str(wrld("6")), "--agent", "-2.978123,56.459977", "--guard",
                 "-2.978220,56.459995", "--steps", "2", "-H", "1", "-P", "5", "--planner",
                 "minimax", "--guard-policy", "random", "--seed", "3", "--json",
                 "--geojson", str(out)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    doc = json.loads(out.read_text())
    kinds = {f["properties"]["kind"]: f for f in doc["features"]}
    assert {"agent start", "guard start", "seen"} <= set(kinds)
    start = kinds["agent start"]["geometry"]["coordinates"]
    assert start == pytest.approx(data["agent_path"][0], abs=1e-12)
    assert -2.99 < start[0] < -2.97 and 56.45 < start[1] < 56.47
    assert _geodesic_area(shape(kinds["seen"]["geometry"])) == pytest.approx(data["area"],
                                                                              rel=1e-3)
