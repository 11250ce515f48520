"""``roadmap-stealth info``: what was loaded from a floor plan file, so a wrong reading shows
at once (format, units, free area, bounds, components, holes, grid, CRS, notes)."""

from __future__ import annotations

import argparse

from .common import add_map_argument, load_map, print_json


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "info",
        help="what a floor plan file was read as: format, units, free area, bounds, parts",
        description="Load MAP and describe what was read: format, units, free area, bounds in "
        "the file's coordinates, connected components and holes, grid size and resolution "
        "where there is one, CRS (none for local frames) and any notes.",
    )
    add_map_argument(parser)
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (keys format, units, free_area, bounds, "
                        "components, holes, crs, notes, ...)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..planinfo import format_info, plan_info

    plan = load_map(args)
    info = plan_info(plan)
    if args.json:
        print_json(info)
    else:
        print(format_info(info))
    return 0
