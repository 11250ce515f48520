"""``roadmap-stealth sweep``: guard placement (``--agent`` fixed) or exposure (``--guard`` fixed).

Writes DIR/sweep.csv, DIR/sweep.png, DIR/sweep.geojson and DIR/sweep.html (each atomically).
Exit codes: 0 done; 2 bad input; 130 interrupted by Ctrl-C (the finished rows are written,
marked incomplete).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..config import MCTS_DEFAULT_ITERATIONS
from ..errors import InputError
from . import PROG
from .behaviour_options import add_behaviour_arguments, behaviour_list, check_behaviour_method
from .cmd_solve import _rules
from .common import (
    add_budget_arguments,
    add_game_arguments,
    add_horizon_penalty_arguments,
    add_map_argument,
    check_budgets,
    check_outputs,
    file_points,
    game_options,
    guard_starts,
    integer,
    load_map,
    note,
    parameters_named,
    positive_int,
    print_json,
)
from .executor_options import add_executor_arguments
from .graph_options import add_graph_arguments, graph_from_args
from .mcts_options import add_mcts_arguments, mcts_options


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep",
        help="solve once per candidate start: where to post a guard (--agent fixed) or how "
        "exposed each scout start is (--guard fixed)",
        description="Build the game once, then solve it for every candidate start of the player "
        "not fixed: with --agent fixed, every guard post (guard placement; the best post has the "
        "lowest value); with --guard fixed, every agent start (exposure; the safest start has "
        "the highest value). Writes DIR/sweep.csv, DIR/sweep.png and DIR/sweep.geojson. With "
        "--guard-behaviour the values are exact expected values against the behaving guards "
        "(method minimax; mcts estimates them); the posted guard of a placement takes the "
        "last behaviour given (--guard order, then the posted guard; once: every guard), as "
        "an adversary or a random walker, never a patrol.",
    )
    add_map_argument(parser)
    add_graph_arguments(parser)
    add_game_arguments(parser, required=False, team=True)
    add_horizon_penalty_arguments(parser, "number of steps (each: agent moves, then guard moves)")
    parser.add_argument("--candidates", default="all", metavar="all|N",
                        help="every graph node (default) or N spread-out nodes (seeded)")
    parser.add_argument("--place", type=positive_int, default=None, metavar="K",
                        help="with --agent: post K guards greedily, each at the best post "
                        "given the ones before (and the --guard guards); writes "
                        "DIR/placement.csv with the value after each post")
    parser.add_argument("--method", default="minimax",
                        help="bruteforce | alphabeta | minimax (default) | mcts")
    parser.add_argument("--prune", default=None, metavar="RULE,...",
                        help="pruning rules to use (minimax default: all); 'none' for none")
    parser.add_argument("--seed", type=integer, default=0,
                        help="seed of the candidate sample and of each candidate's solver "
                        "(default 0)")
    add_budget_arguments(parser, " per candidate")
    add_mcts_arguments(parser.add_argument_group("MCTS options"), MCTS_DEFAULT_ITERATIONS)
    add_behaviour_arguments(parser)
    add_executor_arguments(parser.add_argument_group("executor"))
    parser.add_argument("--json", action="store_true",
                        help='print {"vary", "rows", "best", ...} as one JSON object on stdout')
    parser.add_argument("-o", "--output", metavar="DIR", required=True,
                        help="folder for sweep.csv, sweep.png, sweep.geojson and sweep.html "
                        "(created)")
    parser.set_defaults(func=run)


def _candidates(text: str) -> str | int:
    if text.strip().lower() == "all":
        return "all"
    try:
        count = int(text)
    except ValueError:
        raise InputError(f"expected 'all' or a count, got {text!r}", "--candidates") from None
    if count < 1:
        raise InputError(f"the candidate count must be at least 1, got {count}", "--candidates")
    return count


def _fixed_start(args: argparse.Namespace) -> tuple[str, Any, list]:
    """(vary, fixed, posted): with --agent, guard placement against the --guard guards already
    posted; without, exposure against the --guard guard (a list of starts: a team)."""
    guards = guard_starts(args)
    if args.agent is None and not guards:
        raise InputError("give --agent X,Y (guard placement; with --guard X,Y for guards "
                         "already posted) or --guard X,Y (exposure)", "sweep")
    if args.agent is not None:
        return "guard", args.agent, guards
    if args.place is not None:
        raise InputError("posts guards against a fixed agent: give --agent X,Y", "--place")
    return "agent", guards[0] if len(guards) == 1 else guards, []


def run(args: argparse.Namespace) -> int:
    from ..executors import make_executor
    from ..search import solver_class
    from ..sweeps import SweepSpec
    started = time.perf_counter()
    vary, _, _ = _fixed_start(args)
    _guard_ranges(args, vary)  # a count that fits no team: before the work
    candidates = _candidates(args.candidates)
    prune = _rules(args.prune)
    solver = solver_class(check_behaviour_method(args, _team_size(args, vary, 1),
                                                 posted=vary == "guard"))
    solver.check_rules(prune)  # fail before any heavy work
    solver.check_team(_team_size(args, vary))
    check_budgets(args)
    solver_options = mcts_options(args, args.method == "mcts", MCTS_DEFAULT_ITERATIONS,
                                  "--method")
    solver_options.update(prune=prune, max_nodes=args.max_nodes, max_seconds=args.max_seconds)
    spec = SweepSpec(vary, candidates=candidates, method=args.method,
                     solver_options=solver_options, seed=args.seed)
    outdir = Path(args.output)
    check_outputs(args.geojson, folder=args.output)
    with parameters_named(name="executor", address="ray_address"):
        executor = make_executor(args.executor, args.workers, args.ray_address)  # Ray reachable?
    try:
        plan = load_map(args)  # --agent/--guard typed in the file's coordinates
        vary, fixed, posted = _fixed_start(args)  # now in the plan's frame
        graph = graph_from_args(plan, args, extra_points=_points(fixed, posted))
        game, result = _sweep(plan, graph, args, spec, executor, fixed, posted)
    finally:
        executor.close()
    for text in result.notes:
        note(text)
    files = write_outputs(plan, result, outdir)
    files.append(write_sweep_page(plan, graph, game, result, outdir, solver_options, args))
    _report(args, result.in_file_frame(plan), files, started)
    if not result.complete:
        print(f"{PROG}: interrupted: the files hold the candidates finished so far, "
              "marked incomplete", file=sys.stderr)
        return 130
    if not all(r.optimal for r in (*result.rows, *result.posts)):
        print(f"{PROG}: budget reached: some rows are not proven optimal "
              "(optimal = false)", file=sys.stderr)
    return 0


def _team_size(args: argparse.Namespace, vary: str, posted: int | None = None) -> int:
    """The most guards a game of this sweep has (placement: the --guard guards and every
    posted one, or ``posted`` of them)."""
    return len(guard_starts(args)) + ((posted or args.place or 1) if vary == "guard" else 0)


def _guard_ranges(args: argparse.Namespace, vary: str) -> Any:
    """--guard-range as the game takes it: once for every guard, or once per --guard guard and,
    for guard placement, once more for the posted guard(s); InputError otherwise."""
    ranges = args.guard_range
    if not isinstance(ranges, list) or len(ranges) == 1:
        return ranges[0] if isinstance(ranges, list) else ranges
    given = len(guard_starts(args))
    guards = given + (vary == "guard")
    if len(ranges) != guards:
        posted = " and once for the posted guards" if vary == "guard" else ""
        raise InputError(f"given {len(ranges)} times for {given} --guard guard"
                         f"{'s' if given != 1 else ''}{posted}: give it once for every guard or "
                         f"once per --guard guard{posted}, in --guard order", "--guard-range")
    return tuple(ranges)


def _points(fixed: Any, posted: list) -> tuple:
    """Every typed start, for the graph's extra points."""
    return (*(fixed if isinstance(fixed, list) else [fixed]), *posted)


def _sweep(plan, graph, args: argparse.Namespace, spec, executor, fixed, posted):
    """The built game and the sweep (or the greedy placement of ``--place`` guards)."""
    from ..sweeps import place, sweep, sweep_game

    options = replace(game_options(argparse.Namespace(**{**vars(args), "guard_range": None})),
                      guard_range=_guard_ranges(args, spec.vary))
    behaviours = behaviour_list(args, _team_size(args, spec.vary, 1), plan)
    if behaviours is not None and all(b.name == "adversary" for b in behaviours):
        behaviours = None  # the game against adversaries, value for value
    if args.place is not None:
        with parameters_named(guards="guard", behaviours="guard_behaviour"):
            result, game = place(plan, graph, fixed, args.place, args.horizon, args.penalty,
                                 spec, options, posted, behaviours, executor=executor,
                                 progress=not args.no_progress)
        _print_snaps(plan, game, 1 + len(posted))  # the given starts, not the posts
        return game, result
    with parameters_named(behaviours="guard_behaviour"):
        game = sweep_game(plan, graph, spec.vary, fixed, args.horizon, args.penalty, options,
                          guards=posted, behaviours=behaviours)
    _print_snaps(plan, game)
    return game, sweep(game, spec, executor=executor, progress=not args.no_progress)


def _print_snaps(plan, game, count: int | None = None) -> None:
    """Where each fixed start snapped (the first ``count``), on stderr."""
    for name, snap in list(game.build_info.snaps.items())[:count]:
        (px, py), (x, y) = file_points(plan, [snap.point, game.positions[snap.node]])
        print(f"{name} start ({px:.10g}, {py:.10g}) snapped to node {snap.node} at "
              f"({x:.10g}, {y:.10g}), {snap.distance:.3g} away", file=sys.stderr)


def _report(args: argparse.Namespace, shown, files: list[str], started: float) -> None:
    """The JSON object, or the best candidate (every post) and the files written."""
    if args.json:
        data = shown.to_json()
        data["seconds"] = time.perf_counter() - started
        data["files"] = files
        print_json(data)
        return
    best = shown.best
    question = "best guard post" if shown.vary == "guard" else "safest agent start"
    if shown.guard_behaviours is not None:
        print("values are the agent's expected values against the guards' behaviours "
              f"({', '.join(shown.guard_behaviours)})")
    for k, post in enumerate(shown.posts, start=1):
        print(f"post {k}: node {post.node} at ({post.x:.10g}, {post.y:.10g}), value after it "
              f"{_row_text(post)}")
    if best is not None and not shown.posts:
        print(f"{question}: node {best.node} at ({best.x:.10g}, {best.y:.10g}), value "
              f"{_row_text(best)}")
    print(f"{len(shown.rows)} of {len(shown.candidates)} candidates solved"
          f"{f' (round {len(shown.rounds)})' if shown.posts else ''}, "
          f"{time.perf_counter() - started:.2f} s")
    for path in files:
        print(f"wrote {path}")


def _row_text(row) -> str:
    """A row's value with its area and detections (expected ones against behaviours)."""
    if row.detection_probability is None and isinstance(row.detections, int):
        return f"{row.value:.6f} (area {row.area or 0:.6f}, {row.detections} detections)"
    if row.detection_probability is None:
        return f"{row.value:.6f} (expected area and detections not computed)"
    return (f"{row.value:.6f} (expected area {row.area:.6f}, expected detections "
            f"{row.detections:.6f}, probability of at least one detection "
            f"{row.detection_probability:.6f})")


def write_outputs(plan, result, outdir: Path) -> list[str]:
    """sweep.csv (and placement.csv for a placement), sweep.geojson and sweep.png in ``outdir``
    (created), each written atomically; positions in the CSV and GeoJSON in the plan file's own
    coordinates."""
    from ..atomic import atomic_write
    from ..export import sweep_collection, write_geojson
    from ..plotting.sweeps import plot_sweep

    outdir.mkdir(parents=True, exist_ok=True)
    shown = result.in_file_frame(plan)
    tables = [("sweep.csv", shown.csv_text())]
    if result.posts:
        tables.append(("placement.csv", shown.posts_csv_text()))
    for name, text in tables:
        with atomic_write(outdir / name) as fh:
            fh.write(text)
    write_geojson(str(outdir / "sweep.geojson"), sweep_collection(plan, result))
    files = [str(outdir / name) for name, _ in tables] + [str(outdir / "sweep.geojson")]
    files.append(plot_sweep(plan, result, outdir / "sweep.png"))
    return files


def write_sweep_page(plan, graph, game, result, outdir: Path, solver_options: dict,
                     args: argparse.Namespace) -> str:
    """DIR/sweep.html: the heat map, and the best candidate's game played step by step (one
    more solve, with that candidate's seed and options, so its value is the row's; none after
    Ctrl-C, which asked for no more work)."""
    from .. import viewer
    from ..sweeps import best_play

    play = (best_play(game, result, solver_options, args.seed)
            if result.rows and result.complete else None)
    regions = None if play is None else [  # with the ranges the game was built with
        play.drawing.guard_regions(guard=k) for k in range(len(play.drawing.guards))]
    if regions is not None and len(regions) == 1:
        regions = regions[0]
    scene = viewer.sweep_scene(plan, graph, result, viewer.sweep_cells(plan, result), play,
                               regions)
    return viewer.write_page(outdir / "sweep.html", scene)
