"""Figure 5: seconds to the optimal solution versus T, minimax and MCTS with and without pruning.

The paper's 25 x 15 grid, P = 3, the solver benchmark's starts (agent at the centre, guard in
the south-west corner) and a few seeded random start pairs (medians over them). Exact solvers
are timed to the proven optimum. An MCTS run is timed to the first budget (16, 32, 64, ...
iterations) from which on the value of its solution (the principal variation played out) equals
the exact optimum at every larger budget: the paper's "time to find the optimal solution", made
robust to a lucky early hit. Each run has a time budget; brute force is not started when its exact
tree size (counted without enumerating) says it cannot finish.
"""

from __future__ import annotations

import statistics
from typing import Any

from ..plotting import new_figure
from ..search import bruteforce_nodes, solve
from . import Context, Section
from . import scenarios as S
from .anytime import exact_trial, judge, mcts_trial
from .figures import save_png
from .report import finish_axes, markdown_table, write_csv

TITLE = "Figure 5: computation time vs horizon"

PENALTY = 3.0
#: Brute-force nodes per second assumed when deciding whether a run can finish (generous).
BRUTEFORCE_RATE = 1.0e6

#: method label -> (kind, solver option, legend)
METHODS = {
    "bruteforce": ("exact", "bruteforce", "minimax without pruning (brute force)"),
    "minimax": ("exact", "minimax", "minimax with pruning (all sound rules)"),
    "mcts-uct": ("mcts", "uct", "MCTS without pruning (UCT)"),
    "mcts-paper": ("mcts", "paper", "MCTS with pruning (paper: Theorems 1-2)"),
    "mcts-ours": ("mcts", "default", "MCTS, ours (bounds backed up, exact tail)"),
}

COLUMNS = ["map", "instance", "agent", "guard", "T", "method", "seed", "finished", "seconds",
           "nodes", "iterations", "value", "note"]


def exact_run(trial: dict[str, Any]) -> dict[str, Any]:
    """One exact solve under the time budget."""
    g = S.game(trial["map"], trial["agent"], trial["guard"], trial["T"], PENALTY)
    base = {"map": trial["map"], "instance": trial["instance"], "agent": trial["agent"],
            "guard": trial["guard"], "T": trial["T"], "method": trial["method"], "seed": "",
            "iterations": ""}
    if trial["method"] == "bruteforce":
        size = bruteforce_nodes(g)
        if size / BRUTEFORCE_RATE > 2 * trial["max_seconds"]:
            return {**base, "finished": False, "seconds": None, "nodes": size, "value": None,
                    "note": f"not started: {size:.3g} nodes (exact count) cannot finish"}
    result = solve(g, method=trial["solver"], max_seconds=trial["max_seconds"])
    return {**base, "finished": result.optimal, "seconds": result.seconds, "nodes": result.nodes,
            "value": result.value, "note": "" if result.optimal else "time budget hit"}


def run(ctx: Context) -> Section:
    horizons = ctx.pick([1, 2, 3], list(range(1, 7)), list(range(1, 9)))
    pairs = ctx.pick(1, 3, 4)
    seeds = ctx.pick(1, 2, 2)
    budget = ctx.pick(5.0, 10.0, 120.0)
    largest = ctx.pick(2**9, 2**12, 2**15)
    budgets = [2**k for k in range(4, largest.bit_length())]
    grid = S.paper_map(ctx.size)
    keys = [{"map": grid, "agent": a, "guard": g, "P": PENALTY, "instance": i}
            for i, (a, g) in enumerate([S.BENCH_STARTS[grid], *S.random_start_pairs(
                grid, pairs - 1, S.trial_seed(ctx.seed, "time"))])]
    instances = [{**key, "T": T, "cost": 2.0**T} for key in keys for T in horizons]
    exact = {r["key"]: r for r in ctx.map(exact_trial, instances, "time: first-move values")}
    exact_trials = [{**key, "T": T, "method": m, "solver": opt, "max_seconds": budget,
                     "cost": 3.0**T}
                    for key in keys for T in horizons
                    for m, (kind, opt, _) in METHODS.items() if kind == "exact"]
    mcts_trials = [{**key, "T": T, "method": m, "preset": opt, "budgets": budgets,
                    "max_seconds": budget, "cost": 2.0**T,
                    "seed": S.trial_seed(ctx.seed, "time", key["instance"], T, m, k)}
                   for key in keys for T in horizons
                   for m, (kind, opt, _) in METHODS.items() if kind == "mcts"
                   for k in range(seeds)]
    rows = ctx.map(exact_run, exact_trials, "time: exact solvers")
    runs = ctx.map(mcts_trial, mcts_trials, "time: MCTS")
    for trial, checkpoints in zip(mcts_trials, runs, strict=True):
        judge(checkpoints, exact)
        rows.append(_time_to_optimal(trial, checkpoints))
    rows.sort(key=lambda r: (list(METHODS).index(r["method"]), r["T"], r["instance"],
                             str(r["seed"])))
    csv_path = write_csv(ctx.outdir / "time.csv", rows, COLUMNS)
    fig_path = _figure(ctx, rows, horizons, budget)
    text = _section(ctx, keys, horizons, rows, seeds, budget, largest)
    return Section("time", text, [csv_path, fig_path])


def _time_to_optimal(trial: dict[str, Any], checkpoints: list[dict[str, Any]]) -> dict[str, Any]:
    hit = None
    reached = [c for c in checkpoints if c["reached"]]
    for c in reversed(reached):  # the first budget from which on the solution stays optimal
        if not c["solution_optimal"]:
            break
        hit = c
    base = {"map": trial["map"], "instance": trial["instance"], "agent": trial["agent"],
            "guard": trial["guard"], "T": trial["T"], "method": trial["method"],
            "seed": trial["seed"], "value": None}
    if hit is None:
        last = checkpoints[-1]
        return {**base, "finished": False, "seconds": None, "nodes": last["nodes"],
                "iterations": last["iterations"],
                "note": "no optimal solution within the budgets"}
    return {**base, "finished": True, "seconds": hit["seconds"], "nodes": hit["nodes"],
            "iterations": hit["iterations"], "note": "proven" if hit["proven"] else ""}


def median_seconds(rows: list[dict[str, Any]], method: str, T: int) -> float | None:
    """Median seconds over the runs that finished (None if fewer than half did: a median of
    the finished ones alone would flatter the method)."""
    sel = [r for r in rows if r["method"] == method and r["T"] == T]
    done = [r["seconds"] for r in sel if r["finished"]]
    if not sel or 2 * len(done) < len(sel):
        return None
    return statistics.median(done)


def _figure(ctx: Context, rows, horizons, budget):
    fig, axes = new_figure(width=6.6, height=4.6)
    ax = axes[0][0]
    styles = {"bruteforce": ("k", "s--"), "minimax": ("tab:purple", "s-"),
              "mcts-uct": ("tab:gray", "o--"), "mcts-paper": ("tab:green", "o-"),
              "mcts-ours": ("tab:blue", "o-")}
    for method, (_, _, label) in METHODS.items():
        colour, style = styles[method]
        pts = [(T, median_seconds(rows, method, T)) for T in horizons]
        xs = [T for T, s in pts if s is not None]
        ys = [max(s, 1e-5) for T, s in pts if s is not None]
        ax.plot(xs, ys, style, color=colour, label=label)
        cut = [T for T, s in pts if s is None]
        if cut:
            ax.plot(cut, [budget] * len(cut), "x", color=colour, markersize=8)
    ax.axhline(budget, color="0.5", linewidth=0.8, linestyle=":",
               label=f"time budget {budget:g} s (x: did not finish)")
    ax.set_yscale("log")
    ax.set_xticks(horizons)
    finish_axes(ax, "planning horizon T (steps)", "seconds to the optimal solution (log scale)",
                f"Computation time vs horizon ({rows[0]['map']}, P = {PENALTY:g})")
    return save_png(fig, ctx.outdir / "time.png")


def _section(ctx, keys, horizons, rows, seeds, budget, largest) -> str:
    header = ["seconds (median)", *[f"T = {T}" for T in horizons]]
    body = []
    for method, (_, _, label) in METHODS.items():
        cells = []
        for T in horizons:
            s = median_seconds(rows, method, T)
            cells.append(f"{s:.3g}" if s is not None else "-")
        body.append([label, *cells])
    ratio = ""
    for T in reversed(horizons):
        mm, mc = median_seconds(rows, "minimax", T), median_seconds(rows, "mcts-paper", T)
        if mm and mc:
            ratio = (f" At T = {T} our exact minimax takes {mm:.3g} s and the paper's MCTS "
                     f"variant {mc:.3g} s to an optimal solution (ratio {mc / mm:.2g}).")
            break
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"`{keys[0]['map']}`, P = {PENALTY:g}, {len(keys)} start pair(s): the solver "
        f"benchmark's (agent at {keys[0]['agent']}, guard at {keys[0]['guard']}) and "
        f"{len(keys) - 1} seeded random pair(s) (node ids in `time.csv`); medians over pairs and "
        f"MCTS seeds ({seeds} per pair). Each run has a {budget:g} s budget ('-': fewer than half "
        f"finished). An MCTS run is timed to the first budget (16, 32, ..., {largest:,} "
        "iterations) from which on the value of its solution (principal variation played out) "
        "equals the exact optimum, the paper's criterion (a run cut by the clock counts only "
        "budgets it reached). Seconds exclude building the game "
        "(visibility), which all methods share. Table: `time.csv`.",
        "",
        markdown_table(header, body),
        "",
        "![time vs horizon](time.png)",
        "",
        "**Beside the paper.** Figure 5 of the paper covers T = 1..5 (in MATLAB): minimax is "
        "faster for T < 3, MCTS faster beyond, and pruning lowers both; for T = 10 the paper's "
        "MCTS needed 40,000 iterations (about 50 minutes) and minimax about 10 hours." + ratio,
        "",
        "**Why they differ.** Our exact minimax is not the paper's: its bounds, transposition "
        "table and move ordering cut the tree by orders of magnitude more (see Table I), so exact "
        "search stays fast far beyond T = 5 and the paper's 'MCTS is an order of magnitude "
        "faster' does not carry over; MCTS remains the anytime choice when a budget is fixed. "
        "Times are Python on a shared 2-core machine; compare ratios within this run.",
    ])
