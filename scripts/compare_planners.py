"""Compare mission planners (MCTS against greedy, cautious, random) over online missions on the
office, the 100 m building and the paper's grid, against every guard policy, several seeds.

Usage: python scripts/compare_planners.py -o DIR [--steps 30] [--horizon 3] [--iterations 300]
       [--penalty 10] [--seeds 0 1 2] [--planners mcts greedy cautious random]
       [--guards minimax random patrol chase] [--plans office building_100m paper_25x15]
       python scripts/compare_planners.py -o DIR --from-csv A/planners.csv B/planners.csv

Writes DIR/planners.csv (one row per mission), DIR/planners.md (mean +- standard deviation over
seeds, also printed) and DIR/planners.png. Deterministic: same arguments, same CSV (apart from
the timing columns).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from roadmap_stealth.atomic import atomic_write
from roadmap_stealth.experiments.planner_comparison import (
    DEFAULT_PLANNERS,
    DEFAULT_PLANS,
    comparison_figure,
    read_results,
    run_comparison,
    summary_table,
    write_results,
)
from roadmap_stealth.online import GUARD_POLICIES


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", required=True, metavar="DIR")
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--horizon", type=int, default=3, help="search planners' horizon H")
    parser.add_argument("--iterations", type=int, default=300, help="MCTS iterations per step")
    parser.add_argument("--penalty", type=float, default=10.0, help="P per detection")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--planners", nargs="+", default=list(DEFAULT_PLANNERS))
    parser.add_argument("--guards", nargs="+", default=list(GUARD_POLICIES))
    parser.add_argument("--plans", nargs="+", default=[p.label for p in DEFAULT_PLANS],
                        help="labels of the bundled plans (default: all three)")
    parser.add_argument("--from-csv", nargs="+", type=Path, default=None, metavar="CSV",
                        help="run nothing: join these planners.csv files into one table/figure")
    args = parser.parse_args(argv)

    by_label = {p.label: p for p in DEFAULT_PLANS}
    unknown = [p for p in args.plans if p not in by_label]
    if unknown:
        print(f"error: unknown plan {unknown[0]!r}; choose from {', '.join(by_label)}",
              file=sys.stderr)
        return 2
    start = time.perf_counter()
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    done: list[dict] = []

    def progress(row: dict) -> None:  # the CSV so far survives an interrupted run
        done.append(row)
        write_results(done, out / "planners.csv")
        print(f"{time.perf_counter() - start:7.1f}s {row['plan']} {row['planner']} vs "
              f"{row['guard_policy']} seed {row['seed']}: value {row['value']:.1f}, area "
              f"{row['area']:.1f}, detections {row['detections']}", file=sys.stderr, flush=True)

    if args.from_csv:
        rows = read_results(args.from_csv)
    else:
        rows = run_comparison([by_label[p] for p in args.plans], args.planners, args.guards,
                              args.seeds, steps=args.steps, horizon=args.horizon,
                              penalty=args.penalty, iterations=args.iterations,
                              progress=progress)
    write_results(rows, out / "planners.csv")
    table = summary_table(rows)
    with atomic_write(out / "planners.md") as fh:
        fh.write(table + "\n")
    comparison_figure(rows, out / "planners.png")
    print(table)
    print(f"wrote {out / 'planners.csv'}, {out / 'planners.md'}, {out / 'planners.png'} "
          f"({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
