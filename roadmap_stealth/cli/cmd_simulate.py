"""``roadmap-stealth simulate``: an online mission where the agent replans every step.

Exit codes: 0 done; 2 bad input; 130 interrupted (Ctrl-C; nothing is written).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..config import GUARD_POLICY_NAMES, MISSION_MCTS_ITERATIONS, PLANNER_NAMES
from ..errors import InputError
from .behaviour_options import add_behaviour_arguments, behaviour_list
from .common import (
    add_budget_arguments,
    add_game_arguments,
    add_horizon_penalty_arguments,
    add_map_argument,
    check_budgets,
    check_outputs,
    game_options,
    guard_ranges,
    guard_starts,
    integer,
    is_page,
    load_map,
    note,
    parameters_named,
    paths_to_file,
    positive_int,
    print_json,
    write_play_geojson,
)
from .graph_options import add_graph_arguments, graph_from_args
from .mcts_options import add_mcts_arguments, mcts_options


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="online mission: the agent replans with horizon H every step against a guard policy",
        description="Each step the agent solves the horizon-H game from the true state (what it "
        "has seen counts as seen) and executes the first move; then the guard moves by its "
        "policy. Prints the totals (or --json: trajectories, area and detections over time, "
        "planning time per step); -o writes an animated GIF and a final PNG.",
    )
    add_map_argument(parser)
    add_graph_arguments(parser)
    add_game_arguments(parser, starts="start or waypoint", team=True)
    parser.add_argument("--steps", type=positive_int, required=True, metavar="L",
                        help="mission length in steps")
    add_horizon_penalty_arguments(parser, "planning horizon of every replanning step")
    parser.add_argument("--planner", choices=PLANNER_NAMES, default="mcts",
                        help="minimax or mcts search the horizon-H game each step; greedy, "
                        "cautious and random are one-step baselines (default: mcts)")
    group = parser.add_argument_group("planner options")
    add_mcts_arguments(group, default_iterations=MISSION_MCTS_ITERATIONS)
    add_budget_arguments(group, " per planning step")
    group.add_argument("--reuse", action=argparse.BooleanOptionalAction, default=None,
                       help="mcts: start each step's search from the previous step's subtree "
                       "of the move played and the guard's reply")
    parser.add_argument("--guard-policy", choices=GUARD_POLICY_NAMES, action="append",
                        default=None,
                        help="how the guard moves (default: minimax); against a team once for "
                        "every guard or once per guard, in --guard order; with patrol or chase "
                        "--patrol given once is every such guard's route (default: four spread "
                        "nodes from each guard's start). Not with --guard-behaviour")
    add_behaviour_arguments(parser)
    parser.add_argument("--plan-against", choices=("behaviour", "adversary"), default=None,
                        help="with --guard-behaviour: the agent plans against the guards' "
                        "behaviours (expected value, the default) or against the worst case "
                        "(every guard an adversary)")
    parser.add_argument("--seed", type=integer, default=None,
                        help="seed of the mission (guard's random moves, MCTS seeds)")
    parser.add_argument("--missions", type=positive_int, default=1, metavar="N",
                        help="run N missions seeded --seed, --seed + 1, ... (default 1) and "
                        "print their mean value, area and detections and the share detected "
                        "at least once; -o and --geojson draw the first")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("-o", "--output", default=None, metavar="MISSION.gif",
                        help="animated GIF (plus the final frame as MISSION.png); a .png name "
                        "writes the final picture only; a .html name an interactive page "
                        "that plays the mission step by step")
    parser.set_defaults(func=run)


def planner_options(args: argparse.Namespace) -> dict:
    """The keyword options the chosen planner gets from the command line (budgets checked)."""
    check_budgets(args)
    options: dict = {}
    if args.max_seconds is not None:
        options["max_seconds"] = args.max_seconds
    if args.max_nodes is not None:
        options["max_nodes"] = args.max_nodes
    options.update(mcts_options(args, args.planner == "mcts", MISSION_MCTS_ITERATIONS,
                                "--planner"))
    if args.reuse is not None and args.planner != "mcts":
        flag = "--reuse" if args.reuse else "--no-reuse"
        raise InputError("applies only with --planner mcts", flag)
    return options


def guard_policies(args: argparse.Namespace) -> list[str]:
    """--guard-policy: one for every guard or one per guard (InputError otherwise, before any
    work)."""
    policies = args.guard_policy or ["minimax"]
    guards = len(guard_starts(args))
    if len(policies) not in (1, guards):
        raise InputError(f"given {len(policies)} times for {guards} guard"
                         f"{'s' if guards != 1 else ''}: give it once for every guard or once "
                         "per guard, in --guard order", "--guard-policy")
    return policies


def behaviour_mode(args: argparse.Namespace) -> list | None:
    """Check --guard-policy against --guard-behaviour, --alert and --plan-against (InputError
    before any work); the policies' one --patrol route (None without --guard-policy's)."""
    if args.guard_behaviour is not None:
        if args.guard_policy is not None:
            raise InputError("give either --guard-policy or --guard-behaviour, not both",
                             "--guard-behaviour")
        return None
    for flag, given in (("--alert", args.alert), ("--plan-against", args.plan_against)):
        if given:
            raise InputError("applies only with --guard-behaviour", flag)
    routes = args.patrol_routes or []
    if len(routes) > 1:
        raise InputError("with --guard-policy give it once (every patrol or chase guard's "
                         "route)", "--patrol")
    return routes[0] if routes else None


def run(args: argparse.Namespace) -> int:
    from ..guards import guard_policy_class
    from ..online import MissionSpec, simulate, simulate_missions

    started = time.perf_counter()
    output = Path(args.output) if args.output else None
    if output is not None and output.suffix.lower() not in (".gif", ".png", ".html", ".htm"):
        raise InputError("the output must be a .gif (animation + PNG), a .png or a .html "
                         "(interactive page)", "-o")
    check_outputs(args.output, args.geojson,
                  None if output is None or output.suffix.lower() != ".gif"
                  else str(output.with_suffix(".png")))
    options = planner_options(args)
    policies = guard_policies(args)
    patrol = behaviour_mode(args)
    guard_ranges(args)  # a count that fits neither once nor once per guard: before the work
    if (args.guard_behaviour is None and patrol is not None
            and not any(guard_policy_class(p).follows_route for p in policies)):
        what = (f"the {policies[0]} guard follows" if len(set(policies)) == 1
                else "none of the guards follows")
        note(f"--patrol is ignored: {what} no route "
             "(it applies to --guard-policy patrol and chase)")
    plan = load_map(args)
    guards = guard_starts(args)
    behaviours = behaviour_list(args, len(guards), plan)
    graph = graph_from_args(plan, args, extra_points=(args.agent, *guards))

    def progress(step, mission: str = "") -> None:
        if not args.json:
            flag = " DETECTED" if step.detected else ""
            if step.detected and isinstance(step.guard, tuple):
                flag += " by guard " + ", ".join(str(i + 1) for i in step.detected_by)
            # one write per line: Ctrl-C cannot cut a line in two
            sys.stderr.write(f"{mission}step {step.t:3d}: seen {step.area:9.2f}  detections "
                             f"{step.detections:3d}  planned in {step.planning_seconds:6.2f} s"
                             f"{flag}\n")

    with parameters_named(method="planner"):  # the planner's solver is its method
        spec = MissionSpec(
            agent=args.agent, guard=guards[0] if len(guards) == 1 else guards,
            steps=args.steps, horizon=args.horizon, penalty=args.penalty, planner=args.planner,
            planner_options=options, guard_policy=policies, patrol=patrol,
            seed=args.seed, reuse=args.reuse, options=game_options(args),
            behaviours=behaviours, plan_against=args.plan_against or "behaviour")
        if args.missions == 1:
            batch = None
            mission = simulate(plan, graph, spec, progress=progress, notify=note)
        else:
            batch = simulate_missions(
                plan, graph, spec, args.missions, notify=note,
                progress=lambda k, step: progress(step, f"mission {k + 1}: "))
            mission = batch.missions[0]
    written = _write_files(args, plan, graph, mission, output)
    seconds = time.perf_counter() - started
    if batch is not None:
        _report_batch(args, plan, batch, written, seconds)
        return 0
    if args.json:
        data = paths_to_file(plan, mission.to_json())
        data["seconds"] = seconds
        data["written"] = written
        print_json(data)
    else:
        against = (f"{mission.guard_policies[0]} guard" if len(guards) == 1
                   else f"{len(guards)} guards: {', '.join(mission.guard_policies)}")
        if mission.plan_against is not None:
            against += f", planned against the {mission.plan_against}"
        print(f"mission of {args.steps} steps ({args.planner} planner, horizon {args.horizon}, "
              f"{against}): area seen {mission.area:.3f}, "
              f"detections {mission.detections}, value {mission.value:.3f}, "
              f"planning {mission.planning_seconds:.2f} s, total {seconds:.2f} s")
        for path in written:
            print(f"wrote {path}")
    return 0


def _write_files(args: argparse.Namespace, plan, graph, mission, output: Path | None
                 ) -> list[str]:
    """The pictures or page of ``-o`` and the GeoJSON of ``--geojson``, of ``mission``."""
    written = []
    if output is not None:
        from ..plotting.missions import animate_mission, plot_mission

        if is_page(str(output)):
            from ..viewer import mission_scene, write_page

            written.append(write_page(output, mission_scene(plan, graph, mission)))
        elif output.suffix.lower() == ".gif":
            written.append(animate_mission(plan, mission, output))
            written.append(plot_mission(plan, mission, output.with_suffix(".png")))
        else:
            written.append(plot_mission(plan, mission, output))
    if args.geojson:
        write_play_geojson(plan, args.geojson, mission.agent_positions, mission.guard_positions,
                           args.agent_range, value=mission.value, detections=mission.detections)
    return written


def _report_batch(args: argparse.Namespace, plan, batch, written: list[str],
                  seconds: float) -> None:
    """Each mission's totals and their means (or one JSON object: every mission and the
    summary)."""
    if args.json:
        print_json({"missions": [paths_to_file(plan, m.to_json()) for m in batch.missions],
                    "summary": batch.summary(), "seconds": seconds, "written": written})
        return
    for k, (mission, seed) in enumerate(zip(batch.missions, batch.seeds, strict=True), 1):
        print(f"mission {k} (seed {seed}): area seen {mission.area:.3f}, detections "
              f"{mission.detections}, value {mission.value:.3f}")
    first = batch.missions[0]
    against = ", ".join(first.guard_policies)
    if first.plan_against is not None:
        against += f"; planned against the {first.plan_against}"
    summary = batch.summary()
    print(f"{summary['missions']} missions of {args.steps} steps ({args.planner} planner, "
          f"horizon {args.horizon}, {against}): mean value {summary['mean_value']:.3f}, "
          f"mean area seen {summary['mean_area']:.3f}, mean detections "
          f"{summary['mean_detections']:.3f}, detected at least once in {summary['detected']} "
          f"of {summary['missions']} ({summary['detected_share']:.0%}), total {seconds:.2f} s")
    for path in written:
        print(f"wrote {path} (mission 1, seed {batch.seeds[0]})")
