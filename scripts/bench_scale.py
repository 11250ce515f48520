"""How the game scales with the roadmap: build time, peak memory, MCTS iterations per second and
the per-step time of an online mission, for PRM roadmaps of a floor plan x planning horizons.

Each (size, horizon) cell runs in a fresh subprocess, so peak memory (``ru_maxrss``) is that
cell's alone. Build = ``build_game`` (detections of every node pair, the agent's polygons and
atomic regions of the nodes within the horizon). MCTS: ``--mcts-seconds`` of search on the built
game. Mission: ``--steps`` steps of ``simulate`` (chase guard, MCTS with ``--max-seconds`` per
step); the per-step time is the mean time of steps 2.. (the first includes the mission's
one-off build), so ``--steps`` needs at least 2 for it. Default plan: the bundled 100 m building.
``--jobs 2`` runs two cells at once (halves the wall time, at the price of noisier timings);
a cell over ``--timeout`` is recorded as such. The load average before and after goes into the
JSON (the machine may be shared).

    python scripts/bench_scale.py --json docs/results/scale.json --figure docs/results/scale.png
    python scripts/bench_scale.py --sizes 250 500 1000 --horizons 5 10 20
    python scripts/bench_scale.py --map office.geojson --sizes 5000 --horizons 20 --steps 0
    python scripts/bench_scale.py --from-json docs/results/scale.json --figure scale.png
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time


def one_cell(args: argparse.Namespace) -> dict:
    from roadmap_stealth.game import build_game
    from roadmap_stealth.loaders import bundled_map, load_plan
    from roadmap_stealth.online import MissionSpec, simulate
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
           "arrangement_regions": game.arrangement.n_regions, "area_model": game.area_model,
           "mcts_s": mcts_seconds, "mcts_iterations": iterations,
           "mcts_iter_per_s": iterations / mcts_seconds if mcts_seconds else None}
    if args.steps:
        stamps = [time.perf_counter()]
        mission = simulate(plan, graph, MissionSpec(
            agent, guard, args.steps, args.horizon, args.penalty, planner="mcts",
            guard_policy="chase", seed=args.seed,
            planner_options={"max_seconds": args.max_seconds, "iterations": 10**9}),
            progress=lambda _step: stamps.append(time.perf_counter()))
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        out["mission_s"] = stamps[-1] - stamps[0]
        out["mission_planning_s"] = mission.planning_seconds
        out["mission_first_step_s"] = gaps[0]  # the mission's own build included
        out["mission_area_model"] = mission.area_model  # over the whole mission's reach
        # steps after the first: the game is built, each step replans on with_starts
        later = gaps[1:]
        out["mission_step_s"] = sum(later) / len(later) if later else None
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def run_cell(args: argparse.Namespace, size: int, horizon: int) -> dict:
    """One (size, horizon) cell in a fresh process; a row with ``error`` when it failed or
    ran out of ``--timeout``."""
    cmd = [sys.executable, __file__, "--map", args.map, "--size", str(size),
           "--horizon", str(horizon), "--penalty", str(args.penalty),
           "--mcts-seconds", str(args.mcts_seconds), "--max-seconds", str(args.max_seconds),
           "--steps", str(args.steps), "--seed", str(args.seed)]
    t0 = time.perf_counter()
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
    except subprocess.TimeoutExpired:
        return {"size": size, "horizon": horizon, "error": f"> {args.timeout:g} s (timeout)"}
    if done.returncode:
        last = (done.stderr.strip().splitlines() or ["?"])[-1]
        return {"size": size, "horizon": horizon, "error": f"failed: {last}"}
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row.update(size=size, wall_s=time.perf_counter() - t0)
    return row


def table_line(row: dict) -> str:
    if "error" in row:
        return f"| {row['size']} | {row['horizon']} | {row['error']} | | | | | | | |"
    step, first = row.get("mission_step_s"), row.get("mission_first_step_s")
    return (f"| {row['nodes']} | {row['horizon']} | {row['build_s']:.2f} | "
            f"{row['area_model']} | {row['arrangement_regions']} | "
            f"{row['mcts_iter_per_s']:.0f} | {row.get('mission_area_model') or ''} | "
            f"{'' if first is None else f'{first:.2f}'} | "
            f"{'' if step is None else f'{step:.2f}'} | {row['peak_mb']:.0f} |")


def figure(rows: list[dict], path: str, title: str) -> None:
    """Log-log panels of build time, MCTS iterations/s, mission s/step and peak memory against
    the roadmap size, one line per horizon (cells that failed or timed out are left out)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("build_s", "game build (s)"), ("mcts_iter_per_s", "MCTS iterations / s"),
              ("mission_step_s", "mission s / step (beyond the build)"),
              ("peak_mb", "peak memory (MB)")]
    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    for ax, (key, label) in zip(axes, panels, strict=True):
        for horizon in sorted({r["horizon"] for r in rows}):
            cells = sorted((r["nodes"], r[key], r.get("area_model")) for r in rows
                           if r["horizon"] == horizon and r.get(key))
            if not cells:
                continue
            line, = ax.plot([c[0] for c in cells], [c[1] for c in cells], label=f"T = {horizon}")
            for model, marker in (("exact", "o"), ("raster", "s")):  # circles: exact areas
                pts = [(c[0], c[1]) for c in cells if c[2] == model]
                if pts:
                    ax.plot(*zip(*pts, strict=True), marker=marker, linestyle="",
                            color=line.get_color())
        ax.set_xscale("log")
        ax.set_yscale("log")
        sizes = sorted({r["nodes"] for r in rows})
        ax.set_xticks(sizes, [f"{v:,}" for v in sizes], minor=False)
        ax.set_xticks([], minor=True)
        ax.set_xlabel("roadmap nodes")
        ax.set_title(label, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    from concurrent.futures import ThreadPoolExecutor

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="building_100m.geojson")
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000, 5000])
    parser.add_argument("--horizons", type=int, nargs="+", default=[5, 10, 20, 40])
    parser.add_argument("--penalty", type=float, default=10.0)
    parser.add_argument("--mcts-seconds", type=float, default=1.0)
    parser.add_argument("--max-seconds", type=float, default=0.8)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=900.0, help="per cell, seconds")
    parser.add_argument("--jobs", type=int, default=1, help="cells run at the same time")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--figure", help="write the log-log figure to this image file")
    parser.add_argument("--from-json", help="redraw table and figure from an earlier --json")
    parser.add_argument("--size", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--horizon", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.size is not None:  # one cell, in this process
        print(json.dumps(one_cell(args)))
        return
    print("| nodes | T | build s | area model | regions | MCTS it/s | mission area model | "
          "mission step 1 s (its build included) | mission s/step after | peak MB |")
    print("|---:|---:|---:|---|---:|---:|---|---:|---:|---:|")
    if args.from_json:
        with open(args.from_json) as fh:
            saved = json.load(fh)
        rows, plan_name = saved["rows"], saved["notes"]["map"]
        for row in rows:
            print(table_line(row))
    else:
        plan_name = args.map
        load_before = os.getloadavg()
        cells = [(size, horizon) for size in args.sizes for horizon in args.horizons]
        with ThreadPoolExecutor(max(1, args.jobs)) as pool:
            rows = []
            for row in pool.map(lambda c: run_cell(args, *c), cells):
                rows.append(row)
                print(table_line(row), flush=True)
        notes = {"load_before": load_before, "load_after": os.getloadavg(), "jobs": args.jobs,
                 "map": args.map, "steps": args.steps, "timeout_s": args.timeout}
        print(f"load average before {load_before[0]:.1f}, after {notes['load_after'][0]:.1f}; "
              f"{args.jobs} cell(s) at a time")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"notes": notes, "rows": rows}, fh, indent=1)
    if args.figure:
        done = [r for r in rows if "error" not in r]
        title = (f"{plan_name}: PRM roadmaps, MCTS {args.mcts_seconds:g} s, missions at "
                 f"--max-seconds {args.max_seconds:g}; circles: exact areas, squares: raster")
        figure(done, args.figure, title)


if __name__ == "__main__":
    main()
