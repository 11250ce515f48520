"""Scaling of a sweep with workers: 1 local process, 2 local processes, a local Ray instance.

The game is built once (not timed); each round then runs the same sweep through every executor
back to back, so the ratios compare runs made under the same load on a shared machine. Wall
seconds include what a user waits for: starting the pool (local) or shipping the game into the
object store and scheduling the tasks (Ray; the Ray instance itself is started once, before the
rounds, and its start-up is reported separately). Every run starts with the game's caches
emptied, so none inherits what an earlier run computed. Every executor's sweep.csv text must be
byte-identical to the first one's, or the script stops.

    python scripts/bench_sweep.py                       # 258 guard posts, 25 x 15 grid, T = 6
    python scripts/bench_sweep.py -T 8 --rounds 3       # heavier solves per candidate
    python scripts/bench_sweep.py --vary agent          # exposure instead of guard placement
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from roadmap_stealth import load_plan
from roadmap_stealth.executors import LocalExecutor, RayExecutor
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.sweeps import SweepSpec, sweep, sweep_game


def _cold(game) -> None:
    """Forget what earlier runs cached in this process's game (seen areas, bounds, solver
    tables): an in-process run would otherwise start warm and the pool's copies cold."""
    if hasattr(game.reward, "clear_caches"):
        game.reward.clear_caches()
    game.shared.clear()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--map", default=str(bundled_map("paper_25x15.txt")))
    parser.add_argument("--fixed", default="12.5,8.5", help="the fixed player's start X,Y")
    parser.add_argument("--vary", choices=["guard", "agent"], default="guard")
    parser.add_argument("-T", "--horizon", type=int, default=6)
    parser.add_argument("-P", "--penalty", type=float, default=3.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--no-ray", action="store_true")
    args = parser.parse_args()

    fixed = tuple(float(c) for c in args.fixed.split(","))
    plan = load_plan(args.map)
    t0 = time.perf_counter()
    game = sweep_game(plan, build_roadmap(plan, "grid"), args.vary, fixed, args.horizon,
                      args.penalty)
    game.evasion_tables()
    print(f"{args.map}: {game.n} nodes, vary {args.vary}, T = {args.horizon}, "
          f"P = {args.penalty:g}; game built once in {time.perf_counter() - t0:.2f} s")
    executors = {"local, 1 worker": LocalExecutor(1), "local, 2 workers": LocalExecutor(2)}
    if not args.no_ray:
        t0 = time.perf_counter()
        executors["ray, 2 CPUs"] = RayExecutor(workers=2)
        print(f"Ray instance started in {time.perf_counter() - t0:.2f} s (not counted below)")
    seconds: dict[str, list[float]] = {name: [] for name in executors}
    reference = None
    loads = [os.getloadavg()[0]]
    try:
        for _ in range(args.rounds):
            for name, executor in executors.items():
                _cold(game)
                t0 = time.perf_counter()
                result = sweep(game, SweepSpec(args.vary), executor=executor)
                seconds[name].append(time.perf_counter() - t0)
                text = result.csv_text()
                if reference is None:
                    reference = text
                    best = result.best
                    print(f"{len(result.rows)} candidates; best node {best.node} at "
                          f"({best.x:g}, {best.y:g}), value {best.value:.4f}")
                elif text != reference:
                    raise SystemExit(f"{name}: sweep.csv differs from the first run's")
            loads.append(os.getloadavg()[0])
    finally:
        for executor in executors.values():
            executor.close()
    base = seconds["local, 1 worker"]
    print(f"\n{'executor':<18} {'median s':>9} {'min s':>7} {'speed-up (median)':>18} "
          f"{'speed-up range':>15}")
    for name, times in seconds.items():
        ratios = [b / t for b, t in zip(base, times, strict=True)]
        print(f"{name:<18} {statistics.median(times):9.2f} {min(times):7.2f} "
              f"{statistics.median(base) / statistics.median(times):18.2f} "
              f"{min(ratios):7.2f} - {max(ratios):.2f}")
    print("\nall executors wrote byte-identical sweep.csv text; 1-minute load average "
          f"{min(loads):.1f} - {max(loads):.1f} on {os.cpu_count()} CPUs during the rounds")


if __name__ == "__main__":
    main()
