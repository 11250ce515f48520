"""Measure trimesh's medial axis against ours on the bundled plans (whether to keep trimesh).

Two comparisons per plan, both at our default wall-sampling distance (``step / 4``):

* **raw skeleton**: ``trimesh.path.polygons.medial_axis(polygon, resolution)`` per part of the
  free space against our ``medial_axis.skeleton_ridges`` (both: Voronoi diagram of wall samples,
  ridges kept inside the plan). Reported: time (best of ``--repeat``), Voronoi vertices and
  ridges kept, the share of kept ridges that lie in the closed free space by the exact check
  (``checks.segments_in_free_space``), and the clearance (distance to the nearest wall) of the
  ridges' midpoints, median and minimum.
* **roadmap**: our full ``medial_axis_graph`` (prune, resample, exact chord check, largest
  component) fed by either skeleton: nodes, edges, median edge clearance, time.

    pip install -e '.[compare]'    # trimesh, for this script only
    .venv/bin/python scripts/compare_medial_axis.py [--repeat 3]

Results and the decision (trimesh is not used by the library): docs/roadmaps.md.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
import shapely

from roadmap_stealth.loaders import bundled_map, bundled_maps, load_plan
from roadmap_stealth.roadmaps import checks, medial_axis


def trimesh_ridges(plan, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """trimesh's medial axis of every part, as (vertices, ridges) like ``skeleton_ridges``."""
    from trimesh.path.polygons import medial_axis as trimesh_medial_axis

    vertices, ridges, offset = [], [], 0
    for part in plan.polygons:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trimesh uses shapely.vectorized (deprecated)
            edges, verts = trimesh_medial_axis(part, resolution=spacing)
        vertices.append(np.asarray(verts, dtype=float))
        ridges.append(np.asarray(edges, dtype=np.int64).reshape(-1, 2) + offset)
        offset += len(verts)
    ridges = np.concatenate(ridges)
    return np.concatenate(vertices), np.sort(ridges[ridges[:, 0] != ridges[:, 1]], axis=1)


def best_time(fn, repeat: int, *args):
    """Best wall time of ``fn(*args)`` over ``repeat`` runs, and its last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - start)
    return best, out


def skeleton_row(plan, vertices, ridges) -> dict:
    a, b = vertices[ridges[:, 0]], vertices[ridges[:, 1]]
    inside = checks.segments_in_free_space(plan, a, b)
    clearance = checks.node_clearances(plan, (a + b) / 2)
    return {
        "vertices": len(np.unique(ridges)), "ridges": len(ridges),
        "inside": float(inside.mean()), "outside": int((~inside).sum()),
        "median_clear": float(np.median(clearance)), "min_clear": float(clearance.min()),
    }


def roadmap_row(plan, ridge_function, repeat: int) -> dict:
    original = medial_axis.skeleton_ridges
    medial_axis.skeleton_ridges = ridge_function
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", checks.RoadmapWarning)
            seconds, graph = best_time(medial_axis.medial_axis_graph, repeat, plan)
    finally:
        medial_axis.skeleton_ridges = original
    checks.check_roadmap(plan, graph)  # every edge in the closed free space, connected
    return {
        "nodes": graph.number_of_nodes(), "edges": graph.number_of_edges(),
        "median_edge_clear": float(np.median(checks.edge_clearances(plan, graph))),
        "seconds": seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    try:
        import trimesh  # noqa: F401
    except ImportError:
        sys.exit("compare_medial_axis: needs trimesh (pip install -e '.[compare]')")
    print("raw skeleton (Voronoi of wall samples every step/4):")
    print(f"{'map':18} {'impl':8} {'ms':>8} {'verts':>6} {'ridges':>6} {'in free':>8} "
          f"{'outside':>7} {'med clr':>8} {'min clr':>8}")
    roadmaps = []
    for name in bundled_maps():
        plan = load_plan(bundled_map(name))
        spacing = medial_axis.default_step(plan) / 4
        impls = {"ours": medial_axis.skeleton_ridges, "trimesh": trimesh_ridges}
        for impl, fn in impls.items():
            fn(plan, spacing)  # warm-up: imports, the plan's cached index
            seconds, (vertices, ridges) = best_time(fn, args.repeat, plan, spacing)
            row = skeleton_row(plan, vertices, ridges)
            print(f"{name:18} {impl:8} {1000 * seconds:8.1f} {row['vertices']:6d} "
                  f"{row['ridges']:6d} {row['inside']:8.4f} {row['outside']:7d} "
                  f"{row['median_clear']:8.3f} {row['min_clear']:8.3f}")
        for impl, fn in impls.items():
            roadmaps.append((name, impl, roadmap_row(plan, fn, args.repeat)))
    print("\nroadmap (our prune + resample + exact chord check on either skeleton):")
    print(f"{'map':18} {'impl':8} {'nodes':>6} {'edges':>6} {'med edge clr':>12} {'ms':>8}")
    for name, impl, row in roadmaps:
        print(f"{name:18} {impl:8} {row['nodes']:6d} {row['edges']:6d} "
              f"{row['median_edge_clear']:12.3f} {1000 * row['seconds']:8.1f}")
    print(f"\nshapely {shapely.__version__}")


if __name__ == "__main__":
    main()
