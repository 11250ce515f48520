"""Per-iteration cost of our MCTS next to OpenSpiel's MCTSBot with random rollouts, same game.

OpenSpiel plays our very game through :mod:`roadmap_stealth.openspiel_adapter` (no copy of the
tables; a state clone copies one small tuple). Both searches start from the initial state with
the same iteration budget; measurements alternate between the two and the fastest of
``--repeat`` runs is kept, because the machine is shared and timings are noisy. Our presets:
``default`` (every improvement; it stops early once the root value is proven), ``paper`` and
``uct``. Both sides time the search itself (OpenSpiel's ``mcts_search``; our tree and its
iterations); reading the answer out afterwards (our principal variation, policy and statistics;
OpenSpiel's best child) is left out on both sides. Times are CPU seconds of this process
(``time.process_time``), so that waiting for a core on a shared machine counts for neither side.
``--rounds K`` repeats the whole side-by-side measurement K times and reports, per search, the
range of the K ratios next to the fastest run overall.

    python scripts/bench_mcts.py                 # both instances below, 2,000 iterations
    python scripts/bench_mcts.py --iterations 5000 --repeat 5 --rounds 3
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.search import Termination
from roadmap_stealth.search.mcts import MCTSSolver, run_iterations
from roadmap_stealth.search.mcts_tree import SearchTree

#: (label, map, agent, guard, T, P): a near-tie instance of the acceptance test, and the paper's
#: T = 10 grid with the solver benchmark's starts.
INSTANCES = [
    ("10x10 T=3 P=30", S.SMALL_GRID, (1.5, 6.5), (0.5, 7.5), 3, 30.0),
    ("25x15 T=10 P=3", S.PAPER_GRID, *S.BENCH_STARTS[S.PAPER_GRID], 10, 3.0),
]


def openspiel_run(game, iterations: int, seed: int, c: float) -> tuple[float, int]:
    """Seconds and iterations of one MCTSBot search (random rollouts, OpenSpiel defaults)."""
    from open_spiel.python.algorithms import mcts

    from roadmap_stealth.openspiel_adapter import as_openspiel

    os_game = as_openspiel(game)
    rng = np.random.RandomState(seed)
    evaluator = mcts.RandomRolloutEvaluator(n_rollouts=1, random_state=rng)
    bot = mcts.MCTSBot(os_game, c, iterations, evaluator, random_state=rng)
    state = os_game.new_initial_state()
    t0 = time.process_time()
    root = bot.mcts_search(state)
    return time.process_time() - t0, int(root.explore_count)


def ours_run(game, iterations: int, seed: int, preset: str) -> tuple[float, int]:
    """Seconds and iterations of our search alone (tree built, iterations run until the budget
    or a proof), like ``MCTSBot.mcts_search``; under an hour's time budget, so that the clock
    read after every iteration is paid as in a budgeted search."""
    options = MCTSSolver(game, preset=preset).options
    t0 = time.process_time()
    term = Termination(max_seconds=3600.0)
    tree = SearchTree(game, options, seed, termination=term)
    run_iterations(tree, term, iterations)
    return time.process_time() - t0, tree.iterations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--c", type=float, default=2.0, help="OpenSpiel's uct_c (default 2)")
    args = parser.parse_args()
    try:
        import pyspiel  # noqa: F401
    except ImportError:
        raise SystemExit("OpenSpiel is not installed: pip install open_spiel") from None
    print(f"# MCTS per-iteration cost, {args.iterations} iterations, best of {args.repeat}, "
          f"{args.rounds} round(s)\n")
    print("| instance | search | iterations | seconds | us / iteration | OpenSpiel / ours | "
          "ratio range over rounds |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for label, name, agent, guard, T, P in INSTANCES:
        game = S.game(name, agent, guard, T, P)
        keys = ("openspiel", "default", "paper", "uct")
        runs: dict[str, list] = {k: [] for k in keys}
        ratios: dict[str, list] = {k: [] for k in keys}
        for _ in range(args.rounds):
            this = {k: [] for k in keys}
            for rep in range(args.repeat):
                for key in keys:
                    if key == "openspiel":
                        this[key].append(openspiel_run(game, args.iterations, rep, args.c))
                    else:
                        this[key].append(ours_run(game, args.iterations, rep, key))
            per = {k: min(s / max(i, 1) for s, i in v) for k, v in this.items()}
            for key in keys:
                runs[key] += this[key]
                ratios[key].append(per["openspiel"] / per[key])
        per = {k: min(s / max(i, 1) for s, i in v) for k, v in runs.items()}
        for key in keys:
            sec, its = min(runs[key])
            name_ = "OpenSpiel MCTSBot" if key == "openspiel" else f"ours ({key})"
            spread = f"{min(ratios[key]):.1f}-{max(ratios[key]):.1f}"
            print(f"| {label} | {name_} | {its} | {sec:.3f} | {per[key] * 1e6:.1f} | "
                  f"{per['openspiel'] / per[key]:.1f} | {spread} |")

if __name__ == "__main__":
    main()
