"""MCTS against a team of guards on the 5,000-node building: the whole ``solve`` command's wall
time and peak memory, by ``/usr/bin/time -v``, next to the same command against one guard.

The command is the one-guard scale benchmark's (docs/scale.md: a 5,000-node PRM of the bundled
100 m building, T = 20, P = 10, MCTS with ``--max-seconds 2``) with two more guards: one in the
middle of the corridor and one in a room north of it. ``--max-seconds`` covers the command's
planning; a build announced over it is made anyway and the search keeps its own budget, so the
goal is the whole command: at most 30 s and 2 GB. Each run is a fresh process (its peak memory
is its own); the load average before and after is printed with the figures, since the machine
may be shared. ``--guards 1 3`` (the default) runs one guard and three, alternating, ``--repeat``
times. Past a build over the budget the command's search gets no time, so ``--search`` also
times the search alone: the same game built by ``build_game``, then ``solve(method="mcts",
max_seconds=...)`` on it, in a fresh process (its wall seconds, iterations and interval).

    python scripts/bench_team_mcts.py
    python scripts/bench_team_mcts.py --guards 3 --repeat 3 --search --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

#: Guard starts in order: the one-guard benchmark's, the corridor's middle, a room north of it.
GUARDS = ["97,25", "50,25", "60,40"]
MAP = Path(__file__).resolve().parents[1] / "maps" / "building_100m.geojson"


def command(args: argparse.Namespace, guards: int) -> list[str]:
    """The ``solve`` command line against the first ``guards`` guard starts."""
    cli = [sys.executable, "-m", "roadmap_stealth", "solve", str(MAP), "--graph", "prm",
           "--samples", str(args.samples), "--agent", "3,25"]
    for start in GUARDS[:guards]:
        cli += ["--guard", start]
    return cli + ["-T", str(args.horizon), "-P", "10", "--method", "mcts",
                  "--max-seconds", str(args.max_seconds), "--seed", "0", "--json"]


def run_once(args: argparse.Namespace, guards: int) -> dict:
    """One timed run: wall seconds, peak memory and the answer's figures."""
    cli = ["/usr/bin/time", "-v", *command(args, guards)]
    done = subprocess.run(cli, capture_output=True, text=True, timeout=args.timeout)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", done.stderr)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)
    row = {"guards": guards, "returncode": done.returncode,
           "wall_s": _seconds(wall.group(1)) if wall else None,
           "max_rss_mb": int(rss.group(1)) / 1024 if rss else None}
    try:
        answer = json.loads(done.stdout)
    except json.JSONDecodeError:
        row["error"] = done.stderr.strip().splitlines()[-1:]
        return row
    stats = answer["stats"]
    row.update(value=answer["value"], value_lower=answer["value_lower"],
               value_upper=answer["value_upper"], optimal=answer["optimal"],
               iterations=stats.get("iterations"), search_s=answer["seconds"],
               notes=[line for line in done.stderr.splitlines() if "note" in line.lower()])
    return row


def search_cell(args: argparse.Namespace, guards: int) -> dict:
    """Build the game in this process, then time the MCTS search alone under its budget."""
    import resource
    import time

    from roadmap_stealth.game import build_game
    from roadmap_stealth.loaders import load_plan
    from roadmap_stealth.roadmaps import build_roadmap
    from roadmap_stealth.search import solve

    plan = load_plan(MAP)
    graph = build_roadmap(plan, "prm", samples=args.samples, seed=0)
    starts = [tuple(map(float, g.split(","))) for g in GUARDS[:guards]]
    t0 = time.perf_counter()
    game = build_game(plan, graph, (3.0, 25.0), starts if guards > 1 else starts[0],
                      args.horizon, 10.0)
    t1 = time.perf_counter()
    result = solve(game, "mcts", max_seconds=args.max_seconds, seed=0)
    t2 = time.perf_counter()
    return {"guards": guards, "build_s": t1 - t0, "search_wall_s": t2 - t1,
            "iterations": result.stats["iterations"], "value": result.value,
            "value_lower": result.value_lower, "value_upper": result.value_upper,
            "optimal": result.optimal,
            "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _seconds(text: str) -> float:
    """'m:ss.cc' or 'h:mm:ss' as seconds."""
    total = 0.0
    for part in text.split(":"):
        total = 60 * total + float(part)
    return total


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guards", type=int, nargs="+", default=[1, 3], choices=[1, 2, 3])
    parser.add_argument("--samples", type=int, default=5000)
    parser.add_argument("--horizon", type=int, default=20)
    parser.add_argument("--max-seconds", type=float, default=2.0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--json", help="write the rows here")
    parser.add_argument("--search", action="store_true", help="also time the search alone")
    parser.add_argument("--search-cell", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.search_cell:  # the child process of --search
        print(json.dumps(search_cell(args, args.search_cell)))
        return 0
    rows = []
    for _ in range(args.repeat):
        for guards in args.guards:
            load = os.getloadavg()[0]
            row = run_once(args, guards)
            row["load_before"], row["load_after"] = load, os.getloadavg()[0]
            rows.append(row)
            print(json.dumps(row), flush=True)
            if args.search:
                load = os.getloadavg()[0]
                child = [sys.executable, __file__, "--search-cell", str(guards), "--samples",
                         str(args.samples), "--horizon", str(args.horizon), "--max-seconds",
                         str(args.max_seconds)]
                done = subprocess.run(child, capture_output=True, text=True, check=True,
                                      timeout=args.timeout)
                cell = json.loads(done.stdout.strip().splitlines()[-1])
                cell["load_before"], cell["load_after"] = load, os.getloadavg()[0]
                rows.append(cell)
                print(json.dumps(cell), flush=True)
    print("\n| guards | run | wall s | peak MB | iterations | value | interval | load |")
    print("|---:|---|---:|---:|---:|---:|---|---|")
    for r in rows:
        interval = (f"[{r.get('value_lower') or float('nan'):.1f}, "
                    f"{r.get('value_upper') or float('nan'):.1f}]")
        what, wall = (("command", r["wall_s"]) if "wall_s" in r else
                      ("search alone", round(r["search_wall_s"], 2)))
        print(f"| {r['guards']} | {what} | {wall} | {r['max_rss_mb'] or 0:.0f} | "
              f"{r.get('iterations')} | {r.get('value') or float('nan'):.1f} | {interval} | "
              f"{r['load_before']:.1f}-{r['load_after']:.1f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
