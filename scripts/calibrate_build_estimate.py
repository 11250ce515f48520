"""Measure game builds stage by stage and fit the coefficients of roadmap_stealth.game.estimate.

Run by hand (``python scripts/calibrate_build_estimate.py [--repeat 2] [--csv out.csv]``): it
builds games on the bundled maps and two real samples over a range of roadmap sizes, horizons,
ranges and both area models, records each stage's time (``game.build_info.seconds``) beside
the sizes the estimate sees, fits one non-negative coefficient per cost term (least squares,
relative errors), and prints the measurements, the fitted ``COEFFICIENTS`` and the ratio predicted /
measured of every build under the fitted and under the current coefficients. The numbers go in
docs/errors.md; the coefficients in game/estimate.py.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from roadmap_stealth import build_roadmap, load_plan
from roadmap_stealth.errors import RoadmapStealthError
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.game.estimate import COEFFICIENTS, TERM_STAGES, cost_terms, estimate_build
from roadmap_stealth.game.regions import EXACT_POLYGON_LIMIT
from roadmap_stealth.loaders import bundled_map

REAL = Path(__file__).resolve().parent.parent / "tests" / "data" / "real"

#: (label, map, roadmap options, agent, guard, horizons, game options); starts None: the
#: graph's first and last nodes
INSTANCES = [
    ("grid 10x10", bundled_map("grid_10x10.txt"), {"method": "grid"}, (0.5, 0.5), (9.5, 9.5),
     (2, 4, 8), {}),
    ("paper 25x15", bundled_map("paper_25x15.txt"), {"method": "grid"}, (12.5, 8.5), (3.5, 3.5),
     (3, 6, 10), {}),
    ("office prm 150", bundled_map("office.geojson"), {"method": "prm", "samples": 150},
     (2, 2), (25, 15), (2, 4), {}),
    ("office prm 500", bundled_map("office.geojson"), {"method": "prm", "samples": 500},
     (2, 2), (25, 15), (2, 3, 5), {}),
    ("office grid", bundled_map("office.geojson"), {"method": "grid"}, (2, 2), (25, 15),
     (3, 6), {}),
    ("office medial", bundled_map("office.geojson"), {"method": "medial-axis"}, (2, 2),
     (25, 15), (4, 8), {}),
    ("office prm 300 range 6", bundled_map("office.geojson"), {"method": "prm", "samples": 300},
     (2, 2), (25, 15), (3,), {"agent_range": 6.0, "guard_range": 6.0}),
    ("office prm 500 raster", bundled_map("office.geojson"), {"method": "prm", "samples": 500},
     (2, 2), (25, 15), (4, 8), {"area_model": "raster"}),
    ("building prm 800", bundled_map("building_100m.geojson"), {"method": "prm", "samples": 800},
     (5, 5), (95, 45), (3, 6), {}),
    ("den312d grid", REAL / "movingai" / "den312d.map", {"method": "grid"}, None, None,
     (3, 8), {}),
    # open floors, where every visibility polygon crosses every other: the overlay's cost is
    # in the crossings of their window edges, not in their vertices
    ("wrld floor prm 80", REAL / "wrld" / "westport-house-floor-1.geojson",
     {"method": "prm", "samples": 80}, (-2.9784, 56.4600), (-2.9781, 56.4603), (2, 3), {}),
    ("pavilion prm 150", REAL / "dxf" / "barcelona-pavilion-plan.dxf",
     {"method": "prm", "samples": 150}, (10, 10), (40, 10), (2, 3), {}),
    ("dxf office grid", REAL / "dxf" / "wrld-example-office.dxf", {"method": "grid"},
     None, None, (3,), {}),
    # an occupancy map: polygons of thousands of vertices overlaid in tiles (81 at T = 10)
    ("nav2 depot grid", REAL / "ros" / "nav2_depot" / "depot.yaml", {"method": "grid"},
     (5, 8), (20, 10), (6, 10), {}),
]

#: the stages whose coefficients are fitted (the terms of estimate.cost_terms in each)
STAGES = ("detections", "polygons", "overlay", "raster")
SIZES = ("nodes", "reachable", "plan_vertices", "polygon_vertices", "window_edges",
         "pair_crossings", "pair_overlaps", "area_model", "lattice")


def measure(repeat: int) -> list[dict]:
    rows = []
    for label, path, roadmap, agent, guard, horizons, options in INSTANCES:
        plan = load_plan(path)
        graph = build_roadmap(plan, **roadmap)
        nodes = sorted(graph.nodes)
        # starts are in the file's coordinates (longitude, latitude for geographic files)
        agent = tuple(plan.from_file([agent])[0]) if agent else graph.nodes[nodes[0]]["pos"]
        guard = tuple(plan.from_file([guard])[0]) if guard else graph.nodes[nodes[-1]]["pos"]
        for T in horizons:
            best = None
            for _ in range(repeat):
                try:
                    game = build_game(plan, graph, agent=agent, guard=guard, horizon=T,
                                      penalty=3, options=GameOptions(**options))
                except RoadmapStealthError as exc:
                    print(f"  {label}: skipped ({exc})", file=sys.stderr)
                    break
                st = game.build_info.cpu_seconds
                total = sum(st.values())
                if best is None or total < best[0]:
                    best = (total, game)
            if best is None:
                continue
            total, game = best
            st, est = game.build_info.cpu_seconds, game.build_info.estimate
            exact = est.sizes["area_model"] == "exact"
            areas = sum(t for k, t in st.items() if k == "region overlay"
                        or k.startswith("overlay "))
            rows.append({
                "instance": label, "T": T, **{k: est.sizes[k] for k in SIZES},
                "detections": st["detection table"],
                "polygons": st["estimate"] + st.get("visibility polygons", 0.0),
                "overlay": areas if exact else 0.0, "raster": 0.0 if exact else areas,
                "noding": st.get("overlay noding", 0.0),
                "wall": sum(game.build_info.seconds.values()),
                "measured": total, "estimated_now": est.seconds,
            })
            print(f"  {label}, T = {T}: {total:.3f} s measured, {est.seconds:.3f} s estimated",
                  file=sys.stderr)
    return rows


def fit(rows: list[dict]) -> dict[str, float]:
    """One non-negative coefficient per term and a constant per stage (summed into ``fixed``),
    stage by stage, minimising relative errors."""
    coefficients = {"fixed": 0.0}
    for stage in STAGES:
        used = [r for r in rows if r[stage] > 0]
        if not used:
            continue
        names = sorted({t for r in used for t, size in cost_terms(r).items()
                        if TERM_STAGES[t] == stage and size})
        constant = "raster_grid" if stage == "raster" else "fixed"
        names = [t for t in names if t != constant]
        a = np.array([[1.0, *(cost_terms(r).get(t, 0.0) for t in names)] for r in used])
        coef, _ = nnls(a / np.array([[r[stage]] for r in used]), np.ones(len(used)))
        coefficients[constant] = coefficients.get(constant, 0.0) + float(coef[0])
        coefficients.update(zip(names, (float(c) for c in coef[1:]), strict=True))
    return coefficients


def predict(row: dict, coefficients: dict[str, float]) -> float:
    saved = dict(COEFFICIENTS)
    COEFFICIENTS.update(coefficients)
    try:
        return estimate_build(**{k: row[k] for k in SIZES}, horizon=row["T"],
                              exact_limit=EXACT_POLYGON_LIMIT).seconds
    finally:
        COEFFICIENTS.clear()
        COEFFICIENTS.update(saved)


def read_rows(path: str) -> list[dict]:
    """Rows written by ``--csv``, numbers as numbers."""
    def value(text: str):
        try:
            return int(text)
        except ValueError:
            try:
                return float(text)
            except ValueError:
                return text

    with open(path, newline="") as fh:
        return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2, help="builds per case (the fastest kept)")
    parser.add_argument("--csv", help="also write the measurements here")
    parser.add_argument("--from-csv", help="fit measurements written by --csv (no builds)")
    args = parser.parse_args()
    rows = read_rows(args.from_csv) if args.from_csv else measure(args.repeat)
    fitted = fit(rows)
    print("fitted COEFFICIENTS = {" + ", ".join(f'"{k}": {v:.3g}' for k, v in fitted.items())
          + "}")
    print("| instance | T | nodes | reachable | plan vertices | polygon vertices | "
          "window edges | crossings per pair | areas | wall s | CPU s | estimate (current) | "
          "ratio | estimate (fitted) | ratio |")
    print("|---" * 15 + "|")
    for r in rows:
        now, new = r["estimated_now"], predict(r, fitted)
        print(f"| {r['instance']} | {r['T']} | {r['nodes']} | {r['reachable']} | "
              f"{r['plan_vertices']} | {r['polygon_vertices']:.0f} | {r['window_edges']:.0f} | "
              f"{r['pair_crossings']:.1f} | {r['area_model']} | "
              f"{r['wall']:.3f} | {r['measured']:.3f} | {now:.3f} | "
              f"{now / r['measured']:.2f} | {new:.3f} | {new / r['measured']:.2f} |")
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()
