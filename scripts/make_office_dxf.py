"""Draw the bundled office (maps/office.geojson) as a CAD floor plan: maps/office.dxf.

The DXF is in millimetres ($INSUNITS = 4) with the layers a CAD user would make: ``A-AREA``
(the floor outline), ``A-WALL`` (each wall body a closed polyline), ``A-FURN`` (furniture and
the column), and it uses several entity kinds on purpose so that the loader's readers are all
exercised: LWPOLYLINE, POLYLINE, four LINEs closing a shelf, a HATCH (the cabinet) and a block
INSERT (the table, defined at the origin and placed by the insert's transform). A test checks
that the DXF loads to the same free space as the GeoJSON and the SVG.

    python scripts/make_office_dxf.py            # writes roadmap_stealth/maps/office.dxf
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import ezdxf

ROOT = Path(__file__).resolve().parent.parent
MM = 1000.0  # the drawing is in millimetres


def _rings(geometry: dict) -> list[list[tuple[float, float]]]:
    polys = [geometry["coordinates"]] if geometry["type"] == "Polygon" else \
        geometry["coordinates"]
    return [[(x * MM, y * MM) for x, y in poly[0][:-1]] for poly in polys]


def draw(office: dict, out: Path) -> None:
    doc = ezdxf.new("R2010", units=ezdxf.units.MM)
    for layer in ("A-AREA", "A-WALL", "A-FURN"):
        doc.layers.add(layer)
    msp = doc.modelspace()
    for feat in office["features"]:
        name, role = feat["properties"]["name"], feat["properties"]["role"]
        rings = _rings(feat["geometry"])
        if role == "floor":
            for ring in rings:
                msp.add_lwpolyline(ring, close=True, dxfattribs={"layer": "A-AREA"})
        elif role == "wall":
            for ring in rings:
                msp.add_lwpolyline(ring, close=True, dxfattribs={"layer": "A-WALL"})
        elif name.startswith("table"):
            (x0, y0), *_ = rings[0]
            block = doc.blocks.new("TABLE")
            block.add_lwpolyline([(x - x0, y - y0) for x, y in rings[0]], close=True)
            msp.add_blockref("TABLE", (x0, y0), dxfattribs={"layer": "A-FURN"})
        elif name.startswith("cabinet"):
            hatch = msp.add_hatch(dxfattribs={"layer": "A-FURN"})
            hatch.paths.add_polyline_path(rings[0], is_closed=True)
        elif name.startswith("shelf"):
            ring = rings[0]
            for a, b in zip(ring, ring[1:] + ring[:1], strict=True):
                msp.add_line(a, b, dxfattribs={"layer": "A-FURN"})
        elif name.startswith("partition"):
            msp.add_polyline2d(rings[0], close=True, dxfattribs={"layer": "A-FURN"})
        else:
            msp.add_lwpolyline(rings[0], close=True, dxfattribs={"layer": "A-FURN"})
    doc.saveas(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path,
                        default=ROOT / "roadmap_stealth" / "maps" / "office.dxf")
    args = parser.parse_args()
    office = json.loads((ROOT / "roadmap_stealth" / "maps" / "office.geojson").read_text())
    draw(office, args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
