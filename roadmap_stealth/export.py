"""Results as GeoJSON in the plan file's own coordinates, to lay over the source plan in a GIS.

Geometry is computed in the plan's frame (local metres for a geographic file); everything
written here goes back through :meth:`FloorPlan.to_file` / :meth:`FloorPlan.geometry_to_file`,
so a WRLD or IMDF floor gets longitude/latitude out and QGIS or geojson.io draws the results on
top of the source file. Areas and lengths in the properties stay in metres (the plan's units).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Point, mapping
from shapely.geometry.base import BaseGeometry

from .atomic import atomic_write
from .floorplan import FloorPlan
from .visibility import visibility_polygons


def feature(plan: FloorPlan, geom: BaseGeometry, **properties: Any) -> dict:
    """One GeoJSON Feature of ``geom`` (plan frame) in the file's coordinates."""
    return {"type": "Feature", "properties": properties,
            "geometry": mapping(plan.geometry_to_file(geom))}


def collection(plan: FloorPlan, features: Sequence[dict]) -> dict:
    """A FeatureCollection; a ``crs`` member names the file's CRS unless it is RFC 7946's
    default (longitude/latitude) or the plan is local."""
    doc: dict[str, Any] = {"type": "FeatureCollection", "features": list(features)}
    if plan.crs is not None and plan.crs != "OGC:CRS84":
        doc["crs"] = {"type": "name", "properties": {"name": plan.crs}}
    return doc


def visibility_collection(plan: FloorPlan, points: Sequence[tuple[float, float]],
                          polygons: Sequence[BaseGeometry], areas: Sequence[float]) -> dict:
    """Viewpoints and their visibility polygons (``area`` in the plan's units squared)."""
    features = []
    for k, (p, poly, area) in enumerate(zip(points, polygons, areas, strict=True), start=1):
        features.append(feature(plan, Point(p), kind="viewpoint", index=k))
        features.append(feature(plan, poly, kind="visibility", index=k, area=float(area)))
    return collection(plan, features)


def play_collection(plan: FloorPlan, agent: Sequence[tuple[float, float]],
                    guard: Sequence[Any], seen: BaseGeometry | None,
                    **properties: Any) -> dict:
    """The agent's path and every guard's (LineStrings, or Points when a player never moves),
    their starts, and the region the agent saw (``area`` in the plan's units squared).
    ``guard``: one guard's path, or a list of one path per guard of a team (its features then
    carry ``guard``: 1, 2, ... in team order)."""
    paths = [guard] if _is_path(guard) else list(guard)
    players: list[tuple[str, Any, dict]] = [("agent", agent, {})]
    players += [("guard", path, {} if len(paths) == 1 else {"guard": k})
                for k, path in enumerate(paths, start=1)]
    features = []
    for who, path, which in players:
        geom = LineString(path) if len(set(map(tuple, path))) > 1 else Point(path[0])
        features.append(feature(plan, geom, kind=f"{who} path", **which, steps=len(path) - 1))
        features.append(feature(plan, Point(path[0]), kind=f"{who} start", **which))
    if seen is not None and not seen.is_empty:
        features.append(feature(plan, seen, kind="seen", area=float(seen.area), **properties))
    return collection(plan, features)


def _is_path(value: Sequence[Any]) -> bool:
    """``value`` is one path (a sequence of points), not a list of paths."""
    first = value[0]
    return len(first) == 2 and all(isinstance(c, int | float | np.number) for c in first)


def sweep_collection(plan: FloorPlan, result: Any) -> dict:
    """A sweep's candidates (a :class:`~roadmap_stealth.sweeps.SweepResult`, positions in the
    plan's frame) as points with their row as properties (``role``: ``candidate guard`` or
    ``candidate agent``; ``best``), the fixed player as one more point (``role``: ``fixed
    agent``/``fixed guard``; against a team every fixed guard, with its number ``guard``), a
    placement's posts (``role``: ``post``, ``post`` 1..K, the value after each), and the
    sweep's settings as the collection's ``properties``."""
    features = []
    best = result.best.node if result.best is not None else None
    for row in result.rows:
        if row.x is None:
            continue
        props = {k: v for k, v in row.fields().items() if k not in ("x", "y")}
        features.append(feature(plan, Point(row.x, row.y), **props,
                                role=f"candidate {result.vary}", best=row.node == best))
    if result.fixed.get("position"):
        features.append(feature(plan, Point(result.fixed["position"]),
                                role=f"fixed {result.fixed['player']}",
                                node=result.fixed["node"]))
    for k, guard in enumerate(result.fixed.get("guards", []), start=1):
        features.append(feature(plan, Point(guard["position"]), role="fixed guard",
                                node=guard["node"], guard=k))
    for k, post in enumerate(result.posts, start=1):
        props = {c: v for c, v in post.fields().items() if c not in ("x", "y")}
        features.append(feature(plan, Point(post.x, post.y), **props, role="post", post=k))
    doc = collection(plan, features)
    doc["properties"] = {"vary": result.vary, "horizon": result.horizon,
                         "penalty": result.penalty, "complete": result.complete}
    return doc


def seen_region(plan: FloorPlan, positions: Sequence[tuple[float, float]],
                range: float | None = None) -> BaseGeometry:
    """Union of the visibility polygons at ``positions`` (what the agent saw)."""
    unique = list(dict.fromkeys(map(tuple, positions)))
    return shapely.union_all(visibility_polygons(plan, unique, range=range))


def write_geojson(path: str, doc: dict) -> None:
    """Write ``doc`` atomically (temporary file, then rename)."""
    with atomic_write(path) as handle:
        json.dump(doc, handle, separators=(",", ":"))
        handle.write("\n")
