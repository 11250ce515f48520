"""The paper's T = 10 instance on the 25 x 15 grid (P = 30 and P = 3): how many MCTS iterations
and seconds until it finds the exact optimum, next to the paper's 40,000 iterations / 50 minutes.

Starts: the solver benchmark's (agent in the centre (12.5, 8.5), guard in the south-west corner
(0.5, 0.5); the paper does not print its starts). The exact value of every first move comes from
the minimax solver on the sub-games after each first move and guard reply. For each seed the
search is checked every ``--every`` iterations; reported:

* ``found``: first check at which the recommended first move is optimal *and* the value estimate
  equals the exact optimum (1e-9 relative);
* ``move``: first check at which the recommended first move is optimal (the value may not be
  known yet), and whether the move recommended at the end is optimal;
* ``proven``: iterations until the root's proven interval closed (the search stops there).

    python scripts/mcts_paper_T10.py                      # both penalties, 5 seeds
    python scripts/mcts_paper_T10.py --penalty 3 --seeds 3 --preset paper --max-iterations 40000
"""

from __future__ import annotations

import argparse
import statistics
import time

from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.game import StealthGame
from roadmap_stealth.search import solve
from roadmap_stealth.search.first_moves import first_move_values
from roadmap_stealth.search.mcts import MCTSSolver, best_child
from roadmap_stealth.search.mcts_tree import SearchTree

HORIZON = 10


def run_seed(game: StealthGame, exact: float, optimal_moves: set[int], seed: int, preset: str,
             every: int, max_iterations: int) -> dict:
    solver = MCTSSolver(game, seed=seed, preset=preset)
    tree = SearchTree(game, solver.options, seed)
    tol = 1e-9 * max(1.0, abs(exact))
    t0 = time.perf_counter()
    found = move = None
    ok = False
    while tree.iterations < max_iterations and not tree.proven(tree.root):
        for _ in range(every):
            tree.iterate()
            if tree.proven(tree.root):
                break
        first = best_child(tree, tree.root)
        if first is None:
            continue
        kid, pen = first
        ok = kid.agent in optimal_moves
        if move is None and ok:
            move = tree.iterations
        estimate = tree.root.lower if tree.proven(tree.root) else min(
            max(kid.mean() - pen, tree.root.lower), tree.root.upper)
        if found is None and kid.agent in optimal_moves and abs(estimate - exact) <= tol:
            found = (tree.iterations, time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    proven = tree.proven(tree.root)
    return {"found": found, "move": move, "final_move_optimal": ok,
            "proven": (tree.iterations, seconds) if proven else None,
            "iterations": tree.iterations, "seconds": seconds, "nodes": tree.nodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--penalty", type=float, action="append", default=None)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--preset", default="default", choices=["default", "paper", "uct"])
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--max-iterations", type=int, default=200_000)
    args = parser.parse_args()
    agent, guard = S.BENCH_STARTS[S.PAPER_GRID]
    print(f"# Paper instance: 25 x 15 grid, T = {HORIZON}, agent {agent}, guard {guard}, "
          f"MCTS preset {args.preset}\n")
    print("| P | exact value | minimax s | seed | found at iteration | found s | "
          "optimal move at | final move optimal | proven at iteration | proven s | iterations "
          "| nodes |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|")
    for penalty in args.penalty or [30.0, 3.0]:
        game = S.game(S.PAPER_GRID, agent, guard, HORIZON, penalty)
        t0 = time.perf_counter()
        exact = solve(game, "minimax").value
        exact_seconds = time.perf_counter() - t0
        values = first_move_values(game)
        tol = 1e-9 * max(1.0, abs(exact))
        optimal = {m for m, v in values.items() if abs(v - exact) <= tol}
        assert optimal, "the first-move values must contain the optimum"
        rows = [run_seed(game, exact, optimal, seed, args.preset, args.every,
                         args.max_iterations) for seed in range(args.seeds)]
        for seed, row in enumerate(rows):
            f = row["found"] or ("-", float("nan"))
            p = row["proven"] or ("-", float("nan"))
            print(f"| {penalty:g} | {exact:.4f} | {exact_seconds:.2f} | {seed} | {f[0]} | "
                  f"{f[1]:.2f} | {row['move'] or '-'} | {row['final_move_optimal']} | {p[0]} | "
                  f"{p[1]:.2f} | {row['iterations']} | {row['nodes']} |")
        found = [r["found"] for r in rows if r["found"]]
        if found:
            print(f"| {penalty:g} | | | median | {statistics.median(i for i, _ in found):.0f} | "
                  f"{statistics.median(s for _, s in found):.2f} | | | | | | |")
        print(f"| {penalty:g} | | | found in | {len(found)}/{len(rows)} seeds | | | | | | | |")
    print("\nPaper (MATLAB, same grid size, its own starts): 40,000 iterations, about 50 minutes.")


if __name__ == "__main__":
    main()
