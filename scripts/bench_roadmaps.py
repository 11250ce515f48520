"""Time roadmap construction: PRM (OMPL, exact edge checks included) and the medial axis.

Usage: python scripts/bench_roadmaps.py [MAP] [--samples 500] [--repeat 5] [--json]

MAP (a file, or a bundled map's name) defaults to the bundled office plan. Imports are paid
before timing. Each case is built once on a freshly loaded plan ("cold": the plan's cached
visibility index is built inside the timing) and then ``--repeat`` times on the same plan
("warm": median and fastest run). Goal: PRM with 500 milestones <= 2 s, medial axis <= 2 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings

from roadmap_stealth.experiments.roadmap_comparison import load_map as load
from roadmap_stealth.roadmaps import build_roadmap, checks

GOAL_SECONDS = 2.0


def time_build(path: str, method: str, repeat: int, **options) -> tuple[float, list[float], object]:
    """Seconds of a cold build (fresh plan: its visibility index is built too), then of
    ``repeat`` warm builds on the same plan."""
    plan = load(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        start = time.perf_counter()
        graph = build_roadmap(plan, method, **options)
        cold = time.perf_counter() - start
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            graph = build_roadmap(plan, method, **options)
            times.append(time.perf_counter() - start)
    checks.check_roadmap(plan, graph)  # what was timed is a valid roadmap
    return cold, times, graph


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", nargs="?", default="office.geojson")
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        build_roadmap(load(args.map), "prm", samples=10)  # imports (OMPL, scipy) are not timed
    cases = [
        ("prm", {"samples": args.samples, "seed": 0, "k": args.k, "connect": "knn"}),
        ("prm", {"samples": args.samples, "seed": 0, "connect": "radius"}),
        ("medial-axis", {}),
    ]
    results = []
    for method, options in cases:
        cold, times, graph = time_build(args.map, method, args.repeat, **options)
        results.append({
            "map": args.map, "method": method, "options": options,
            "nodes": graph.number_of_nodes(), "edges": graph.number_of_edges(),
            "cold_seconds": cold, "median_seconds": statistics.median(times),
            "min_seconds": min(times), "goal_seconds": GOAL_SECONDS,
            "meets_goal": max(cold, statistics.median(times)) <= GOAL_SECONDS,
        })
    if args.json:
        json.dump(results, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        for r in results:
            opts = " ".join(f"{k}={v}" for k, v in r["options"].items())
            print(
                f"{r['method']:<12} {opts:<40} {r['nodes']:>5} nodes {r['edges']:>6} edges  "
                f"cold {r['cold_seconds']:.3f} s  warm median {r['median_seconds']:.3f} s "
                f"min {r['min_seconds']:.3f} s  "
                f"goal <= {GOAL_SECONDS:g} s: {'yes' if r['meets_goal'] else 'NO'}"
            )
    return 0 if all(r["meets_goal"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
