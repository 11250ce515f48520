"""Free areas of the real building plans in tests/data/real: ``info --json`` beside an
independent computation (pyproj.Geod on the file's own polygons for geographic files).

    python scripts/measure_real_plans.py

Prints one line per plan: the plan, info's free area (m^2), the reference (m^2) and the
relative difference. The references read the files with json/shapely only (never through the
loaders) and measure geodesic areas on the WGS84 ellipsoid; the CAD and Inkscape plans'
references are the readings the tests use (``roadmap_stealth.testing.real_plans``).
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import shapely
from pyproj import Geod
from shapely.geometry import shape

from roadmap_stealth.cli import main
from roadmap_stealth.testing.real_plans import (
    house_reference,
    osm_reference_area,
    pavilion_reference,
)

TESTS = Path(__file__).resolve().parent.parent / "tests"
REAL = TESTS / "data" / "real"

GEOD = Geod(ellps="WGS84")


def geodesic(geom) -> float:
    return abs(GEOD.geometry_area_perimeter(geom)[0])


def info(*argv: str) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["info", *argv, "--json"]) == 0
    return json.loads(out.getvalue())


def wrld_reference(path: Path) -> float:
    """Outline and rooms minus walls, inaccessible space, windows and floor openings (doors
    cut out of them), as the WRLD format defines a floor."""
    by_type: dict[str, list] = {}
    for feat in json.loads(path.read_text())["features"]:
        by_type.setdefault(feat["properties"]["type"], []).append(shape(feat["geometry"]))
    blocked = {"wall", "window", "door", "inaccessible_space", "floor_opening"}
    floor = shapely.union_all([g for t, gs in by_type.items() if t not in blocked for g in gs])
    doors = shapely.union_all(by_type.get("door", []))
    cut = shapely.union_all([g for t in blocked - {"door"} for g in by_type.get(t, [])])
    return geodesic(floor.difference(cut.difference(doors)))


def imdf_reference(folder: Path, ordinal: int) -> float:
    """The union of the level's units (IMDF draws walls between units without thickness)."""
    levels = {f["id"] for f in json.loads((folder / "level.geojson").read_text())["features"]
              if f["properties"]["ordinal"] == ordinal}
    units = [shape(f["geometry"]) for f in
             json.loads((folder / "unit.geojson").read_text())["features"]
             if f["properties"]["level_id"] in levels]
    return geodesic(shapely.union_all(units))


def osm_rows() -> list[tuple[str, float, float]]:
    """OSM indoor exports: GeoJSON and OSM XML (whose reference is its osmtogeojson sister)."""
    osm = REAL / "osm"
    rows = []
    for level in (0, 1, 2, 3):
        ref = osm_reference_area(osm / "tud-apb.geojson", level)
        for suffix in ("geojson", "osm"):
            rows.append((f"OSM TU Dresden APB .{suffix}, level {level}",
                         info(str(osm / f"tud-apb.{suffix}"), "--level", str(level))
                         ["free_area"], ref))
    for level in (1, 2):
        rows.append((f"OSM Ulm University (nested tags), level {level}",
                     info(str(osm / "ulm-uni-unit.json"), "--level", str(level))["free_area"],
                     osm_reference_area(osm / "ulm-uni-unit.json", level)))
    for suffix in ("geojson", "osm"):  # held out
        for level in (0, 1):
            rows.append((f"OSM Berlin Hbf .{suffix} (held out), level {level}",
                         info(str(osm / f"berlin-hbf.{suffix}"), "--level", str(level))
                         ["free_area"], osm_reference_area(osm / "berlin-hbf.geojson", level)))
    return rows


def main_() -> None:
    rows = []
    for floor in ("gf", "5", "1", "2", "6"):
        path = REAL / "wrld" / f"westport-house-floor-{floor}.geojson"
        rows.append((f"WRLD {path.name}", info(str(path))["free_area"], wrld_reference(path)))
    campus = REAL / "imdf" / "spbstu-campus"
    rows.append(("IMDF campus, level ordinal 2 (--level 2)", info(str(campus), "--level", "2")
                 ["free_area"], imdf_reference(campus, 2)))
    rows.append(("IMDF campus, ordinal 0 (default)", info(str(campus))["free_area"],
                 imdf_reference(campus, 0)))
    hospital = REAL / "imdf" / "addenbrookes"
    rows.append(("IMDF Addenbrooke's ground floor (held out)", info(str(hospital))["free_area"],
                 imdf_reference(hospital, 0)))
    pavilion = REAL / "dxf" / "barcelona-pavilion-plan.dxf"
    rows.append(("DXF Barcelona Pavilion (held out, --layers Crystal:glass)",
                 info(str(pavilion), "--layers", "Crystal:glass")["free_area"],
                 pavilion_reference(pavilion)["motion"].area))
    house = REAL / "inkscape" / "webian-home-floorplan.svg"
    rows.append(("Inkscape house plan (held out, user units)", info(str(house))["free_area"],
                 house_reference(house)["motion"].area))
    rows.extend(osm_rows())
    for name, ours, ref in rows:
        print(f"{name:52s} info {ours:12.3f} m^2   reference {ref:12.3f} m^2   "
              f"{(ours - ref) / ref:+.2e}")


if __name__ == "__main__":
    main_()
