"""How well an MCTS time budget holds on a cold game (its one-off tables not yet computed).

Builds each game once (PRM roadmap of a floor plan, agent on the first node, guard on the
middle one, as ``bench_scale.py``), pickles it, and for every trial searches a fresh unpickled
copy (so the hide-and-seek evasion tables and the reward's reach sets start empty, as on a game
just built) with ``solve(game, "mcts", max_seconds=S)``; reports the wall seconds the search
took, its iterations and the overrun (seconds / budget). ``--cache DIR`` keeps the pickled games
between runs (so two versions of the code can be timed on the very same games, alternating).

    python scripts/mcts_budget_overrun.py --cache games --sizes 250 --horizons 10 20 40
    python scripts/mcts_budget_overrun.py --cache games --seconds 0.25 1 --repeat 3
"""

from __future__ import annotations

import argparse
import os
import pickle
import time
from pathlib import Path


def cold_game(args: argparse.Namespace, size: int, horizon: int) -> bytes:
    """The pickled game of (size, horizon), built once (and kept under ``--cache``)."""
    path = Path(args.cache) / f"{Path(args.map).stem}_{size}_T{horizon}.pickle" if args.cache \
        else None
    if path is not None and path.exists():
        return path.read_bytes()
    from roadmap_stealth.game import build_game
    from roadmap_stealth.loaders import bundled_map, load_plan
    from roadmap_stealth.roadmaps import build_roadmap

    plan = load_plan(bundled_map(args.map))
    graph = build_roadmap(plan, "prm", samples=size, seed=0)
    nodes = sorted(graph.nodes)
    game = build_game(plan, graph, nodes[0], nodes[len(nodes) // 2], horizon, args.penalty)
    data = pickle.dumps(game)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="building_100m.geojson")
    parser.add_argument("--sizes", type=int, nargs="+", default=[250])
    parser.add_argument("--horizons", type=int, nargs="+", default=[10, 20, 40])
    parser.add_argument("--seconds", type=float, nargs="+", default=[1.0])
    parser.add_argument("--penalty", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--preset", default="default")
    parser.add_argument("--cache", help="directory for the pickled games")
    args = parser.parse_args()
    from roadmap_stealth.search import solve

    print(f"# load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}\n")
    print("| nodes | T | budget s | search s (runs) | worst overrun | iterations (runs) |")
    print("|---:|---:|---:|---|---:|---|")
    for size in args.sizes:
        for horizon in args.horizons:
            data = cold_game(args, size, horizon)
            for budget in args.seconds:
                secs, its = [], []
                for rep in range(args.repeat):
                    game = pickle.loads(data)
                    t0 = time.perf_counter()
                    result = solve(game, "mcts", max_seconds=budget, iterations=10**9,
                                   seed=rep, preset=args.preset)
                    secs.append(time.perf_counter() - t0)
                    its.append(result.stats["iterations"])
                print(f"| {game.n} | {horizon} | {budget:g} | "
                      f"{', '.join(f'{s:.2f}' for s in secs)} | {max(secs) / budget:.2f}x | "
                      f"{', '.join(map(str, its))} |", flush=True)
            del data
    print(f"\n# load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
