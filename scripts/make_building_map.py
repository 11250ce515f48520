"""Draw the bundled 100 m x 50 m building (``roadmap_stealth/maps/building_100m.geojson``): an
east-west corridor 3 m wide between two rows of 16 rooms (32 rooms, each 6.25 m x 23.3 m),
0.2 m walls, one 2.5 m door from each room to the corridor, in the office map's format (a floor
polygon and wall features).

    python scripts/make_building_map.py            # rewrites the bundled file
"""

from __future__ import annotations

import json
from pathlib import Path

WIDTH, DEPTH = 100.0, 50.0
ROOMS_PER_ROW = 16
CORRIDOR = (23.5, 26.5)  # y range of the corridor
WALL = 0.2
DOOR = 2.5
OUT = Path(__file__).resolve().parent.parent / "roadmap_stealth" / "maps" / "building_100m.geojson"


def rect(x0: float, y0: float, x1: float, y1: float) -> list:
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def walls() -> list:
    parts = []
    room = WIDTH / ROOMS_PER_ROW
    for y in CORRIDOR:  # corridor walls, a door per room
        y0, y1 = (y - WALL, y) if y == CORRIDOR[0] else (y, y + WALL)
        x = 0.0
        for i in range(ROOMS_PER_ROW):
            door = i * room + room / 2 - DOOR / 2
            parts.append(rect(x, y0, door, y1))
            x = door + DOOR
        parts.append(rect(x, y0, WIDTH, y1))
    for i in range(1, ROOMS_PER_ROW):  # partitions between rooms, both rows
        x = i * room - WALL / 2
        parts.append(rect(x, 0.0, x + WALL, CORRIDOR[0] - WALL))
        parts.append(rect(x, CORRIDOR[1] + WALL, x + WALL, DEPTH))
    return [[[[round(c, 6) for c in p] for p in ring] for ring in poly] for poly in parts]


def main() -> None:
    data = {"type": "FeatureCollection", "name": "building_100m", "units": "m", "features": [
        {"type": "Feature", "properties": {"name": "floor", "role": "floor"},
         "geometry": {"type": "Polygon", "coordinates": rect(0.0, 0.0, WIDTH, DEPTH)}},
        {"type": "Feature", "properties": {"name": "walls", "role": "wall"},
         "geometry": {"type": "MultiPolygon", "coordinates": walls()}},
    ]}
    OUT.write_text(json.dumps(data) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
