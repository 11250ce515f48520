"""Figure 8: iterations MCTS needs to succeed in at least 80% of trials, versus the horizon T.

The same seeded random start pairs on the 10 x 10 grid at every horizon, several MCTS seeds each;
every run is observed at doubling budgets (one search per run, see
:mod:`~roadmap_stealth.experiments.anytime`); the required budget is the smallest at which at
least 80% of the runs succeed (exact first-move values and optimum from minimax).
"""

from __future__ import annotations

import itertools
from typing import Any

from ..plotting import new_figure
from . import Context, Section
from . import scenarios as S
from .anytime import CRITERIA, MCTS_LABELS, exact_trial, judge, mcts_trial
from .figures import save_png
from .report import finish_axes, markdown_table, write_csv

TITLE = "Figure 8: iterations MCTS needs for 80% success vs horizon (10 x 10 grid)"

PENALTY = 10.0
TARGET = 0.8

VARIANTS = {name: (name, MCTS_LABELS[name]) for name in ("paper", "default")}

COLUMNS = ["T", "instance", "agent", "guard", "variant", "seed", "budget", "iterations",
           "first_move", "optimal_move", "gap", "pv_value", "solution_optimal", "proven", "nodes",
           "seconds"]
SUMMARY_COLUMNS = ["T", "variant", "criterion", "required_iterations", "success_at_required",
                   "runs", "largest_budget"]


def run(ctx: Context) -> Section:
    horizons = ctx.pick([1, 2], [1, 2, 3, 4, 5], [1, 2, 3, 4, 5, 6])
    pairs_per_t = ctx.pick(2, 5, 10)
    seeds_per_pair = ctx.pick(2, 3, 5)
    largest = ctx.pick(2**7, 2**13, 2**15)
    budget_seconds = ctx.pick(10.0, 20.0, 600.0)
    budgets = [2**k for k in range(2, largest.bit_length())]
    pairs = S.random_start_pairs(S.SMALL_GRID, pairs_per_t, S.trial_seed(ctx.seed, "mcts-horizon"))
    instances = [{"map": S.SMALL_GRID, "agent": a, "guard": g, "T": T, "P": PENALTY,
                  "instance": i, "cost": float(T)}
                 for T in horizons for i, (a, g) in enumerate(pairs)]
    exact = {r["key"]: r for r in ctx.map(exact_trial, instances, "mcts-horizon: exact")}
    trials = [{**inst, "preset": preset, "variant": name, "budgets": budgets,
               "max_seconds": budget_seconds, "cost": 2.0 ** inst["T"],
               "seed": S.trial_seed(ctx.seed, "mcts-horizon", inst["T"], inst["instance"], k)}
              for inst in instances for name, (preset, _) in VARIANTS.items()
              for k in range(seeds_per_pair)]
    runs = ctx.map(mcts_trial, trials, "mcts-horizon: MCTS")
    rows = [{**row, "variant": trial["variant"]}
            for trial, run_rows in zip(trials, runs, strict=True) for row in run_rows]
    judge(rows, exact)
    summary = required_iterations(rows, horizons, budgets)
    csv_path = write_csv(ctx.outdir / "mcts_horizon_runs.csv", rows, COLUMNS)
    sum_path = write_csv(ctx.outdir / "mcts_horizon.csv", summary, SUMMARY_COLUMNS)
    fig_path = _figure(ctx, summary, horizons, largest)
    text = _section(ctx, summary, horizons, pairs_per_t, seeds_per_pair, largest, budget_seconds)
    return Section("mcts-horizon", text, [csv_path, sum_path, fig_path])




def required_iterations(rows: list[dict[str, Any]], horizons: list[int],
                        budgets: list[int]) -> list[dict[str, Any]]:
    """Per (T, variant, criterion): the smallest budget at which >= 80% of runs succeed."""
    out = []
    for T, variant, criterion in itertools.product(horizons, VARIANTS, CRITERIA):
        key = CRITERIA[criterion][0]
        need, rate, runs = None, None, 0
        for b in budgets:
            sel = [r for r in rows if r["T"] == T and r["variant"] == variant
                   and r["budget"] == b]
            runs = len(sel)
            frac = sum(r[key] for r in sel) / runs if runs else 0.0
            if frac >= TARGET:
                need, rate = b, frac
                break
        out.append({"T": T, "variant": variant, "criterion": criterion,
                    "required_iterations": need, "success_at_required": rate, "runs": runs,
                    "largest_budget": budgets[-1]})
    return out


def _figure(ctx: Context, summary, horizons, largest):
    fig, axes = new_figure(width=6.4, height=4.4)
    ax = axes[0][0]
    colours = {"paper": "tab:green", "default": "tab:blue"}
    styles = {"move": "o-", "solution": "s--"}
    for (variant, (_, label)), (criterion, (_, what)) in itertools.product(
            VARIANTS.items(), CRITERIA.items()):
        sel = [s for s in summary if s["variant"] == variant and s["criterion"] == criterion]
        xs = [s["T"] for s in sel if s["required_iterations"]]
        ys = [s["required_iterations"] for s in sel if s["required_iterations"]]
        ax.plot(xs, ys, styles[criterion], color=colours[variant], label=f"{label}, {what}")
        missed = [s["T"] for s in sel if not s["required_iterations"]]
        if missed:
            lift = 1.5 if criterion == "move" else 2.2  # keep the two markers apart
            ax.plot(missed, [largest * lift] * len(missed), "^", color=colours[variant],
                    mfc="none", label=f"{label}, {what}: not reached by {largest:,}")
    ax.set_yscale("log", base=2)
    ax.set_xticks(horizons)
    finish_axes(ax, "planning horizon T (steps)",
                f"MCTS iterations for >= {TARGET:.0%} success (log scale)",
                f"Iterations needed vs horizon (10 x 10 grid, P = {PENALTY:g})", legend_size=7,
                legend_loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1)
    return save_png(fig, ctx.outdir / "mcts_horizon.png")


def _section(ctx, summary, horizons, pairs, seeds, largest, budget_seconds) -> str:
    header = ["", *[f"T = {T}" for T in horizons]]
    body = []
    for (criterion, (_, what)), (variant, (_, label)) in itertools.product(
            CRITERIA.items(), VARIANTS.items()):
        cells = []
        for T in horizons:
            s = next(x for x in summary if x["T"] == T and x["variant"] == variant
                     and x["criterion"] == criterion)
            cells.append(f"{s['required_iterations']:,}" if s["required_iterations"]
                         else f"> {largest:,}")
        body.append([f"{what}: {label}", *cells])
    paper_row = [s for s in summary if s["variant"] == "paper" and s["criterion"] == "solution"
                 and s["required_iterations"]]
    growth = ""
    if len(paper_row) >= 2:
        first, last = paper_row[0], paper_row[-1]
        factor = (last["required_iterations"] / first["required_iterations"]) ** (
            1 / max(1, last["T"] - first["T"]))
        growth = (f" For the paper's variant and criterion the required budget grows by about "
                  f"x{factor:.1f} "
                  f"per step of horizon between T = {first['T']} and T = {last['T']}.")
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"The same {pairs} seeded random start pairs at every horizon, on `{S.SMALL_GRID}`, x "
        f"{seeds} MCTS "
        f"seeds, P = {PENALTY:g}; budgets 4, 8, ..., {largest:,} iterations (a run is also cut "
        f"at {budget_seconds:g} s). Success, two ways: the recommended first move has the "
        "optimal exact value, or (the paper's criterion) the value of the solution found (the "
        "principal variation played out) equals the optimum. Tables: `mcts_horizon.csv` "
        "(summary), `mcts_horizon_runs.csv` (every run and "
        "budget).",
        "",
        "Iterations needed for at least 80% success:",
        "",
        markdown_table(header, body),
        "",
        "![iterations vs horizon](mcts_horizon.png)",
        "",
        "**Beside the paper.** The paper (Figure 8) reports no numbers in the text; it finds that "
        "the iterations needed for 80% success 'increases exponentially' with the horizon." + growth
        + " The y axis is logarithmic, so exponential growth is a straight line.",
        "",
        "**Why they may differ.** The paper's exploration constant and penalty are not "
        "stated (we use c scaled to the root's value range, P = 10). Our default MCTS proves the "
        "root's value on these small instances and then stops: its requirement measures how soon "
        "the proof or a stable recommendation arrives, not the paper's plain search.",
    ])
