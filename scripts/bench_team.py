"""Exact solves against a team of guards on the bundled 25 x 15 grid, and the speed-up over a
plain memoised minimax with joint guard moves.

    python scripts/bench_team.py --part goals        # 2 guards T = 8, 3 guards T = 6 (P = 3)
    python scripts/bench_team.py --part memo -T 5    # the speed-up at T = 5 (same run)
    python scripts/bench_team.py --part ablation     # nodes and seconds, each rule left out

Instance: ``paper_25x15.txt``, 4-neighbour grid roadmap with staying, unlimited ranges, P = 3,
agent at (10.5, 6.5) on the central corridor; guard 1 at (14.5, 6.5) (the one-guard
benchmark's guard), guard 2 at (4.5, 8.5), guard 3 at (18.5, 2.5) (override with --guard,
repeated). Every guard has the same (unlimited) range, so the guards are interchangeable.
Output: Markdown tables on stdout (paste into docs/solvers.md), with the load average.
"""

from __future__ import annotations

import argparse
import itertools
import os
import resource
import sys
import time

from roadmap_stealth.game import build_game
from roadmap_stealth.game.team import TeamGame
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import RULES, solve

GUARDS = [(14.5, 6.5), (4.5, 8.5), (18.5, 2.5)]


def team_game(plan, graph, args, guards: int, horizon: int) -> TeamGame:
    """The team game of the first ``guards`` guard starts (build_game with several guards)."""
    starts = (args.guard or GUARDS)[:guards]
    return build_game(plan, graph, agent=args.agent, guard=starts, horizon=horizon,
                      penalty=args.penalty)


def load() -> float:
    return os.getloadavg()[0]


def cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def timed(fn, *a, **kw):
    w0, c0 = time.perf_counter(), cpu()
    out = fn(*a, **kw)
    return out, time.perf_counter() - w0, cpu() - c0


def memo_joint_minimax(game) -> tuple[float, int]:
    """Plain memoised minimax over joint guard moves: memo on (t, agent, guards, seen bits),
    every joint move of the product tried, no pruning. (value, memo entries)."""
    reward, P, T, moves = game.reward, game.penalty, game.horizon, game.moves
    dets, bits_of = game.guard_detect, reward.seen_bits
    memo: dict = {}

    def future(t, a, guards, token):
        if t == T:
            return reward.value(token)
        key = (t, a, guards, bits_of(token))
        got = memo.get(key)
        if got is not None:
            return got
        best = None
        for a2 in moves[a]:
            tok2 = reward.advance(token, a2)
            worst = None
            for joint in itertools.product(*(moves[g] for g in guards)):
                seen = any(rows[g][a2] for rows, g in zip(dets, joint, strict=True))
                w = future(t + 1, a2, joint, tok2) - P * seen
                if worst is None or w < worst:
                    worst = w
            if best is None or worst > best:
                best = worst
        memo[key] = best
        return best

    value = future(0, game.agent_start, tuple(game.guard_starts), game.initial_token())
    return value, len(memo)


def part_goals(plan, graph, args) -> None:
    print("| guards | T | P | value | nodes | policy nodes | solve s (wall) | CPU s | "
          "optimal | load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for guards, T in ((2, args.t2), (3, args.t3)):
        game = team_game(plan, graph, args, guards, T)
        for policy in (False, True):
            result, wall, used = timed(solve, game, "minimax", policy=policy)
            print(f"| {guards} | {T} | {args.penalty:g} | {result.value:.6f} | "
                  f"{result.nodes:,} | {result.stats.get('policy_nodes', '-')} | "
                  f"{wall:.2f} | {used:.2f} | {result.optimal} | {load():.1f} |", flush=True)


def part_memo(plan, graph, args) -> None:
    print("| guards | T | method | value | nodes / memo states | wall s | CPU s | load |")
    print("|---|---|---|---|---|---|---|---|")
    game = team_game(plan, graph, args, args.guards, args.horizon)
    result, wall_s, cpu_s = timed(solve, game, "minimax", policy=False)
    print(f"| {args.guards} | {args.horizon} | minimax (all rules) | {result.value:.6f} | "
          f"{result.nodes:,} | {wall_s:.2f} | {cpu_s:.2f} | {load():.1f} |", flush=True)
    (value, states), wall_m, cpu_m = timed(memo_joint_minimax, game)
    print(f"| {args.guards} | {args.horizon} | memoised joint minimax | {value:.6f} | "
          f"{states:,} | {wall_m:.2f} | {cpu_m:.2f} | {load():.1f} |")
    print(f"\nsame value: {abs(value - result.value) <= 1e-9 * max(1.0, abs(value))}; "
          f"speed-up {wall_m / wall_s:.0f}x wall, {cpu_m / cpu_s:.0f}x CPU")


def part_ablation(plan, graph, args) -> None:
    game = team_game(plan, graph, args, args.guards, args.horizon)
    print(f"{args.guards} guards, T = {args.horizon}, P = {args.penalty:g}, no policy\n")
    print("| rules | nodes | seconds | CPU s | value |\n|---|---|---|---|---|")
    rows = [("all", list(RULES))] + [(f"all but {r}", [x for x in RULES if x != r])
                                     for r in RULES if r != "beam"]
    for name, rules in rows:
        game.reward.clear_caches()
        result, wall, used = timed(solve, game, "minimax", prune=rules, policy=False,
                                   max_seconds=args.limit)
        note = "" if result.optimal else " (budget hit)"
        print(f"| {name} | {result.nodes:,}{note} | {wall:.2f} | {used:.2f} | "
              f"{result.value:.6f} |", flush=True)
    print(f"\nload {load():.1f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default=str(bundled_map("paper_25x15.txt")))
    parser.add_argument("--agent", type=float, nargs=2, default=(10.5, 6.5))
    parser.add_argument("--guard", type=float, nargs=2, action="append",
                        help="a guard's start (repeat for each guard)")
    parser.add_argument("-T", "--horizon", type=int, default=5, help="memo and ablation T")
    parser.add_argument("--guards", type=int, default=2, help="memo and ablation team size")
    parser.add_argument("--t2", type=int, default=8, help="goals: T with 2 guards")
    parser.add_argument("--t3", type=int, default=6, help="goals: T with 3 guards")
    parser.add_argument("-P", "--penalty", type=float, default=3.0)
    parser.add_argument("--limit", type=float, default=120.0, help="ablation: seconds per row")
    parser.add_argument("--part", choices=["goals", "memo", "ablation"], default="goals")
    args = parser.parse_args(argv)
    args.agent = tuple(args.agent)
    if args.guard:
        args.guard = [tuple(g) for g in args.guard]
    plan = load_plan(args.map)
    graph = build_roadmap(plan, "grid")
    print(f"load at the start {load():.1f}\n")
    {"goals": part_goals, "memo": part_memo, "ablation": part_ablation}[args.part](
        plan, graph, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
