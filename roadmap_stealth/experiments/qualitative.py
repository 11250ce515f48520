"""Figures 3 and 4: the 25 x 15 grid, T = 10, high (P = 30) and low (P = 3) penalty.

Frames at t = 2, 4, 6, 8, 10 of the optimal play (agent red, guard blue, the agent's seen region
shaded) for both penalties, and the values found by exact minimax and by MCTS (the paper's
variant and ours), each MCTS recommendation judged by the exact values of all first moves.
"""

from __future__ import annotations

from typing import Any

from ..plotting import new_figure
from ..search import solve
from ..search.base import guard_best_response
from . import Context, Section
from . import scenarios as S
from .figures import draw_play, save_png
from .report import markdown_table, write_csv

TITLE = "Figures 3-4: qualitative examples, high and low penalty"

PENALTIES = (30.0, 3.0)

#: MCTS variants: label -> (preset, child order)
MCTS_VARIANTS = {"mcts-paper": ("paper", "random"), "mcts-ours": ("default", "given")}

COLUMNS = ["P", "method", "iterations", "value", "optimal", "first_move", "first_move_value",
           "first_move_optimal", "open_loop_value", "detections", "area", "nodes", "seconds",
           "agent_path", "guard_path"]


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """The exact solve, the first-move values, or one MCTS run, for one penalty."""
    agent, guard = S.BENCH_STARTS[trial["map"]]
    g = S.game(trial["map"], agent, guard, trial["T"], trial["P"])
    if trial["kind"] == "first-moves":
        values = S.first_move_values(g)
        return {"P": trial["P"], "values": {g.node_ids[a]: v for a, v in values.items()}}
    if trial["kind"] == "exact":
        result = solve(g, method="minimax")
    else:
        preset, order = MCTS_VARIANTS[trial["method"]]
        result = solve(g, method="mcts", preset=preset, order=order, seed=trial["seed"],
                       iterations=trial["iterations"])
    index = {v: i for i, v in enumerate(g.node_ids)}
    path = [index[v] for v in result.agent_path]
    hits, _ = guard_best_response(g, path)
    return {"map": trial["map"], "P": trial["P"], "method": trial["method"],
            "iterations": result.stats.get("iterations", ""), "value": result.value,
            "optimal": result.optimal, "first_move": result.agent_path[1],
            "open_loop_value": g.seen_area(path) - g.penalty * hits,
            "detections": result.detections, "area": result.area, "nodes": result.nodes,
            "seconds": result.seconds, "agent_path": result.agent_path,
            "guard_path": result.guard_path}


def run(ctx: Context) -> Section:
    T = ctx.pick(4, 10, 10)
    iterations = ctx.pick(300, 10_000, 40_000)
    trials = []
    for P in PENALTIES:
        base = {"map": S.paper_map(ctx.size), "T": T, "P": P}
        trials.append({**base, "kind": "exact", "method": "minimax", "cost": 5.0})
        trials.append({**base, "kind": "first-moves", "cost": 10.0})
        for method in MCTS_VARIANTS:
            trials.append({**base, "kind": "mcts", "method": method, "iterations": iterations,
                           "seed": S.trial_seed(ctx.seed, "qualitative", P, method),
                           "cost": 8.0})
    results = ctx.map(run_trial, trials, "qualitative")
    first = {r["P"]: r["values"] for r in results if "values" in r}
    rows = [r for r in results if "values" not in r]
    for row in rows:
        values = first[row["P"]]
        best = max(values.values())
        row["first_move_value"] = values[row["first_move"]]
        row["first_move_optimal"] = row["first_move_value"] >= best - 1e-9 * max(1.0, abs(best))
    csv_path = write_csv(ctx.outdir / "qualitative.csv", rows, COLUMNS)
    frames = [t for t in (2, 4, 6, 8, 10) if t <= T] if T >= 4 else list(range(1, T + 1))
    fig_path = _figure(ctx, rows, T, frames)
    text = _section(ctx, rows, T, iterations, frames)
    return Section("qualitative", text, [csv_path, fig_path])


def _figure(ctx: Context, rows, T, frames):
    fig, axes = new_figure(width=3.6 * len(frames), ncols=len(frames), nrows=len(PENALTIES),
                           height=2.7 * len(PENALTIES))
    grid = rows[0]["map"]
    plan = S.plan(grid)
    agent, guard = S.BENCH_STARTS[grid]
    for i, P in enumerate(PENALTIES):
        exact = next(r for r in rows if r["P"] == P and r["method"] == "minimax")
        g = S.game(grid, agent, guard, T, P)
        for j, t in enumerate(frames):
            ax = axes[i][j]
            draw_play(ax, plan, g, exact["agent_path"], exact["guard_path"], t)
            ax.set_title(f"P = {P:g}, t = {t}", fontsize=9)
            ax.tick_params(labelsize=6)
            if j:
                ax.set_ylabel("")
    axes[0][-1].legend(fontsize=6, loc="upper right")
    fig.suptitle(f"Optimal play on {grid}, T = {T} (agent red, guard blue, "
                 "seen region shaded; squares: starts)", fontsize=10)
    return save_png(fig, ctx.outdir / "qualitative.png")


def _section(ctx, rows, T, iterations, frames) -> str:
    header = ["P", "method", "iterations", "value (MCTS: estimate)", "proven optimal",
              "first move optimal", "value of its first move", "PV detections",
              "PV area seen (m^2)", "nodes", "seconds"]
    body = [[f"{r['P']:g}", r["method"], r["iterations"] if r["iterations"] != "" else "-",
             r["value"], r["optimal"], r["first_move_optimal"], r["first_move_value"],
             r["detections"], r["area"], r["nodes"], r["seconds"]] for r in rows]
    grid = rows[0]["map"]
    agent, guard = S.BENCH_STARTS[grid]
    hi = next(r for r in rows if r["P"] == PENALTIES[0] and r["method"] == "minimax")
    lo = next(r for r in rows if r["P"] == PENALTIES[1] and r["method"] == "minimax")
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"`{grid}`, T = {T}, agent starts at {agent}, guard at {guard} (the paper does "
        f"not give its starts). Frames at t = {', '.join(map(str, frames))} show the exact "
        "solution's principal variation (minimax; the paper drew its MCTS solution, which it "
        f"found equal). MCTS ran {iterations:,} iterations (the paper: 40,000); its 'value' is "
        "its own estimate, and its recommended first move is judged by the exact value of "
        "every first move. PV: the principal variation (both players' best play as the solver "
        "sees it). `qualitative.csv` also has `open_loop_value`: the PV's agent path played "
        "as a fixed path against a guard that knows it, which shows how much replanning "
        "after each guard move is worth.",
        "",
        markdown_table(header, body),
        "",
        "![qualitative frames](qualitative.png)",
        "",
        "**Beside the paper.** With the high penalty the agent should trade area for hiding, "
        f"with the low one explore more: here P = {PENALTIES[0]:g} gives {hi['detections']} "
        f"detection(s) and {hi['area']:.1f} m^2 seen, P = {PENALTIES[1]:g} gives "
        f"{lo['detections']} detection(s) and {lo['area']:.1f} m^2. The paper reports that both "
        "searches find the same optimal solution, MCTS in 40,000 iterations (about 50 minutes) "
        "and minimax in about 10 hours (MATLAB); compare the seconds above.",
        "",
        "**Why they differ.** Our map is a 25 x 15 grid close to, not identical with, the "
        "paper's environment (its caption says 20 x 15), and the starts are ours, so paths and "
        "values are not comparable number for number; the behaviour (hiding under a high "
        "penalty, exploring under a low one) is what carries over. Our minimax is exact with "
        "sound pruning and finishes in seconds rather than hours.",
    ])
