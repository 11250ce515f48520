"""Benchmark: our exact visibility polygons against CGAL's (pyvispoly), side by side.

For every bundled map (and two generated plans), times a batch of all cell centres (grid maps)
and of 1,000 random free points, per point, shapely conversion included on both sides: ours
returns shapely Polygons; the CGAL side builds its polygon from shapely once per plan (outside
the timing, like our own precomputation), queries, and converts each result to a shapely Polygon.
Runs alternate between the backends so machine load hits both alike. Also times
``visibility_matrix`` on up to 1,000 points.

    python scripts/bench_visibility.py [--points 1000] [--repeat 3] [--large]
    python scripts/bench_visibility.py --game PLAN [-T 6] [--repeat 3]

``--game PLAN``: the visibility work of the default ``solve PLAN -T 6`` game between the two
seeded start points of scripts/bench_real_maps.py (the agent's polygons over its reach and the
detection table among the nodes either player reaches) against CGAL's polygons of the same
sighted nodes, alternating, best of ``--repeat``.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
import time

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import box

from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.testing import cell_centres, grid_plan, random_grid, sample_free
from roadmap_stealth.visibility import visibility_matrix, visibility_polygons
from roadmap_stealth.visibility.cgal import calculators
from roadmap_stealth.visibility.planindex import plan_index

MAPS = os.path.join(os.path.dirname(__file__), "..", "roadmap_stealth", "maps")


def random_grid_plan(
    rng: np.random.Generator, h: int, w: int, blocked: float
) -> tuple[str, FloorPlan, np.ndarray]:
    """A random h x w grid plan (union of free unit cells) and its cell centres."""
    cells = random_grid(rng, h, w, blocked)
    grid = grid_plan(cells, name=f"random grid {w}x{h}")
    return grid.name, grid, cell_centres(cells)


def generated_plans(rng: np.random.Generator) -> list[tuple[str, FloorPlan, np.ndarray | None]]:
    _, grid, centres = random_grid_plan(rng, 15, 25, 0.25)
    room = box(0, 0, 40, 30)
    holes = []
    while len(holes) < 25:
        x, y = rng.uniform(1, 37, 2)
        hole = shapely.affinity.rotate(
            box(x, y, x + rng.uniform(0.5, 3), y + rng.uniform(0.3, 2)), float(rng.uniform(0, 180))
        )
        if room.buffer(-0.5).contains(hole) and all(hole.distance(o) > 0.1 for o in holes):
            holes.append(hole)
    slanted = FloorPlan(
        shapely.Polygon(room.exterior.coords, [h.exterior.coords for h in holes]),
        name="generated 25 rotated obstacles",
    )
    return [(grid.name, grid, centres), (slanted.name, slanted, None)]


def bundled_plans() -> list[tuple[str, FloorPlan, np.ndarray | None]]:
    try:
        from roadmap_stealth.loaders import load_plan
    except ImportError:
        return []
    out = []
    for path in sorted(glob.glob(os.path.join(MAPS, "*"))):
        try:
            plan = load_plan(path)
        except Exception as exc:  # report and go on with the other maps
            print(f"skip {os.path.basename(path)}: {exc}", file=sys.stderr)
            continue
        centres = None
        if plan.grid is not None:
            free = np.asarray(plan.grid, dtype=bool)
            r, c = np.nonzero(free)
            s = plan.cell_size
            centres = np.column_stack(
                [plan.origin[0] + (c + 0.5) * s, plan.origin[1] + (free.shape[0] - r - 0.5) * s]
            )
        out.append((os.path.basename(path), plan, centres))
    return out


def per_point(plan: FloorPlan, pts: np.ndarray, backend: str, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        visibility_polygons(plan, pts, backend=backend)
        best = min(best, time.perf_counter() - t)
    return best / len(pts)


def game_work(path: str, horizon: int, repeat: int) -> None:
    """Our visibility work for one default game against CGAL's polygons of its nodes."""
    import networkx as nx

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_real_maps import start_points

    from roadmap_stealth import build_roadmap, load_plan
    from roadmap_stealth.game.build import snap_point

    plan = load_plan(path)
    graph = build_roadmap(plan, "grid")
    pos = np.array([graph.nodes[v]["pos"] for v in range(graph.number_of_nodes())])
    starts = plan.from_file(start_points(plan, 0))
    nodes = [snap_point(plan, pos, tuple(p), np.inf, "start").node for p in starts]
    reach = sorted(nx.single_source_shortest_path_length(graph, nodes[0], cutoff=horizon))
    sighted = sorted(set(reach) | set(nx.single_source_shortest_path_length(
        graph, nodes[1], cutoff=horizon)))
    plan_index(plan)
    calculators(plan)
    ours, cgal = float("inf"), float("inf")
    for _ in range(repeat):
        t = time.process_time()
        visibility_polygons(plan, pos[reach])
        visibility_matrix(plan, pos[sighted])
        ours = min(ours, time.process_time() - t)
        t = time.process_time()
        visibility_polygons(plan, pos[sighted], backend="cgal")
        cgal = min(cgal, time.process_time() - t)
    print(f"{os.path.basename(path)}: {graph.number_of_nodes()} nodes, reach {len(reach)}, "
          f"sighted {len(sighted)}; ours (polygons + sight table) {ours:.2f} s CPU, CGAL "
          f"polygons of the sighted nodes {cgal:.2f} s CPU: ratio {ours / cgal:.2f} "
          f"(load {os.getloadavg()[0]:.1f})")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--game", default=None, metavar="PLAN")
    ap.add_argument("-T", type=int, default=6)
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--large", action="store_true", help="also 40x40 and 60x80 random grids")
    args = ap.parse_args()
    if args.game:
        game_work(args.game, args.T, args.repeat)
        return 0
    rng = np.random.default_rng(args.seed)
    plans = bundled_plans() + generated_plans(rng)
    if args.large:
        plans += [random_grid_plan(rng, 40, 40, 0.3), random_grid_plan(rng, 60, 80, 0.2)]
    print(
        f"{'map':34s} {'batch':>8s} {'n':>5s} {'verts':>6s} {'ours ms':>8s} {'cgal ms':>8s} "
        f"{'ratio':>6s}"
    )
    for name, plan, centres in plans:
        plan_index(plan)
        calculators(plan)  # one-off per-plan set-up on both sides
        batches = [("random", sample_free(plan, args.points, rng))]
        if centres is not None:
            batches.insert(0, ("centres", centres))
        verts = len(shapely.get_coordinates(plan.free))
        for label, pts in batches:
            ours, cgal = float("inf"), float("inf")
            for _ in range(args.repeat):  # alternate, keep the best of each
                ours = min(ours, per_point(plan, pts, "exact", 1))
                cgal = min(cgal, per_point(plan, pts, "cgal", 1))
            print(
                f"{name[:34]:34s} {label:>8s} {len(pts):5d} {verts:6d} {ours * 1e3:8.3f} "
                f"{cgal * 1e3:8.3f} {ours / cgal:6.2f}"
            )
        n = min(1000, len(batches[-1][1]))
        pts = batches[-1][1][:n]
        t = time.perf_counter()
        visibility_matrix(plan, pts)
        print(f"{'':34s} visibility_matrix of {n} points: {time.perf_counter() - t:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
