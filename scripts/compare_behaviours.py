"""Missions against guards with behaviours: planning against the behaviour vs against the
adversary (the paper's worst-case plan), in the same seeded missions.

    python scripts/compare_behaviours.py                     # every map (minutes)
    python scripts/compare_behaviours.py --maps paper_25x15.txt --missions 5

For each bundled map (the office, the 100 m building, the paper's 25 x 15 grid; each on its
4-neighbour grid roadmap), one guard that walks at random, patrols, or patrols alert (its route:
four well-spread nodes from its start, as the ``patrol`` mission policy picks them), and each
seed 0..N-1: one mission planned against the behaviour (exact expectimax, ``minimax``
planner) and one planned against the adversary (minimax), both of ``--steps`` steps with
horizon ``-H`` and penalty ``-P``. Output: a Markdown table of the mean value, area and
detections (pasted into docs/behaviours.md), with the load average at the end of each map.
"""

from __future__ import annotations

import argparse
import os
import statistics

from roadmap_stealth.game import build_game
from roadmap_stealth.game.behaviours import Patrol, RandomWalk
from roadmap_stealth.guards import patrol_route
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.roadmaps import build_roadmap

#: map -> (agent start, guard start)
STARTS = {
    "office.geojson": ((2.0, 2.0), (25.0, 15.0)),
    "building_100m.geojson": ((3.0, 25.0), (97.0, 25.0)),
    "paper_25x15.txt": ((10.5, 6.5), (14.5, 6.5)),
}


def behaviours(plan, graph, agent, guard, penalty: float) -> dict[str, object]:
    """The three behaviours of the comparison, the patrol's route as node labels."""
    game = build_game(plan, graph, agent, guard, 1, penalty)
    route = tuple(game.node_ids[v] for v in patrol_route(game, None, plan, None))
    return {"random": RandomWalk(), "patrol": Patrol(route),
            "alert patrol": Patrol(route, alert=True)}


def compare_map(name: str, args: argparse.Namespace) -> list[str]:
    plan = load_plan(bundled_map(name))
    graph = build_roadmap(plan, "grid")
    agent, guard = STARTS[name]
    rows = []
    for label, behaviour in behaviours(plan, graph, agent, guard, args.penalty).items():
        cells = []
        for against in ("behaviour", "adversary"):
            runs = [simulate(plan, graph, MissionSpec(
                agent, guard, args.steps, args.horizon, args.penalty, planner="minimax",
                behaviours=behaviour, plan_against=against, seed=seed))
                for seed in range(args.missions)]
            cells.append((statistics.fmean(m.value for m in runs),
                          statistics.fmean(m.area for m in runs),
                          statistics.fmean(m.detections for m in runs)))
        (vb, ab, db), (va, aa, da) = cells
        rows.append(f"| {name} ({graph.number_of_nodes()} nodes) | {label} | {vb:.2f} | "
                    f"{ab:.2f} | {db:.2f} | {va:.2f} | {aa:.2f} | {da:.2f} |")
        print(rows[-1], flush=True)
    print(f"<!-- {name}: load {os.getloadavg()[0]:.1f} -->", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--maps", nargs="+", default=list(STARTS), choices=list(STARTS))
    parser.add_argument("--missions", type=int, default=20)
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("-H", "--horizon", type=int, default=3)
    parser.add_argument("-P", "--penalty", type=float, default=5.0)
    args = parser.parse_args()
    print(f"{args.missions} missions per row, {args.steps} steps, H = {args.horizon}, "
          f"P = {args.penalty:g}; means over the missions\n")
    print("| map | guard | value (vs behaviour) | area | detections | value (vs adversary) "
          "| area | detections |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.maps:
        compare_map(name, args)


if __name__ == "__main__":
    main()
