"""``roadmap-stealth demo``: a first picture with no arguments at all.

Loads the bundled office plan, computes the visibility polygons of a few viewpoints, draws them
with the plan's grid roadmap and writes ``demo.png``. The body is :func:`run_demo`, so the demo
can grow (a solved game on top) without touching the command line.
"""

from __future__ import annotations

import argparse

#: Viewpoints of the demo (metres in the office plan): a room, the corridor, another room.
DEMO_POINTS = ((2.0, 2.0), (12.0, 10.0), (25.0, 15.0))


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="draw the bundled office plan with a few visibility polygons (no input needed)",
        description="Load the bundled office plan, compute visibility at a few points and write "
        "a picture.",
    )
    parser.add_argument("-o", "--output", default="demo.png", metavar="FILE.png",
                        help="image to write (default demo.png)")
    parser.set_defaults(func=run)


def run_demo(output: str = "demo.png") -> dict:
    """Build the demo picture; returns what was computed (plan, points, areas, output)."""
    from ..loaders import bundled_map, load_plan
    from ..plotting import new_figure, plot_plan, plot_points, plot_polygons, save_figure
    from ..plotting.graphs import plot_graph
    from ..roadmaps import grid_graph
    from ..visibility import visibility_polygons

    plan = load_plan(bundled_map("office.geojson"))
    polygons = visibility_polygons(plan, DEMO_POINTS)
    graph = grid_graph(plan)
    fig, axes = new_figure(plan)
    ax = axes[0, 0]
    plot_plan(ax, plan, title="office: visibility from three viewpoints")
    plot_graph(ax, graph, color="0.6", edge_width=0.3, alpha=0.6)
    plot_polygons(ax, polygons, color=["tab:orange", "tab:blue", "tab:green"])
    plot_points(ax, DEMO_POINTS, labels=["1", "2", "3"])
    save_figure(fig, output)
    return {
        "plan": plan.name, "plan_area": plan.area, "points": list(DEMO_POINTS),
        "areas": [float(p.area) for p in polygons], "graph_nodes": graph.number_of_nodes(),
        "output": output,
    }


def run(args: argparse.Namespace) -> int:
    summary = run_demo(args.output)
    print(f"loaded the bundled plan '{summary['plan']}' ({summary['plan_area']:g} m^2, "
          f"{summary['graph_nodes']}-node grid roadmap)")
    for k, ((x, y), area) in enumerate(zip(summary["points"], summary["areas"], strict=True), 1):
        print(f"viewpoint {k} at ({x:g}, {y:g}) sees {area:.2f} m^2 "
              f"({area / summary['plan_area']:.1%} of the plan)")
    print(f"wrote {summary['output']}")
    return 0
