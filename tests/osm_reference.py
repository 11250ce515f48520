"""Reading OSM indoor exports without the loader: the independent side of the OSM checks
(tests/test_building_osm.py and scripts/measure_real_plans.py). json and shapely only, a level
parser of its own, geodesic areas with pyproj.Geod on WGS84."""

from __future__ import annotations

import json
import re
from pathlib import Path

import shapely
from pyproj import Geod
from shapely.geometry import shape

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
