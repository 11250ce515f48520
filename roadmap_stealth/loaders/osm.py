"""OpenStreetMap indoor data (Simple Indoor Tagging) in the GeoJSON loader's terms.

OSM draws a floor as areas (``indoor=room|corridor|area``) whose shared outlines are the walls,
doors as *nodes* on those outlines (``door=*``), and free-standing walls as *ways*
(``indoor=wall``). Exports come in two shapes: overpass-turbo and osmtogeojson nest the tags
under ``properties.tags`` (with ``type``/``id`` of the OSM element beside them), other tools
write them flat. This module flattens the tags and turns the points and lines that mean
something (doors, walls) into polygons in metres, once the plan is projected; every other point
or line (POIs, routing paths) is skipped with a count in a note.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import shapely
from shapely.geometry import LineString, MultiLineString, MultiPoint, Point, Polygon
from shapely.geometry.base import BaseGeometry

#: Width of a door drawn as a node, when its ``width`` tag does not say (metres): a common
#: interior door leaf.
DOOR_WIDTH = 0.9

#: A door drawn as a way opens the walls within this distance of its line (metres).
DOOR_REACH = 0.25

#: Thickness of a wall drawn as a way (``indoor=wall`` line) when its ``width`` tag does not
#: say (metres): an interior partition.
WALL_WIDTH = 0.1

#: Thickness given to room outlines, which OSM draws without thickness (metres); as IMDF's unit
#: boundaries, thin so the plan's area stays that of the rooms.
ROOM_WALL_WIDTH = 0.01

#: The geometry types read as marks (doors, walls) in OSM data; other files refuse them.
MARK_TYPES = ("Point", "MultiPoint", "LineString", "MultiLineString")


def flatten_tags(props: Mapping) -> dict:
    """``properties.tags`` (overpass-turbo, osmtogeojson) merged over the other properties, so
    ``indoor``, ``level`` and ``door`` are found wherever the exporter put them."""
    tags = props.get("tags")
    if not isinstance(tags, dict):
        return dict(props)
    out = {k: v for k, v in props.items() if k != "tags"}
    out.update(tags)
    return out


def mark_role(props: Mapping, geometry_type: str) -> str | None:
    """What a point or line of OSM data is: ``door`` (a ``door=*`` or ``indoor=door`` node or
    way), ``wall`` (an ``indoor=wall`` way), or None (skipped)."""
    indoor = str(props.get("indoor", "")).lower()
    if props.get("door") not in (None, "no") or indoor == "door":
        return "door"
    if indoor == "wall" and "Line" in geometry_type:
        return "wall"
    return None


def _width(props: Mapping, default: float) -> float:
    """The ``width`` tag in metres (``"0.8"``, ``"0.8 m"``), else ``default``."""
    text = str(props.get("width", "")).strip().removesuffix("m").strip()
    try:
        value = float(text)
    except ValueError:
        return default
    return value if math.isfinite(value) and 0.05 <= value <= 20 else default


def mark_polygon(geom: BaseGeometry, props: Mapping) -> Polygon | BaseGeometry:
    """A door node or way, or a wall way, in plan units (metres), as the polygon it occupies:
    a door node a disc as wide as the door, a door way a band :data:`DOOR_REACH` either side of
    its line, a wall way a band as thick as the wall."""
    if mark_role(props, geom.geom_type) == "door":
        if isinstance(geom, Point | MultiPoint):
            return shapely.buffer(geom, _width(props, DOOR_WIDTH) / 2, quad_segs=4)
        return shapely.buffer(geom, DOOR_REACH, cap_style="flat")
    return shapely.buffer(geom, _width(props, WALL_WIDTH) / 2, cap_style="flat",
                          join_style="mitre")


def mark_geometry(raw: dict, positions: Any) -> BaseGeometry:
    """A shapely point or line from a GeoJSON geometry's checked positions (a list of (x, y)
    for a line, of lines for a multi-line, one (x, y) for a point)."""
    kind = raw["type"]
    if kind == "Point":
        return Point(positions[0])
    if kind == "MultiPoint":
        return MultiPoint(positions)
    if kind == "LineString":
        return LineString(positions)
    return MultiLineString(positions)
