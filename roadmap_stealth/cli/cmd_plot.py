"""``roadmap-stealth plot``: a picture of a floor plan, optionally with a roadmap graph and the
visibility polygons of some viewpoints."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from ..errors import InputError
from .cmd_visibility import add_viewpoint_arguments, viewpoints
from .common import add_map_argument, check_outputs, is_page, load_map
from .graph_options import add_graph_arguments, graph_from_args

#: Colours cycled through for the viewpoints' visibility polygons.
VIEW_COLORS = ("tab:orange", "tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:pink")

#: Highest resolution accepted: a figure is at most 28 inches wide, so 28 * 1200 pixels.
MAX_DPI = 1200


def _dpi(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= MAX_DPI:
        raise argparse.ArgumentTypeError(f"expected 1 to {MAX_DPI} dots per inch, got {value}")
    return value


def check_image_suffix(output: str, option: str = "-o") -> None:
    """Refuse, before any work, an output name whose suffix matplotlib cannot write."""
    from matplotlib.backend_bases import FigureCanvasBase

    suffix = Path(output).suffix.lower().lstrip(".")
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise InputError(
            f"cannot write a picture as {suffix or '(no suffix)'!r}; use one of "
            f"{', '.join(sorted(formats))}", option)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "plot",
        help="draw a floor plan (with a roadmap graph and visibility polygons if asked)",
        description="Draw MAP: walls dark, free space light; --graph overlays a roadmap, --at "
        "draws each viewpoint's visibility polygon translucently.",
    )
    add_map_argument(parser)
    add_viewpoint_arguments(parser)
    add_graph_arguments(parser, default=None)
    parser.add_argument("-o", "--output", metavar="FILE.png",
                        help="image to write; format from the suffix (default: MAP's name "
                        ".png); FILE.html: an interactive page (roadmap on/off, the viewpoints "
                        "one by one)")
    parser.add_argument("--dpi", type=_dpi, default=120,
                        help=f"resolution, 1 to {MAX_DPI} (default 120)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..plotting import new_figure, plot_plan, plot_points, plot_polygons, save_figure

    output = args.output if args.output is not None else f"{Path(args.map).stem}.png"
    if not is_page(output):
        check_image_suffix(output)
    check_outputs(output)
    plan = load_map(args)
    points = viewpoints(plan, args)
    graph = None
    if args.graph:
        from ..roadmaps.checks import RoadmapWarning

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RoadmapWarning)
            graph = graph_from_args(plan, args, extra_points=tuple(points))
        for warning in caught:
            print(f"roadmap-stealth: note: {warning.message}", file=sys.stderr)
    if is_page(output):
        return _write_page(args, plan, graph, points, output)
    fig, axes = new_figure(plan)
    ax = axes[0, 0]
    plot_plan(ax, plan)
    if graph is not None:
        from ..plotting.graphs import plot_graph

        plot_graph(ax, graph, label=f"{graph.graph.get('method', 'graph')} roadmap")
    if points:
        from ..visibility import visibility_polygons

        polygons = visibility_polygons(plan, points, range=args.range, backend=args.backend)
        colors = [VIEW_COLORS[k % len(VIEW_COLORS)] for k in range(len(points))]
        plot_polygons(ax, polygons, color=colors)
        plot_points(ax, points, labels=[str(k + 1) for k in range(len(points))])
    save_figure(fig, output, dpi=args.dpi)
    parts = [f"plan {plan.name or args.map}"]
    if graph is not None:
        parts.append(f"{graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges")
    if points:
        parts.append(f"{len(points)} visibility polygon(s)")
    print(f"wrote {output} ({'; '.join(parts)})")
    return 0


def _write_page(args: argparse.Namespace, plan, graph, points, output: str) -> int:
    from ..viewer import plan_scene, write_page
    from ..visibility import visibility_polygons

    polygons = (visibility_polygons(plan, points, range=args.range, backend=args.backend)
                if points else [])
    write_page(output, plan_scene(plan, graph, points, polygons))
    print(f"wrote {output} (interactive page)")
    return 0
