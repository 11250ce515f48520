"""Argument helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import sys
from collections.abc import Iterator
from typing import Any

from ..atomic import check_writable
from ..config import AREA_MODELS
from ..errors import PARAMETER, InputError, RoadmapStealthError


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
        help="floor plan file (.txt/.grid ASCII grid, .map MovingAI grid, .yaml ROS map_server "
        "map, .geojson/.json, .svg, .dxf, IMDF folder or .zip); format from extension",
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
    parser.add_argument(
        "--crs", default=None, metavar="CRS",
        help="GeoJSON: CRS of the file's coordinates (e.g. EPSG:4326; 'local' = use them as "
        "they are); default: the file's crs member, else longitude/latitude when they look so",
    )
    parser.add_argument(
        "--roles", default=None, metavar="KEY=VALUE:ROLE,...",
        help="GeoJSON: feature roles (floor, wall, obstacle, window, glass, railing, barrier, "
        "door, ignore) by property, ahead of the automatic reading (WRLD, IMDF, OSM, role)",
    )
    parser.add_argument(
        "--layers", default=None, metavar="NAME:ROLE,...",
        help="DXF: roles of layers (floor, wall, obstacle, window, glass, railing, barrier, "
        "door, ignore), ahead of the defaults for common names (wall, A-WALL, door, A-GLAZ, ...)",
    )
    parser.add_argument(
        "--level", default=None, metavar="LEVEL",
        help="IMDF: the level to load, by id, short name or ordinal (default: ordinal 0, else "
        "the lowest); GeoJSON: a level=* value such as 0, 1 or -1 (OSM indoor, also z_order or "
        "ordinal; default: 0, else the lowest); CubiCasa SVG: the storey, N or Floor-N "
        "(default: the first)",
    )
    parser.add_argument(
        "--unknown",
        choices=["blocked", "free"],
        default=None,
        help="occupancy maps (.yaml) only: read unknown cells as blocked (default: the safe "
        "reading, unexplored space may hold walls) or as free floor",
    )
    parser.add_argument(
        "--simplify", type=any_float, default=None, metavar="TOL",
        help="grids and occupancy maps only: simplify the pixel-exact outline to within TOL "
        "plan units (metres for ROS maps); a note states the area it changed (default: exact)",
    )


#: Options holding points the user types in the file's own coordinates.
POINT_OPTIONS = ("at", "agent", "guard", "goal", "patrol")


def load_map(args: argparse.Namespace):
    """Load MAP with the map options, then bring every typed point (``POINT_OPTIONS``, graph
    ``--point``s) from the file's coordinates into the plan's frame: the one place this
    happens, so ``--at`` and ``--agent`` are longitude/latitude for a geographic file."""
    from ..loaders import load_plan

    plan = load_plan(args.map, repair=args.repair, scale=args.scale, crs=args.crs,
                     roles=args.roles, level=args.level, layers=args.layers,
                     unknown=args.unknown, simplify=getattr(args, "simplify", None))
    if getattr(args, "simplify", None) is not None and args.command not in ("info", "visibility"):
        note(plan.notes[-1])  # what the simplification changed (those two print every note)
    if plan.frame is None:
        return plan
    for name in (*POINT_OPTIONS, "points"):
        value = getattr(args, name, None)
        if isinstance(value, tuple):
            setattr(args, name, plan_point(plan, value))
        elif isinstance(value, list) and value and all(isinstance(v, tuple) for v in value):
            setattr(args, name, [plan_point(plan, v) for v in value])
    return plan


def plan_point(plan, point: tuple[float, float]) -> tuple[float, float]:
    """A point typed in the file's coordinates, in the plan's frame."""
    x, y = plan.from_file([point])[0]
    return float(x), float(y)


def file_points(plan, points) -> list[list[float]]:
    """Points of the plan's frame as [x, y] lists in the file's own coordinates (for output)."""
    pts = list(points)
    return plan.to_file(pts).tolist() if pts else []


def add_game_arguments(parser: argparse.ArgumentParser, starts: str = "start",
                       required: bool = True, team: bool = False) -> None:
    """Starts, staying and sensing ranges: the game options of ``solve`` and ``simulate``
    (``required=False``: the caller checks which starts are given, as ``sweep`` does).
    ``team``: ``--guard`` may be repeated (one start per guard of a team, ``args.guard`` a list
    in the order given) and ``--guard-range`` given once for all or once per guard
    (:func:`guard_ranges`); otherwise ``args.guard`` is one point and ``--guard-range`` one
    range."""
    repeated = {"action": "append"} if team else {}
    parser.add_argument("--agent", type=parse_point, required=required, metavar="X,Y",
                        help="agent start (snapped to the nearest node in sight)")
    parser.add_argument("--guard", type=parse_point, required=required, metavar="X,Y",
                        help="guard start (snapped to the nearest node in sight)" + (
                            "; repeat it for a team of guards, numbered 1, 2, ... in the "
                            "order given" if team else ""), **repeated)
    parser.add_argument("--no-stay", action="store_true", help="players may not wait in place")
    parser.add_argument("--agent-range", type=positive_float, default=None, metavar="R",
                        help="agent sensing range (default unlimited)")
    parser.add_argument("--guard-range", type=positive_float, default=None, metavar="R",
                        help="guard sensing range (default unlimited)" + (
                            ": once for every guard, or once per guard in --guard order"
                            if team else ""), **repeated)
    parser.add_argument("--snap-tolerance", type=positive_float, default=None, metavar="D",
                        help=f"farthest a {starts} may be from its node (default: the larger of "
                        "the graph's longest edge and the plan's largest clearance)")
    parser.add_argument("--area-model", choices=AREA_MODELS, default="auto",
                        help="how seen areas are computed: exact atomic regions, a raster "
                        "(an estimate with a stated error bound, never claimed optimal), or "
                        "auto: exact while the visibility polygons are few enough, raster "
                        "beyond (default; docs/scale.md)")
    parser.add_argument("--raster-cell", type=positive_float, default=None, metavar="D",
                        help="the raster's cell side, in plan units (default: the plan's "
                        "bounding box in about 2**18 cells)")
    add_geojson_argument(parser, "the agent's and guard's paths and the area the agent saw")


def guard_starts(args: argparse.Namespace) -> list[tuple[float, float]]:
    """Every ``--guard`` given, in order (one point for a command without teams)."""
    guard = args.guard
    if guard is None:
        return []
    return list(guard) if isinstance(guard, list) else [guard]


def guard_ranges(args: argparse.Namespace) -> float | tuple[float, ...] | None:
    """``--guard-range`` as the game takes it: None (unlimited), one range for every guard, or
    a tuple of one per guard, in ``--guard`` order; InputError when given another number of
    times than once or once per guard."""
    ranges = args.guard_range
    if not isinstance(ranges, list):
        return ranges
    guards = len(guard_starts(args))
    if len(ranges) == 1:
        return ranges[0]
    if len(ranges) != guards:
        raise InputError(f"given {len(ranges)} times for {guards} guard"
                         f"{'s' if guards != 1 else ''}: give it once for every guard or once "
                         "per guard, in --guard order", "guard_range")
    return tuple(ranges)


def game_options(args: argparse.Namespace, **extra: Any) -> Any:
    """The :class:`~roadmap_stealth.game.GameOptions` of :func:`add_game_arguments`' options
    (``extra``: more fields, e.g. the reward of ``solve``)."""
    from ..game import GameOptions

    return GameOptions(allow_stay=not args.no_stay, agent_range=args.agent_range,
                       guard_range=guard_ranges(args), snap_tolerance=args.snap_tolerance,
                       area_model=args.area_model, raster_cell=args.raster_cell, **extra)


def paths_to_file(plan, data: dict) -> dict:
    """The paths of a result's JSON (``agent_path``, ``guard_path`` or every guard's in
    ``guard_paths``) in the file's own coordinates."""
    if plan.frame is not None:
        for key in ("agent_path", "guard_path"):
            if data.get(key) and None not in data[key]:
                data[key] = file_points(plan, data[key])
        if "guard_paths" in data:
            data["guard_paths"] = [file_points(plan, p) if p and None not in p else p
                                   for p in data["guard_paths"]]
    return data


def write_play_geojson(plan, path: str, agent, guards, agent_range: float | None,
                       **properties) -> None:
    """--geojson of solve and simulate: the agent's path, every guard's (``guards``: one path,
    or a list of one path per guard) and what the agent saw along its path."""
    from ..export import play_collection, seen_region, write_geojson

    seen = seen_region(plan, agent, range=agent_range)
    write_geojson(path, play_collection(plan, agent, guards, seen, **properties))


def add_geojson_argument(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("--geojson", default=None, metavar="FILE.geojson",
                        help=f"also write {what} as GeoJSON in the map file's own coordinates "
                        "(longitude/latitude for a geographic file), to lay over the plan in a GIS")


def add_horizon_penalty_arguments(parser: argparse.ArgumentParser, horizon_help: str) -> None:
    """``-T/-H/--horizon`` and ``-P/--penalty``, parsed alike by every command: any integer and
    any number here, their ranges checked by the game (one error naming the quantity)."""
    parser.add_argument("-T", "-H", "--horizon", type=integer, required=True, metavar="T",
                        help=horizon_help)
    parser.add_argument("-P", "--penalty", type=any_float, required=True, metavar="PENALTY",
                        help="value lost per detection (>= 0)")


def add_budget_arguments(group: argparse._ActionsContainer, per: str) -> None:
    """``--max-nodes`` and ``--max-seconds`` (0 allowed: stop at once with the fallback
    answer); ``per`` says what one budget covers, e.g. " per planning step". Ranges are the
    library's (:func:`check_budgets`)."""
    group.add_argument("--max-nodes", type=integer, default=None, metavar="N",
                       help=f"budget{per}: stop after N created nodes (answer may not be optimal)")
    group.add_argument("--max-seconds", type=any_float, default=None, metavar="S",
                       help=f"budget{per}: stop after S seconds (answer may not be optimal)")


def import_stages() -> None:
    """Import the pipeline's stages (readers, roadmaps, game, search) now: a command that starts
    its ``--max-seconds`` clock after this counts planning, not Python's imports
    (docs/errors.md, "What each budget counts")."""
    for stage in ("loaders", "roadmaps", "game", "search"):
        importlib.import_module(f"roadmap_stealth.{stage}")


def check_budgets(args: argparse.Namespace) -> None:
    """Refuse bad --max-nodes/--max-seconds before any heavy work, by the library's own check."""
    from ..search.termination import Termination

    Termination(max_nodes=args.max_nodes, max_seconds=args.max_seconds)


def is_page(output: str | None) -> bool:
    """True when an output name asks for the interactive page (``.html``)."""
    return output is not None and output.lower().endswith((".html", ".htm"))


def check_outputs(*files: str | None, folder: str | None = None) -> None:
    """Refuse, before any work, output files (None: not asked for) or an output folder that
    could not be written at the end."""
    for path in files:
        if path is not None:
            check_writable(path)
    if folder is not None:
        check_writable(folder, folder=True)


@contextlib.contextmanager
def parameters_named(**names: str) -> Iterator[None]:
    """Errors from the library calls inside speak of the library's parameters; where an option
    fills a parameter of another name (``build_roadmap(..., seed=args.graph_seed)``), say which
    (``parameters_named(seed="graph_seed")``) so that the error names that option."""
    try:
        yield
    except RoadmapStealthError as exc:
        def rename(match) -> str:
            name, value = names.get(match.group(1), match.group(1)), match.group(2)
            return f"`{name}`" if value is None else f"`{name}={value}`"

        source = names.get(exc.source, exc.source) if exc.source else exc.source
        raise exc.rewritten(PARAMETER.sub(rename, exc.message), source) from exc


def note(text: str) -> None:
    """Print ``roadmap-stealth: note: text`` on stderr (not a failure; the command goes on)."""
    from . import PROG

    print(f"{PROG}: note: {text}", file=sys.stderr)


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=None, separators=(",", ":"))
    sys.stdout.write("\n")

