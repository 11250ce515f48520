"""Free areas of the real building plans in tests/data/real: ``info --json`` beside an
independent computation (pyproj.Geod on the file's own polygons for geographic files).

    python scripts/measure_real_plans.py

Prints one line per plan: the plan, info's free area (m^2), the reference (m^2) and the
relative difference. The references read the files with json/shapely only (never through the
loaders) and measure geodesic areas on the WGS84 ellipsoid; the CAD and Inkscape plans'
references are the readings in tests/test_real_dxf.py and tests/test_real_inkscape.py.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path

import shapely
from pyproj import Geod
from shapely.geometry import shape

from roadmap_stealth.cli import main

REAL = Path(__file__).resolve().parent.parent / "tests" / "data" / "real"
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
    sys.path.insert(0, str(REAL.parent.parent))  # the tests' own reading of the CAD plan
    from test_real_dxf import LAYERS, PAVILION, pavilion_reference

    rows.append(("DXF Barcelona Pavilion (held out, --layers Crystal:glass)",
                 info(str(PAVILION), "--layers", LAYERS)["free_area"],
                 pavilion_reference()["motion"].area))
    from test_real_inkscape import HOUSE, house_reference

    rows.append(("Inkscape house plan (held out, user units)", info(str(HOUSE))["free_area"],
                 house_reference()["motion"].area))
    for name, ours, ref in rows:
        print(f"{name:48s} info {ours:12.3f} m^2   reference {ref:12.3f} m^2   "
              f"{(ours - ref) / ref:+.2e}")


if __name__ == "__main__":
    main_()
