"""``roadmap-stealth demo``: the main job on a bundled map, with no arguments at all.

Solves the paper's setting exactly (the bundled 25 x 15 grid, horizon T = 10, penalty P = 3, the
agent starting mid-map and the guard in the south-west), prints the answer and writes a picture of
the plan, both players' paths and the region the agent saw. The body is :func:`run_demo`.
"""

from __future__ import annotations

import argparse
import time

from .cmd_plot import check_image_suffix
from .common import check_outputs

#: The demo instance: bundled map, agent and guard starts (cell centres), horizon and penalty.
DEMO_MAP = "paper_25x15.txt"
DEMO_AGENT = (12.5, 8.5)
DEMO_GUARD = (3.5, 3.5)
DEMO_HORIZON = 10
DEMO_PENALTY = 3.0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="solve a bundled instance (25 x 15 grid, T=10, P=3) and draw it (no input needed)",
        description="Solve the stealth game exactly on the bundled 25 x 15 grid with T = 10 and "
        "P = 3, print the value and paths, and write a picture.",
    )
    parser.add_argument("-o", "--output", default="demo.png", metavar="FILE.png",
                        help="image to write (default demo.png)")
    parser.set_defaults(func=run)


def run_demo(output: str = "demo.png") -> dict:
    """Solve the demo instance and write its picture; returns the plan, game, result and times."""
    from ..game import build_game
    from ..loaders import bundled_map, load_plan
    from ..plotting.solutions import plot_solution
    from ..roadmaps import grid_graph
    from ..search import solve

    started = time.perf_counter()
    plan = load_plan(bundled_map(DEMO_MAP))
    graph = grid_graph(plan)
    game = build_game(plan, graph, agent=DEMO_AGENT, guard=DEMO_GUARD, horizon=DEMO_HORIZON,
                      penalty=DEMO_PENALTY)
    result = solve(game, "minimax")
    if result.interrupted:  # Ctrl-C: the solver stopped early; the demo writes nothing
        raise KeyboardInterrupt
    plot_solution(plan, game, result, output)
    return {"plan": plan, "graph": graph, "game": game, "result": result, "output": output,
            "seconds": time.perf_counter() - started}


def run(args: argparse.Namespace) -> int:
    check_image_suffix(args.output)
    check_outputs(args.output)
    summary = run_demo(args.output)
    plan, result = summary["plan"], summary["result"]
    print(f"bundled plan '{plan.name}' ({plan.area:g} m^2 free, "
          f"{summary['graph'].number_of_nodes()} grid nodes); agent at {DEMO_AGENT}, guard at "
          f"{DEMO_GUARD}, T={DEMO_HORIZON}, P={DEMO_PENALTY:g}")
    status = "optimal" if result.optimal else "not proven optimal"
    print(f"value {result.value:.4f} ({status}): area seen {result.area:.4f} m^2, "
          f"{result.detections} detection(s); {result.nodes} nodes in {summary['seconds']:.2f} s")
    print("agent path: " + " ".join(f"({x:g},{y:g})" for x, y in result.agent_positions))
    print("guard path: " + " ".join(f"({x:g},{y:g})" for x, y in result.guard_positions))
    print(f"wrote {summary['output']}")
    return 0
