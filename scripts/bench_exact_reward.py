"""MCTS on exact games with tens of thousands of atomic regions: iterations per second with the
seen areas summed by bit planes (the former code) and byte by byte (``ByteWeights``), side by
side in one process, and the crossover that sets ``arrangement.BYTE_SUM_MIN_REGIONS``.

Games: PRM roadmaps of a plan (default the bundled 100 m building) x horizons, exact area model,
agent on the first node and guard on the middle one (as ``bench_scale.py``). Per game and round,
the two area paths run alternately on fresh copies of the built game (cold caches, as a new
solve) for the same seeded ``--iterations``; the script checks that both give the same value,
principal variation and iteration count, and reports CPU time (``time.process_time``, so that
waiting for a core on a shared machine counts for neither). The game's evasion tables (built
once per game, shared by ``with_starts``, no part of the reward) are built before the timed
search and reported apart. ``us per area``: microseconds of one area of a rollout-like seen set
(the union of T + 1 random reachable nodes' regions). ``--mission-steps K``: also seeded
``simulate`` missions (MCTS at a fixed iteration count per step, chase guard) on both paths,
checked to make the same moves, with the CPU time per step after the first.

    python scripts/bench_exact_reward.py                          # 250 and 500 nodes, T = 10, 20
    python scripts/bench_exact_reward.py --sizes 250 --horizons 10 40 --iterations 4000
    python scripts/bench_exact_reward.py --sizes 250 --horizons 10 --mission-steps 4
    python scripts/bench_exact_reward.py --crossover              # planes vs bytes by size
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import time
from functools import partial

import numpy as np

from roadmap_stealth.game import arrangement as arrangement_module

PATHS = {"planes": 10**12, "bytes": arrangement_module.BYTE_SUM_MIN_REGIONS}
PENALTY = 10.0


def use_path(name: str) -> None:
    """Route every non-uniform arrangement's areas through bit planes or bytes."""
    arrangement_module.BYTE_SUM_MIN_REGIONS = PATHS[name]


def roadmap(plan_name: str, size: int, seed: int):
    """The plan, its PRM, and the agent's and guard's start nodes (first and middle node)."""
    from roadmap_stealth.loaders import bundled_map, load_plan
    from roadmap_stealth.roadmaps import build_roadmap

    plan = load_plan(bundled_map(plan_name))
    graph = build_roadmap(plan, "prm", samples=size, seed=seed)
    nodes = sorted(graph.nodes)
    return plan, graph, nodes[0], nodes[len(nodes) // 2]


def build(plan_name: str, size: int, horizon: int, seed: int):
    from roadmap_stealth.game import GameOptions, build_game

    plan, graph, agent, guard = roadmap(plan_name, size, seed)
    t0 = time.perf_counter()
    game = build_game(plan, graph, agent, guard, horizon, PENALTY, GameOptions(area_model="exact"))
    return game, time.perf_counter() - t0


def mission_run(args: argparse.Namespace, size: int, horizon: int, path: str) -> tuple:
    """CPU seconds per step after the first (the first builds the mission's game) of a seeded
    ``simulate`` (MCTS with ``--mission-iterations`` per step, chase guard, exact areas), and
    the mission's paths and value."""
    from roadmap_stealth.game import GameOptions
    from roadmap_stealth.online import MissionSpec, simulate

    use_path(path)
    plan, graph, agent, guard = roadmap(args.map, size, args.seed)
    stamps = [time.process_time()]
    mission = simulate(plan, graph, MissionSpec(
        agent, guard, args.mission_steps, horizon, PENALTY, planner="mcts", guard_policy="chase",
        seed=args.seed, planner_options={"iterations": args.mission_iterations},
        options=GameOptions(area_model="exact")),
        progress=lambda _step: stamps.append(time.process_time()))
    later = [b - a for a, b in zip(stamps[1:], stamps[2:], strict=False)]
    return (sum(later) / max(1, len(later)),
            (tuple(mission.agent_path), tuple(mission.guard_path), mission.value))


def per_call(game, path: str, sets: list[int], repeat: int = 3) -> float:
    """Best-of-``repeat`` microseconds of one ``units`` call over ``sets``."""
    use_path(path)
    arr = game.arrangement
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for bits in sets:
            arr.units(bits)
        best = min(best, time.process_time() - t0)
    return best / len(sets) * 1e6


def rollout_sets(game, count: int, seed: int) -> list[int]:
    rng = np.random.default_rng(seed)
    reach = np.array(game.agent_reachable)
    k = min(len(reach), game.horizon + 1)
    return [game.arrangement.union_bits(rng.choice(reach, size=k, replace=False).tolist())
            for _ in range(count)]


def mcts_run(blob: bytes, path: str, iterations: int, seed: int) -> tuple[float, float, tuple]:
    """CPU seconds of the game's evasion tables and of one seeded MCTS solve after them, on a
    fresh copy of the game (cold reward caches), and what the solve found."""
    from roadmap_stealth.search import solve

    use_path(path)
    game = pickle.loads(blob)
    t0 = time.process_time()
    game.evasion_tables()  # built once per game and shared by with_starts: not the reward's
    t1 = time.process_time()
    result = solve(game, "mcts", seed=seed, iterations=iterations)
    t2 = time.process_time()
    return t1 - t0, t2 - t1, (result.value, tuple(result.agent_path),
                              result.stats.get("iterations"))


def bench_game(args: argparse.Namespace, size: int, horizon: int) -> dict:
    game, build_s = build(args.map, size, horizon, args.seed)
    blob = pickle.dumps(game)
    sets = rollout_sets(game, 200, args.seed)
    row = {"nodes": game.n, "horizon": horizon, "regions": game.arrangement.n_regions,
           "build_s": build_s, "iterations": args.iterations}
    seconds: dict[str, list[float]] = {"planes": [], "bytes": []}
    found = {}
    setup = []
    for _ in range(args.rounds):
        for path in ("planes", "bytes"):
            tables, s, what = mcts_run(blob, path, args.iterations, args.seed)
            setup.append(tables)
            seconds[path].append(s)
            found.setdefault(path, what)
            if what != found["planes"] or what != found[path]:
                raise SystemExit(f"{size} nodes, T = {horizon}: {path} found {what}, "
                                 f"planes found {found['planes']}")
    for path in ("planes", "bytes"):
        done = found[path][2] or args.iterations
        row[f"{path}_it_per_s"] = done / min(seconds[path])
        row[f"{path}_us_per_call"] = per_call(game, path, sets)
    if args.mission_steps:
        per_step: dict[str, list[float]] = {"planes": [], "bytes": []}
        missions = set()
        for _ in range(args.rounds):
            for path in ("planes", "bytes"):
                step_s, what = mission_run(args, size, horizon, path)
                per_step[path].append(step_s)
                missions.add(what)
        if len(missions) != 1:
            raise SystemExit(f"{size} nodes, T = {horizon}: the missions differ: {missions}")
        for path in ("planes", "bytes"):
            row[f"{path}_mission_step_s"] = min(per_step[path])
    ratios = [p / w for p, w in zip(seconds["planes"], seconds["bytes"], strict=True)]
    row["speedup_rounds"] = [round(r, 2) for r in ratios]
    row["value"] = found["bytes"][0]
    row["evasion_tables_s"] = min(setup)
    use_path("bytes")
    return row


def structured_set(rng: np.random.Generator, n: int, mixed: float) -> int:
    """A set like the seen sets of large games: runs of 64 ones or zeros, and a share ``mixed``
    of 64-bit words with random bits (a seen set's boundary)."""
    n_words = -(-n // 64)
    words = np.where(rng.random(n_words) < 0.6, np.uint64(2**64 - 1), np.uint64(0))
    some = rng.random(n_words) < mixed
    words[some] = rng.integers(1, 2**63, int(some.sum()), dtype=np.int64).astype(np.uint64)
    return int.from_bytes(words.tobytes(), "little") & ((1 << n) - 1)


def crossover(args: argparse.Namespace) -> None:
    """Per-call microseconds of both paths on synthetic arrangements of growing size (areas
    log-normal like an overlay's slivers and rooms; sets with 30 % mixed words)."""
    rng = np.random.default_rng(args.seed)
    print("| regions | planes us | bytes us | coarse planes us | coarse bytes us |")
    print("|---:|---:|---:|---:|---:|")
    for n in (256, 1024, 2048, 4096, 8192, 16384, 65536):
        arr = arrangement_module.make_arrangement(rng.lognormal(0.0, 4.0, n), [])
        sets = [structured_set(rng, n, 0.3) for _ in range(100)]
        timings = []
        for planes in (arr.planes, arr.coarse_planes):  # area(), and area_upper()'s planes
            timings += _time_both(planes, n, sets)
        print(f"| {n} | " + " | ".join(f"{t:.1f}" for t in timings) + " |", flush=True)


def _time_both(planes, n: int, sets: list[int]) -> list[float]:
    """Best-of-3 microseconds per set of the bit planes and of the byte sums."""
    timings = []
    by_bytes = arrangement_module.ByteWeights(planes, n)
    for fn in (partial(arrangement_module.plane_units, planes=planes), by_bytes.units):
        best = float("inf")
        for _ in range(3):
            t0 = time.process_time()
            for bits in sets:
                fn(bits)
            best = min(best, time.process_time() - t0)
        timings.append(best / len(sets) * 1e6)
    return timings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="building_100m.geojson")
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500])
    parser.add_argument("--horizons", type=int, nargs="+", default=[10, 20])
    parser.add_argument("--iterations", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mission-steps", type=int, default=0,
                        help="also run seeded missions of this many steps (H = each horizon)")
    parser.add_argument("--mission-iterations", type=int, default=1000,
                        help="MCTS iterations per mission step")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--crossover", action="store_true",
                        help="only time both paths on synthetic arrangements by size")
    args = parser.parse_args()
    if args.crossover:
        crossover(args)
        return
    load_before = os.getloadavg()[0]
    print("| nodes | T | regions | MCTS it/s (CPU), planes | bytes | speedup by round | "
          "us per area, planes | bytes | evasion tables s |")
    print("|---:|---:|---:|---:|---:|---|---:|---:|---:|")
    rows = []
    for size in args.sizes:
        for horizon in args.horizons:
            row = bench_game(args, size, horizon)
            rows.append(row)
            print(f"| {row['nodes']} | {horizon} | {row['regions']} | "
                  f"{row['planes_it_per_s']:.0f} | {row['bytes_it_per_s']:.0f} | "
                  f"{', '.join(f'{r:.2f}' for r in row['speedup_rounds'])} | "
                  f"{row['planes_us_per_call']:.0f} | {row['bytes_us_per_call']:.0f} | "
                  f"{row['evasion_tables_s']:.2f} |",
                  flush=True)
            if args.mission_steps:
                print(f"  mission, CPU s per step after the first: planes "
                      f"{row['planes_mission_step_s']:.2f}, bytes {row['bytes_mission_step_s']:.2f}"
                      " (same moves and value)", flush=True)
    notes = {"load_before": load_before, "load_after": os.getloadavg()[0], "map": args.map,
             "iterations": args.iterations, "rounds": args.rounds}
    print(f"load average before {notes['load_before']:.1f}, after {notes['load_after']:.1f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"notes": notes, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
