"""OSM indoor data (Simple Indoor Tagging) as GeoJSON: tags flat or nested, ``level=*`` storeys,
room outlines as walls opened by door nodes, on real exports of two university buildings.

Independent references: the files read with json/shapely only (never through the loader), a
level parser written here, geodesic areas with ``pyproj.Geod`` on WGS84, door and wall counts
straight from the features.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import shape

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import plan_from_geojson
from roadmap_stealth.loaders.levels import level_labels
from roadmap_stealth.testing.real_plans import (
    geodesic_area,
    level_features,
    on_level,
    osm_reference_area,
)
from roadmap_stealth.visibility import sees

REAL = Path(__file__).parent / "data" / "real" / "osm"
APB = REAL / "tud-apb.geojson"  # flat tags (osmtogeojson), doors as nodes, walls as ways
ULM = REAL / "ulm-uni-unit.json"  # overpass-turbo export: tags nested under properties.tags


# references, read without the loader: roadmap_stealth.testing.real_plans

def _info(capsys, *argv):
    assert main(["info", *map(str, argv), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


# --- the level syntax ------------------------------------------------------------------------

@pytest.mark.parametrize("value, labels", [
    ("0", ["0"]), (1, ["1"]), (-1.0, ["-1"]), ("1;2", ["1", "2"]), ("0-3", ["0", "1", "2", "3"]),
    ("-1-1", ["-1", "0", "1"]), ("-2--1", ["-2", "-1"]), ("0.5", ["0.5"]), ("1.0", ["1"]),
    (" 2 ; 3 ", ["2", "3"]), ("L2", ["L2"]), ("", []), (None, []), (True, []),
])
def test_level_values(value, labels):
    assert level_labels(value) == labels


@given(st.integers(-5, 40), st.integers(0, 30))
def test_a_level_range_names_every_level_in_it(low, span):
    labels = level_labels(f"{low}-{low + span}")
    assert labels == [str(v) for v in range(low, low + span + 1)]
    assert all(on_level(f"{low}-{low + span}", int(v)) for v in labels)


# --- synthetic plans ---------------------------------------------------------------------------

def _feature(tags, geometry, nested=False):
    props = {"type": "way", "id": 1, "tags": tags} if nested else dict(tags)
    return {"type": "Feature", "properties": props, "geometry": geometry}


def _box(x0, y0, x1, y1):
    return {"type": "Polygon",
            "coordinates": [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]}


def _two_storeys(nested=False, door=True):
    """Level 0: two 5 x 4 rooms side by side sharing the wall x = 5, a door node on it; level
    1: one room over both; a stairwell on both (``0-1``); a POI and a path that mean nothing."""
    feats = [
        _feature({"indoor": "room", "level": "0", "ref": "A"}, _box(0, 0, 5, 4), nested),
        _feature({"indoor": "room", "level": "0", "ref": "B"}, _box(5, 0, 10, 4), nested),
        _feature({"indoor": "room", "level": "0-1", "room": "stairs"}, _box(10, 0, 12, 4),
                 nested),
        _feature({"indoor": "room", "level": "1"}, _box(0, 0, 10, 4), nested),
        _feature({"amenity": "toilets", "level": "0"},
                 {"type": "Point", "coordinates": [2, 2]}, nested),
        _feature({"highway": "footway", "level": "0"},
                 {"type": "LineString", "coordinates": [[1, 1], [9, 1]]}, nested),
        _feature({"building": "university"}, _box(0, 0, 12, 4), nested),
    ]
    if door:
        feats.append(_feature({"door": "hinged", "level": "0"},
                              {"type": "Point", "coordinates": [5, 2]}, nested))
    return {"type": "FeatureCollection", "features": feats}


def test_room_outlines_are_walls_opened_by_door_nodes():
    plan = plan_from_geojson(_two_storeys(), crs="local")
    assert plan.reading == "OSM indoor"
    # 1 cm walls between the rooms: 4 m at x = 10, 4 m at x = 5 less the 0.9 m door
    assert plan.area == pytest.approx(48 - 0.01 * 4 - 0.01 * (4 - 0.9), abs=1e-3)
    assert sees(plan, (4, 2), (6, 2))  # through the door node's 0.9 m opening
    assert not sees(plan, (4, 0.5), (6, 0.5)) and not sees(plan, (4, 3.5), (6, 3.5))
    assert not sees(plan, (9, 2), (11, 2))  # the stairwell has no door on level 0
    closed = plan_from_geojson(_two_storeys(door=False), crs="local")
    assert not sees(closed, (4, 2), (6, 2))
    assert any("outlines of 3 rooms are walls" in n for n in plan.notes)
    assert any("skipped 2 point(s) and line(s)" in n for n in plan.notes)


def test_nested_tags_read_as_flat_ones():
    flat = plan_from_geojson(_two_storeys(), crs="local")
    nested = plan_from_geojson(_two_storeys(nested=True), crs="local")
    assert shapely.equals(flat.free, nested.free)
    assert nested.role_counts == flat.role_counts


def test_levels_default_to_zero_and_are_listed_in_a_note():
    plan = plan_from_geojson(_two_storeys(), crs="local")
    assert any("2 levels (level): 0, 1; loaded level 0" in n for n in plan.notes)
    upstairs = plan_from_geojson(_two_storeys(), crs="local", level="1")
    assert sees(upstairs, (4, 2), (6, 2)) and sees(upstairs, (4, 0.5), (6, 3.5))
    assert upstairs.area == pytest.approx(48, rel=1e-3)  # the stairwell is on level 1 too


def test_without_level_zero_the_lowest_level_loads():
    doc = _two_storeys()
    for feat in doc["features"]:
        if "level" in feat["properties"]:
            feat["properties"]["level"] = {"0": "-2", "1": "3", "0-1": "-2;3"}[
                feat["properties"]["level"]]
    plan = plan_from_geojson(doc, crs="local")
    assert any("loaded level -2" in n for n in plan.notes)
    assert not sees(plan, (4, 0.5), (6, 0.5))


def test_an_unknown_level_is_an_error_listing_the_levels(tmp_path, capsys):
    path = tmp_path / "two.geojson"
    path.write_text(json.dumps({**_two_storeys(), "units": "m"}))
    with pytest.raises(FloorPlanError, match=r"no level '7'; the levels \(level\) are 0, 1"):
        load_plan(path, level="7")
    assert main(["info", str(path), "--level", "7"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "two.geojson" in err and "Traceback" not in err
    assert main(["info", str(path), "--level", "1.0", "--json"]) == 0


def test_level_on_a_file_without_levels_is_an_error(tmp_path):
    path = tmp_path / "flat.geojson"
    path.write_text(json.dumps(_box(0, 0, 4, 4)))
    with pytest.raises(FloorPlanError, match="no feature has a level property"):
        load_plan(path, level="1")


def test_points_and_lines_outside_osm_data_are_still_refused():
    doc = {"type": "FeatureCollection", "features": [
        _feature({"role": "floor"}, _box(0, 0, 4, 4)),
        _feature({"role": "wall"}, {"type": "LineString", "coordinates": [[0, 1], [4, 1]]})]}
    with pytest.raises(FloorPlanError, match="'LineString' is not supported"):
        plan_from_geojson(doc, crs="local")


def test_a_wall_way_is_a_wall_and_a_door_way_opens_it():
    doc = {"type": "FeatureCollection", "features": [
        _feature({"indoor": "corridor"}, _box(0, 0, 10, 4)),
        _feature({"indoor": "wall"}, {"type": "LineString", "coordinates": [[5, 0], [5, 4]]}),
        _feature({"door": "yes", "width": "1.2"},
                 {"type": "LineString", "coordinates": [[5, 1], [5, 2.2]]})]}
    plan = plan_from_geojson(doc, crs="local")
    assert plan.area == pytest.approx(40 - 0.1 * (4 - 1.2), rel=1e-6)
    assert sees(plan, (4, 1.6), (6, 1.6)) and not sees(plan, (4, 3), (6, 3))


# --- real exports ------------------------------------------------------------------------------

@pytest.mark.parametrize("path, level", [(APB, 0), (APB, 1), (APB, 3), (ULM, 1), (ULM, 2)])
def test_real_free_area_is_the_rooms_geodesic_area(capsys, path, level):
    info = _info(capsys, path, "--level", level)
    areas, rooms, doors, walls = level_features(path, level)
    reference = geodesic_area(shapely.union_all(areas))
    assert info["free_area"] == pytest.approx(reference, rel=5e-3)
    assert info["crs"] == "OGC:CRS84" and info["roles"]["reading"] == "OSM indoor"
    counts = info["roles"]["counts"]
    assert counts.get("door", 0) == len(doors) and counts.get("wall", 0) == len(walls)
    assert any(f"loaded level {level}" in n for n in info["notes"])


def test_real_levels_are_listed(capsys):
    notes = _info(capsys, APB)["notes"]
    assert any("5 levels (level): -1, 0, 1, 2, 3; loaded level 0" in n for n in notes)
    with pytest.raises(FloorPlanError, match="the levels .* -1, 0, 1, 2, 3"):
        load_plan(APB, level="4")


def _neighbours(frame, areas, rooms, doors, min_shared=1.0):
    """Pairs of areas, one of them a room, sharing at least ``min_shared`` m of outline, split
    by whether a door node lies on the shared part (lengths in the plan's local frame)."""
    local = [frame.geometry_to_local(r) for r in areas]
    is_room = [any(a.equals(r) for r in rooms) for a in areas]
    door_pts = [frame.geometry_to_local(d) for d in doors]
    walled, opened = [], []
    for i in range(len(local)):
        for j in range(i + 1, len(local)):
            if not (is_room[i] or is_room[j]):
                continue
            shared = local[i].boundary.intersection(local[j].boundary)
            if shared.length < min_shared:
                continue
            has_door = any(shared.distance(d) < 0.05 for d in door_pts)
            (opened if has_door else walled).append((local[i], local[j], shared))
    return walled, opened


def test_real_rooms_do_not_see_into_neighbours_through_walls():
    """APB level 1: from just inside a room, a point just across a doorless shared wall is
    never seen; across a wall with a door node, the point facing the door is."""
    plan = load_plan(APB, level=1)
    areas, rooms, doors, _ = level_features(APB, 1)
    walled, opened = _neighbours(plan.frame, areas, rooms, doors)
    assert len(walled) > 40 and len(opened) > 40, (len(walled), len(opened))
    checked = 0
    for a, b, shared in walled:
        mid = shared.interpolate(0.5, normalized=True)
        p = _inside(a, mid, b)
        q = _inside(b, mid, a)
        if p is not None and q is not None:
            assert not sees(plan, p, q)
            checked += 1
    assert checked >= 0.8 * len(walled), (checked, len(walled))
    frame = plan.frame
    door_pts = [frame.geometry_to_local(d) for d in doors]
    seen = 0
    for a, b, shared in opened:
        door = min(door_pts, key=shared.distance)
        p, q = _inside(a, door, b), _inside(b, door, a)
        if p is not None and q is not None:
            seen += sees(plan, p, q)
    assert seen >= 0.9 * len(opened), (seen, len(opened))


def _inside(room, at, other, step=0.3):
    """A point ``step`` m from ``at`` into ``room`` (away from ``other``), or None."""
    for angle in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        x, y = at.x + step * np.cos(angle), at.y + step * np.sin(angle)
        pt = shapely.Point(x, y)
        if room.contains(pt) and not other.buffer(0.05).contains(pt) and \
                room.exterior.distance(pt) > 0.1:
            return (x, y)
    return None


# --- WRLD units and storeys --------------------------------------------------------------------

def _wrld(*features):
    return {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": props, "geometry": geometry}
        for props, geometry in features]}


def test_wrld_units_get_walls_cut_by_doors():
    """WRLD ``unit``: "areas around which interior walls should be created"."""
    doc = _wrld(({"type": "building_outline", "id": "o"}, _box(0, 0, 20, 10)),
                ({"type": "unit", "id": "u1"}, _box(0, 5, 8, 10)),
                ({"type": "unit", "id": "u2"}, _box(8, 5, 20, 10)),
                ({"type": "door", "id": "d"}, _box(3, 4.8, 4, 5.2)))
    plan = plan_from_geojson(doc, crs="local")
    assert plan.reading == "WRLD"
    assert not sees(plan, (4, 7), (12, 7))  # the wall between the two units
    assert not sees(plan, (6, 2), (6, 7))  # the unit's front, away from the door
    assert sees(plan, (3.5, 2), (3.5, 7))  # through the door
    assert plan.area == pytest.approx(200 - 0.01 * (20 - 1) - 0.01 * 5, abs=1e-3)


def test_wrld_storeys_in_one_file_are_not_merged():
    doc = _wrld(({"type": "building_outline", "z_order": 0}, _box(0, 0, 10, 10)),
                ({"type": "wall", "z_order": 0}, _box(4.9, 0, 5.1, 10)),
                ({"type": "building_outline", "z_order": 1}, _box(0, 0, 10, 10)))
    ground = plan_from_geojson(doc, crs="local")
    assert any("2 levels (z_order): 0, 1; loaded level 0" in n for n in ground.notes)
    assert not sees(ground, (2, 5), (8, 5))
    first = plan_from_geojson(doc, crs="local", level="1")
    assert sees(first, (2, 5), (8, 5)) and first.area == pytest.approx(100)


# --- OSM XML -------------------------------------------------------------------------------

APB_XML = REAL / "tud-apb.osm"  # the JOSM file the repository made tud-apb.geojson from


@pytest.mark.parametrize("level", ["0", "1", "2", "3"])
def test_osm_xml_loads_as_its_osmtogeojson_conversion(level):
    """The repository converted its JOSM file with osmtogeojson (an independent reader of
    nodes, ways and multipolygons): both files give the same free space, level by level."""
    xml = load_plan(APB_XML, level=level)
    geo = load_plan(APB, level=level)
    assert xml.format == "osm" and xml.crs == "OGC:CRS84"
    assert xml.role_counts == geo.role_counts
    assert shapely.symmetric_difference(xml.free, geo.free).area < 1e-6
    assert xml.area == pytest.approx(osm_reference_area(APB, int(level)), rel=5e-3)


def _osm(body: str) -> bytes:
    return f'<?xml version="1.0"?>\n<osm version="0.6">\n{body}\n</osm>\n'.encode()


def _nodes(points, start=1):
    return "\n".join(f'<node id="{start + k}" lat="{51 + y * 1e-5:.8f}" lon="{13 + x * 1e-5:.8f}"/>'
                     for k, (x, y) in enumerate(points))


def _way(ident, refs, **tags):
    nds = "".join(f'<nd ref="{r}"/>' for r in refs)
    tag_xml = "".join(f'<tag k="{k.replace("_", ":")}" v="{v}"/>' for k, v in tags.items())
    return f'<way id="{ident}">{nds}{tag_xml}</way>'


def test_osm_multipolygon_with_split_outer_and_a_hole(tmp_path):
    """A multipolygon room whose outer ring is two ways and whose inner ring is a column."""
    body = "\n".join([
        _nodes([(0, 0), (10, 0), (10, 10), (0, 10)], 1),
        _nodes([(4, 4), (6, 4), (6, 6), (4, 6)], 11),
        _way(100, [1, 2, 3]), _way(101, [3, 4, 1]), _way(102, [11, 12, 13, 14, 11]),
        '<relation id="200"><member type="way" ref="100" role="outer"/>'
        '<member type="way" ref="101" role="outer"/><member type="way" ref="102" role="inner"/>'
        '<tag k="type" v="multipolygon"/><tag k="indoor" v="room"/></relation>',
        '<way id="300" action="delete"><nd ref="1"/><nd ref="3"/>'
        '<tag k="indoor" v="wall"/></way>'])
    path = tmp_path / "room.osm"
    path.write_bytes(_osm(body))
    plan = load_plan(path)
    lon = lambda x: 13 + x * 1e-5  # noqa: E731
    lat = lambda y: 51 + y * 1e-5  # noqa: E731
    ring = [(lon(0), lat(0)), (lon(10), lat(0)), (lon(10), lat(10)), (lon(0), lat(10))]
    hole = [(lon(4), lat(4)), (lon(6), lat(4)), (lon(6), lat(6)), (lon(4), lat(6))]
    expected = geodesic_area(shapely.Polygon(ring, [hole]))
    assert plan.area == pytest.approx(expected, rel=1e-4)
    a, b = plan.from_file([(lon(1), lat(5)), (lon(9), lat(5))])
    assert not sees(plan, tuple(a), tuple(b))  # the column is in the way
    c = plan.from_file([(lon(9), lat(1))])[0]
    assert sees(plan, tuple(a), tuple(c))  # the deleted wall way is not there


def test_osm_overpass_out_geom_positions_and_missing_nodes(tmp_path):
    """Overpass ``out geom`` puts lat/lon on each <nd>; a way cut off by the export's
    bounding box (a node not in the file) is skipped with a note."""
    nds = "".join(f'<nd ref="{k}" lat="{51 + y * 1e-5}" lon="{13 + x * 1e-5}"/>'
                  for k, (x, y) in enumerate([(0, 0), (8, 0), (8, 5), (0, 5), (0, 0)]))
    body = (f'<way id="1">{nds}<tag k="indoor" v="corridor"/><tag k="level" v="2"/></way>\n'
            '<way id="2"><nd ref="77"/><nd ref="78"/><nd ref="79"/><nd ref="77"/>'
            '<tag k="indoor" v="room"/><tag k="level" v="2"/></way>')
    path = tmp_path / "geom.osm"
    path.write_bytes(_osm(body))
    plan = load_plan(path)
    assert plan.area == pytest.approx(geodesic_area(shapely.Polygon(
        [(13, 51), (13 + 8e-5, 51), (13 + 8e-5, 51 + 5e-5), (13, 51 + 5e-5)])), rel=1e-4)
    assert any("skipped 1 way(s) or relation(s) whose nodes are not in the file" in n
               for n in plan.notes)


def test_osm_xml_options(tmp_path):
    path = tmp_path / "r.osm"
    path.write_bytes(_osm(_nodes([(0, 0), (5, 0), (5, 5), (0, 5)]) +
                          _way(9, [1, 2, 3, 4, 1], indoor="room")))
    with pytest.raises(FloorPlanError, match="crs does not apply to OSM XML"):
        load_plan(path, crs="EPSG:25833")
    assert load_plan(path, roles="indoor=room:floor").area > 0


_SMALL_OSM = _osm("\n".join([
    _nodes([(0, 0), (6, 0), (6, 4), (0, 4), (3, 0), (3, 4)]),
    _way(10, [1, 5, 6, 4, 1], indoor="room", level="0"),
    _way(11, [5, 2, 3, 6, 5], indoor="corridor", level="0;1"),
    '<node id="20" lat="51.00002" lon="13.00003"><tag k="door" v="yes"/></node>',
    '<relation id="30"><member type="way" ref="10" role="outer"/>'
    '<tag k="type" v="multipolygon"/><tag k="indoor" v="area"/></relation>']))


@given(st.lists(st.tuples(st.integers(0, len(_SMALL_OSM) - 1), st.binary(max_size=3)),
                max_size=4))
def test_mangled_osm_xml_loads_or_says_why(tmp_path_factory, edits):
    """Bytes cut, replaced or inserted anywhere: a plan or one FloorPlanError, never a crash."""
    data = bytearray(_SMALL_OSM)
    for at, new in edits:
        data[at:at + len(new)] = new
    path = tmp_path_factory.mktemp("fuzz") / "m.osm"
    path.write_bytes(bytes(data))
    try:
        plan = load_plan(path)
    except FloorPlanError as exc:
        assert str(path) in str(exc)
    else:
        assert plan.area > 0


def test_indoor_no_and_yes_are_not_rooms_and_closed_wall_ways_are_solid(tmp_path):
    """Held-out Berlin Hbf taught these: ``indoor=no`` platforms and ``indoor=yes`` marks beside
    mapped rooms are not floor; a closed ``indoor=wall`` way is a pillar, not a hollow ring."""
    body = "\n".join([
        _nodes([(0, 0), (20, 0), (20, 10), (0, 10)], 1),
        _nodes([(8, 4), (10, 4), (10, 6), (8, 6)], 11),
        _nodes([(30, 0), (40, 0), (40, 10), (30, 10)], 21),
        _way(100, [1, 2, 3, 4, 1], indoor="corridor"),
        _way(101, [11, 12, 13, 14, 11], indoor="wall"),
        _way(102, [21, 22, 23, 24, 21], indoor="no", railway="platform"),
        _way(103, [21, 22, 23, 24, 21], indoor="yes")])
    path = tmp_path / "hall.osm"
    path.write_bytes(_osm(body))
    plan = load_plan(path)
    frame = plan.frame
    corridor = frame.geometry_to_local(shapely.Polygon(
        [(13, 51), (13 + 20e-5, 51), (13 + 20e-5, 51 + 10e-5), (13, 51 + 10e-5)]))
    pillar = frame.geometry_to_local(shapely.Polygon(
        [(13 + 8e-5, 51 + 4e-5), (13 + 10e-5, 51 + 4e-5), (13 + 10e-5, 51 + 6e-5),
         (13 + 8e-5, 51 + 6e-5)]))
    assert plan.area == pytest.approx(corridor.area - pillar.area, rel=1e-6)
    assert not plan.contains(*pillar.centroid.coords[0])


HBF = REAL / "berlin-hbf.geojson"  # held out: first loaded once the readers were written


@pytest.mark.parametrize("level", [-1, 0, 1])
def test_held_out_station_areas_and_its_osm_xml(capsys, level):
    info = _info(capsys, HBF, f"--level={level}")
    areas, rooms, doors, walls = level_features(HBF, level)
    assert info["free_area"] == pytest.approx(geodesic_area(shapely.union_all(areas)),
                                              rel=5e-3)
    xml = load_plan(REAL / "berlin-hbf.osm", level=str(level))
    assert xml.area == pytest.approx(info["free_area"], rel=1e-9)


@pytest.mark.parametrize("path, level", [(HBF, 0), (APB, 2)])
def test_visibility_from_a_doorless_room_stays_in_it_in_longitude_latitude(capsys, path,
                                                                           level):
    """``visibility --json`` at the inside of every room without a door node on its outline:
    the polygon comes back in longitude/latitude and inside the room (1 cm of slack)."""
    plan = load_plan(path, level=str(level))
    _, rooms, doors, _ = level_features(path, level)
    checked = 0
    for room in rooms:
        if any(room.boundary.distance(d) < 2e-6 for d in doors) or room.area < 1e-10:
            continue
        at = room.representative_point()
        if not plan.contains(*plan.from_file([at.coords[0]])[0]):
            continue  # covered by a wall or pillar mapped over the room
        assert main(["visibility", str(path), f"--level={level}",
                     f"--at={at.x!r},{at.y!r}", "--json"]) == 0
        polygon = shape(json.loads(capsys.readouterr().out)["results"][0]["polygon"])
        local = plan.frame.geometry_to_local
        assert local(polygon).difference(local(room).buffer(0.01)).area < 1e-4
        checked += 1
    assert checked >= 3, checked
