"""IMDF archives (folder or zip) on two real archives (a campus; a hospital, held out), and
hostile archives.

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
import shapely.affinity
from pyproj import Geod, Transformer
from shapely.geometry import shape
from shapely.geometry.base import BaseGeometry

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders.archive import MAX_ARCHIVE_BYTES
from roadmap_stealth.loaders.imdf import UNIT_WALL_WIDTH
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


class Reading:
    """An independent reading of one level of a real IMDF archive: json, shapely and a
    transverse Mercator of our own (never the loader), in metres."""

    def __init__(self, archive: Path, level_ids: set[str]):
        def features(kind):
            return [f for f in json.loads((archive / f"{kind}.geojson").read_text())["features"]
                    if f["properties"]["level_id"] in level_ids]

        self.units_lonlat = [shape(f["geometry"]) for f in features("unit")]
        self.openings_lonlat = [shape(f["geometry"]) for f in features("opening")]
        lon, lat = shapely.union_all(self.units_lonlat).centroid.coords[0]
        self._to_metres = Transformer.from_crs(
            "EPSG:4326", f"+proj=tmerc +lat_0={lat} +lon_0={lon} +datum=WGS84 +units=m",
            always_xy=True)
        self.units = [self.metres(u) for u in self.units_lonlat]
        self.openings = [self.metres(o) for o in self.openings_lonlat]

    def metres(self, geom):
        return shapely.transform(geom, lambda xy: np.column_stack(
            self._to_metres.transform(xy[:, 0], xy[:, 1])))

    def lonlat(self, x: float, y: float) -> tuple[float, float]:
        return self._to_metres.transform(x, y, direction="INVERSE")

    def area(self) -> float:
        """Geodesic area of the union of the units (IMDF draws walls without thickness)."""
        return _area(shapely.union_all(self.units_lonlat))

    def door_components(self) -> list[set[int]]:
        """Units joined where an opening runs along both: at least half its length within
        5 cm of each unit's boundary (a unit that only meets a door's end is not joined)."""
        joined = nx.Graph()
        joined.add_nodes_from(range(len(self.units)))
        for line in self.openings:
            touched = [k for k, u in enumerate(self.units)
                       if line.intersection(u.boundary.buffer(0.05)).length > line.length / 2]
            joined.add_edges_from(zip(touched, touched[1:], strict=False))
        return list(nx.connected_components(joined))

    def sight_cones(self, k: int, viewpoint) -> BaseGeometry:
        """Where sight from ``viewpoint`` inside unit ``k`` can leave it: the cones from the
        viewpoint through the openings on the unit's boundary (each taken 30 cm wide)."""
        edge = self.units[k].boundary
        cones = [shapely.convex_hull(shapely.union(viewpoint, shapely.affinity.scale(
            door, 1000, 1000, origin=viewpoint))) for door in
            (o.buffer(0.3) for o in self.openings if o.distance(edge) < 0.3)]
        return shapely.union_all(cones) if cones else shapely.Polygon()


ADDENBROOKES = CAMPUS.parent / "addenbrookes"
REAL_LEVELS = {  # archive, level (None: the default), level ids; which were held out
    "campus-ground": (CAMPUS, None, _level_ids(0)),
    "campus-level-3": (CAMPUS, LEVEL_3, {LEVEL_3}),
    "heldout-addenbrookes": (ADDENBROOKES, None, {"65a3cf8b-179e-4da7-9301-bb4747c7db2d"}),
}


@pytest.fixture(scope="module", params=sorted(REAL_LEVELS))
def real_level(request):
    archive, level, ids = REAL_LEVELS[request.param]
    return archive, level, load_plan(archive, level=level), Reading(archive, ids)


def test_free_area_is_the_units(real_level):
    _, _, plan, reading = real_level
    assert plan.area == pytest.approx(reading.area(), rel=5e-3)


def test_motion_space_is_connected_the_way_the_doors_say(real_level):
    """Every unit lies in one component of the motion space, and two units share a component
    exactly when openings join them (the campus ground floor once fell into 56 pieces: hairline
    cracks between units that doors could not cross, and slivers where units overlap)."""
    _, _, plan, reading = real_level
    groups = reading.door_components()
    parts = [reading.metres(plan.geometry_to_file(p)) for p in
             getattr(plan.free, "geoms", [plan.free])]
    where = []
    for unit in reading.units:  # a point well inside the unit, away from its 1 cm walls
        inside = unit.buffer(-0.2)
        point = (inside if not inside.is_empty else unit).representative_point()
        hits = [k for k, part in enumerate(parts) if part.distance(point) < 1e-6]
        assert len(hits) == 1
        where.append(hits[0])
    assert len(parts) == len(groups)
    assert sorted(sorted({where[k] for k in group}) for group in groups) == \
        sorted([k] for k in range(len(parts)))


def test_sight_from_each_room_leaves_it_only_through_its_openings(real_level, tmp_path, capsys):
    """``visibility --json`` from a point inside every unit, typed and read back in
    longitude/latitude: what it sees outside the unit lies in the cones through the unit's
    openings, so the walls between units and rooms stop sight everywhere else."""
    archive, level, _, reading = real_level
    points = []
    for unit in reading.units:
        inside = unit.buffer(-0.3)
        points.append((inside if not inside.is_empty else unit).representative_point())
    csv = tmp_path / "points.csv"
    csv.write_text("".join("{:.10f},{:.10f}\n".format(*reading.lonlat(p.x, p.y))
                           for p in points))
    argv = ["visibility", str(archive), "--points", str(csv), "--json"]
    assert main(argv + (["--level", level] if level else [])) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    assert len(results) == len(points)
    leaving = 0
    for k, (point, result) in enumerate(zip(points, results, strict=True)):
        assert (result["x"], result["y"]) == pytest.approx(reading.lonlat(point.x, point.y))
        seen = reading.metres(shape(result["polygon"]))  # lon/lat back to our own metres
        assert seen.buffer(1e-6).contains(point)
        outside = seen.difference(reading.units[k].buffer(0.05))
        leak = outside.difference(reading.sight_cones(k, point))
        assert leak.area < 0.01, (k, leak.area)
        leaving += outside.area > 1.0
    assert leaving > len(points) / 4  # sight does leave rooms through their doors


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


@pytest.mark.parametrize("gap", [0.0, 2e-6, 3e-3, 0.04, 0.2])
def test_a_door_joins_units_across_a_crack_or_gap(tmp_path, gap):
    """Two rooms whose shared wall is drawn twice, from micrometres to 20 cm apart (as
    hand-digitised archives do), a 1 m door on one of them: one piece with the door, two
    without it; the door opens a doorway as wide as the gap or the 1 cm wall, nothing more."""
    rooms = [_box(0, 0, 5, 4), _box(5 + gap, 0, 10, 4)]
    door = [(5, 1.5), (5, 2.5)]
    with_door = load_plan(_archive(tmp_path / "a", rooms, [door]))
    without = load_plan(_archive(tmp_path / "b", rooms, []))
    assert len(_pieces(with_door)) == 1 and len(_pieces(without)) == 2
    units = json.loads((tmp_path / "a" / "imdf" / "unit.geojson").read_text())["features"]
    assert without.area == pytest.approx(_area(shapely.union_all(
        [shape(f["geometry"]) for f in units])), abs=0.05)  # the 1 cm wall, if any
    # a wider gap is bridged; a narrower one is closed, with a 1 cm wall along either side
    doorway = gap if gap >= UNIT_WALL_WIDTH else UNIT_WALL_WIDTH + gap
    assert with_door.area - without.area == pytest.approx(doorway * 1.0, abs=2e-3)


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
