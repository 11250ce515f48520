"""Independent reference for the benchmark: plain memoised minimax, no pruning at all.

    python scripts/memo_minimax_reference.py -T 8

Same instance as scripts/bench_solvers.py. ``roadmap_stealth.testing.memo_minimax_value``: the
memo key is (t, turn, agent, guard, seen region bit set) and the search uses only the game's
public state interface (legal_moves, apply, returns), so its value checks the fast solver's
independently. Prints value, seconds (wall and CPU), states, peak RSS, and the fast solver's
speed-up in the same run (its reward caches cleared first).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

from bench_solvers import add_instance_arguments, load_instance  # same folder

from roadmap_stealth.game import build_game
from roadmap_stealth.search import solve
from roadmap_stealth.testing import memo_minimax_value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_instance_arguments(parser)
    args = parser.parse_args(argv)
    plan, graph = load_instance(args)
    game = build_game(plan, graph, agent=args.agent, guard=args.guard, horizon=args.horizon,
                      penalty=args.penalty)
    load = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    value, states = memo_minimax_value(game)
    t1, c1 = time.perf_counter(), time.process_time()
    game.reward.clear_caches()  # the fast solver starts cold, as a new solve would
    fast = solve(game)
    t2, c2 = time.perf_counter(), time.process_time()
    print(f"T={args.horizon} P={args.penalty:g} memoised minimax: value {value:.9f} in "
          f"{t1 - t0:.1f} s ({c1 - c0:.1f} s CPU), {states} memo states, peak RSS "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    print(f"minimax solver: value {fast.value:.9f} in {t2 - t1:.2f} s ({c2 - c1:.2f} s CPU, "
          f"step-2 policy included), nodes {fast.nodes}; difference "
          f"{abs(fast.value - value):.2e}")
    print(f"speed-up {(t1 - t0) / (t2 - t1):.0f}x wall, {(c1 - c0) / (c2 - c1):.0f}x CPU; "
          f"load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end")
    return 0 if abs(fast.value - value) <= 1e-9 * max(1.0, abs(value)) else 1


if __name__ == "__main__":
    sys.exit(main())
