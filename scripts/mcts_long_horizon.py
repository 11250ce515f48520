"""Long horizons: plain MCTS against MCTS with macro-actions under the same time budget, on the
office, the 100 m building and the paper's 25 x 15 grid (horizons 20, 30, 40 by default).

Usage: python scripts/mcts_long_horizon.py -o DIR [--seconds 1] [--horizons 20 30 40]
       [--starts 4] [--penalty 10] [--mission-steps 10 [--missions-only]] [--guard chase]
       [--plans office building_100m paper_25x15] [--variants plain macro reuse macro+reuse]
       python scripts/mcts_long_horizon.py -o DIR --from-csv A/long_horizon.csv ...

Each search's plan is judged open-loop against the guard that knows it (exact fewest
detections); with --mission-steps N each variant also flies an N-step online mission. Writes
DIR/long_horizon.csv, DIR/long_horizon.md (also printed) and DIR/long_horizon.png.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from roadmap_stealth.errors import InputError
from roadmap_stealth.experiments.long_horizon import (
    COLUMNS,
    check_variants,
    run_long_horizon,
    write_outputs,
    write_results,
)
from roadmap_stealth.experiments.planner_comparison import DEFAULT_PLANS, plans_by_label
from roadmap_stealth.experiments.report import read_csv

NUMERIC = ("nodes", "horizon", "start", "detections", "seconds_budget", "area", "value")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", required=True, metavar="DIR")
    parser.add_argument("--seconds", type=float, default=1.0, help="budget per search")
    parser.add_argument("--horizons", type=int, nargs="+", default=[20, 30, 40])
    parser.add_argument("--starts", type=int, default=4, help="start pairs per plan")
    parser.add_argument("--penalty", type=float, default=10.0)
    parser.add_argument("--mission-steps", type=int, default=0)
    parser.add_argument("--missions-only", action="store_true",
                        help="with --mission-steps: skip the open-loop plans")
    parser.add_argument("--guard", default="chase", help="the missions' guard policy")
    parser.add_argument("--variants", nargs="+", default=["plain", "macro"],
                        help="plain, macro, reuse (missions only), macro+reuse")
    parser.add_argument("--plans", nargs="+", default=[p.label for p in DEFAULT_PLANS])
    parser.add_argument("--from-csv", nargs="+", type=Path, default=None, metavar="CSV")
    args = parser.parse_args(argv)
    try:
        plans = plans_by_label(args.plans)
        check_variants(args.variants)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    if args.from_csv:
        rows = [{k: (float(row[k]) if k in NUMERIC else row[k]) for k in COLUMNS}
                for path in args.from_csv for row in read_csv(path)]
    else:
        rows = run_long_horizon(plans, args.horizons, args.starts, seconds=args.seconds,
                                penalty=args.penalty, mission_steps=args.mission_steps,
                                guard_policy=args.guard, variants=args.variants,
                                progress=_Progress(out / "long_horizon.csv"),
                                plans_too=not args.missions_only)
    print(write_outputs(rows, out))
    return 0


class _Progress:
    """Rewrites the CSV after every row (an interrupted run keeps what it measured) and logs
    the row on stderr."""

    def __init__(self, csv_path: Path) -> None:
        self.csv_path, self.rows, self.t0 = csv_path, [], time.perf_counter()

    def __call__(self, row: dict) -> None:
        self.rows.append(row)
        write_results(self.rows, self.csv_path)
        print(f"{time.perf_counter() - self.t0:7.1f}s {row['plan']} H={row['horizon']} start "
              f"{row['start']} {row['kind']} {row['variant']}: value {row['value']:.1f} (area "
              f"{row['area']:.1f}, {row['detections']} det.)", file=sys.stderr, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
