"""Speed and tree-size benchmark of the exact solvers on the bundled 25 x 15 grid.

    python scripts/bench_solvers.py            # everything (several minutes)
    python scripts/bench_solvers.py --part t10 # only the T = 10, P = 3 headline run

Instance: ``paper_25x15.txt``, 4-neighbour grid roadmap with staying, unlimited ranges, P = 3,
agent at (10.5, 6.5) on the central corridor (a cell with 4 free neighbours), guard at
(14.5, 6.5), four cells east in the same corridor (override with
--agent/--guard). Parts:
* ``t10``: build the game and solve T = 10 exactly; seconds (build, solve) and peak memory;
* ``table``: nodes generated for T = 3..7 (brute force by counting; alpha-beta and minimax over
  30 seeded random child orders: max / median / min), next to the paper's Table I;
* ``ablation``: nodes and seconds with every rule, and with each rule left out (T = 8);
* ``time``: minimax seconds (wall and CPU) vs T until one T takes longer than ``--limit``
  (a minute; of CPU time with ``--cpu-budget``), with the load average after each; a stopped T
  shows its proven interval.
Output: Markdown tables on stdout (paste into docs/solvers.md).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time

from roadmap_stealth.game import build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import RULES, Termination, bruteforce_nodes, solve, solver_class

PAPER_TABLE = {  # the paper's Table I: brute force; alpha-beta max/median/min; all pruning
    3: ("625", "403 / 206 / 104", "388 / 105 / 78"),
    4: ("1.56E4", "3844 / 2822 / 1444", "1389 / 639 / 563"),
    5: ("3.90E5", "7.08E4 / 1.80E4 / 7860", "3.3E4 / 4064 / 3016"),
    6: ("9.76E6", "1.70E6 / 2.46E5 / 1.86E5", "4.81E5 / 3.74E4 / 2.94E4"),
    7: ("3.05E8 (worst)", "-", "best 2.45E5"),
}


def build(plan, graph, args, horizon):
    return build_game(plan, graph, agent=args.agent, guard=args.guard, horizon=horizon,
                      penalty=args.penalty)


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def part_t10(plan, graph, args) -> None:
    t0 = time.perf_counter()
    game = build(plan, graph, args, args.horizon)
    t1 = time.perf_counter()
    result = solve(game, "minimax")
    t2 = time.perf_counter()
    print(f"## T = {args.horizon}, P = {args.penalty:g}, agent {args.agent}, guard {args.guard}\n")
    print("| stage | seconds |\n|---|---|")
    print(f"| build game (visibility, arrangement of {game.arrangement.n_regions} regions) "
          f"| {t1 - t0:.2f} |")
    print(f"| solve (minimax, all rules, incl. policy) | {t2 - t1:.2f} |")
    print(f"| total | {t2 - t0:.2f} |\n")
    print(f"value {result.value:.6f}, optimal {result.optimal}, nodes {result.nodes}, "
          f"area {result.area:.4f}, detections {result.detections}, "
          f"peak RSS {peak_mb():.0f} MB\n")
    print(f"agent path {result.agent_path}\nguard path {result.guard_path}\n")


def spread(values: list[int]) -> str:
    return f"{max(values)} / {int(statistics.median(values))} / {min(values)}"


def part_table(plan, graph, args) -> None:
    print("## Nodes generated (max / median / min over "
          f"{args.orders} random child orders)\n")
    print("| T | brute force | alpha-beta | minimax (all rules) | minimax, given order "
          "| paper: brute force | paper: alpha-beta | paper: all pruning |")
    print("|---|---|---|---|---|---|---|---|")
    for T in range(3, 8):
        game = build(plan, graph, args, T)
        brute = bruteforce_nodes(game)
        if T <= args.alphabeta_max_t:
            ab = [solve(game, "alphabeta", order="random", seed=s, policy=False).nodes
                  for s in range(args.orders)]
            ab_text = spread(ab)
        else:
            ab_text = "not run"
        mm = [solve(game, order="random", seed=s, policy=False).nodes for s in range(args.orders)]
        game.reward.clear_caches()
        given = solve(game, policy=False).nodes
        paper = PAPER_TABLE[T]
        print(f"| {T} | {brute:.3g} | {ab_text} | {spread(mm)} | {given} | {paper[0]} "
              f"| {paper[1]} | {paper[2]} |", flush=True)
    print()


def part_ablation(plan, graph, args) -> None:
    T = args.ablation_t
    game = build(plan, graph, args, T)
    print(f"## Ablation at T = {T} (given order, no policy): every rule, and each rule left out\n")
    print("| rules | nodes | seconds | CPU s | value |\n|---|---|---|---|---|")
    variants = [("all", None)] + [(f"all but {r}", [x for x in RULES if x != r]) for r in RULES]
    variants.append(("alphabeta only", ["alphabeta"]))
    for name, rules in variants:
        game.reward.clear_caches()  # every variant starts cold
        cpu = time.process_time()
        result = solve(game, prune=rules, policy=False, max_seconds=args.limit)
        cpu = time.process_time() - cpu
        mark = "" if result.optimal else " (budget hit)"
        print(f"| {name} | {result.nodes} | {result.seconds:.2f} | {cpu:.2f} "
              f"| {result.value:.6f}{mark} |", flush=True)
    print()


def part_time(plan, graph, args) -> None:
    clock = "CPU" if args.cpu_budget else "wall"
    print(f"## Minimax time vs T (P = {args.penalty:g}, step-2 policy included, "
          f"{args.limit:g} s {clock} budget)\n")
    print("| T | build s | solve s | solve CPU s | nodes | value | load |\n"
          "|---|---|---|---|---|---|---|")
    for T in range(args.t_min, 40):
        t0 = time.perf_counter()
        game = build(plan, graph, args, T)
        t1, c1 = time.perf_counter(), time.process_time()
        if args.cpu_budget:  # the budget counts this process's CPU time, not the wall clock
            budget = Termination(max_seconds=args.limit, clock=time.process_time)
            result = solver_class("minimax")(game).solve(budget)
        else:
            result = solve(game, max_seconds=args.limit)
        t2, c2 = time.perf_counter(), time.process_time()
        if result.optimal:  # the value is proven; the budget may still have cut the policy
            mark = " (step-2 policy cut by the budget)" if result.stats.get(
                "policy_incomplete") else ""
        else:
            mark = (f" (budget hit: not exact, proven interval [{result.value_lower:.4f}, "
                    f"{result.value_upper:.4f}])")
        print(f"| {T} | {t1 - t0:.2f} | {t2 - t1:.2f} | {c2 - c1:.2f} | {result.nodes} "
              f"| {result.value:.4f}{mark} | {os.getloadavg()[0]:.1f} |", flush=True)
        if not result.optimal or (c2 - c1 if args.cpu_budget else t2 - t1) > args.limit:
            break
    print()


def add_instance_arguments(parser: argparse.ArgumentParser) -> None:
    """The benchmark instance's options (shared with memo_minimax_reference.py)."""
    parser.add_argument("--map", default=str(bundled_map("paper_25x15.txt")))
    parser.add_argument("--agent", type=float, nargs=2, default=(10.5, 6.5))
    parser.add_argument("--guard", type=float, nargs=2, default=(14.5, 6.5))
    parser.add_argument("-T", "--horizon", type=int, default=10)
    parser.add_argument("-P", "--penalty", type=float, default=3.0)


def load_instance(args: argparse.Namespace):
    """(plan, grid roadmap) of the benchmark map; normalises the start tuples in ``args``."""
    args.agent, args.guard = tuple(args.agent), tuple(args.guard)
    plan = load_plan(args.map)
    return plan, build_roadmap(plan, "grid")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_instance_arguments(parser)
    parser.add_argument("--orders", type=int, default=30)
    parser.add_argument("--alphabeta-max-t", type=int, default=6)
    parser.add_argument("--limit", type=float, default=60.0, help="seconds per T in 'time'")
    parser.add_argument("--ablation-t", type=int, default=8, help="horizon of the ablation")
    parser.add_argument("--t-min", type=int, default=1, help="first horizon of 'time'")
    parser.add_argument("--cpu-budget", action="store_true",
                        help="'time': the budget counts CPU seconds (what a shared machine's "
                             "load does not change), not wall seconds")
    parser.add_argument("--part", choices=["t10", "table", "ablation", "time", "all"],
                        default="all")
    args = parser.parse_args(argv)
    plan, graph = load_instance(args)
    if args.part in ("t10", "all"):
        part_t10(plan, graph, args)
    if args.part in ("table", "all"):
        part_table(plan, graph, args)
    if args.part in ("ablation", "all"):
        part_ablation(plan, graph, args)
    if args.part in ("time", "all"):
        part_time(plan, graph, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
