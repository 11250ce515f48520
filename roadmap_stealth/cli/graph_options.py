"""The ``--graph`` option family shared by ``plot``, ``graph``, ``solve`` and ``simulate``."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from .common import note, parameters_named, positive_float

if TYPE_CHECKING:
    import networkx as nx

    from ..floorplan import FloorPlan


def add_graph_arguments(parser: argparse.ArgumentParser, default: str | None = "grid") -> None:
    group = parser.add_argument_group("roadmap graph")
    group.add_argument(
        "--graph",
        default=default,
        metavar="grid|prm|medial-axis|FILE.json",
        help="discretisation method, or a node-link JSON graph file with 'pos' on each node"
        + (f" (default: {default})" if default else ""),
    )
    group.add_argument(
        "--cell", type=positive_float, default=None,
        help="grid: cell size for rasterising a non-grid plan (default: the plan's own grid if "
        "the game can hold its cells, else 1/40 of the longer side)",
    )
    group.add_argument("--samples", type=int, default=500, help="prm: milestones (default 500)")
    group.add_argument(
        "--connect", choices=["knn", "radius"], default="knn",
        help="prm: connect k nearest neighbours or all within --radius (default knn)",
    )
    group.add_argument("--k", type=int, default=10, help="prm: neighbours for knn (default 10)")
    group.add_argument(
        "--radius", type=positive_float, default=None,
        help="prm: connection radius (needs --connect radius; default: PRM*'s radius)",
    )
    group.add_argument(
        "--step", type=positive_float, default=None,
        help="medial-axis: target edge length (default: chosen from the plan's size)",
    )
    group.add_argument(
        "--graph-seed", type=int, default=0, help="prm: random seed for sampling (default 0)"
    )


def graph_from_args(
    plan: FloorPlan, args: argparse.Namespace, extra_points: tuple = ()
) -> nx.Graph:
    """Build or load the graph the options describe. ``extra_points`` are added as milestones
    where the method supports it (prm)."""
    from .. import graphio
    from ..roadmaps import build_roadmap

    choice = args.graph
    if choice.endswith(".json") or Path(choice).suffix:
        return graphio.read_graph(choice, plan=plan)
    if choice == "grid":
        from ..roadmaps.checks import RoadmapWarning
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RoadmapWarning)
            graph = build_roadmap(plan, "grid", cell=args.cell)
        for warning in caught:
            note(str(warning.message))
        return graph
    if choice == "prm":
        with parameters_named(seed="graph_seed"):
            return build_roadmap(
                plan, "prm", samples=args.samples, seed=args.graph_seed, connect=args.connect,
                k=args.k, radius=args.radius, extra_points=extra_points,
            )
    return build_roadmap(plan, choice, step=args.step) if choice == "medial-axis" else \
        build_roadmap(plan, choice)
