"""MCTS under a wall-clock budget against the exact value on random games of the paper's 25 x 15
grid: the share of games where the value of the move MCTS recommends (the exact value of that
first move) is within ``--tolerance`` (relative) of the optimum, and the share where MCTS's own
value estimate is.

The exact reference is the minimax solver on the whole game and on the T - 1 sub-games after
each first move (:func:`roadmap_stealth.search.first_moves.first_move_values`).

    python scripts/mcts_vs_exact.py --games 30 --seconds 1 -T 10
    python scripts/mcts_vs_exact.py --games 50 --seconds 1 -T 10 --presets default macro

With several ``--presets`` each game is searched by each in turn (paired, same budget) and the
shares are reported per preset.
"""

from __future__ import annotations

import argparse
import time

from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.search import solve
from roadmap_stealth.search.first_moves import first_move_values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", type=int, default=30)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("-T", "--horizon", type=int, default=10)
    parser.add_argument("-P", "--penalty", type=float, default=3.0)
    parser.add_argument("--tolerance", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--presets", nargs="+", default=["default"],
                        help="MCTS presets to compare (default, macro, paper, uct)")
    args = parser.parse_args()
    pairs = S.random_start_pairs(S.PAPER_GRID, args.games, args.seed)
    within = dict.fromkeys(args.presets, 0)
    estimates = dict.fromkeys(args.presets, 0)
    print("| agent | guard | preset | exact | MCTS move's value | gap % | MCTS estimate "
          "| estimate gap % | MCTS s | iterations |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for agent, guard in pairs:
        game = S.game(S.PAPER_GRID, agent, guard, args.horizon, args.penalty)
        exact = solve(game, "minimax").value
        values = first_move_values(game)
        for preset in args.presets:
            t0 = time.perf_counter()
            result = solve(game, "mcts", max_seconds=args.seconds, iterations=10**9,
                           seed=args.seed, preset=preset)
            seconds = time.perf_counter() - t0
            move_value = values[result.agent_path[1]]
            gap = (exact - move_value) / max(abs(exact), 1e-9)
            within[preset] += gap <= args.tolerance
            estimate_gap = abs(result.value - exact) / max(abs(exact), 1e-9)
            estimates[preset] += estimate_gap <= args.tolerance
            print(f"| {agent} | {guard} | {preset} | {exact:.3f} | {move_value:.3f} | "
                  f"{100 * gap:.2f} | {result.value:.3f} | {100 * estimate_gap:.2f} | "
                  f"{seconds:.2f} | {result.stats.get('iterations')} |", flush=True)
    print()
    for preset in args.presets:
        print(f"{preset}: within {100 * args.tolerance:g}% of exact: {within[preset]}/"
              f"{len(pairs)} ({100 * within[preset] / len(pairs):.0f}%), T = {args.horizon}, "
              f"P = {args.penalty:g}, {args.seconds:g} s per search; MCTS estimate within "
              f"{100 * args.tolerance:g}%: {estimates[preset]}/{len(pairs)}")


if __name__ == "__main__":
    main()
