"""``--guard-behaviour``, ``--patrol`` and ``--alert``: guards that follow a behaviour
(docs/semantics.md "Guards with behaviours") instead of hunting the agent."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import GameError
from .common import file_points, parse_point, plan_point

BEHAVIOUR_NAMES = ("adversary", "random", "patrol")


def _route(text: str) -> list[tuple[float, float]]:
    points = [p for p in text.replace(" ", "").split(";") if p]
    if not points:
        raise argparse.ArgumentTypeError("expected X,Y;X,Y;... with at least one point")
    return [parse_point(p) for p in points]


def add_behaviour_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("guard behaviours")
    group.add_argument("--guard-behaviour", action="append", choices=BEHAVIOUR_NAMES,
                       default=None, metavar="adversary|random|patrol",
                       help="how the guards move: adversary (hunts the agent, the default), "
                       "random (uniform over its moves) or patrol (along --patrol); once for "
                       "every guard, or once per guard in --guard order. The value is then "
                       "the agent's expected value")
    group.add_argument("--patrol", dest="patrol_routes", action="append", type=_route,
                       default=None, metavar="X,Y;X,Y;...",
                       help="a patrolling guard's cyclic route (each point snapped to a node); "
                       "once per patrolling guard, in guard order")
    group.add_argument("--alert", action="store_true",
                       help="every guard with a behaviour chases the agent where it last saw it")


def check_behaviour_method(args: argparse.Namespace, guards: int | None = None,
                           posted: bool = False) -> str:
    """The method that will run (``minimax`` on behaving guards is expectimax), checked with
    the behaviour options' counts (``guards``: the game's, default the ``--guard`` count)
    before any heavy work; ``posted``: the last guard is a sweep's posted candidate, which
    cannot patrol. GameError naming the option."""
    if guards is None:
        guards = len(args.guard) if isinstance(args.guard, list) else 1
    names = _check_counts(args.guard_behaviour or ["adversary"], guards, args)
    if posted and names[-1] == "patrol":
        raise GameError("the posted guard cannot patrol: its route, not its post, would decide "
                        "where it walks; give it adversary or random (the last "
                        "--guard-behaviour)", "--guard-behaviour")
    if set(names) == {"adversary"} or args.method == "mcts":
        return args.method
    if args.method not in ("minimax", "expectimax"):
        raise GameError(f"method {args.method} does not solve games with guard behaviours; "
                        "use minimax (exact expectimax) or mcts (sampled chance nodes)",
                        "--method")
    return "expectimax"


def _check_counts(names: list[str], k: int, args: argparse.Namespace) -> list[str]:
    """One behaviour per guard (``names`` once for all, or once per guard), one route per
    patrolling guard, ``--alert`` only with a behaving guard."""
    if len(names) not in (1, k):
        raise GameError(f"give one behaviour for every guard or one per guard ({k}), got "
                        f"{len(names)}", "--guard-behaviour")
    names = names * k if len(names) == 1 else names
    patrolling = names.count("patrol")
    routes = args.patrol_routes or []
    if len(routes) != patrolling:
        raise GameError(f"give one route per patrolling guard ({patrolling}), got "
                        f"{len(routes)}", "--patrol")
    if args.alert and set(names) == {"adversary"}:
        raise GameError("only a guard with a behaviour (random or patrol) can be alert; "
                        "add --guard-behaviour", "--alert")
    return names


def behaviour_list(args: argparse.Namespace, k: int, plan: Any,
                   route: Any = None) -> list[Any] | None:
    """Each of the ``k`` guards' behaviour from the options (None when none is given): a
    patrol's points in the plan's coordinates, or ``route(points)`` of them when given."""
    from ..game.behaviours import make_behaviour

    if args.guard_behaviour is None:
        return None
    names = _check_counts(args.guard_behaviour, k, args)
    behaviours, queue = [], iter(args.patrol_routes or [])
    for name in names:
        points = None
        if name == "patrol":
            points = next(queue)
            if plan.frame is not None:
                points = [plan_point(plan, p) for p in points]
            points = tuple(points) if route is None else route(points)
        behaviours.append(make_behaviour(name, points, alert=args.alert and name != "adversary"))
    return behaviours


def behaviours_from_args(args: argparse.Namespace, plan: Any, game: Any) -> Any:
    """``game`` with the guards' behaviours (a BehaviourGame), or ``game`` itself when every
    guard is an adversary; GameError naming the option for counts that do not match."""
    from ..game.behaviours import with_behaviours
    from ..guards import patrol_route

    _check_counts(args.guard_behaviour or ["adversary"], game.team_size, args)
    tolerance = getattr(getattr(game.build_info, "options", None), "snap_tolerance", None)
    behaviours = behaviour_list(args, game.team_size, plan,
                                lambda points: patrol_route(game, points, plan, tolerance))
    if behaviours is None or all(b.name == "adversary" for b in behaviours):
        return game
    return with_behaviours(game, behaviours)


def behaviour_summary(result: Any, plan: Any = None) -> list[str]:
    """What a user reads of an expected value: expected area, detections, the probability of
    being detected at least once, the first move (at its position in ``plan``'s file
    coordinates) and the most likely line's probability (nothing for a game without
    behaviours)."""
    stats = result.stats
    if "expected_area" in stats:
        lines = ["the value is the agent's expected value over the guards' behaviours",
                 f"expected area {stats['expected_area']:.6f}, expected detections "
                 f"{stats['expected_detections']:.6f}, probability of at least one detection "
                 f"{stats['detection_probability']:.6f}"]
    elif "chance_nodes" in stats:  # MCTS: the chance nodes sampled
        lines = ["the value is the agent's expected value over the guards' behaviours, "
                 "estimated by sampling",
                 f"expected area and detections not computed ({stats['readout']})"]
    elif "readout" in stats:
        return [f"expected area and detections not computed ({stats['readout']})"]
    else:
        return []
    if result.first_move is not None:
        where = ""
        if plan is not None and result.agent_positions[1] is not None:
            x, y = file_points(plan, [result.agent_positions[1]])[0]
            where = f" at ({x:.10g}, {y:.10g})"
        lines.append(f"first move: to node {result.first_move}{where}")
    lines.append("the paths below are the most likely line (each behaving guard on its most "
                 "probable move), of probability "
                 f"{stats.get('line_probability', math.nan):.6g}")
    return lines


def behaviour_json(game: Any, result: Any = None) -> dict[str, Any]:
    """The guards' behaviours for a JSON answer, and the agent's first move (``result``'s);
    nothing for a game without behaviours."""
    behaviours = getattr(game, "behaviours", None)
    if behaviours is None:
        return {}
    data = {"guard_behaviours": [b.name for b in behaviours],
            "alert": [b.alert for b in behaviours],
            "patrol_routes": [list(route) for route in game.routes if route]}
    if result is not None:
        data["first_move"] = result.first_move
    return data
