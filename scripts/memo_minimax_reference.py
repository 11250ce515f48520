"""Independent reference for the benchmark: plain memoised minimax, no pruning at all.

    python scripts/memo_minimax_reference.py -T 8

Same instance as scripts/bench_solvers.py. ``roadmap_stealth.testing.memo_minimax_value``: the
memo key is (t, turn, agent, guard, seen region bit set) and the search uses only the game's
public state interface (legal_moves, apply, returns), so its value checks the fast solver's
independently. Prints value, seconds, states, peak RSS.
"""

from __future__ import annotations

import argparse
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
    t0 = time.perf_counter()
    value, states = memo_minimax_value(game)
    t1 = time.perf_counter()
    fast = solve(game)
    print(f"T={args.horizon} memoised minimax: value {value:.9f} in {t1 - t0:.1f} s, "
          f"{states} memo states, peak RSS "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    print(f"minimax solver: value {fast.value:.9f} in {fast.seconds:.2f} s, nodes {fast.nodes}; "
          f"difference {abs(fast.value - value):.2e}")
    return 0 if abs(fast.value - value) <= 1e-9 * max(1.0, abs(value)) else 1


if __name__ == "__main__":
    sys.exit(main())
