"""``roadmap-stealth visibility``: visibility polygons and their areas at given points.

Points come from ``--at X,Y`` (repeatable) and then from ``--points FILE.csv`` (one ``x,y`` per
line; a header line, blank lines and ``#`` comments are allowed), in that order. With ``--json``
stdout is exactly one object ``{"results": [{"x", "y", "area", "polygon"}, ...]}`` with each
polygon as a GeoJSON geometry.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..errors import InputError
from .common import (
    add_geojson_argument,
    add_map_argument,
    check_outputs,
    file_points,
    load_map,
    parse_point,
    plan_point,
    positive_float,
    print_json,
)

if TYPE_CHECKING:
    from ..floorplan import FloorPlan


def add_viewpoint_arguments(parser: argparse.ArgumentParser) -> None:
    """--at, --points, --range and --backend (shared by ``visibility`` and ``plot``)."""
    parser.add_argument(
        "--at", dest="at", type=parse_point, action="append", default=[], metavar="X,Y",
        help="a viewpoint (repeatable)",
    )
    parser.add_argument(
        "--points", metavar="FILE.csv",
        help="more viewpoints, one x,y per line (a header line is allowed)",
    )
    parser.add_argument("--range", type=positive_float, default=None, metavar="R",
                        help="sensing range (default: unlimited)")
    parser.add_argument("--backend", choices=["exact", "cgal"], default="exact",
                        help="exact (default) or CGAL's triangular expansion (pyvispoly)")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "visibility",
        help="visibility polygons and their areas at given points",
        description="Compute the exact visibility polygon (closure of all points seen) of each "
        "viewpoint in MAP, optionally clipped to a sensing range.",
    )
    add_map_argument(parser)
    add_viewpoint_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_geojson_argument(parser, "viewpoints and visibility polygons")
    parser.set_defaults(func=run)


def read_points_csv(path: str) -> list[tuple[float, float]]:
    """Points from a CSV file: ``x,y`` per line; the first non-blank line may be a header."""
    from ..loaders import read_input

    try:
        lines = read_input(path, InputError, "points file").decode("utf-8-sig").splitlines()
    except UnicodeDecodeError:
        raise InputError("points file is not UTF-8 text", path) from None
    points: list[tuple[float, float]] = []
    seen_content = False
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f.strip() for f in text.split(",")]
        try:
            if len(fields) != 2:
                raise ValueError
            x, y = float(fields[0]), float(fields[1])
        except ValueError:
            if not seen_content and not _looks_numeric(fields):
                seen_content = True  # a header line such as "x,y"
                continue
            raise InputError(f"line {number}: expected x,y (two numbers), got {text!r}",
                             path) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"line {number}: coordinates must be finite, got {text!r}", path)
        seen_content = True
        points.append((x, y))
    return points


def _looks_numeric(fields: Sequence[str]) -> bool:
    for field in fields:
        try:
            float(field)
            return True
        except ValueError:
            pass
    return False


def viewpoints(plan: FloorPlan, args: argparse.Namespace) -> list[tuple[float, float]]:
    """--at points then --points file points, each checked to lie in the free space."""
    points = list(args.at)
    names = [f"--at point {k + 1}" for k in range(len(points))]
    if args.points:
        from_file = [plan_point(plan, p) for p in read_points_csv(args.points)]
        points += from_file
        names += [f"point {k + 1} of {args.points}" for k in range(len(from_file))]
    for (x, y), name in zip(points, names, strict=True):
        plan.require_free(x, y, name)
    return points


def visibility_results(plan: FloorPlan, points, range: float | None = None,
                       backend: str = "exact") -> tuple[list[dict], list]:
    """One ``{"x", "y", "area", "polygon"}`` record per point, with the point and polygon in
    the file's own coordinates and ``area`` exact (true arcs) in the plan's units; and the
    polygons in the plan's frame."""
    import shapely.geometry

    from ..visibility import visibility_area, visibility_polygons

    polygons = visibility_polygons(plan, points, range=range, backend=backend)
    results = []
    for (x, y), (fx, fy), poly in zip(points, file_points(plan, points), polygons, strict=True):
        area = poly.area if range is None else visibility_area(plan, (x, y), range, backend)
        results.append({"x": float(fx), "y": float(fy), "area": float(area),
                        "polygon": shapely.geometry.mapping(plan.geometry_to_file(poly))})
    return results, polygons


def run(args: argparse.Namespace) -> int:
    import shapely.geometry  # here, not at the top: --help need not load the geometry

    check_outputs(args.geojson)
    plan = load_map(args)
    points = viewpoints(plan, args)
    if not points:
        raise InputError("give at least one viewpoint with --at X,Y or --points FILE.csv", "--at")
    results, polygons = visibility_results(plan, points, args.range, args.backend)
    if args.geojson:
        from ..export import visibility_collection, write_geojson

        write_geojson(args.geojson, visibility_collection(
            plan, points, polygons, [row["area"] for row in results]))
    for note in plan.notes:
        print(f"roadmap-stealth: note: {note}", file=sys.stderr)
    if args.json:
        print_json({"results": results})
        return 0
    digits = 4 if plan.frame is None else 10  # degrees need more digits than metres
    print(f"{'#':>3}  {'x':>10}  {'y':>10}  {'area':>12}  {'share':>6}  vertices")
    for k, row in enumerate(results, start=1):
        vertices = len(shapely.geometry.shape(row["polygon"]).exterior.coords) - 1 \
            if row["polygon"]["type"] == "Polygon" else "multi"
        print(f"{k:>3}  {row['x']:>10.{digits}g}  {row['y']:>10.{digits}g}  {row['area']:>12.6g}  "
              f"{row['area'] / plan.area:>6.1%}  {vertices}")
    return 0
