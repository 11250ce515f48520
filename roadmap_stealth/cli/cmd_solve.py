"""``roadmap-stealth solve``: the exact (or budgeted) stealth game on a floor plan.

Exit codes: 0 solved (optimal, or budget reached: the answer says ``optimal: false``); 2 bad
input; 130 interrupted by Ctrl-C (the best answer so far is still printed and plotted, marked
incomplete).
"""

from __future__ import annotations

import argparse
import sys
import time

from ..config import MCTS_DEFAULT_ITERATIONS
from . import PROG
from .behaviour_options import (
    add_behaviour_arguments,
    behaviour_json,
    behaviour_summary,
    behaviours_from_args,
    check_behaviour_method,
)
from .cmd_plot import check_image_suffix
from .common import (
    add_budget_arguments,
    add_game_arguments,
    add_horizon_penalty_arguments,
    add_map_argument,
    check_budgets,
    check_outputs,
    file_points,
    game_options,
    guard_ranges,
    guard_starts,
    import_stages,
    integer,
    is_page,
    load_map,
    note,
    parse_point,
    paths_to_file,
    positive_float,
    print_json,
    write_play_geojson,
)
from .graph_options import add_graph_arguments, graph_from_args
from .mcts_options import add_mcts_arguments, mcts_options


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "solve",
        help="solve the stealth game (agent explores, guard hunts) exactly or within a budget",
        description="Snap the starts to the roadmap, build the game (exact visibility, "
        "detections, seen-area arrangement) and solve it by game-tree search.",
    )
    add_map_argument(parser)
    add_graph_arguments(parser)
    add_game_arguments(parser, team=True)
    add_horizon_penalty_arguments(parser, "number of steps (each: agent moves, then guard moves)")
    parser.add_argument("--method", default="minimax",
                        help="bruteforce | alphabeta | minimax (default) | mcts")
    parser.add_argument("--prune", default=None, metavar="RULE,...",
                        help="pruning rules to use (minimax default: all); 'none' for none")
    parser.add_argument("--order", choices=["given", "random"], default=None,
                        help="child order (random: seeded by --seed; default: the method's own, "
                        "given for the exact solvers, the preset's for mcts)")
    parser.add_argument("--seed", type=integer, default=None, help="seed for random orders")
    add_budget_arguments(parser, "")
    parser.add_argument("--reward", choices=["exploration", "goal"], default="exploration",
                        help="exploration: area seen (default); goal: reward for nearing --goal")
    parser.add_argument("--goal", type=parse_point, default=None, metavar="X,Y",
                        help="goal point for --reward goal (snapped to a node)")
    parser.add_argument("--goal-weight", type=positive_float, default=100.0, metavar="W",
                        help="goal reward on reaching the goal (default 100)")
    add_mcts_arguments(parser.add_argument_group("MCTS options"), MCTS_DEFAULT_ITERATIONS)
    add_behaviour_arguments(parser)
    parser.add_argument("--no-policy", action="store_true",
                        help="skip the step-2 policy (the extra searches it needs)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("-o", "--output", metavar="FILE.png", default=None,
                        help="write a picture of the plan, both paths and the seen region; "
                        "FILE.html: an interactive page that plays the solution step by step")
    parser.set_defaults(func=run)


def _rules(text: str | None):
    if text is None:
        return None
    if text.strip().lower() == "none":
        return ()
    return [r.strip() for r in text.split(",") if r.strip()]


def run(args: argparse.Namespace) -> int:
    from ..search import check_tree, solve

    import_stages()  # before the clock: the budget counts planning, not imports
    started = time.perf_counter()
    game, plan, options = _build_game(args, started)
    # --max-seconds covers the whole command's planning (reading the plan, its roadmap, the
    # game's build, the search): the search gets what is left, also after a build announced
    # over the budget (docs/errors.md; a search with 0 s left returns its proven fallback)
    budget = (None if args.max_seconds is None
              else max(0.0, args.max_seconds - (time.perf_counter() - started)))
    # refuses a hopeless tree before the search starts (solve() would too, after the notes)
    advice = check_tree(game, args.method, max_nodes=args.max_nodes,
                        max_seconds=budget, iterations=options.get("iterations"))
    if advice:
        note(advice)
    result = solve(game, args.method, prune=_rules(args.prune), order=args.order, seed=args.seed,
                   max_nodes=args.max_nodes, max_seconds=budget, **options)
    seconds = time.perf_counter() - started
    # the answer first (at once after Ctrl-C, and kept if a file cannot be written), then files
    if args.json:
        print_json(_json_answer(args, plan, game, result, seconds))
    else:
        _print_answer(args, plan, game, result, seconds)
    sys.stdout.flush()
    if args.output and is_page(args.output):
        from ..viewer import solve_page_scene, write_page

        write_page(args.output, solve_page_scene(result))
    elif args.output:
        from ..plotting.solutions import plot_solution

        plot_solution(plan, game, result, args.output)
        if not args.json:
            print(f"wrote {args.output}")
    if args.geojson:
        write_play_geojson(plan, args.geojson, result.agent_positions, _guard_paths(result),
                           args.agent_range, value=result.value, detections=result.detections)
    if result.interrupted:
        print(f"{PROG}: interrupted: the answer above is the best found so far (incomplete)",
              file=sys.stderr)
        return 130
    if not result.optimal:
        print(f"{PROG}: budget reached: the answer is not proven optimal", file=sys.stderr)
    return 0


def _build_game(args: argparse.Namespace, started: float):
    """(game, plan, solver options): every option checked before the heavy work, then the
    plan, the roadmap and the game built (the build's budget counts the time since
    ``started``); the starts' snapping printed as notes."""
    from ..game import BuildBudget, build_game
    from ..search import solver_class

    solver = solver_class(check_behaviour_method(args))
    solver.check_rules(_rules(args.prune))  # fail before any heavy work
    solver.check_team(len(guard_starts(args)))
    check_budgets(args)
    guard_ranges(args)  # a count that fits neither once nor once per guard: before the work
    if args.output and not is_page(args.output):
        check_image_suffix(args.output)
    check_outputs(args.output, args.geojson)
    options = mcts_options(args, args.method == "mcts", MCTS_DEFAULT_ITERATIONS, "--method")
    if args.no_policy:
        options["policy"] = False
    plan = load_map(args)
    guards = guard_starts(args)
    graph = graph_from_args(plan, args, extra_points=(args.agent, *guards))
    game = build_game(
        plan, graph, agent=args.agent, guard=guards, horizon=args.horizon,
        penalty=args.penalty,
        options=game_options(args, reward=args.reward, goal=args.goal,
                             goal_weight=args.goal_weight),
        budget=BuildBudget(max_seconds=args.max_seconds,
                           spent_seconds=time.perf_counter() - started, notify=note),
    )
    game = behaviours_from_args(args, plan, game)
    for name, snap in game.build_info.snaps.items():
        (px, py), (x, y) = file_points(plan, [snap.point, game.positions[snap.node]])
        print(f"{name} start ({px:.10g}, {py:.10g}) snapped to node {snap.node} "
              f"at ({x:.10g}, {y:.10g}), {snap.distance:.3g} away", file=sys.stderr)
    return game, plan, options


def _json_answer(args: argparse.Namespace, plan, game, result, seconds: float) -> dict:
    """The answer as JSON; points in the map file's own coordinates."""
    data = paths_to_file(plan, result.to_json())
    data["solve_seconds"] = data["seconds"]
    data["seconds"] = seconds
    data["snapped"] = {
        name: {"node": snap.node, "position": file_points(plan, [game.positions[snap.node]])[0],
               "distance": snap.distance, "requested": file_points(plan, [snap.point])[0]}
        for name, snap in game.build_info.snaps.items()
    }
    data["horizon"], data["penalty"] = game.horizon, game.penalty
    data.update(behaviour_json(game, result))
    if args.output:
        data["output"] = args.output
    return data


def _print_answer(args: argparse.Namespace, plan, game, result, seconds: float) -> None:
    digits = 6 if plan.frame is None else 10  # degrees need more digits than metres
    status = "optimal" if result.optimal else "NOT proven optimal (budget or interrupt)"
    print(f"value {result.value:.6f} ({status})")
    if not result.optimal and (result.value_lower, result.value_upper) != (None, None):
        lo, hi = (f"{v:.6f}" if v is not None else "unknown"
                  for v in (result.value_lower, result.value_upper))
        print(f"proven value interval [{lo}, {hi}]")
    for line in behaviour_summary(result, plan):
        print(line)
    print(f"reward {result.reward:.6f}, area seen {result.area:.6f}, "
          f"detections {result.detections}, penalty {game.penalty:g}")
    for who, path in (("agent", result.agent_positions), *_named_guard_paths(result)):
        print(f"{who} path: " + " ".join(f"({x:.{digits}g},{y:.{digits}g})"
                                       for x, y in file_points(plan, path)))
    print(f"method {result.method}, rules {','.join(result.prune) or 'none'}, "
          f"nodes {result.nodes}, {seconds:.3f} s")


def _guard_paths(result) -> list:
    """One guard's positions, or every guard's (a list per guard) against a team."""
    return result.guard_positions if result.team_size == 1 else result.guard_paths_positions


def _named_guard_paths(result) -> list[tuple[str, list]]:
    """("guard", positions) for one guard; ("guard 1", ...), ... for a team."""
    if result.team_size == 1:
        return [("guard", result.guard_positions)]
    return [(f"guard {k}", path) for k, path in enumerate(result.guard_paths_positions, 1)]
