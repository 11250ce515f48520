"""MCTS through chance nodes under a wall-clock budget against exact expectimax, on games
against one guard with a behaviour (a random walker, a patroller): the share of games where
the exact expected value of the first move MCTS recommends is within ``--tolerance``
(relative) of the optimum, and the share where MCTS's reported value is.

Grids as ``scripts/mcts_vs_exact.py`` makes them: the bundled ``paper_25x15.txt``, and random
grids of the same size and share of blocked cells (``--grids K`` of them from
``--grid-seed``, the largest 4-connected free region kept), ``--games`` start pairs on each
(distinct free nodes drawn with ``--seed``). The patroller walks the four well-spread nodes
the ``patrol`` mission policy picks from its start (farthest-point sampling), not alert; the
random walker is not alert either (``--alert`` makes both alert).

The exact reference is ``solve(game, "minimax")`` (expectimax) on the whole game; the chosen
first move's exact value, when it is not the exact search's own first move, is the
probability-weighted value of its outcomes, each the expectimax value of the T - 1 sub-game
from the step-1 state (the guard's new node and memory, the start counted as seen) minus the
step's detection. MCTS runs in this process on the built game, ``solve(game, "mcts",
max_seconds=S, seed=...)``, or with ``--iterations N`` an iteration budget instead (the same
answers whatever the machine's load).

    python scripts/mcts_behaviours_vs_exact.py --games 10 --grids 2 --seconds 1 -T 8
    python scripts/mcts_behaviours_vs_exact.py --games 10 --grids 2 --iterations 2500 -T 8
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the grids of mcts_vs_exact.py

from mcts_vs_exact import random_grid_text, start_pairs  # noqa: E402

from roadmap_stealth.experiments import scenarios as S  # noqa: E402
from roadmap_stealth.game.behaviours import CHANCE, Patrol, RandomWalk, with_behaviours  # noqa: E402
from roadmap_stealth.game.core import AGENT  # noqa: E402
from roadmap_stealth.game.instances import grid_game  # noqa: E402
from roadmap_stealth.guards import patrol_route  # noqa: E402
from roadmap_stealth.loaders import bundled_map  # noqa: E402
from roadmap_stealth.search import solve  # noqa: E402


def behaviour_game(text: str, agent, guard, kind: str, args: argparse.Namespace):
    """The game on grid ``text`` against one guard that walks at random or patrols."""
    game = grid_game(text, agent, guard, args.horizon, args.penalty)
    if kind == "random":
        behaviour = RandomWalk(alert=args.alert)
    else:
        route = patrol_route(game, None, None, None, game.guard_start)
        behaviour = Patrol(tuple(game.node_ids[v] for v in route), alert=args.alert)
    return with_behaviours(game, behaviour)


def move_value(game, move: int) -> float:
    """The exact expected value of the agent's first move ``move`` (a node index): its
    step-1 outcomes (chance nodes weighed, adversaries minimising), each the expectimax value
    of the T - 1 sub-game from there minus the step's detection."""
    ids, P = game.node_ids, game.penalty
    seen = [ids[v] for v in (game.agent_start, *game.visited)]

    def value(state) -> float:
        if state.turn != AGENT:
            player = game.current_player(state)
            if player == CHANCE:
                return sum(float(p) * value(game.apply(state, m))
                           for m, p in game.chance_outcomes(state))
            return min(value(game.apply(state, m)) for m in game.legal_moves(state))
        now = -P * state.detections
        if game.horizon == 1:
            return now + game.reward.value(state.token)
        sub = game.with_starts(ids[state.agent], [ids[g] for g in state.guard], visited=seen,
                               horizon=game.horizon - 1, memory=state.memory)
        return now + solve(sub, "minimax").value

    return value(game.apply(game.initial_state(), move))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, default=2, help="random grids beside the bundled")
    parser.add_argument("--grid-seed", type=int, default=100, help="seed of the first random grid")
    parser.add_argument("--games", type=int, default=10, help="start pairs per grid")
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--iterations", type=int, default=None,
                        help="an iteration budget instead of --seconds (load-independent)")
    parser.add_argument("-T", "--horizon", type=int, default=8)
    parser.add_argument("-P", "--penalty", type=float, default=3.0)
    parser.add_argument("--tolerance", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=0, help="seed of the start pairs")
    parser.add_argument("--mcts-seed", type=int, default=0)
    parser.add_argument("--behaviours", nargs="+", default=["random", "patrol"],
                        choices=["random", "patrol"])
    parser.add_argument("--alert", action="store_true", help="the guards are alert")
    args = parser.parse_args()
    grids = [("bundled", bundled_map(S.PAPER_GRID).read_text())]
    grids += [(f"random {s}", random_grid_text(s))
              for s in range(args.grid_seed, args.grid_seed + args.grids)]
    print("| grid | guard | agent | guard start | exact | MCTS move's value | gap % | MCTS value "
          "| value gap % | interval | proven | iterations | exact s | load |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---:|")
    tally: dict[tuple[str, str], list[int]] = {}
    for label, text in grids:
        family = "bundled" if label == "bundled" else "random grids"
        for kind in args.behaviours:
            counts = tally.setdefault((family, kind), [0, 0, 0])
            for agent, guard in start_pairs(text, args.games, args.seed):
                game = behaviour_game(text, agent, guard, kind, args)
                t0 = time.perf_counter()
                reference = solve(game, "minimax")
                exact_seconds = time.perf_counter() - t0
                exact = reference.value
                budget = ({"iterations": args.iterations} if args.iterations else
                          {"max_seconds": args.seconds, "iterations": 10**9})
                answer = solve(game, "mcts", seed=args.mcts_seed, **budget)
                ids = list(game.node_ids)
                chosen = ids.index(answer.agent_path[1])
                best = ids.index(reference.agent_path[1])
                value = exact if chosen == best else move_value(game, chosen)
                scale = max(abs(exact), 1e-9)
                gap, value_gap = (exact - value) / scale, abs(answer.value - exact) / scale
                counts[0] += 1
                counts[1] += gap <= args.tolerance
                counts[2] += value_gap <= args.tolerance
                lo, hi = answer.value_lower, answer.value_upper
                print(f"| {label} | {kind} | {agent} | {guard} | {exact:.3f} | {value:.3f} | "
                      f"{100 * gap:.2f} | {answer.value:.3f} | {100 * value_gap:.2f} | "
                      f"[{lo:.2f}, {hi:.2f}] | {answer.optimal} | "
                      f"{answer.stats['iterations']} | {exact_seconds:.1f} | "
                      f"{os.getloadavg()[0]:.1f} |", flush=True)
    print("\n| grids | guard | games | within by the move's value | within by the reported "
          "value |\n|---|---|---:|---:|---:|")
    for (family, kind), (total, by_move, by_value) in tally.items():
        print(f"| {family} | {kind} | {total} | {by_move} ({100 * by_move / total:.0f}%) | "
              f"{by_value} ({100 * by_value / total:.0f}%) |")
    budget = (f"{args.iterations} iterations" if args.iterations
              else f"{args.seconds:g} s of MCTS search")
    print(f"\nwithin {100 * args.tolerance:g}% of the exact expected value; T = {args.horizon}, "
          f"P = {args.penalty:g}, {budget} per game")


if __name__ == "__main__":
    main()
