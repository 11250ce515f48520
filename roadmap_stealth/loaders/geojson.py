"""GeoJSON floor plans -> :class:`FloorPlan`.

Accepted: a Polygon, MultiPolygon, Feature, FeatureCollection or GeometryCollection of those
(OSM indoor data may also hold points and lines: door nodes and wall ways, see ``osm.py``).
What each feature means comes from its properties (``roles.py``: the ``role`` convention, WRLD,
IMDF, OSM indoor); holes are obstacles. Geographic files are projected to a local metric frame
(``frames.py``); a file with several storeys (``level`` and similar properties) loads one
(``levels.py``). ``units`` (top level, or on any feature's properties) names a local plan's
unit; ``name`` likewise. Features without geometry (allowed by GeoJSON) are skipped with a note
in ``plan.notes``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import FloorPlanError
from ..floorplan import MAX_COORDINATE, MAX_PLAN_VERTICES, FloorPlan, repair_free_space
from ..frames import choose_crs, geojson_crs_name, make_frame
from . import osm
from .levels import select_level
from .roles import (
    Classified,
    RoleRule,
    assemble,
    choose_reading,
    classify,
    parse_role_rules,
    unit_walls,
)

#: Most positions a GeoJSON plan may give (all polygons together). The text is refused before
#: it is parsed when it holds more JSON arrays than this, so a file of millions of vertices
#: never becomes millions of Python lists.
MAX_GEOJSON_POSITIONS = 2 * MAX_PLAN_VERTICES


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} is not allowed")


def _ring(raw: Any, where: str, source: str | None) -> list[tuple[float, float]]:
    points = _ring_positions(raw, where, source)
    if len(points) < 4 or points[0] != points[-1]:
        raise FloorPlanError(
            f"{where}: a linear ring needs at least 4 positions with the last equal to the first "
            f"(got {len(points)} position(s))",
            source,
        )
    return points


def _ring_positions(raw: Any, where: str, source: str | None) -> list[tuple[float, float]]:
    """A list of [x, y] positions, each checked (finite numbers within the coordinate cap)."""
    if not isinstance(raw, list):
        raise FloorPlanError(f"{where}: a ring must be a list of positions", source)
    points = []
    for k, pos in enumerate(raw):
        if (
            not isinstance(pos, list)
            or len(pos) < 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pos[:2])
        ):
            raise FloorPlanError(f"{where}, position {k}: expected [x, y] numbers, got {pos!r}",
                                 source)
        try:
            x, y = float(pos[0]), float(pos[1])
        except OverflowError:  # a JSON integer beyond the float range
            x = y = math.inf
        if not (math.isfinite(x) and math.isfinite(y)):
            raise FloorPlanError(f"{where}, position {k}: coordinates must be finite", source)
        if max(abs(x), abs(y)) > MAX_COORDINATE:
            raise FloorPlanError(f"{where}, position {k}: ({x:g}, {y:g}) exceeds the coordinate "
                                 f"limit of {MAX_COORDINATE:g}; shift or rescale the plan", source)
        points.append((x, y))
    return points


def _polygon(raw: Any, where: str, source: str | None) -> Polygon:
    if not isinstance(raw, list) or not raw:
        raise FloorPlanError(f"{where}: Polygon coordinates must be a non-empty list of rings",
                             source)
    rings = [_ring(r, f"{where}, ring {i}", source) for i, r in enumerate(raw)]
    return Polygon(rings[0], rings[1:])


def _geometry(raw: Any, where: str, source: str | None,
              marks: bool = False) -> list[BaseGeometry]:
    """The polygons of one GeoJSON geometry object; with ``marks``, points and lines too (as
    shapely points and lines: OSM door nodes and wall ways)."""
    if not isinstance(raw, dict):
        raise FloorPlanError(f"{where}: a geometry must be a JSON object", source)
    kind = raw.get("type")
    if marks and kind in osm.MARK_TYPES:
        return [osm.mark_geometry(raw, _mark_positions(raw, where, source))]
    if kind == "Polygon":
        return [_polygon(raw.get("coordinates"), where, source)]
    if kind == "MultiPolygon":
        coords = raw.get("coordinates")
        if not isinstance(coords, list):
            raise FloorPlanError(f"{where}: MultiPolygon coordinates must be a list", source)
        return [_polygon(p, f"{where}, polygon {i}", source) for i, p in enumerate(coords)]
    if kind == "GeometryCollection":
        parts = raw.get("geometries")
        if not isinstance(parts, list):
            raise FloorPlanError(f"{where}: GeometryCollection needs a 'geometries' list", source)
        return [p for i, g in enumerate(parts)
                for p in _geometry(g, f"{where}[{i}]", source, marks)]
    raise FloorPlanError(
        f"{where}: geometry type {kind!r} is not supported (use Polygon or MultiPolygon)", source
    )


def _mark_positions(raw: dict, where: str, source: str | None) -> Any:
    """The checked positions of a Point, MultiPoint, LineString or MultiLineString."""
    coords = raw.get("coordinates")
    kind = raw["type"]
    if kind == "Point":
        return _ring_positions([coords], where, source)
    if kind == "MultiLineString":
        if not isinstance(coords, list):
            raise FloorPlanError(f"{where}: MultiLineString coordinates must be a list", source)
        lines = [_ring_positions(c, f"{where}, line {i}", source) for i, c in enumerate(coords)]
    else:
        lines = [_ring_positions(coords, where, source)]
    if kind == "MultiPoint":
        return lines[0]
    if any(len(line) < 2 for line in lines):
        raise FloorPlanError(f"{where}: a line needs at least 2 positions", source)
    return lines if kind == "MultiLineString" else lines[0]


def _features(doc: Any, source: str | None) -> list[tuple[str, dict, Any]]:
    """(where, properties, geometry) for every feature-like object in ``doc``."""
    if not isinstance(doc, dict) or "type" not in doc:
        raise FloorPlanError("not GeoJSON: expected a JSON object with a 'type' member", source)
    kind = doc["type"]
    if kind == "FeatureCollection":
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise FloorPlanError("FeatureCollection needs a 'features' list", source)
        out = []
        for i, feat in enumerate(feats):
            if not isinstance(feat, dict) or feat.get("type") != "Feature":
                raise FloorPlanError(f"features[{i}] is not a Feature object", source)
            out.append(_feature(feat, f"features[{i}]", source))
        return out
    if kind == "Feature":
        return [_feature(doc, "feature", source)]
    return [("geometry", {}, doc)]


def _feature(feat: dict, where: str, source: str | None) -> tuple[str, dict, Any]:
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise FloorPlanError(f"{where}: 'properties' must be an object or null", source)
    props = osm.flatten_tags(props)
    label = props.get("name") or feat.get("id")
    where = f"{where} ({label})" if label else where
    if "geometry" not in feat:
        raise FloorPlanError(f"{where}: a Feature needs a 'geometry' member (null for none)",
                             source)
    return (where, props, feat["geometry"])


def _checked(poly: Polygon, where: str, repair: bool, notes: list[str],
             source: str | None) -> BaseGeometry:
    if poly.is_valid:
        return poly
    if not repair:
        raise FloorPlanError(
            f"{where}: invalid polygon ({shapely.is_valid_reason(poly)}); pass `repair=True` "
            "to fix it",
            source,
        )
    fixed, note = repair_free_space(poly, source)
    notes.append(f"{where}: {note}")
    return fixed


def geojson_features(doc: Any, source: str | None = None, *, marks: bool = False,
                     ) -> list[tuple[str, dict, list[BaseGeometry]]]:
    """(where, properties, polygons) of every feature, in the file's coordinates; a feature
    without geometry has no polygons. With ``marks``, the points and lines of OSM data that
    are doors or walls (:func:`osm.mark_role`) are kept as points and lines; other points and
    lines are dropped (a feature with nothing else left has no polygons)."""
    out = []
    positions = 0
    for where, props, geometry in _features(doc, source):
        if geometry is None:  # GeoJSON allows unlocated features; they add nothing
            out.append((where, props, []))
            continue
        polys = _geometry(geometry, where, source, marks)
        if marks:
            kept = [g for g in polys if isinstance(g, Polygon)
                    or osm.mark_role(props, g.geom_type) is not None]
            if polys and not kept:
                continue  # a point of interest or a path: counted by _skipped_marks
            polys = kept
        positions += sum(shapely.get_num_coordinates(p) for p in polys)
        if positions > MAX_GEOJSON_POSITIONS:
            raise FloorPlanError(f"more than {MAX_GEOJSON_POSITIONS} positions (at {where}); "
                                 "refused before building the plan", source)
        out.append((where, props, polys))
    return out


def plan_from_geojson(
    doc: Any, source: str | None = None, *, repair: bool = False, name: str = "",
    crs: str | None = None, roles: str | Sequence[RoleRule] | None = None,
    level: str | None = None, fmt: str = "geojson", notes: Sequence[str] = (),
) -> FloorPlan:
    """Build a plan from a parsed GeoJSON object (see the module docstring for conventions).

    ``crs`` overrides the file's coordinate reference system ("local": use the coordinates as
    they are); ``roles`` adds ``KEY=VALUE:ROLE`` rules ahead of the automatic reading;
    ``level`` selects the storey of a file with several (default: level 0, else the lowest).
    ``fmt`` and ``notes`` are for readers that convert to GeoJSON first (OSM XML).
    """
    props_list = [props for _, props, _ in _features(doc, source)]
    marks = choose_reading(props_list).name == "OSM indoor"
    features = geojson_features(doc, source, marks=marks)
    units = doc.get("units") if isinstance(doc, dict) else None
    units = units or next((p["units"] for _, p, _ in features if p.get("units")), None)
    features, level_notes, _ = select_level(features, level, source)
    notes = [*notes, *level_notes]
    if marks:
        notes.extend(_skipped_marks(doc, source))
    notes.extend(f"{where}: skipped a feature without geometry"
                 for where, _, polys in features if not polys)
    plan_name = name or (doc.get("name") if isinstance(doc, dict) else "") or ""
    return plan_from_features(
        [f for f in features if f[2]], source, repair=repair, name=str(plan_name),
        named_crs=geojson_crs_name(doc), crs=crs, units=units, roles=roles, notes=notes,
        fmt=fmt,
    )


def _skipped_marks(doc: Any, source: str | None) -> list[str]:
    """A note counting the points and lines of OSM data that are neither doors nor walls."""
    skipped = 0
    for _, props, geometry in _features(doc, source):
        kinds = _geometry_types(geometry)
        skipped += sum(1 for kind in kinds if kind in osm.MARK_TYPES
                       and osm.mark_role(props, kind) is None)
    return [f"skipped {skipped} point(s) and line(s) that are neither doors nor walls "
            "(points of interest, paths)"] if skipped else []


def _geometry_types(geometry: Any) -> list[str]:
    if not isinstance(geometry, dict):
        return []
    if geometry.get("type") == "GeometryCollection":
        return [k for g in geometry.get("geometries") or [] for k in _geometry_types(g)]
    return [str(geometry.get("type"))]


def plan_from_features(
    features: Sequence[tuple[str, dict, list[Polygon]]], source: str | None, *,
    repair: bool = False, name: str = "", named_crs: str | None = None,
    crs: str | None = None, units: Any = None, roles: str | Sequence[RoleRule] | None = None,
    notes: Sequence[str] = (), fmt: str = "geojson", openings: Sequence[LineString] = (),
    wall_width: float | None = None, opening_reach: float = 0.0,
) -> FloorPlan:
    """Projected, classified, assembled: the shared back end of the GeoJSON-family loaders.

    ``features`` are (where, properties, polygons in the file's coordinates); ``named_crs`` is
    the CRS the file names, ``crs`` the caller's override. With ``wall_width`` (metres) the
    boundaries between floor polygons become walls that thick, opened within ``opening_reach``
    of each line in ``openings`` (file coordinates): IMDF units.
    """
    notes = list(notes)
    explicit_units = isinstance(units, str) and bool(units)
    polys = [p for _, _, ps in features for p in ps]
    coords = shapely.get_coordinates(polys) if polys else np.zeros((0, 2))
    file_crs, guess = choose_crs(named_crs, coords, crs, explicit_units)
    if guess:
        notes.append(guess)
    frame = None
    if file_crs is not None and len(coords):
        frame = make_frame(file_crs, coords, source)
        notes.append(f"frame: {frame.describe()}")
        features = [(w, p, [frame.geometry_to_local(g) for g in ps]) for w, p, ps in features]
        openings = [frame.geometry_to_local(line) for line in openings]
    features = [(w, p, [g if isinstance(g, Polygon) else osm.mark_polygon(g, p) for g in ps])
                for w, p, ps in features]
    checked = [(w, p, [_checked(g, f"{w} polygon {k}", repair, notes, source)
                       for k, g in enumerate(ps)]) for w, p, ps in features]
    rules = parse_role_rules(roles, "roles") if isinstance(roles, str) else tuple(roles or ())
    classified = classify(checked, rules, source, walls_elsewhere=wall_width is not None)
    notes.extend(classified.notes)
    parts = classified.parts + _outline_walls(classified, openings, wall_width, opening_reach,
                                              notes)
    spaces = assemble(parts, source)
    space = spaces.motion
    if not space.is_valid and repair:
        space, note = repair_free_space(space, source)
        notes.append(note)
    if frame is not None or not explicit_units:
        units = "m"
    return FloorPlan(free=space, units=units, name=name, source=source, notes=tuple(notes),
                     format=fmt, crs=file_crs, sight=spaces.sight, frame=frame,
                     reading=classified.reading, role_counts=dict(classified.counts))


def _outline_walls(classified: Classified, openings: Sequence[LineString],
                   wall_width: float | None, opening_reach: float,
                   notes: list[str]) -> list[tuple[str, BaseGeometry]]:
    """Walls along the outlines the reading draws without thickness (IMDF units with
    ``wall_width`` and ``openings``; OSM rooms and WRLD units, cut by their door features)."""
    floor = [g for role, g in classified.parts if role == "floor"]
    if wall_width is not None:  # IMDF: every unit, opened by the archive's openings
        derived = unit_walls(classified.outlined, openings, wall_width, opening_reach, floor)
        classified.counts["opening"] = len(openings)
        notes.append(f"boundaries between units are walls {wall_width:g} m thick, opened by "
                     f"{len(openings)} opening(s)" if derived else "no boundary between units")
        return derived
    if not classified.outlined:
        return []
    width = osm.ROOM_WALL_WIDTH
    derived = unit_walls(classified.outlined, (), width, 0.0, floor)
    what = "rooms" if classified.reading.startswith("OSM") else "units"
    notes.append(f"the outlines of {len(classified.outlined)} {what} are walls {width:g} m "
                 "thick where they are not the plan's outline (doors cut them)")
    return derived


def parse_geojson_text(text: str, source: str | None = None) -> Any:
    """``json.loads`` that rejects NaN/Infinity and names the file and line on syntax errors.

    Text with more than :data:`MAX_GEOJSON_POSITIONS` arrays (an upper bound on its positions) is
    refused before parsing.
    """
    arrays = text.count("[")
    if arrays > MAX_GEOJSON_POSITIONS:
        raise FloorPlanError(
            f"the file holds {arrays} JSON arrays, more than the limit of "
            f"{MAX_GEOJSON_POSITIONS} positions; refused before parsing", source)
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise FloorPlanError(f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                             source) from None
    except ValueError as exc:
        raise FloorPlanError(f"not valid GeoJSON: {exc}", source) from None
    except RecursionError:
        raise FloorPlanError("not valid GeoJSON: nested too deeply", source) from None
