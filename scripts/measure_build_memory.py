"""Compare the game-build estimate's bytes with the memory a build really takes.

Run by hand (``python scripts/measure_build_memory.py``): each build of a few instances of
``calibrate_build_estimate.INSTANCES`` runs in a fresh process, which reads its resident set
(``/proc/self/statm``) just before the build and its peak resident set
(``resource.getrusage``) just after; the growth of the peak over the resident set before is the
build's memory (a floor when loading had peaked higher: marked ``<=``). It prints a table of
estimated bytes, measured growth and their ratio for docs/errors.md ("The game-build
estimate").
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: (instance label of calibrate_build_estimate.INSTANCES, horizon)
CASES = [("grid 10x10", 8), ("paper 25x15", 10), ("office prm 500", 5),
         ("office prm 500 raster", 8), ("building prm 800", 6), ("den312d grid", 8),
         ("wrld floor prm 80", 3), ("pavilion prm 150", 3)]

CHILD = """
import json, resource, sys
sys.path.insert(0, {here!r})
from calibrate_build_estimate import INSTANCES
from roadmap_stealth import build_roadmap, load_plan
from roadmap_stealth.game import GameOptions, build_game

label, horizon = {label!r}, {horizon!r}
_, path, roadmap, agent, guard, _, options = next(i for i in INSTANCES if i[0] == label)
plan = load_plan(path)
graph = build_roadmap(plan, **roadmap)
nodes = sorted(graph.nodes)
agent = tuple(plan.from_file([agent])[0]) if agent else graph.nodes[nodes[0]]["pos"]
guard = tuple(plan.from_file([guard])[0]) if guard else graph.nodes[nodes[-1]]["pos"]
page = resource.getpagesize()
with open("/proc/self/statm") as fh:
    resident = int(fh.read().split()[1]) * page
peak_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
game = build_game(plan, graph, agent=agent, guard=guard, horizon=horizon, penalty=3,
                  options=GameOptions(**options))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({{"estimate": game.build_info.estimate.bytes, "growth": peak - resident,
                  "floor": peak <= peak_before, "sizes": game.build_info.estimate.sizes,
                  "regions": game.arrangement.n_regions}}, default=float))
"""


def measure(label: str, horizon: int) -> dict:
    code = CHILD.format(here=str(HERE), label=label, horizon=horizon)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if proc.returncode:
        sys.exit(f"{label}, T = {horizon}: the build failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args()
    print("| instance | T | nodes | reachable | regions | areas | estimate MiB | measured MiB | "
          "estimate / measured |")
    print("|---" * 9 + "|")
    for label, horizon in CASES:
        row = measure(label, horizon)
        mib = 2.0 ** 20
        sizes = row["sizes"]
        measured = ("<= " if row["floor"] else "") + f"{row['growth'] / mib:.1f}"
        print(f"| {label} | {horizon} | {sizes['nodes']} | {sizes['reachable']} | "
              f"{row['regions']} | {sizes['area_model']} | {row['estimate'] / mib:.1f} | "
              f"{measured} | {row['estimate'] / max(row['growth'], 1):.2f} |", flush=True)


if __name__ == "__main__":
    main()
