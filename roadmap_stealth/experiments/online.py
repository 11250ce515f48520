"""Online missions: the agent replans with a short horizon every step and executes the first move,
against each guard policy (minimax, random, patrol, chase), with the exact and the MCTS planner.

Not in the paper (it plans once, offline); this is what a user of the tool runs next. Totals per
mission, the area and detections over time, and a map of one mission per guard policy.
"""

from __future__ import annotations

import statistics
from typing import Any

import shapely

from ..online import MissionSpec, simulate
from ..plotting import new_figure
from . import Context, Section
from . import scenarios as S
from .figures import draw_mission, save_png
from .report import markdown_table, write_csv

TITLE = "Online missions: receding-horizon replanning against each guard policy"

MAP = "office.geojson"
CELL = 2.0
AGENT = (3.0, 17.0)
GUARD = (27.0, 3.0)
PENALTY = 10.0
POLICIES = ("minimax", "random", "patrol", "chase")
PLANNERS = ("minimax", "mcts")

COLUMNS = ["planner", "guard_policy", "seed", "steps", "horizon", "area", "detections", "value",
           "planning_seconds", "max_step_seconds", "all_plans_exact"]
STEP_COLUMNS = ["planner", "guard_policy", "seed", "t", "agent", "guard", "detected", "area",
                "detections", "planning_seconds"]


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """One mission."""
    plan = S.plan(MAP)
    graph = S.roadmap(MAP, "grid", (("cell", CELL),))
    options = {"iterations": trial["iterations"]} if trial["planner"] == "mcts" else {}
    mission = simulate(plan, graph, MissionSpec(
        AGENT, GUARD, trial["steps"], trial["horizon"], PENALTY, planner=trial["planner"],
        planner_options=options, guard_policy=trial["guard_policy"], seed=trial["seed"]))
    keep = {k: trial[k] for k in ("planner", "guard_policy", "seed", "steps", "horizon")}
    steps = [{**keep, "t": s.t, "agent": s.agent, "guard": s.guard, "detected": s.detected,
              "area": s.area, "detections": s.detections,
              "planning_seconds": s.planning_seconds} for s in mission.steps]
    return {**keep, "area": mission.area, "detections": mission.detections,
            "value": mission.value, "planning_seconds": mission.planning_seconds,
            "max_step_seconds": max(s.planning_seconds for s in mission.steps),
            "all_plans_exact": all(s.planner_optimal for s in mission.steps),
            "initial_area": mission.initial_area, "step_rows": steps,
            "agent_xy": mission.agent_positions, "guard_xy": mission.guard_positions,
            "seen_wkb": shapely.to_wkb(mission.seen_regions[-1])}


def run(ctx: Context) -> Section:
    steps = ctx.pick(5, 20, 30)
    horizon = ctx.pick(2, 4, 5)
    iterations = ctx.pick(200, 500, 2000)
    random_seeds = ctx.pick(1, 3, 5)
    trials = []
    for planner in PLANNERS:
        for policy in POLICIES:
            repeats = random_seeds if policy == "random" or planner == "mcts" else 1
            for k in range(repeats):
                trials.append({"planner": planner, "guard_policy": policy, "steps": steps,
                               "horizon": horizon, "iterations": iterations,
                               "seed": S.trial_seed(ctx.seed, "online", planner, policy, k),
                               "cost": 2.0 if planner == "mcts" else 1.0})
    missions = ctx.map(run_trial, trials, "online")
    csv_path = write_csv(ctx.outdir / "online.csv", missions, COLUMNS)
    step_rows = [row for m in missions for row in m["step_rows"]]
    steps_path = write_csv(ctx.outdir / "online_steps.csv", step_rows, STEP_COLUMNS)
    fig_path = _figure(ctx, missions, steps)
    text = _section(ctx, missions, steps, horizon, iterations, random_seeds)
    return Section("online", text, [csv_path, steps_path, fig_path])


def _mean_curve(missions: list[dict[str, Any]], key: str) -> list[float]:
    first = missions[0]
    start = first["initial_area"] if key == "area" else 0.0
    curves = [[start, *(s[key] for s in m["step_rows"])] for m in missions]
    return [statistics.fmean(vals) for vals in zip(*curves, strict=True)]


def _figure(ctx: Context, missions, steps):
    fig, axes = new_figure(width=13.8, ncols=3, nrows=2, height=6.8)
    colours = {"minimax": "tab:purple", "random": "tab:gray", "patrol": "tab:green",
               "chase": "tab:red"}
    styles = {"minimax": "-", "mcts": "--"}
    xs = list(range(steps + 1))
    for planner in PLANNERS:
        for policy in POLICIES:
            sel = [m for m in missions if m["planner"] == planner and m["guard_policy"] == policy]
            label = f"{planner} planner vs {policy} guard" + (" (mean)" if len(sel) > 1 else "")
            axes[0][0].plot(xs, _mean_curve(sel, "area"), styles[planner],
                            color=colours[policy], label=label)
            axes[0][1].plot(xs, _mean_curve(sel, "detections"), styles[planner],
                            color=colours[policy], label=label)
    axes[0][0].set_xlabel("mission step")
    axes[0][0].set_ylabel("area seen so far (m^2)")
    axes[0][0].set_title("Area seen over time")
    axes[0][1].set_xlabel("mission step")
    axes[0][1].set_ylabel("detections so far (count)")
    axes[0][1].set_title("Detections over time")
    for ax in axes[0][:2]:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    axes[0][2].axis("off")
    axes[0][2].legend(handles, labels, fontsize=7, loc="center", title="solid: exact planner, "
                      "dashed: MCTS", title_fontsize=7)
    plan = S.plan(MAP)
    panels = [axes[1][0], axes[1][1], axes[1][2]]
    for ax, policy in zip(panels, ("minimax", "patrol", "chase"), strict=True):
        m = next(x for x in missions if x["planner"] == "minimax" and x["guard_policy"] == policy)
        draw_mission(ax, plan, shapely.from_wkb(m["seen_wkb"]), m["agent_xy"], m["guard_xy"])
        ax.set_title(f"exact planner vs {policy} guard: {m['area']:.0f} m^2, "
                     f"{m['detections']} det.", fontsize=8)
        ax.tick_params(labelsize=6)
    panels[-1].legend(fontsize=6, loc="upper right")
    fig.suptitle(f"Online missions on {MAP} ({steps} steps, P = {PENALTY:g})", fontsize=10)
    return save_png(fig, ctx.outdir / "online.png")


def _section(ctx, missions, steps, horizon, iterations, random_seeds) -> str:
    header = ["planner", "guard policy", "missions", "area seen (m^2)", "detections", "value",
              "planning s (total)", "slowest step s"]
    body = []
    for planner in PLANNERS:
        for policy in POLICIES:
            sel = [m for m in missions if m["planner"] == planner and m["guard_policy"] == policy]
            body.append([planner, policy, len(sel),
                         statistics.fmean(m["area"] for m in sel),
                         statistics.fmean(m["detections"] for m in sel),
                         statistics.fmean(m["value"] for m in sel),
                         statistics.fmean(m["planning_seconds"] for m in sel),
                         max(m["max_step_seconds"] for m in sel)])
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"`{MAP}` as a grid roadmap of {CELL:g} m cells, agent from {AGENT}, guard from {GUARD}, "
        f"P = {PENALTY:g}, {steps} steps; every step the agent solves the horizon-{horizon} game "
        "from the true state (what it has seen counts as seen) and executes the first move. "
        f"Planners: exact minimax, and MCTS with {iterations:,} iterations per step (seeded). "
        f"Guard policies as in `roadmap_stealth.online`; the random guard and the MCTS planner "
        f"are averaged over {random_seeds} seeds. Tables: `online.csv` (one row per mission), "
        "`online_steps.csv` (every step).",
        "",
        markdown_table(header, body),
        "",
        "![online missions](online.png)",
        "",
        "**Beside the paper.** The paper solves one finite-horizon game offline and reports no "
        "missions; it assumes the agent knows the guard's position at every step, which is what "
        "makes replanning from the true state possible. A guard that plays the game's optimal "
        "reply is the worst case the short-horizon plan is built against; the patrol and chase "
        "guards are not adversarial in that sense, so the agent usually does at least as well "
        "against them, though a short horizon can walk it into a patrol it does not foresee. "
        "Where the area curve goes flat, nothing unseen lies within the horizon's reach: the "
        "receding-horizon agent is myopic and stays put rather than walk towards far unseen "
        "rooms (a longer horizon, or a reward for distance to the unseen, would fix that).",
    ])
