"""``roadmap-stealth graph``: discretise a floor plan into a roadmap graph file.

Builds a grid, PRM or medial-axis roadmap (or reads the user's own graph file), checks it exactly
against the plan, and writes node-link JSON. Warnings from the builder (dropped samples) become
one ``note:`` line each on stderr.
"""

from __future__ import annotations

import argparse
import warnings

from ..config import ROADMAP_METHODS
from ..errors import InputError
from .common import (
    add_map_argument,
    check_outputs,
    load_map,
    note,
    parameters_named,
    parse_point,
    positive_float,
    print_json,
)
from .graph_options import add_graph_arguments, graph_from_args

#: Default of --spur-length: the medial-axis builder's own ``prune`` default.
SPUR_LENGTH = 1.5


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "graph",
        help="discretise a floor plan into a roadmap graph (grid, prm, medial-axis)",
        description="Build a roadmap of MAP, check every node and edge exactly against the free "
        "space, and write it as node-link JSON.",
    )
    add_map_argument(parser)
    parser.add_argument(
        "--method", choices=sorted(ROADMAP_METHODS), default=None,
        help="discretisation (default: --graph's value, else grid)",
    )
    add_graph_arguments(parser, default=None)
    extra = parser.add_argument_group("prm and medial-axis extras")
    extra.add_argument(
        "--point", dest="points", type=parse_point, action="append", default=[], metavar="X,Y",
        help="prm: add X,Y as a milestone (agent or guard start, a goal); repeatable",
    )
    extra.add_argument(
        "--axis", type=float, default=0.3,
        help="prm: fraction of milestones drawn on the medial axis, so doors get some "
        "(default 0.3)",
    )
    extra.add_argument(
        "--bridge", type=int, default=30,
        help="prm: join leftover components by trying each milestone's N nearest milestones in "
        "other components (default 30; 0: off)",
    )
    extra.add_argument(
        "--spacing", type=positive_float, default=None,
        help="medial-axis: wall sampling distance (default: --step / 4)",
    )
    extra.add_argument(
        "--spur-length", type=float, default=None, metavar="F",
        help="medial-axis: drop dead-end branches up to F times their junction's clearance "
        f"(default {SPUR_LENGTH}; 0 keeps all)",
    )
    # the old spelling (solve's --prune names pruning rules): still read, with a note
    extra.add_argument("--prune", dest="old_prune", type=float, default=None,
                       help=argparse.SUPPRESS)
    parser.add_argument("-o", "--output", metavar="FILE.json", help="write the graph here")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..roadmaps import checks  # here, not at the top: --help need not load the geometry

    method = _method(args)
    check_outputs(args.output)
    plan = load_map(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", checks.RoadmapWarning)
        graph = _build(plan, method, args)
    for warning in caught:
        note(str(warning.message))
    # a grid of a plan with separate parts is legitimately disconnected (every free cell is a
    # node); PRM and medial axis promise one connected roadmap
    checks.check_roadmap(plan, graph, connected=method in ("prm", "medial-axis"))
    if args.output:
        from .. import graphio

        graphio.write_graph(graph, args.output)
    summary = graph_summary(graph)
    summary["output"] = args.output
    if args.json:
        print_json(summary)
    else:
        where = f" -> {args.output}" if args.output else ""
        print(f"{summary['method']}: {summary['nodes']} nodes, {summary['edges']} edges{where}")
    return 0


def _method(args: argparse.Namespace) -> str:
    """--method, or --graph (a method name or a graph file), else grid."""
    if args.method and args.graph and args.method != args.graph:
        from ..errors import InputError

        raise InputError(
            f"--method {args.method} and --graph {args.graph} disagree; give one", "--method"
        )
    return args.method or args.graph or "grid"


def _build(plan, method: str, args: argparse.Namespace):
    from ..roadmaps import build_roadmap

    if method == "prm":
        with parameters_named(seed="graph_seed"):
            return build_roadmap(
                plan, "prm", samples=args.samples, seed=args.graph_seed, connect=args.connect,
                k=args.k, radius=args.radius, extra_points=args.points, axis=args.axis,
                bridge=args.bridge,
            )
    if method == "medial-axis":
        spur_length = _spur_length(args)
        with parameters_named(prune="spur_length"):
            return build_roadmap(
                plan, "medial-axis", step=args.step, spacing=args.spacing, prune=spur_length
            )
    args.graph = method
    return graph_from_args(plan, args)


def _spur_length(args: argparse.Namespace) -> float:
    """--spur-length, or the deprecated --prune spelling of it (with a note)."""
    if args.old_prune is not None:
        if args.spur_length is not None:
            raise InputError("give --spur-length only (--prune is its old name)", "--prune")
        note("graph --prune is deprecated: it is now --spur-length (solve's --prune names "
             "pruning rules)")
        return args.old_prune
    return SPUR_LENGTH if args.spur_length is None else args.spur_length


def graph_summary(graph) -> dict:
    """Nodes, edges, method and mean edge length of a roadmap."""
    import numpy as np

    from ..roadmaps import checks

    pos = checks.positions(graph)
    edges = checks.edge_array(graph)
    lengths = np.hypot(*(pos[edges[:, 0]] - pos[edges[:, 1]]).T) if len(edges) else np.zeros(0)
    return {
        "method": graph.graph.get("method", "file"),
        "nodes": graph.number_of_nodes(),
        "edges": graph.number_of_edges(),
        "mean_edge_length": float(lengths.mean()) if len(lengths) else 0.0,
        "dropped": int(graph.graph.get("dropped", 0)),
    }
