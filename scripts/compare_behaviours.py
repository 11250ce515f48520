"""Missions against guards with behaviours: planning against the behaviour vs against the
adversary (the paper's worst-case plan), in the same seeded missions.

    python scripts/compare_behaviours.py                     # every map (tens of minutes)
    python scripts/compare_behaviours.py --maps paper_25x15.txt --missions 5

For each bundled map (the office, the 100 m building, the paper's 25 x 15 grid; each on its
4-neighbour grid roadmap, unlimited ranges), one guard that walks at random, patrols, or patrols
alert (its route: four well-spread nodes from its start, as the ``patrol`` mission policy picks
them), and each seed 0..N-1: one mission planned against the behaviour (exact expectimax,
``minimax`` planner) and one planned against the adversary (minimax), both of ``--steps``
steps with horizon ``-H``.

Where the guard starts is fixed by a rule, not chosen per map (:func:`guard_start`): at ``2 H``
hops from the agent's start (agent and guard walking toward each other meet within one plan's
horizon), out of sight of the agent's start (the agent is not detected before it can react),
the lowest node id among such nodes; with none at ``2 H`` hops, the nearest hop distance beyond.
The penalty is fixed by a rule too (:func:`view_penalty`, unless ``-P`` is given): a detection
costs one typical view, the median area seen from a node of the roadmap, rounded.

Output: a Markdown table (pasted into docs/behaviours.md) of the mean value (with its standard
error), area, detections and the share of missions detected at least once, per plan, the
difference of the means with the standard error of the per-seed differences, and the load
average at the end of each map. Each plan's missions run on one game built once
(:func:`~roadmap_stealth.online.simulate_missions`, the very missions of their seeds).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics

import networkx as nx

from roadmap_stealth.game import build_game
from roadmap_stealth.game.behaviours import Patrol, RandomWalk
from roadmap_stealth.guards import patrol_route
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate_missions
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.visibility import sees, visibility_polygon

#: map -> the agent's start
AGENT_STARTS = {
    "office.geojson": (2.0, 2.0),
    "building_100m.geojson": (3.0, 25.0),
    "paper_25x15.txt": (10.5, 6.5),
}


def guard_start(plan, graph: nx.Graph, agent_node, horizon: int):
    """The rule's guard start (a node label): the lowest node id at ``2 * horizon`` hops from
    ``agent_node`` that does not see it; none there, the nearest hop distance beyond."""
    hops = nx.single_source_shortest_path_length(graph, agent_node)
    at = graph.nodes[agent_node]["pos"]
    for distance in range(2 * horizon, max(hops.values()) + 1):
        ring = sorted(v for v, d in hops.items() if d == distance)
        hidden = [v for v in ring if not sees(plan, graph.nodes[v]["pos"], at)]
        if hidden:
            return hidden[0]
    raise SystemExit(f"no node out of sight of the agent's start {at}")


def view_penalty(plan, graph: nx.Graph) -> float:
    """The rule's penalty: the median area of the visibility polygons of the roadmap's nodes,
    rounded to a whole number (a detection costs one typical view, on any map's scale)."""
    areas = [visibility_polygon(plan, graph.nodes[v]["pos"]).area for v in graph]
    return float(round(statistics.median(areas)))


def behaviours(plan, graph, agent, guard, penalty: float) -> dict[str, object]:
    """The three behaviours of the comparison, the patrol's route as node labels."""
    game = build_game(plan, graph, agent, guard, 1, penalty)
    route = tuple(game.node_ids[v] for v in patrol_route(game, None, plan, None))
    return {"random": RandomWalk(), "patrol": Patrol(route),
            "alert patrol": Patrol(route, alert=True)}


def standard_error(values: list[float]) -> float:
    return statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else 0.0


def summary(runs) -> tuple[float, float, float, float, float]:
    """Mean value, its standard error, mean area, mean detections, share detected once."""
    values = [m.value for m in runs]
    return (statistics.fmean(values), standard_error(values),
            statistics.fmean(m.area for m in runs),
            statistics.fmean(m.detections for m in runs),
            sum(m.detections > 0 for m in runs) / len(runs))


def compare_map(name: str, args: argparse.Namespace) -> list[str]:
    plan = load_plan(bundled_map(name))
    graph = build_roadmap(plan, "grid")
    penalty = view_penalty(plan, graph) if args.penalty is None else args.penalty
    agent_game = build_game(plan, graph, AGENT_STARTS[name], AGENT_STARTS[name], 1, penalty)
    agent = agent_game.node_ids[agent_game.agent_start]
    guard = guard_start(plan, graph, agent, args.horizon)
    print(f"<!-- {name}: agent node {agent} at {graph.nodes[agent]['pos']}, guard node {guard} "
          f"at {graph.nodes[guard]['pos']}, P = {penalty:g} -->", flush=True)
    rows = []
    for label, behaviour in behaviours(plan, graph, agent, guard, penalty).items():
        batches = [simulate_missions(plan, graph, MissionSpec(
            agent, guard, args.steps, args.horizon, penalty, planner="minimax",
            behaviours=behaviour, plan_against=against, seed=0), args.missions).missions
            for against in ("behaviour", "adversary")]
        (vb, eb, ab, db, sb), (va, ea, aa, da, sa) = (summary(runs) for runs in batches)
        # the plans meet the same seeds: the difference's error, mission by mission
        paired = standard_error([b.value - a.value for b, a in zip(*batches, strict=True)])
        rows.append(f"| {name} ({graph.number_of_nodes()} nodes, P = {penalty:g}) | {label} | "
                    f"{vb:.2f} ± {eb:.2f} | {ab:.2f} | {db:.2f} | {sb:.0%} | "
                    f"{va:.2f} ± {ea:.2f} | {aa:.2f} | {da:.2f} | {sa:.0%} | "
                    f"{vb - va:+.2f} ± {paired:.2f} |")
        print(rows[-1], flush=True)
    print(f"<!-- {name}: load {os.getloadavg()[0]:.1f} -->", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--maps", nargs="+", default=list(AGENT_STARTS),
                        choices=list(AGENT_STARTS))
    parser.add_argument("--missions", type=int, default=20)
    parser.add_argument("--steps", type=int, default=12)
    parser.add_argument("-H", "--horizon", type=int, default=4)
    parser.add_argument("-P", "--penalty", type=float, default=None,
                        help="the penalty on every map (default: each map's median view area)")
    args = parser.parse_args()
    print(f"{args.missions} missions per row, {args.steps} steps, H = {args.horizon}; "
          "means over the missions (value ± its standard error)\n")
    print("| map | guard | value (vs behaviour) | area | detections | detected | "
          "value (vs adversary) | area | detections | detected | difference (per-seed SE) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.maps:
        compare_map(name, args)


if __name__ == "__main__":
    main()
