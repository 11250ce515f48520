"""Floor plan files -> :class:`~roadmap_stealth.floorplan.FloorPlan`.

The format comes from the file's extension: ``.txt``/``.grid`` ASCII grids, ``.map`` MovingAI
benchmark maps (first line ``type ...``; a headerless ``.map`` is an ASCII grid),
``.yaml``/``.yml`` ROS map_server occupancy maps, ``.geojson``/``.json`` GeoJSON, ``.svg`` SVG,
``.osm`` OSM XML.
Every failure (missing or unreadable file, bad
encoding, malformed content, invalid geometry) raises :class:`FloorPlanError` naming the file.
The conventions of each format are in ``docs/formats.md`` and in the modules' docstrings.
"""

from __future__ import annotations

import importlib
import os
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import FloorPlanError
from ..floorplan import FloorPlan
from .grid_text import MAX_GRID_CELLS, plan_from_array, plan_from_ascii
from .reading import MAX_FILE_BYTES, read_input
from .vectorise import simplify_plan

#: Readers imported when first used (a grid's command never pays for YAML, SVG or the
#: vector formats' modules): name -> its module.
_READERS = {
    "plan_from_dxf": "dxf", "parse_geojson_text": "geojson", "plan_from_geojson": "geojson",
    "plan_from_imdf": "imdf", "is_movingai": "movingai", "plan_from_movingai": "movingai",
    "plan_from_osm_xml": "osm_xml", "UNKNOWN_POLICIES": "rosmap",
    "plan_from_ros_map": "rosmap", "plan_from_svg": "svg",
}


def __getattr__(name: str) -> Any:
    """The readers of :data:`_READERS`, imported on first use."""
    module = _READERS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def _reader(name: str) -> Any:
    """A reader of :data:`_READERS` (imported now if it was not yet)."""
    return globals()[name] if name in globals() else __getattr__(name)

__all__ = [
    "MAX_FILE_BYTES", "MAX_GRID_CELLS", "FORMATS", "UNKNOWN_POLICIES", "bundled_map",
    "bundled_maps", "load_plan", "plan_from_array", "plan_from_ascii", "plan_from_dxf",
    "plan_from_geojson", "plan_from_imdf", "plan_from_movingai", "plan_from_osm_xml",
    "plan_from_ros_map",
    "plan_from_svg", "read_input",
]

#: Extension -> format name.
FORMATS = {
    ".txt": "ascii", ".grid": "ascii", ".map": "ascii",
    ".geojson": "geojson", ".json": "geojson",
    ".svg": "svg",
    ".zip": "imdf",
    ".dxf": "dxf",
    ".osm": "osm",
    ".yaml": "rosmap", ".yml": "rosmap",
}

#: Images that are only half of a map: their resolution and origin are in a YAML beside them.
_BARE_IMAGES = (".pgm", ".png")

def load_plan(
    path: str | os.PathLike[str], *, repair: bool = False, scale: float | None = None,
    crs: str | None = None, roles: str | None = None, level: str | None = None,
    layers: str | None = None,
    unknown: str | None = None,
    simplify: float | None = None,
) -> FloorPlan:
    """Load a floor plan; the format comes from the extension (see :data:`FORMATS`).

    ``repair`` fixes invalid polygons with shapely's ``make_valid`` (noted in ``plan.notes``);
    ``scale`` (metres per SVG user unit) applies to SVG only. ``crs`` (the CRS of the file's
    coordinates, "local" for none) and ``roles`` (``KEY=VALUE:ROLE,...`` rules) apply to
    GeoJSON and IMDF; ``level`` selects the level of an IMDF archive (a folder holding
    ``manifest.json``, or a ``.zip`` of one) or of a GeoJSON with ``level`` properties (OSM);
    ``unknown`` ("blocked", the default, or "free") says how the unknown cells of an occupancy
    map are read; ``simplify`` (plan units) simplifies
    the pixel-exact outline of a grid or occupancy map, with a note of the area it changed;
    see docs/formats.md.
    """
    plan = _load_plan(path, repair=repair, scale=scale, crs=crs, roles=roles, level=level,
                      layers=layers, unknown=unknown)
    if simplify is None:
        return plan
    if plan.format not in RASTER_FORMATS:
        raise FloorPlanError(f"simplify applies to grids and occupancy maps only, not to a "
                             f"{plan.format} plan (its outline is not made of pixels)",
                             plan.source)
    return simplify_plan(plan, simplify)


#: Formats whose outline is traced from cells (the ones ``simplify`` applies to).
RASTER_FORMATS = ("ascii", "movingai", "rosmap")


def _load_plan(
    path: str | os.PathLike[str], *, repair: bool, scale: float | None, crs: str | None,
    roles: str | None, level: str | None, layers: str | None, unknown: str | None,
) -> FloorPlan:
    """:func:`load_plan` without the simplification."""
    source = str(path)
    suffix = Path(source).suffix.lower()
    fmt = "imdf" if os.path.isdir(source) else FORMATS.get(suffix)
    if suffix in _BARE_IMAGES:
        raise FloorPlanError(
            "an image alone has no resolution or origin; give the map_server YAML that names "
            "it (image:, resolution:, origin:)", source)
    if unknown is not None and fmt != "rosmap":
        raise FloorPlanError(
            f"the reading of unknown cells applies to occupancy maps (.yaml) only, not to a "
            f"{fmt or suffix} plan", source)
    if level is not None and fmt not in ("imdf", "svg", "geojson", "osm"):
        raise FloorPlanError(f"level applies to IMDF archives, GeoJSON, OSM and CubiCasa SVG "
                             f"drawings only, not to a {fmt} plan", source)
    if fmt == "imdf":
        if crs is not None:
            raise FloorPlanError("crs does not apply to IMDF: its coordinates are always "
                                 "longitude/latitude", source)
        if os.path.isdir(source) and not os.path.isfile(os.path.join(source, "manifest.json")):
            raise FloorPlanError("is a directory without manifest.json, not an IMDF archive",
                                 source)
        if not os.path.exists(source):
            raise FloorPlanError("no such floor plan file", source)
        return _reader("plan_from_imdf")(source, repair=repair, level=level, roles=roles,
                              name=Path(source).stem)
    if fmt is None:
        raise FloorPlanError(
            f"unknown floor plan format {Path(source).suffix or '(no extension)'!r}; use one of "
            f"{', '.join(sorted(FORMATS))}",
            source,
        )
    if scale is not None and fmt != "svg":
        raise FloorPlanError(
            f"scale applies to SVG plans only; a {fmt} plan is in its own units", source
        )
    if layers is not None and fmt != "dxf":
        raise FloorPlanError(f"layers apply to DXF drawings only, not to a {fmt} plan", source)
    if crs is not None and fmt == "osm":
        raise FloorPlanError("crs does not apply to OSM XML: its coordinates are always "
                             "longitude/latitude", source)
    for option, value in (("crs", crs), ("roles", roles)):
        if value is not None and fmt not in ("geojson", "osm"):
            raise FloorPlanError(f"{option} applies to GeoJSON and IMDF plans only, not to a "
                                 f"{fmt} plan", source)
    data = read_input(source, FloorPlanError, "floor plan file")
    name = Path(source).stem
    if fmt == "dxf":
        return _reader("plan_from_dxf")(data, source, layers=layers, name=name)
    if fmt == "osm":
        return _reader("plan_from_osm_xml")(data, source, repair=repair, name=name, roles=roles,
                                 level=level)
    if fmt == "svg":
        return _reader("plan_from_svg")(data, source, repair=repair, scale=scale, name=name,
                                        level=level)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FloorPlanError(f"not UTF-8 text (bad byte at offset {exc.start})", source) from None
    if fmt == "rosmap":
        return _reader("plan_from_ros_map")(text, source, unknown=unknown or "blocked", name=name)
    if fmt == "ascii":
        if suffix == ".map" and _reader("is_movingai")(text):
            return _reader("plan_from_movingai")(text, source, name=name)
        return plan_from_ascii(text, source, name=name)
    return _reader("plan_from_geojson")(_reader("parse_geojson_text")(text, source), source,
                                        repair=repair, name=name, crs=crs, roles=roles,
                                        level=level)


def bundled_maps() -> list[str]:
    """File names of the floor plans shipped with the package (``roadmap_stealth/maps``)."""
    folder = resources.files(__package__.rpartition(".")[0]) / "maps"
    return sorted(p.name for p in folder.iterdir() if Path(p.name).suffix.lower() in FORMATS)


_PREFERRED = {".geojson": 0, ".txt": 1, ".svg": 2, ".dxf": 3}


def bundled_map(name: str) -> Path:
    """Path of a bundled floor plan by file name (``"office.geojson"``) or stem (``"office"``)."""
    by_preference = sorted(bundled_maps(), key=lambda n: (_PREFERRED.get(Path(n).suffix, 9), n))
    for candidate in by_preference:  # "office" is the GeoJSON office, not the SVG or DXF one
        if name in (candidate, Path(candidate).stem):
            path = resources.files(__package__.rpartition(".")[0]) / "maps" / candidate
            return Path(str(path))
    raise FloorPlanError(f"no bundled map {name!r}; bundled: {', '.join(bundled_maps())}")
