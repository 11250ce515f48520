"""What a loaded floor plan is, as one JSON-ready dict: the library behind ``info``.

A wrong reading of a file (a flipped axis, walls read as floor, pixels read as metres) shows at
once in these numbers, so :func:`plan_info` reports them in the file's own terms: its format,
units, coordinates and, for grids and occupancy maps, the cell counts behind the free area.
"""

from __future__ import annotations

from typing import Any

import shapely

from .floorplan import FloorPlan


def plan_info(plan: FloorPlan) -> dict[str, Any]:
    """Summary of ``plan``: at least ``format, units, free_area, bounds, components, holes, crs,
    notes`` (bounds are ``[minx, miny, maxx, maxy]`` in the plan's coordinates).

    Grid plans add ``grid`` (rows, columns, cell size, origin and cell counts); plans read from
    a raster (an occupancy map) add the same under ``grid`` with the counts of free, occupied
    and unknown pixels.
    """
    polygons = plan.polygons
    info: dict[str, Any] = {
        "name": plan.name,
        "source": plan.source,
        "format": plan.format or "memory",
        "units": plan.units,
        "crs": plan.crs,
        "free_area": plan.area,
        "area_units": f"{plan.units}^2",
        "bounds": [float(v) for v in plan.bounds],
        "components": len(polygons),
        "holes": sum(len(p.interiors) for p in polygons),
        "vertices": int(shapely.get_num_coordinates(plan.free)),
    }
    grid = _grid_info(plan)
    if grid is not None:
        info["grid"] = grid
    info.update(_building_info(plan))
    info["notes"] = list(plan.notes)
    return info


def _building_info(plan: FloorPlan) -> dict[str, Any]:
    """Frame, feature roles and sight space of plans read from building formats: ``frame``
    (None: coordinates used as they are; bounds then stay in the file's coordinates and
    ``local_bounds`` gives the metric frame's), ``roles`` (the reading and features per role),
    ``sight_area`` (the sight space, when motion-only obstacles make it larger)."""
    out: dict[str, Any] = {}
    if plan.frame is not None:
        out["frame"] = {**plan.frame.to_json(), "description": plan.frame.describe()}
        out["local_bounds"] = [float(v) for v in plan.bounds]
        corners = plan.geometry_to_file(plan.free).bounds
        out["bounds"] = [float(v) for v in corners]
    elif plan.format in ("geojson", "imdf"):
        out["frame"] = None
    if plan.reading:
        out["roles"] = {"reading": plan.reading, "counts": dict(plan.role_counts)}
    if plan.sight is not None:
        out["sight_area"] = float(plan.sight.area)
    return out


def _grid_info(plan: FloorPlan) -> dict[str, Any] | None:
    raster = getattr(plan, "raster", None)
    if raster is not None:
        return raster.as_dict()
    if plan.grid is None:
        return None
    rows, cols = plan.grid.shape
    free = int(plan.grid.sum())
    return {
        "rows": int(rows), "cols": int(cols), "cell_size": float(plan.cell_size),
        "origin": [float(v) for v in plan.origin],
        "free_cells": free, "blocked_cells": int(rows * cols - free),
    }


def format_info(info: dict[str, Any]) -> str:
    """``info`` as readable lines (the command's plain-text output)."""
    minx, miny, maxx, maxy = info["bounds"]
    lines = [
        f"plan       {info['name'] or '(unnamed)'} ({info['format']})",
        f"units      {info['units']}; CRS {info['crs'] or 'none (local frame)'}",
        f"free area  {info['free_area']:.10g} {info['area_units']}",
        f"bounds     x {minx:.10g} .. {maxx:.10g}, y {miny:.10g} .. {maxy:.10g}",
        f"parts      {info['components']} connected component(s), {info['holes']} hole(s), "
        f"{info['vertices']} vertices",
    ]
    grid = info.get("grid")
    if grid:
        counts = ", ".join(f"{grid[k]} {k.removesuffix('_cells')}"
                           for k in grid if k.endswith("_cells"))
        lines.append(f"grid       {grid['rows']} rows x {grid['cols']} columns of "
                     f"{grid['cell_size']:g} {info['units']}; cells: {counts}")
    if info.get("frame"):
        lines.append(f"frame      {info['frame']['description']}")
    if info.get("roles"):
        counts = ", ".join(f"{n} {role}" for role, n in info["roles"]["counts"].items())
        lines.append(f"roles      read as {info['roles']['reading']}: {counts}")
    if "sight_area" in info:
        lines.append(f"sight area {info['sight_area']:.10g} {info['area_units']} (windows, "
                     "glass and railings block motion only)")
    extra = [k for k in info if k not in _SHOWN]
    for key in extra:
        lines.append(f"{key:<10} {info[key]}")
    lines.extend(f"note: {note}" for note in info["notes"])
    return "\n".join(lines)


_SHOWN = frozenset({"name", "source", "format", "units", "crs", "free_area", "area_units",
                    "bounds", "components", "holes", "vertices", "grid", "notes", "frame",
                    "local_bounds", "roles", "sight_area"})
