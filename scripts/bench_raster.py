"""Loading a 1.7 M pixel occupancy map and one visibility call on it (the goal: at most 5 s).

Times, in one process and side by side, on the nav2 warehouse map (1,006 x 1,674 pixels at 3 cm,
tests/data/real/ros/nav2_warehouse): ``load_plan`` of the YAML (image decoding, the map_server
reading, outline tracing, validation), the first exact visibility call (which also builds the
plan's per-plan index) and a second one, next to GEOS's union of one square per free pixel (the
way grids were vectorised before), CGAL's visibility at the same point, a visibility call on the
bundled office plan for scale, and the whole command as a user runs it. Each step is run
``--repeat`` times in alternation and the fastest wall-clock run is kept (the machine is shared).

    python scripts/bench_raster.py
    python scripts/bench_raster.py --repeat 5 --map path/to/map.yaml
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import shapely

DEFAULT_MAP = (Path(__file__).resolve().parents[1]
               / "tests/data/real/ros/nav2_warehouse/warehouse.yaml")


def squares_union(free: np.ndarray, cell: float, origin: tuple[float, float]):
    """The previous vectorisation: GEOS's coverage union of one box per free pixel."""
    rows = free.shape[0]
    rr, cc = np.nonzero(free)
    boxes = shapely.box(origin[0] + cc * cell, origin[1] + (rows - rr - 1) * cell,
                        origin[0] + (cc + 1) * cell, origin[1] + (rows - rr) * cell)
    return shapely.coverage_union_all(boxes)


def timed(fn, *args, **kwargs):
    start = time.perf_counter()
    value = fn(*args, **kwargs)
    return time.perf_counter() - start, value


def one_round(path: str) -> tuple[dict[str, float], dict]:
    """Seconds per step for one load and its visibility calls, and what they computed."""
    from roadmap_stealth.floorplan import FREE_CELL
    from roadmap_stealth.loaders import bundled_map, load_plan
    from roadmap_stealth.visibility import visibility_area

    t: dict[str, float] = {}
    t[LOAD], plan = timed(load_plan, path)
    point = max(plan.polygons, key=lambda part: part.area).representative_point()
    p = (point.x, point.y)
    t[FIRST], area = timed(visibility_area, plan, p)  # builds the plan index too
    t[BOTH] = t[LOAD] + t[FIRST]
    t["second visibility call"], _ = timed(visibility_area, plan, (p[0] + 0.01, p[1]))
    raster = plan.raster
    free = raster.cells == FREE_CELL
    t[UNION], union = timed(squares_union, free, raster.resolution, raster.origin)
    t["CGAL visibility call (pyvispoly, same point)"], cgal = timed(
        visibility_area, plan, p, backend="cgal")
    office = load_plan(bundled_map("office.geojson"))
    visibility_area(office, (12.0, 10.0))  # builds its plan index
    t["bundled office.geojson: a visibility call, for scale"], _ = timed(
        visibility_area, office, (12.01, 10.0))
    facts = {"plan": plan, "free": free, "point": p, "area": area, "cgal": cgal,
             "same": plan.free.equals(union)}
    return t, facts


LOAD = "load_plan (decode, classify, trace, validate)"
FIRST = "first visibility call (with plan index)"
BOTH = "load + first visibility call"
UNION = "GEOS union of one square per free pixel (old way)"


def cli_seconds(path: str, point: tuple[float, float]) -> float:
    """Wall time of the whole command a user runs (Python start-up and imports included)."""
    command = [sys.executable, "-m", "roadmap_stealth", "visibility", path, "--at",
               f"{point[0]!r},{point[1]!r}", "--json"]
    seconds, _ = timed(subprocess.run, command, capture_output=True, check=True)
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default=str(DEFAULT_MAP))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    best: dict[str, float] = {}
    for _ in range(args.repeat):
        seconds, facts = one_round(args.map)
        seconds["whole CLI: roadmap-stealth visibility MAP --at X,Y"] = cli_seconds(
            args.map, facts["point"])
        for name, value in seconds.items():
            best[name] = min(best.get(name, float("inf")), value)
    plan, free, p = facts["plan"], facts["free"], facts["point"]
    rows, cols = free.shape
    print(f"map {args.map}: {cols} x {rows} = {rows * cols:,} pixels, "
          f"{int(free.sum()):,} free, {shapely.get_num_coordinates(plan.free):,} vertices, "
          f"{len(plan.polygons)} components")
    for name, value in best.items():
        print(f"{name:<54} {value * 1000:9.1f} ms   (best of {args.repeat})")
    print(f"traced outline equals the union of squares: {facts['same']}; "
          f"old union / whole load_plan = {best[UNION] / best[LOAD]:.1f}x")
    print(f"visibility area at ({p[0]:.4f}, {p[1]:.4f}): ours {facts['area']:.9f}, CGAL "
          f"{facts['cgal']:.9f}, relative difference "
          f"{abs(facts['area'] - facts['cgal']) / facts['cgal']:.2e}")


if __name__ == "__main__":
    main()
