"""The overlay with GEOS's face test against the star polygons' (game/membership.py).

    python scripts/bench_face_assignment.py [PLAN] [--agent X,Y] [-T 6] [--repeat 1]

Builds the default game's inputs as ``solve PLAN --agent X,Y -T T`` does (the default grid
roadmap, the visibility polygons of the nodes the agent reaches within T moves), then overlays
them with :func:`~roadmap_stealth.game.regions.build_arrangement` without and with the nodes as
centres, and prints each one's CPU time (process time: what the machine's load does not
stretch), the load, and whether the two arrangements are the same bit for bit. Default: the
nav2 depot from (5, 8).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

import networkx as nx
import numpy as np

from roadmap_stealth import build_roadmap, load_plan, visibility
from roadmap_stealth.game import regions
from roadmap_stealth.game.build import snap_point

ROOT = Path(__file__).resolve().parent.parent
DEPOT = ROOT / "tests" / "data" / "real" / "ros" / "nav2_depot" / "depot.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", nargs="?", type=Path, default=DEPOT)
    parser.add_argument("--agent", default="5,8")
    parser.add_argument("-T", type=int, default=6)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    plan = load_plan(args.plan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the coarse default grid's note
        graph = build_roadmap(plan, "grid")
    pos = np.array([graph.nodes[v]["pos"] for v in range(graph.number_of_nodes())], dtype=float)
    agent = tuple(float(c) for c in args.agent.split(","))
    start = snap_point(plan, pos, agent, np.inf, "agent").node
    reach = sorted(nx.single_source_shortest_path_length(graph, start, cutoff=args.T))
    points = [tuple(pos[v]) for v in reach]
    polys = visibility.visibility_polygons(plan, points)
    walls = plan.sight_space.boundary
    print(f"{args.plan.name}: {len(polys)} polygons (T = {args.T}), load "
          f"{os.getloadavg()[0]:.2f}")
    results = {}
    for label, centres in (("GEOS contains_xy", None), ("star polygons", points)):
        for _ in range(args.repeat):
            started = time.process_time()
            results[label] = regions.build_arrangement(polys, walls=walls, centres=centres)
            print(f"  {label:18s} overlay CPU {time.process_time() - started:6.2f} s")
    one, other = results.values()
    same = (one.node_bits == other.node_bits
            and np.array_equal(np.asarray(one.region_areas), np.asarray(other.region_areas)))
    print(f"  {one.n_regions} regions; the same bit for bit: {same}")


if __name__ == "__main__":
    main()
