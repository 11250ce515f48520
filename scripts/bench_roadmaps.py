"""Time roadmap construction: PRM (OMPL, exact edge checks included) and the medial axis.

Usage: python scripts/bench_roadmaps.py [MAP] [--samples 500] [--repeat 5] [--json]

MAP defaults to the bundled office plan. Each build runs ``--repeat`` times after one warm-up
(the warm-up pays for imports and the plan's cached visibility index); the report gives the
median and the fastest run. Goal: PRM with 500 milestones <= 2 s, medial axis <= 2 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings

from roadmap_stealth.roadmaps import build_roadmap, checks

GOAL_SECONDS = 2.0


def load(path: str):
    from roadmap_stealth.loaders import load_plan

    return load_plan(path)


def time_build(plan, method: str, repeat: int, **options) -> tuple[list[float], object]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = build_roadmap(plan, method, **options)  # warm-up
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            graph = build_roadmap(plan, method, **options)
            times.append(time.perf_counter() - start)
    checks.check_roadmap(plan, graph)  # what was timed is a valid roadmap
    return times, graph


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", nargs="?", default="office.geojson")
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)
    plan = load(args.map)
    cases = [
        ("prm", {"samples": args.samples, "seed": 0, "k": args.k, "connect": "knn"}),
        ("prm", {"samples": args.samples, "seed": 0, "connect": "radius"}),
        ("medial-axis", {}),
    ]
    results = []
    for method, options in cases:
        times, graph = time_build(plan, method, args.repeat, **options)
        results.append({
            "map": args.map, "method": method, "options": options,
            "nodes": graph.number_of_nodes(), "edges": graph.number_of_edges(),
            "median_seconds": statistics.median(times), "min_seconds": min(times),
            "goal_seconds": GOAL_SECONDS, "meets_goal": statistics.median(times) <= GOAL_SECONDS,
        })
    if args.json:
        json.dump(results, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        for r in results:
            opts = " ".join(f"{k}={v}" for k, v in r["options"].items())
            print(
                f"{r['method']:<12} {opts:<40} {r['nodes']:>5} nodes {r['edges']:>6} edges  "
                f"median {r['median_seconds']:.3f} s  min {r['min_seconds']:.3f} s  "
                f"goal <= {GOAL_SECONDS:g} s: {'yes' if r['meets_goal'] else 'NO'}"
            )
    return 0 if all(r["meets_goal"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
