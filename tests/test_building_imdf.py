"""IMDF archives (folder or zip) on a real campus archive, and hostile archives.

References: geodesic areas (``pyproj.Geod``) of the union of the chosen level's units, read from
the files without our loader; unit boundaries and opening lines in longitude/latitude.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import shapely
from pyproj import Geod, Transformer
from shapely.geometry import shape

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders.archive import MAX_ARCHIVE_BYTES
from roadmap_stealth.visibility import sees

CAMPUS = Path(__file__).parent / "data" / "real" / "imdf" / "spbstu-campus"
GEOD = Geod(ellps="WGS84")
LEVEL_3 = "bc3da182-1284-4143-8937-7b298f0c9693"  # ordinal 2, held out during development


def _area(geom) -> float:
    return abs(GEOD.geometry_area_perimeter(geom)[0])


def _units(level_ids: set[str]) -> list:
    feats = json.loads((CAMPUS / "unit.geojson").read_text())["features"]
    return [shape(f["geometry"]) for f in feats if f["properties"]["level_id"] in level_ids]


def _level_ids(ordinal: int) -> set[str]:
    feats = json.loads((CAMPUS / "level.geojson").read_text())["features"]
    return {f["id"] for f in feats if f["properties"]["ordinal"] == ordinal}


def _openings(level_ids: set[str]):
    feats = json.loads((CAMPUS / "opening.geojson").read_text())["features"]
    return shapely.union_all([shape(f["geometry"]) for f in feats
                              if f["properties"]["level_id"] in level_ids])


@pytest.fixture(scope="module")
def ground():
    return load_plan(CAMPUS)


def test_default_level_is_ordinal_zero_and_area_is_the_units(ground):
    ids = _level_ids(0)
    assert len(ids) == 2  # the ground floors of two buildings
    expected = _area(shapely.union_all(_units(ids)))
    assert ground.area == pytest.approx(expected, rel=5e-3)
    assert ground.format == "imdf" and ground.crs == "OGC:CRS84" and ground.reading == "IMDF"
    assert any("3 levels" in n for n in ground.notes)
    assert ground.role_counts["opening"] == 114


def test_held_out_level_by_id_ordinal_and_name():
    by_id = load_plan(CAMPUS, level=LEVEL_3)
    expected = _area(shapely.union_all(_units({LEVEL_3})))
    assert by_id.area == pytest.approx(expected, rel=5e-3)
    assert load_plan(CAMPUS, level="2").area == pytest.approx(by_id.area)  # ordinal
    assert load_plan(CAMPUS, level="3").area == pytest.approx(by_id.area)  # short name


def test_walls_between_units_stop_sight_except_at_openings(ground):
    """Either side of every boundary between two units, 30 cm off it and more than a metre from
    any opening, two points never see each other; with the walls taken away they would."""
    ids = _level_ids(0)
    units = _units(ids)
    outline = shapely.union_all(units).boundary
    inner = shapely.union_all([u.boundary for u in units]).difference(outline.buffer(1e-7))
    inner = ground.frame.geometry_to_local(inner)
    near_openings = ground.frame.geometry_to_local(_openings(ids)).buffer(1.0)
    from roadmap_stealth.loaders.roles import polygonal

    bare = FloorPlan(free=polygonal(shapely.union_all(
        [ground.frame.geometry_to_local(u) for u in units])))
    checked = bare_seen = 0
    for line in getattr(inner, "geoms", [inner]):
        coords = np.asarray(line.coords)
        for a, b in zip(coords[:-1], coords[1:], strict=True):
            length = float(np.hypot(*(b - a)))
            if length < 1.0:
                continue
            mid = (a + b) / 2
            normal = np.array([a[1] - b[1], b[0] - a[0]]) / length
            p, q = mid + 0.3 * normal, mid - 0.3 * normal
            if shapely.Point(mid).intersects(near_openings):
                continue
            if ground.contains(*p) and ground.contains(*q):
                checked += 1
                assert not sees(ground, tuple(p), tuple(q)), (p, q)
                bare_seen += bare.contains(*p) and bare.contains(*q) and sees(bare, tuple(p),
                                                                              tuple(q))
    assert checked > 100 and bare_seen > 0.9 * checked


def test_a_door_lets_sight_through(ground):
    """Points a metre either side of an opening's midpoint see each other through it."""
    ids = _level_ids(0)
    feats = json.loads((CAMPUS / "opening.geojson").read_text())["features"]
    seen_through = 0
    for f in feats:
        if f["properties"]["level_id"] not in ids:
            continue
        line = ground.frame.geometry_to_local(shape(f["geometry"]))
        mid = np.asarray(line.interpolate(0.5, normalized=True).coords[0])
        (ax, ay), (bx, by) = np.asarray(line.coords)[[0, -1]]
        normal = np.array([ay - by, bx - ax]) / np.hypot(bx - ax, by - ay)
        p, q = mid + 0.5 * normal, mid - 0.5 * normal
        if ground.contains(*p) and ground.contains(*q):
            seen_through += sees(ground, tuple(p), tuple(q))
    assert seen_through > 50


def test_zip_archive_loads_the_same(tmp_path, ground):
    archive = tmp_path / "campus.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for member in CAMPUS.iterdir():
            zf.write(member, f"campus/{member.name}")  # one top folder, as exporters do
    plan = load_plan(archive)
    assert plan.area == pytest.approx(ground.area, rel=1e-12)


def test_cli_level_and_errors(tmp_path, capsys):
    assert main(["visibility", str(CAMPUS), "--level", "nowhere", "--at", "0,0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no level 'nowhere'" in err[0] and "ordinal 2" in err[0]
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "manifest.json").write_text("{}")
    assert main(["visibility", str(empty), "--at", "0,0"]) == 2
    assert "no unit.geojson" in capsys.readouterr().err
    assert main(["visibility", str(tmp_path), "--at", "0,0"]) == 2
    assert "without manifest.json" in capsys.readouterr().err


def _zip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def test_hostile_archives_are_refused(tmp_path):
    with pytest.raises(FloorPlanError, match="path traversal"):
        load_plan(_zip(tmp_path / "a.zip", {"manifest.json": b"{}", "../../evil.geojson": b""}))
    with pytest.raises(FloorPlanError, match="not a readable zip"):
        (tmp_path / "b.zip").write_bytes(b"PK\x03\x04 not really")
        load_plan(tmp_path / "b.zip")
    bomb = b"{" + b" " * (MAX_ARCHIVE_BYTES + 10) + b"}"
    with pytest.raises(FloorPlanError, match="more than"):
        load_plan(_zip(tmp_path / "c.zip", {"manifest.json": b"{}", "unit.geojson": bomb}))
    with pytest.raises(FloorPlanError, match="not an IMDF archive"):
        load_plan(_zip(tmp_path / "d.zip", {"unit.geojson": b"{}"}))


def _door_components(level_ids: set[str]) -> list[set[int]]:
    """An independent reading of how the doors join the units: units in metres (a transverse
    Mercator of our own), joined where an opening line passes within 5 cm of both."""
    to_metres = Transformer.from_crs("EPSG:4326", "+proj=tmerc +lat_0=60.0074 +lon_0=30.373 "
                                     "+datum=WGS84 +units=m", always_xy=True)

    def project(geom):
        return shapely.transform(geom, lambda xy: np.column_stack(
            to_metres.transform(xy[:, 0], xy[:, 1])))

    units = [project(u) for u in _units(level_ids)]
    feats = json.loads((CAMPUS / "opening.geojson").read_text())["features"]
    joined = nx.Graph()
    joined.add_nodes_from(range(len(units)))
    for f in feats:
        if f["properties"]["level_id"] in level_ids:
            line = project(shape(f["geometry"]))
            touched = [k for k, u in enumerate(units) if u.distance(line) < 0.05]
            joined.add_edges_from(zip(touched, touched[1:], strict=False))
    return list(nx.connected_components(joined))


@pytest.mark.parametrize("level", [None, LEVEL_3], ids=["ground", "held-out-level-3"])
def test_motion_space_is_connected_the_way_the_doors_say(level):
    """Every unit lies in one component of the motion space, and two units share a component
    exactly when openings join them (the ground floor once fell into 56 pieces: hairline cracks
    between units that doors could not cross, and slivers where units overlap)."""
    plan = load_plan(CAMPUS, level=level)
    level_ids = _level_ids(0) if level is None else {level}
    groups = _door_components(level_ids)
    parts = list(getattr(plan.free, "geoms", [plan.free]))
    units = [plan.frame.geometry_to_local(u) for u in _units(level_ids)]
    where = []
    for unit in units:  # a point well inside the unit, away from its 1 cm walls
        inside = unit.buffer(-0.2)
        point = (inside if not inside.is_empty else unit).representative_point()
        hits = [k for k, part in enumerate(parts) if part.distance(point) < 1e-9]
        assert len(hits) == 1
        where.append(hits[0])
    assert len(parts) == len(groups)
    assert sorted(sorted({where[k] for k in group}) for group in groups) == \
        sorted([k] for k in range(len(parts)))


def _archive(tmp_path: Path, units: list, openings: list) -> Path:
    """A one-level IMDF folder near (30.37, 60.007) from unit rings and opening lines given in
    metres east/north of that point."""
    lon0, lat0 = 30.37, 60.007
    per_lat = 111_412.0  # metres per degree of latitude there, near enough: the checks
    per_lon = per_lat * np.cos(np.radians(lat0))  # allow centimetres

    def geo(points):
        return [[lon0 + x / per_lon, lat0 + y / per_lat] for x, y in points]

    def feats(kind, geoms):
        return {"type": "FeatureCollection", "features": [
            {"type": "Feature", "id": f"{kind}{k}", "feature_type": kind,
             "properties": {"level_id": "L0", "category": "room"}, "geometry": g}
            for k, g in enumerate(geoms)]}

    folder = tmp_path / "imdf"
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text('{"version": "1.0.0"}')
    (folder / "level.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "id": "L0", "feature_type": "level", "geometry": None,
         "properties": {"ordinal": 0, "short_name": {"en": "G"}}}]}))
    (folder / "unit.geojson").write_text(json.dumps(feats("unit", [
        {"type": "Polygon", "coordinates": [geo(r)]} for r in units])))
    (folder / "opening.geojson").write_text(json.dumps(feats("opening", [
        {"type": "LineString", "coordinates": geo(line)} for line in openings])))
    return folder


def _pieces(plan: FloorPlan) -> list:
    return list(getattr(plan.free, "geoms", [plan.free]))


def _box(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]


@pytest.mark.parametrize("gap", [0.0, 2e-6, 3e-3])
def test_a_door_joins_units_across_a_hairline_crack(tmp_path, gap):
    """Two rooms whose shared wall is drawn twice, up to a few millimetres apart: one piece with
    the door, two without it, and the crack itself adds no room."""
    rooms = [_box(0, 0, 5, 4), _box(5 + gap, 0, 10, 4)]
    door = [(5, 1.5), (5, 2.5)]
    with_door = load_plan(_archive(tmp_path / "a", rooms, [door]))
    without = load_plan(_archive(tmp_path / "b", rooms, []))
    assert len(_pieces(with_door)) == 1 and len(_pieces(without)) == 2
    assert with_door.area == pytest.approx(40 - gap * 4, abs=0.05)


def test_overlapping_units_leave_no_floating_sliver(tmp_path):
    """Stairs drawn inside a room, and a room overlapping its neighbour by 4 cm: the smaller
    unit takes the overlap, so the only pieces are the ones the doors make."""
    room, neighbour = _box(0, 0, 10, 6), _box(9.96, 0, 16, 6)
    stairs = _box(2, 2, 4, 3)
    plan = load_plan(_archive(tmp_path / "a", [room, neighbour, stairs],
                              [[(9.96, 2), (9.96, 3)], [(3, 2), (3.5, 2)]]))
    assert len(_pieces(plan)) == 1 and len(plan.free.interiors) == 1  # the stairs' wall
    sealed = load_plan(_archive(tmp_path / "b", [room, neighbour, stairs], []))
    assert len(_pieces(sealed)) == 3 and min(p.area for p in _pieces(sealed)) > 1.5
