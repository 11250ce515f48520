"""Exact expected values against guards with behaviours on the bundled 25 x 15 grid.

    python scripts/bench_behaviours.py                  # every part (minutes)
    python scripts/bench_behaviours.py --part t8        # one random guard, T = 8
    python scripts/bench_behaviours.py --part largest --limit 60

Instance: ``paper_25x15.txt``, 4-neighbour grid roadmap with staying, unlimited ranges, P = 3,
agent at (10.5, 6.5), guard 1 at (14.5, 6.5) (the solver benchmark's starts), guard 2 at
(3.5, 3.5). Parts:

* ``t8``: one random guard, T = 8: build and solve seconds (wall and CPU), nodes, the expected
  value, area, detections and detection probability; the same game with the guard an adversary
  beside it;
* ``rules``: the T = 7 game with every rule and with each rule left out (nodes, seconds);
* ``largest``: seconds against T for one behaving guard (random; an alert patrol) and two
  (random + alert patrol; two random walkers, interchangeable), until a T takes longer than
  ``--limit`` seconds (a stopped T shows its proven interval), with the load average after
  each.

Output: Markdown tables on stdout (pasted into docs/behaviours.md). Note the load beside every
figure: the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import time

from roadmap_stealth.game import build_game
from roadmap_stealth.game.behaviours import Adversary, Patrol, RandomWalk, with_behaviours
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.search.expectimax import RULES

AGENT, GUARD_1, GUARD_2 = (10.5, 6.5), (14.5, 6.5), (3.5, 3.5)
#: guard 1's patrol: along the corridor to the west end and back (points snapped to nodes)
ROUTE_1 = ((14.5, 6.5), (3.5, 6.5))
ROUTE_2 = ((3.5, 3.5), (20.5, 3.5))


def load() -> float:
    return os.getloadavg()[0]


def team(plan, graph, horizon: int, penalty: float, kinds: list[str]):
    """The game against ``len(kinds)`` guards: random, patrol (alert) or adversary."""
    starts = [GUARD_1, GUARD_2][:len(kinds)]
    game = build_game(plan, graph, agent=AGENT, guard=starts if len(starts) > 1 else starts[0],
                      horizon=horizon, penalty=penalty)
    behaviours = []
    for i, kind in enumerate(kinds):
        if kind == "random":
            behaviours.append(RandomWalk())
        elif kind == "patrol":
            route = [node_at(game, p) for p in (ROUTE_1, ROUTE_2)[i]]
            behaviours.append(Patrol(route, alert=True))
        else:
            behaviours.append(Adversary())
    return with_behaviours(game, behaviours)


def node_at(game, point) -> int:
    return min(range(game.n), key=lambda v: (game.positions[v][0] - point[0]) ** 2
               + (game.positions[v][1] - point[1]) ** 2)


def timed(game, **options):
    c0, t0 = time.process_time(), time.perf_counter()
    result = solve(game, "expectimax", **options)
    return result, time.perf_counter() - t0, time.process_time() - c0


def part_t8(plan, graph, args) -> None:
    print(f"## One random guard, T = 8, P = {args.penalty:g}\n")
    print("| guard | build s | solve s (wall / CPU) | nodes | value | E[area] | E[detections] "
          "| P[detected] | load |\n|---|---|---|---|---|---|---|---|---|")
    for kind in ("random", "adversary"):
        t0 = time.perf_counter()
        game = team(plan, graph, 8, args.penalty, [kind])
        built = time.perf_counter() - t0
        if kind == "adversary":
            t0, c0 = time.perf_counter(), time.process_time()
            result = solve(build_game(plan, graph, agent=AGENT, guard=GUARD_1, horizon=8,
                                      penalty=args.penalty), "minimax")
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        else:
            result, wall, cpu = timed(game)
        s = result.stats
        print(f"| {kind} | {built:.2f} | {wall:.2f} / {cpu:.2f} | {result.nodes} | "
              f"{result.value:.4f} | {s.get('expected_area', result.area):.4f} | "
              f"{s.get('expected_detections', result.detections):.4f} | "
              f"{s.get('detection_probability', float(result.detections > 0)):.4f} | "
              f"{load():.1f} |")
    print()


def part_rules(plan, graph, args) -> None:
    game = team(plan, graph, 7, args.penalty, ["random"])
    timed(game)  # once untimed: the game's shared tables (reward caches, bounds) are made here
    print(f"## Rules, one random guard, T = 7, P = {args.penalty:g}\n")
    print("| rules | nodes | seconds (wall / CPU) | load |\n|---|---|---|---|")
    for label, prune in [("all", RULES)] + [(f"all but {r}", tuple(x for x in RULES if x != r))
                                           for r in RULES]:
        result, wall, cpu = timed(game, prune=prune, max_seconds=args.limit)
        mark = "" if result.optimal else " (stopped)"
        print(f"| {label} | {result.nodes}{mark} | {wall:.2f} / {cpu:.2f} | {load():.1f} |")
    print()


def part_largest(plan, graph, args) -> None:
    print(f"## Seconds against T (limit {args.limit:g} s), P = {args.penalty:g}\n")
    print("| guards | T | seconds (wall / CPU) | nodes | value | load |\n|---|---|---|---|---|---|")
    for kinds in (["random"], ["patrol"], ["random", "patrol"], ["random", "random"]):
        for T in range(2, 30):
            game = team(plan, graph, T, args.penalty, kinds)
            result, wall, cpu = timed(game, max_seconds=args.limit)
            value = (f"{result.value:.4f}" if result.optimal else
                     f"stopped: [{result.value_lower:.4f}, {result.value_upper:.4f}]")
            print(f"| {' + '.join(kinds)} | {T} | {wall:.2f} / {cpu:.2f} | {result.nodes} | "
                  f"{value} | {load():.1f} |", flush=True)
            if not result.optimal:
                break
    print()


PARTS = {"t8": part_t8, "rules": part_rules, "largest": part_largest}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=sorted(PARTS), action="append")
    parser.add_argument("--penalty", type=float, default=3.0)
    parser.add_argument("--limit", type=float, default=60.0,
                        help="seconds per solve in the largest-T part (default 60)")
    args = parser.parse_args()
    plan = load_plan(bundled_map("paper_25x15.txt"))
    graph = build_roadmap(plan, "grid")
    for name in args.part or list(PARTS):
        PARTS[name](plan, graph, args)


if __name__ == "__main__":
    main()
