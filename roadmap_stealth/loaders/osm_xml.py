"""OSM XML (``.osm``: JOSM saves, the OSM API, Overpass ``out geom``) -> the GeoJSON features
the OSM indoor reading takes (``osm.py``), as osmtogeojson would write them.

* Tagged nodes become Points; ways become Polygons when closed (except ``area=no``, and
  ``highway``/``barrier`` ways without ``area=yes`` or an ``indoor`` or ``building`` tag:
  lines; a closed ``indoor=wall`` way is a solid wall, as osmtogeojson reads it), else
  LineStrings;
  ``type=multipolygon`` relations become (Multi)Polygons: their outer and inner member ways are
  joined end to end into rings, inner rings cut out. Untagged ways (members of relations,
  construction lines) add nothing themselves.
* Node positions come from ``<node>`` elements, or from ``lat``/``lon`` on the ``<nd>`` and
  ``<member>`` children Overpass writes with ``out geom``.
* JOSM's ``action="delete"`` and ``visible="false"`` elements are skipped; a way or relation
  whose nodes are missing from the file (an export cut at a bounding box) is skipped, counted
  in a note.

Safe and bounded like the other loaders: the bytes go through ``defusedxml`` (no DTD, no
entities, no external references), the file size is capped by the caller, and at most
:data:`MAX_OSM_ELEMENTS` elements are read. Coordinates are WGS84 longitude/latitude, always.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Any

import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import linemerge

from ..errors import FloorPlanError
from ..floorplan import FloorPlan
from .geojson import plan_from_geojson
from .safe_xml import parse_safe_xml

#: Most nodes, ways and relations (together) an OSM file may hold.
MAX_OSM_ELEMENTS = 1_000_000

#: The CRS every OSM file is in, as GeoJSON names it.
OSM_CRS = {"type": "name", "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}}


def plan_from_osm_xml(
    data: bytes, source: str | None = None, *, repair: bool = False, name: str = "",
    roles: str | None = None, level: str | None = None,
) -> FloorPlan:
    """Load an OSM XML file's indoor data (one level; see ``docs/formats.md``)."""
    doc, notes = osm_xml_to_geojson(data, source)
    return plan_from_geojson(doc, source, repair=repair, name=name, roles=roles, level=level,
                             fmt="osm", notes=notes)


def osm_xml_to_geojson(data: bytes, source: str | None = None) -> tuple[dict, list[str]]:
    """A GeoJSON FeatureCollection (longitude/latitude) of the file's tagged elements, and
    notes about what was skipped."""
    root = parse_safe_xml(data, source, "OSM XML")
    if root.tag != "osm":
        raise FloorPlanError(f"not an OSM XML file: the root element is <{root.tag}>, not <osm>",
                             source)
    if len(root) > MAX_OSM_ELEMENTS:
        raise FloorPlanError(f"{len(root)} elements, more than the limit of "
                             f"{MAX_OSM_ELEMENTS}", source)
    live = [e for e in root if e.get("action") != "delete" and e.get("visible") != "false"]
    nodes = {e.get("id"): _position(e, source) for e in live if e.tag == "node"}
    ways = {e.get("id"): e for e in live if e.tag == "way"}
    features: list[dict] = []
    missing = 0
    for elem in live:
        tags = _tags(elem)
        if not tags or elem.tag not in ("node", "way", "relation"):
            continue
        ident = f"{elem.tag}/{elem.get('id')}"
        if elem.tag == "node":
            pos = nodes[elem.get("id")]
            geometry: dict | None = None if pos is None else {"type": "Point",
                                                               "coordinates": list(pos)}
        elif elem.tag == "way":
            geometry = _way_geometry(elem, nodes, tags, source)
        elif tags.get("type") == "multipolygon":
            geometry = _multipolygon(elem, nodes, ways, source)
        else:
            continue  # routes, levels, buildings as relations: no geometry of their own
        if geometry is None:
            missing += 1
            continue
        features.append({"type": "Feature", "id": ident,
                         "properties": {**tags, "id": ident}, "geometry": geometry})
    notes = [f"skipped {missing} way(s) or relation(s) whose nodes are not in the file"
             ] if missing else []
    if not features:
        raise FloorPlanError("the OSM file has no tagged node, way or relation", source)
    return {"type": "FeatureCollection", "crs": OSM_CRS, "features": features}, notes


def _tags(elem: ET.Element) -> dict[str, str]:
    return {t.get("k"): t.get("v", "") for t in elem if t.tag == "tag" and t.get("k")}


def _position(elem: ET.Element, source: str | None) -> tuple[float, float] | None:
    """(lon, lat) of a ``node``/``nd`` element, None when it has none; bad numbers are errors."""
    lat, lon = elem.get("lat"), elem.get("lon")
    if lat is None or lon is None:
        return None
    try:
        x, y = float(lon), float(lat)
    except ValueError:
        x = y = math.nan
    if not (math.isfinite(x) and math.isfinite(y) and abs(x) <= 180 and abs(y) <= 90):
        raise FloorPlanError(f"{elem.tag} {elem.get('id') or elem.get('ref') or ''}: lat/lon "
                             f"({lat!r}, {lon!r}) are not a position on Earth", source)
    return (x, y)


def _way_points(way: ET.Element, nodes: dict, source: str | None) -> list | None:
    """The way's (lon, lat) positions, or None when a node is missing."""
    points = []
    for nd in way:
        if nd.tag != "nd":
            continue
        pos = _position(nd, source) or nodes.get(nd.get("ref"))
        if pos is None:
            return None
        points.append(pos)
    return points


def _is_area(tags: dict) -> bool:
    if tags.get("area") == "no":
        return False
    if "indoor" in tags or "building" in tags or "building:part" in tags:
        return True  # an elevator shaft is highway=elevator and indoor=room
    if ("highway" in tags or "barrier" in tags) and tags.get("area") != "yes":
        return False
    return True


def _way_geometry(way: ET.Element, nodes: dict, tags: dict, source: str | None) -> dict | None:
    points = _way_points(way, nodes, source)
    if points is None or len(points) < 2:
        return None
    coords = [list(p) for p in points]
    if len(points) >= 4 and points[0] == points[-1] and _is_area(tags):
        return {"type": "Polygon", "coordinates": [coords]}
    return {"type": "LineString", "coordinates": coords}


def _multipolygon(rel: ET.Element, nodes: dict, ways: dict, source: str | None) -> dict | None:
    """Outer rings minus inner rings, each ring joined from its member ways end to end."""
    lines: dict[str, list[LineString]] = {"outer": [], "inner": []}
    for member in rel:
        if member.tag != "member" or member.get("type") != "way":
            continue
        inline = [_position(nd, source) for nd in member if nd.tag == "nd"]
        if inline and None not in inline:
            points = inline
        elif member.get("ref") in ways:
            points = _way_points(ways[member.get("ref")], nodes, source)
        else:
            return None
        if points is None or len(points) < 2:
            return None
        lines["inner" if member.get("role") == "inner" else "outer"].append(LineString(points))
    outers, inners = _rings(lines["outer"]), _rings(lines["inner"])
    if not outers:
        return None
    holes: list[list] = [[] for _ in outers]
    for inner in inners:  # each inner ring is a hole of the outer ring around it
        inside = Point(inner.coords[0]) if inner.is_empty else inner.centroid
        k = next((k for k, outer in enumerate(outers) if outer.covers(inside)), None)
        if k is not None:
            holes[k].append(inner.exterior)
    return {"type": "MultiPolygon", "coordinates": [
        [_coords(outer.exterior), *(_coords(h) for h in hs)]
        for outer, hs in zip(outers, holes, strict=True)]}


def _rings(lines: list[LineString]) -> list[Polygon]:
    """Closed rings (as polygons) joined from way pieces; pieces that close nothing are
    dropped."""
    if not lines:
        return []
    merged = linemerge(lines) if len(lines) > 1 else lines[0]
    out = []
    for line in shapely.get_parts(merged):
        coords = list(line.coords)
        if len(coords) >= 4 and coords[0] == coords[-1]:
            out.append(Polygon(coords))
    return out


def _coords(ring: Any) -> list[list[float]]:
    return [list(c) for c in ring.coords]
