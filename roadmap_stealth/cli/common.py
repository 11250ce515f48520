"""Argument helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from ..atomic import atomic_write


def parse_point(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` into two finite floats (argparse type)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y but got {text!r}")
    try:
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers X,Y but got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"coordinates must be finite, got {text!r}")
    return x, y


def integer(text: str) -> int:
    """Any integer (argparse type); range checks belong to the library or to the caller."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1 (argparse type)."""
    value = integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def any_float(text: str) -> float:
    """Any number (argparse type); range checks are the library's (one-line errors)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def nonnegative_float(text: str) -> float:
    """A finite number >= 0 (argparse type)."""
    value = any_float(text)
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse type)."""
    value = any_float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "map",
        metavar="MAP",
        help="floor plan file (.txt/.grid ASCII grid, .geojson/.json, .svg); format from extension",
    )
    parser.add_argument(
        "--repair",
        action="store_true",
        help="fix invalid polygons with shapely's make_valid (and say what changed)",
    )
    parser.add_argument(
        "--scale",
        type=positive_float,
        default=None,
        help="SVG only: metres per SVG user unit (default: the file's own, else 1)",
    )


def add_game_arguments(parser: argparse.ArgumentParser, starts: str = "start") -> None:
    """Starts, staying and sensing ranges: the game options of ``solve`` and ``simulate``."""
    parser.add_argument("--agent", type=parse_point, required=True, metavar="X,Y",
                        help="agent start (snapped to the nearest node in sight)")
    parser.add_argument("--guard", type=parse_point, required=True, metavar="X,Y",
                        help="guard start (snapped to the nearest node in sight)")
    parser.add_argument("--no-stay", action="store_true", help="players may not wait in place")
    parser.add_argument("--agent-range", type=positive_float, default=None, metavar="R",
                        help="agent sensing range (default unlimited)")
    parser.add_argument("--guard-range", type=positive_float, default=None, metavar="R",
                        help="guard sensing range (default unlimited)")
    parser.add_argument("--snap-tolerance", type=positive_float, default=None, metavar="D",
                        help=f"farthest a {starts} may be from its node (default: the larger of "
                        "the graph's longest edge and the plan's largest clearance)")


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=None, separators=(",", ":"))
    sys.stdout.write("\n")


def write_json(path: str, obj: Any) -> None:
    with atomic_write(path) as fh:
        json.dump(obj, fh, indent=1)
        fh.write("\n")
