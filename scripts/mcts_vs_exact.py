"""MCTS under a wall-clock budget against the exact value on random T = 10 games of a 25 x 15
grid: the share of games where the value of the move MCTS recommends (the exact value of that
first move) is within ``--tolerance`` (relative) of the optimum, and the share where MCTS's
reported value is.

The grid is the bundled ``paper_25x15.txt`` (``--grid bundled``), or random grids of the same
size and share of blocked cells (``--grid random``: each cell blocked independently with that
probability, seeded by ``--grid-seed``, then only the largest 4-connected free region kept;
``--grids K`` of them, ``--games`` start pairs each). Start pairs are distinct free nodes
drawn with ``--seed``; MCTS runs with ``--mcts-seed`` (default: ``--seed``).

The exact reference is the minimax solver on the whole game and on the T - 1 sub-games after
each first move (:func:`roadmap_stealth.search.first_moves.first_move_values`). MCTS runs
in this process (``solve(game, "mcts", max_seconds=...)`` on a freshly built game, so that its
tables start cold as in a command; the build is not timed), or with
``--whole-command`` as ``roadmap-stealth solve MAP ... --method mcts --max-seconds S --seed S
--json`` in a fresh process, timed from start to exit (the budget then covers the imports
and the game's build too). ``--clock cpu`` (in this process only) counts the budget in CPU
seconds of the process instead of wall seconds: what the budget buys on an idle machine, so
that a loaded machine's figures can be set beside an idle one's. Each run prints the load
average (1 minute) at its start and end; the ``exact`` column says whether the exact slice
of the budget (docs/mcts.md "The exact slice") answered the game.

    python scripts/mcts_vs_exact.py --games 30 --seconds 1 -T 10
    python scripts/mcts_vs_exact.py --grid random --grids 5 --games 10 --grid-seed 100
    python scripts/mcts_vs_exact.py --grid random --grids 5 --games 10 --whole-command
    python scripts/mcts_vs_exact.py --games 50 --seconds 1 -T 10 --presets default macro

With several ``--presets`` each game is searched by each in turn (paired, same budget) and the
shares are reported per preset.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import deque
from pathlib import Path

import numpy as np

from roadmap_stealth.experiments import scenarios as S
from roadmap_stealth.game.instances import grid_game
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.loaders.grid_text import plan_from_ascii
from roadmap_stealth.roadmaps import grid_graph
from roadmap_stealth.search import Termination, solve
from roadmap_stealth.search.first_moves import first_move_values
from roadmap_stealth.search.mcts import MCTSSolver


def bundled_density() -> float:
    """Share of blocked cells of the bundled 25 x 15 grid."""
    cells = [c for c in bundled_map(S.PAPER_GRID).read_text() if c in ".#"]
    return cells.count("#") / len(cells)


def random_grid_text(seed: int, width: int = 25, height: int = 15,
                     density: float | None = None) -> str:
    """An ASCII grid (``#`` blocked): each cell blocked with probability ``density`` (default:
    the bundled grid's share), then every free cell outside the largest 4-connected free
    region blocked too, so that any two free cells are connected."""
    density = bundled_density() if density is None else density
    free = np.random.default_rng(seed).random((height, width)) >= density
    label = np.full(free.shape, -1)
    sizes: list[int] = []
    for r, c in zip(*np.nonzero(free), strict=True):
        if label[r, c] >= 0:
            continue
        label[r, c], queue, size = len(sizes), deque([(r, c)]), 0
        while queue:
            y, x = queue.popleft()
            size += 1
            for yy, xx in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
                if 0 <= yy < height and 0 <= xx < width and free[yy, xx] and label[yy, xx] < 0:
                    label[yy, xx] = len(sizes)
                    queue.append((yy, xx))
        sizes.append(size)
    keep = label == int(np.argmax(sizes))
    return "\n".join("".join("." if keep[y, x] else "#" for x in range(width))
                     for y in range(height)) + "\n"


def start_pairs(text: str, count: int, seed: int) -> list[tuple[tuple, tuple]]:
    """``count`` pairs of distinct free cell centres (agent, guard), drawn with ``seed``; on
    the bundled grid the pairs of ``scenarios.random_start_pairs``."""
    if text == bundled_map(S.PAPER_GRID).read_text():
        graph = S.roadmap(S.PAPER_GRID)
        pairs = S.random_start_pairs(S.PAPER_GRID, count, seed)
    else:
        graph = grid_graph(plan_from_ascii(text))
        nodes = sorted(graph.nodes)
        rng = np.random.default_rng(seed)
        pairs = [tuple(nodes[i] for i in rng.choice(len(nodes), size=2, replace=False))
                 for _ in range(count)]
    return [(tuple(graph.nodes[a]["pos"]), tuple(graph.nodes[g]["pos"])) for a, g in pairs]


def whole_command(map_path: Path, agent: tuple, guard: tuple, args: argparse.Namespace,
                  preset: str) -> tuple[dict | None, float, str]:
    """The JSON answer (None when the command refused or failed), wall seconds and the last
    line of stderr of one ``roadmap-stealth solve`` process."""
    cmd = [sys.executable, "-m", "roadmap_stealth", "solve", str(map_path),
           "--agent", f"{agent[0]:g},{agent[1]:g}", "--guard", f"{guard[0]:g},{guard[1]:g}",
           "-T", str(args.horizon), "-P", f"{args.penalty:g}", "--method", "mcts",
           "--max-seconds", f"{args.seconds:g}", "--seed", str(args.mcts_seed), "--json",
           "--no-policy"]
    if preset != "default":
        cmd += ["--preset", preset]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - t0
    said = (done.stderr.strip().splitlines() or [""])[-1]
    if done.returncode != 0:
        return None, seconds, said
    return json.loads(done.stdout), seconds, said


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", choices=["bundled", "random"], default="bundled")
    parser.add_argument("--grids", type=int, default=1, help="random grids (with --grid random)")
    parser.add_argument("--grid-seed", type=int, default=0, help="seed of the first random grid")
    parser.add_argument("--games", type=int, default=30, help="start pairs per grid")
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("-T", "--horizon", type=int, default=10)
    parser.add_argument("-P", "--penalty", type=float, default=3.0)
    parser.add_argument("--tolerance", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=0, help="seed of the start pairs")
    parser.add_argument("--mcts-seed", type=int, default=None, help="MCTS seed (default: --seed)")
    parser.add_argument("--whole-command", action="store_true",
                        help="run each search as a whole solve command in a fresh process")
    parser.add_argument("--presets", nargs="+", default=["default"],
                        help="MCTS presets to compare (default, macro, paper, uct)")
    parser.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                        help="what --seconds counts in this process: wall seconds or CPU "
                        "seconds of the process (what they buy on an idle machine)")
    args = parser.parse_args()
    if args.whole_command and args.clock == "cpu":
        parser.error("--clock cpu counts this process's time: not with --whole-command")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    args.mcts_seed = args.seed if args.mcts_seed is None else args.mcts_seed
    if args.grid == "bundled":
        grids = [("bundled", bundled_map(S.PAPER_GRID).read_text())]
    else:
        grids = [(f"random {s}", random_grid_text(s))
                 for s in range(args.grid_seed, args.grid_seed + args.grids)]
    within = dict.fromkeys(args.presets, 0)
    estimates = dict.fromkeys(args.presets, 0)
    solved = dict.fromkeys(args.presets, 0)
    failed = dict.fromkeys(args.presets, 0)
    total = 0
    print("| grid | agent | guard | preset | exact | MCTS move's value | gap % | MCTS value "
          "| value gap % | interval | MCTS s | iterations | exact slice |")
    print("|---|---:|---:|---|---:|---:|---:|---:|---:|---|---:|---:|---|")
    with tempfile.TemporaryDirectory() as folder:
        for label, text in grids:
            map_path = Path(folder) / "grid.txt"
            map_path.write_text(text)
            for agent, guard in start_pairs(text, args.games, args.seed):
                game = grid_game(text, agent, guard, args.horizon, args.penalty)
                exact = solve(game, "minimax").value
                values = first_move_values(game)
                ids = list(game.node_ids)
                total += 1
                for preset in args.presets:
                    if args.whole_command:
                        answer, seconds, said = whole_command(map_path, agent, guard, args,
                                                              preset)
                        if answer is None:  # a miss by both measures (the build took the budget)
                            failed[preset] += 1
                            print(f"| {label} | {agent} | {guard} | {preset} | {exact:.3f} | "
                                  f"no answer: {said[:120]} | | | | | {seconds:.2f} | | |",
                                  flush=True)
                            continue
                    else:
                        clock = time.process_time if args.clock == "cpu" else time.perf_counter
                        # a fresh build: the search starts with cold tables, as a command's
                        fresh = grid_game(text, agent, guard, args.horizon, args.penalty)
                        t0 = time.perf_counter()
                        answer = MCTSSolver(fresh, iterations=10**9, seed=args.mcts_seed,
                                            preset=preset).solve(
                            Termination(max_seconds=args.seconds, clock=clock)).to_json()
                        seconds = time.perf_counter() - t0
                    move_value = values[ids.index(answer["agent_nodes"][1])]
                    scale = max(abs(exact), 1e-9)
                    gap = (exact - move_value) / scale
                    within[preset] += gap <= args.tolerance
                    value_gap = abs(answer["value"] - exact) / scale
                    estimates[preset] += value_gap <= args.tolerance
                    lo, hi = answer["value_lower"], answer["value_upper"]
                    interval = f"[{lo:.2f}, {hi:.2f}]" if None not in (lo, hi) else "-"
                    attempt = answer["stats"].get("exact")
                    sliced = "-" if attempt is None else "solved" if attempt["solved"] else "cut"
                    solved[preset] += sliced == "solved"
                    print(f"| {label} | {agent} | {guard} | {preset} | {exact:.3f} | "
                          f"{move_value:.3f} | {100 * gap:.2f} | {answer['value']:.3f} | "
                          f"{100 * value_gap:.2f} | {interval} | {seconds:.2f} | "
                          f"{answer['stats'].get('iterations')} | {sliced} |", flush=True)
    print()
    where = "whole command" if args.whole_command else "search"
    unit = "CPU s" if args.clock == "cpu" else "s"
    for preset in args.presets:
        print(f"{preset}: within {100 * args.tolerance:g}% of exact: {within[preset]}/{total} "
              f"({100 * within[preset] / total:.0f}%) by the move's exact value, "
              f"{estimates[preset]}/{total} ({100 * estimates[preset] / total:.0f}%) by the "
              f"reported value; {solved[preset]} answered by the exact slice; "
              f"{failed[preset]} commands without an answer; "
              f"T = {args.horizon}, P = {args.penalty:g}, {args.seconds:g} {unit} per {where}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
