"""``roadmap-stealth reproduce EXPERIMENT|all``: the paper's evaluation in one command."""

from __future__ import annotations

import argparse
import shlex

from ..config import EXPERIMENT_SIZES, EXPERIMENTS
from .common import check_outputs, parameters_named
from .executor_options import add_executor_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "reproduce",
        help="regenerate the paper's tables and figures (CSV, PNG, REPORT.md)",
        description="Run the paper's evaluation (Section V) and what users ask next; write per "
        "experiment a CSV table, a PNG figure and a section of DIR/REPORT.md that sets our "
        "numbers beside the paper's. Experiments: " + ", ".join(EXPERIMENTS) + ".",
    )
    parser.add_argument("experiments", nargs="+", metavar="EXPERIMENT",
                        choices=["all", *EXPERIMENTS],
                        help="one or more of: all, " + ", ".join(EXPERIMENTS))
    sizes = parser.add_mutually_exclusive_group()  # --quick --size full: which one was meant?
    sizes.add_argument("--quick", action="store_const", const="quick", dest="size",
                       help="shrunk sizes: 'all' finishes in a few minutes on 2 cores")
    sizes.add_argument("--size", choices=EXPERIMENT_SIZES, dest="size",
                       help="smoke (seconds, for tests), quick (= --quick) or full (the "
                       "paper's sizes; the default)")
    parser.add_argument("-o", "--output", default="reproduction", metavar="DIR",
                        help="output directory (default: ./reproduction)")
    add_executor_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="base seed of every trial (default 0)")
    parser.set_defaults(func=run, size=None)


def canonical_command(args: argparse.Namespace) -> str:
    """The command line that reproduces this run (what REPORT.md quotes)."""
    words = ["roadmap-stealth", "reproduce", *args.experiments]
    size = args.size or "full"
    words += ["--quick"] if size == "quick" else [] if size == "full" else ["--size", size]
    words += ["-o", args.output]
    if args.executor != "local":
        words += ["--executor", args.executor]
    if args.seed:
        words += ["--seed", str(args.seed)]
    return " ".join(shlex.quote(w) for w in words)


def run(args: argparse.Namespace) -> int:
    from ..experiments import run_experiments  # here: --help need not load the experiments

    check_outputs(folder=args.output)
    with parameters_named(name="executor", address="ray_address"):  # make_executor's names
        sections = run_experiments(
            args.experiments, args.output, size=args.size or "full", seed=args.seed,
            executor=args.executor, workers=args.workers, ray_address=args.ray_address,
            progress=not args.no_progress, command=canonical_command(args),
        )
    for section in sections:
        for path in section.files:
            print(path)
    print(f"{args.output}/REPORT.md")
    return 0
