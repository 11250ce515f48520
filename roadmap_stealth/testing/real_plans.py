"""Independent readings of the real plans in ``tests/data/real``: the other side of the tests
that compare the loaders with them (and of ``scripts/measure_real_plans.py``).

Each reads the file without the loader under test: OSM indoor GeoJSON with json, shapely and a
level parser of its own (geodesic areas with ``pyproj.Geod`` on WGS84); the Barcelona Pavilion
DXF with ezdxf and shapely; the Inkscape house SVG with svgelements and shapely.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import ezdxf
import numpy as np
import shapely
import svgelements as se
from pyproj import Geod
from shapely.geometry import LineString, Point, Polygon, shape

POOL_AREA = 40.0  # m^2: the pavilion's only cells larger than this are its two pools
WALL_STROKE = 5.0  # user units: the house's walls are the strokes at least this wide
GAP = 1.0  # user units: the house's walls and window frames miss each other by up to ~0.5

# ----------------------------------------------------------------------------- OSM indoor

GEOD = Geod(ellps="WGS84")


def osm_tags(props: dict) -> dict:
    """Tags flat in ``properties`` or nested under ``properties.tags`` (overpass-turbo)."""
    nested = props.get("tags")
    return {**props, **nested} if isinstance(nested, dict) else props


def on_level(value, level: int) -> bool:
    """OSM ``level=*``: ``1``, ``1;2``, ``0-3`` (a range), ``-1-3``."""
    for item in str(value).split(";"):
        m = re.fullmatch(r"(-?\d+)(?:-(-?\d+))?", item.strip())
        if m and int(m.group(1)) <= level <= int(m.group(2) or m.group(1)):
            return True
    return False


def level_features(path: Path, level: int):
    """(areas, rooms, door points, wall lines) of one level, in longitude/latitude: areas are
    the ``indoor=room|corridor|area`` polygons, doors the ``door=*`` nodes other than
    ``door=no``, walls the ``indoor=wall`` lines."""
    areas, rooms, doors, walls = [], [], [], []
    for feat in json.loads(path.read_text())["features"]:
        tags, geom = osm_tags(feat["properties"]), feat["geometry"]
        if not geom or not on_level(tags.get("level", ""), level):
            continue
        kind = geom["type"]
        if kind in ("Polygon", "MultiPolygon") and tags.get("indoor") in ("room", "corridor",
                                                                           "area"):
            areas.append(shape(geom))
            if tags["indoor"] == "room":
                rooms.append(shape(geom))
        elif kind == "Point" and tags.get("door", "no") != "no":
            doors.append(shape(geom))
        elif kind == "LineString" and tags.get("indoor") == "wall":
            walls.append(shape(geom))
    return areas, rooms, doors, walls


def geodesic_area(geom) -> float:
    """Geodesic area; normalised first so holes wind against their shell (Geod adds a hole
    that winds like its shell)."""
    return abs(GEOD.geometry_area_perimeter(shapely.normalize(geom))[0])


def osm_reference_area(path: Path, level: int) -> float:
    """The free area the file means on ``level``: the union of its rooms, corridors and
    areas (OSM draws the walls between rooms without thickness)."""
    return geodesic_area(shapely.union_all(level_features(path, level)[0]))


# ----------------------------------------------------------------------------- DXF pavilion


def _dxf_line_work(doc, layer: str) -> list:
    out = []
    for e in doc.modelspace().query(f'*[layer=="{layer}"]'):
        if e.dxftype() == "LINE":
            out.append(LineString([e.dxf.start.vec2, e.dxf.end.vec2]))
        elif e.dxftype() == "ARC":
            out.append(LineString([p.vec2 for p in e.flattening(0.005)]))
        elif e.dxftype() == "CIRCLE":
            out.append(Point(e.dxf.center.vec2).buffer(e.dxf.radius, quad_segs=64).exterior)
    return out


def _cells(lines: list) -> np.ndarray:
    noded = shapely.node(shapely.set_precision(shapely.union_all(lines), 1e-3))
    return shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))


def pavilion_reference(path: str | Path) -> dict:
    """The Barcelona Pavilion drawing read with ezdxf and shapely alone: its floor (every cell
    the paving, walls, glass and columns close, except the two pools: the only cells over
    ``POOL_AREA``), sight space (minus the regions the walls', columns' and furniture's line
    work close), motion space (minus 10 cm glass panes), pools and walls."""
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 6  # metres
    work = {layer: _dxf_line_work(doc, layer) for layer in
            ("Flooring", "Walls", "Crystal", "Columns", "Furniture")}
    podium = _cells(work["Flooring"] + work["Walls"] + work["Crystal"] + work["Columns"])
    floor = shapely.union_all([c for c in podium if c.area <= POOL_AREA])
    pools = [c.area for c in podium if c.area > POOL_AREA]
    walls = shapely.union_all(_cells(work["Walls"]))
    columns = shapely.union_all(_cells(work["Columns"]))
    furniture = shapely.union_all(_cells(work["Furniture"]))
    glass = shapely.union_all([shapely.buffer(g, 0.05, cap_style="flat")
                               for g in work["Crystal"]])
    sight = floor.difference(shapely.union_all([walls, columns, furniture]))
    return {"pools": sorted(pools), "floor": floor, "sight": sight,
            "motion": sight.difference(glass), "walls": walls}


# ----------------------------------------------------------------------------- Inkscape house


def svg_shapes(path: str | Path):
    """(kind, stroke width, polylines) in viewBox user units, y up from the viewBox bottom."""
    svg = se.SVG.parse(str(path))
    k = svg.width / svg.viewbox.width  # svgelements maps the viewBox onto 297 mm in px
    height = svg.viewbox.height + svg.viewbox.y  # plan: viewBox user units, y up
    for element in svg.elements():
        if not isinstance(element, se.Shape) or isinstance(element, se.Group):
            continue
        path = abs(se.Path(element))
        lines = []
        for sub in path.as_subpaths():
            sub = se.Path(sub)
            if len(sub) and sub.length() > 0:
                pts = sub.npoint(np.linspace(0, 1, 400))
                lines.append(np.column_stack([pts[:, 0] / k, height - pts[:, 1] / k]))
        scale = np.sqrt(abs(element.transform.determinant)) / k
        yield type(element).__name__, float(element.stroke_width or 0) * scale, lines


def _sides(pts: np.ndarray) -> tuple[float, float]:
    box = shapely.minimum_rotated_rectangle(shapely.MultiPoint(pts))
    c = np.asarray(box.exterior.coords)
    return float(np.hypot(*(c[1] - c[0]))), float(np.hypot(*(c[2] - c[1])))


def house_reference(path: str | Path) -> dict:
    """An Inkscape house plan read with svgelements and shapely alone: walls are the strokes at
    least ``WALL_STROKE`` wide, the footprint what all the line work encloses (gaps under
    ``GAP`` closed), windows the thin rectangles in the wall line; doors and stairs pass.
    Footprint, motion space and walls."""
    walls, windows, strokes = [], [], []
    for kind, width, lines in svg_shapes(path):
        for pts in lines:
            line = LineString(pts)
            strokes.append(line.buffer(max(width, 0.5) / 2, cap_style="flat", join_style="mitre"))
            if width >= WALL_STROKE:
                walls.append(line.buffer(width / 2, cap_style="flat", join_style="mitre"))
            elif kind == "Rect" and min(_sides(pts)) <= WALL_STROKE * 2:  # in the wall line
                windows.append(Polygon(pts))
    union = shapely.union_all(strokes).buffer(GAP, join_style="mitre")  # half-pixel gaps closed
    footprint = shapely.union_all([Polygon(p.exterior) for p in union.geoms]).buffer(
        -GAP, join_style="mitre")
    motion = footprint.difference(shapely.union_all(walls + windows))
    return {"footprint": footprint, "motion": motion, "walls": shapely.union_all(walls)}
