"""Discretise one plan three ways (grid, PRM, medial axis) and compare them.

Usage: python scripts/compare_roadmaps.py MAP -o DIR [--samples 500] [--seed 0] [--step S]
       [--cell C] [--methods grid,prm,medial-axis]

Writes DIR/roadmaps.csv, DIR/roadmaps.md (the same table in markdown, also printed) and
DIR/roadmaps.png (the graphs side by side on the plan).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from roadmap_stealth.experiments.roadmap_comparison import (
    DEFAULT_METHODS,
    build_roadmaps,
    comparison_figure,
    load_map,
    roadmap_metrics,
    write_table,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", help="floor plan file, or a bundled map's name")
    parser.add_argument("-o", "--output", required=True, metavar="DIR")
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS))
    parser.add_argument("--samples", type=int, default=500, help="prm milestones")
    parser.add_argument("--seed", type=int, default=0, help="prm seed")
    parser.add_argument("--k", type=int, default=10, help="prm neighbours")
    parser.add_argument("--step", type=float, default=None, help="medial-axis edge length")
    parser.add_argument("--cell", type=float, default=None, help="grid cell size")
    args = parser.parse_args(argv)

    plan = load_map(args.map)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    per_method = {
        "grid": {"cell": args.cell},
        "prm": {"samples": args.samples, "seed": args.seed, "k": args.k},
        "medial_axis": {"step": args.step},
    }
    options = {key: value for key, value in per_method.items() if key.replace("_", "-") in methods}
    built = build_roadmaps(plan, methods, **options)
    rows = [roadmap_metrics(plan, graph, seconds) for graph, seconds in built.values()]
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print(write_table(rows, out / "roadmaps.csv", out / "roadmaps.md"), end="")
    comparison_figure(plan, {name: graph for name, (graph, _) in built.items()},
                      str(out / "roadmaps.png"))
    print(f"wrote {out / 'roadmaps.csv'}, {out / 'roadmaps.md'}, {out / 'roadmaps.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
