"""How the game scales with the roadmap: build time, peak memory, MCTS iterations per second and
the per-step time of an online mission, for PRM roadmaps of a floor plan x planning horizons.

Each (size, horizon) cell runs in a fresh subprocess, so peak memory (``ru_maxrss``) is that
cell's alone. Build = ``build_game`` (detections of every node pair, the agent's polygons and
atomic regions of the nodes within the horizon). MCTS: ``--mcts-seconds`` of search on the built
game. Mission: ``--steps`` steps of ``simulate`` (chase guard, MCTS with ``--max-seconds`` per
step); the per-step time excludes the one-off build.

    python scripts/bench_scale.py --sizes 250 500 1000 --horizons 5 10 20
    python scripts/bench_scale.py --map office.geojson --sizes 5000 --horizons 20 --steps 0
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def one_cell(args: argparse.Namespace) -> dict:
    from roadmap_stealth.game import build_game
    from roadmap_stealth.loaders import bundled_map, load_plan
    from roadmap_stealth.online import simulate
    from roadmap_stealth.roadmaps import build_roadmap
    from roadmap_stealth.search import solve

    plan = load_plan(bundled_map(args.map))
    graph = build_roadmap(plan, "prm", samples=args.size, seed=args.seed)
    nodes = sorted(graph.nodes)
    agent, guard = nodes[0], nodes[len(nodes) // 2]
    t0 = time.perf_counter()
    game = build_game(plan, graph, agent, guard, args.horizon, args.penalty)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    result = solve(game, "mcts", max_seconds=args.mcts_seconds, seed=args.seed,
                   iterations=10**9)
    mcts_seconds = time.perf_counter() - t0
    iterations = result.stats.get("iterations", 0)
    out = {"map": args.map, "nodes": game.n, "horizon": args.horizon, "build_s": build,
           "arrangement_regions": game.arrangement.n_regions,
           "mcts_s": mcts_seconds, "mcts_iterations": iterations,
           "mcts_iter_per_s": iterations / mcts_seconds if mcts_seconds else None}
    if args.steps:
        t0 = time.perf_counter()
        mission = simulate(plan, graph, agent, guard, args.steps, args.horizon, args.penalty,
                           planner="mcts", guard_policy="chase", seed=args.seed,
                           planner_options={"max_seconds": args.max_seconds,
                                            "iterations": 10**9})
        total = time.perf_counter() - t0
        out["mission_s"] = total
        out["mission_planning_s"] = mission.planning_seconds
        out["mission_step_s"] = (total - build) / args.steps  # the mission builds its game once
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="office.geojson")
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000, 5000])
    parser.add_argument("--horizons", type=int, nargs="+", default=[5, 10, 20, 40])
    parser.add_argument("--penalty", type=float, default=10.0)
    parser.add_argument("--mcts-seconds", type=float, default=1.0)
    parser.add_argument("--max-seconds", type=float, default=0.8)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=900.0, help="per cell, seconds")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--size", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--horizon", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.size is not None:  # one cell, in this process
        print(json.dumps(one_cell(args)))
        return
    rows = []
    print("| nodes | T | build s | regions | MCTS it/s | mission s/step | peak MB |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for size in args.sizes:
        for horizon in args.horizons:
            cmd = [sys.executable, __file__, "--map", args.map, "--size", str(size),
                   "--horizon", str(horizon), "--penalty", str(args.penalty),
                   "--mcts-seconds", str(args.mcts_seconds), "--max-seconds",
                   str(args.max_seconds), "--steps", str(args.steps), "--seed", str(args.seed)]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
            except subprocess.TimeoutExpired:
                print(f"| {size} | {horizon} | > {args.timeout:g} (timeout) | | | | |", flush=True)
                continue
            if done.returncode:
                last = (done.stderr.strip().splitlines() or ["?"])[-1]
                print(f"| {size} | {horizon} | failed: {last} | | | | |", flush=True)
                continue
            row = json.loads(done.stdout.strip().splitlines()[-1])
            rows.append(row)
            step = row.get("mission_step_s")
            print(f"| {row['nodes']} | {horizon} | {row['build_s']:.2f} | "
                  f"{row['arrangement_regions']} | {row['mcts_iter_per_s']:.0f} | "
                  f"{'' if step is None else f'{step:.2f}'} | {row['peak_mb']:.0f} |", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
