"""The default ``solve`` on every real sample and bundled map, as a new user would run it.

    python scripts/bench_real_maps.py [-T 6] [-P 5] [--seed 0] [--only SUBSTRING ...]
                                      [--timeout 600] [--markdown] [--against CHECKOUT]
                                      [--same-play]

For each plan (every file under tests/data/real, see its SOURCES.md, and the bundled maps) two
seeded random points of one connected piece of the free space (the largest) are drawn, and
``roadmap-stealth solve PLAN --agent A --guard G -T 6 -P 5 --json`` runs in a fresh process.
Prints one row per plan: the whole command's wall time (interpreter start included), its CPU
time (user + system: what the machine's load does not stretch), the search's share
(``solve_seconds`` of the JSON), the value, or the last line of the refusal.

``--against CHECKOUT`` (another version's source tree) runs the same command with that
version's package first on the path, right before each of this version's runs, and prints both
CPU times and whether the answers agree: the same paths and node count, values within 1e-9.
``--same-play`` compares the play alone (paths, step-2 policy, values within 1e-9), not the node
count: for a change to the pruning, which may create other nodes but must answer the same.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.prepared import prep

from roadmap_stealth.loaders import bundled_map, bundled_maps, load_plan
from roadmap_stealth.testing import plan_files

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT / "tests" / "data" / "real"
def start_points(plan, seed: int) -> list[list[float]]:
    """Two seeded random points of the largest connected piece of the free space, in the
    file's own coordinates."""
    pieces = sorted(getattr(plan.free, "geoms", [plan.free]), key=lambda g: -g.area)
    piece = prep(pieces[0])
    x0, y0, x1, y1 = pieces[0].bounds
    rng = np.random.default_rng(seed)
    found: list[tuple[float, float]] = []
    while len(found) < 2:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if piece.contains(shapely.Point(x, y)):
            found.append((float(x), float(y)))
    return plan.to_file(found).tolist()


def solve_args(path: Path, points, horizon: int, penalty: float) -> list[str]:
    """The ``solve`` command line for these start points (full float reprs, so both versions
    of a comparison snap the same points)."""
    (ax, ay), (gx, gy) = points
    return ["solve", str(path), "--agent", f"{ax!r},{ay!r}", "--guard", f"{gx!r},{gy!r}",
            "-T", str(horizon), "-P", str(penalty)]


def run_solve(path: Path, points, horizon: int, penalty: float, timeout: float,
              source: Path | None = None) -> dict:
    """One ``solve --json`` in a fresh interpreter (``source``: the package from that source
    tree instead): wall time, search time, value or error."""
    argv = [sys.executable, "-m", "roadmap_stealth", *solve_args(path, points, horizon, penalty),
            "--json"]
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    if source is not None:
        env["PYTHONPATH"] = str(source)
    started = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=env,
                              cwd=source or ROOT)  # python -m puts the working folder first
    except subprocess.TimeoutExpired:
        return {"wall": time.perf_counter() - started, "cpu": float("nan"),
                "error": f"timeout {timeout:g} s"}
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        return {"wall": wall, "cpu": cpu,
                "error": lines[-1] if lines else f"exit {proc.returncode}"}
    data = json.loads(proc.stdout)
    return {"wall": wall, "cpu": cpu, "search": data["solve_seconds"], "value": data["value"],
            "nodes": data.get("nodes"), "policy": data.get("policy"),
            "paths": (data.get("agent_nodes"), data.get("guard_nodes"))}


def same_answer(a: dict, b: dict, play_only: bool = False) -> bool:
    """Both runs answered with the same paths and node count (``play_only``: the same step-2
    policy instead of the node count) and values within 1e-9."""
    if "value" not in a or "value" not in b:
        return a.get("error") == b.get("error")
    same_search = a["policy"] == b["policy"] if play_only else a["nodes"] == b["nodes"]
    return (a["paths"] == b["paths"] and same_search
            and abs(a["value"] - b["value"]) <= 1e-9 * max(1.0, abs(a["value"])))


def _answer_text(row: dict) -> str:
    if "value" not in row:
        return f"refused: {row['error']}"
    return (f"value {row['value']!r}, nodes {row['nodes']}, paths {row['paths']}, "
            f"policy {row['policy']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-T", type=int, default=6)
    parser.add_argument("-P", type=float, default=5.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", nargs="*", default=None, help="plans whose path contains any")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--markdown", action="store_true", help="rows as a markdown table")
    parser.add_argument("--against", type=Path, default=None,
                        help="another version's source tree, run side by side")
    parser.add_argument("--same-play", action="store_true",
                        help="with --against: compare paths, policy and values, not node counts")
    args = parser.parse_args()
    plans = plan_files(REAL) + [bundled_map(name) for name in bundled_maps()]
    if args.only:
        plans = [p for p in plans if any(s in str(p) for s in args.only)]
    if args.markdown:
        print("| plan | whole command, wall (s) | CPU (s) | of which the search (s) | value |")
        print("|---|---:|---:|---:|---|")
    for path in plans:
        name = (str(path.relative_to(REAL)) if path.is_relative_to(REAL)
                else f"bundled {path.name}")
        try:
            points = start_points(load_plan(path), args.seed)
        except Exception as exc:  # noqa: BLE001  (a plan that does not load is a row too)
            print(f"{name}: does not load: {exc}", flush=True)
            continue
        if args.against is not None:
            other = run_solve(path, points, args.T, args.P, args.timeout, args.against)
        row = run_solve(path, points, args.T, args.P, args.timeout)
        search = f"{row['search']:.3f}" if "search" in row else "-"
        outcome = f"{row['value']:.4f}" if "value" in row else f"refused: {row['error']}"
        if args.against is not None:
            same = same_answer(other, row, args.same_play)
            searched = f"{other['search']:.3f}" if "search" in other else "-"
            print(f"{name:45s} cpu {other['cpu']:7.2f} -> {row['cpu']:7.2f} s  wall "
                  f"{other['wall']:7.2f} -> {row['wall']:7.2f} s  search {searched:>7s} -> "
                  f"{search:>7s}  "
                  f"{outcome}  same {'play' if args.same_play else 'answer'}: {same}",
                  flush=True)
            if not same:  # what the other version answered, to tell a change from a failure
                print(f"{'':45s} other: {_answer_text(other)}\n{'':45s} this:  "
                      f"{_answer_text(row)}", flush=True)
            continue
        if args.markdown:
            print(f"| {name} | {row['wall']:.2f} | {row['cpu']:.2f} | {search} | {outcome} |",
                  flush=True)
        else:
            print(f"{name:45s} {row['wall']:8.2f} s  cpu {row['cpu']:7.2f} s  search "
                  f"{search:>7s}  {outcome}", flush=True)


if __name__ == "__main__":
    main()
