"""Figure 7: how often MCTS returns an optimal first move, versus iterations, with and without
pruning (T = 3 on the 10 x 10 grid, 50 trials).

A trial is a seeded random start pair with its own MCTS seed. The exact value of every first move
comes from the minimax solver (sub-games after each first move and guard reply); a run succeeds
when the exact value of the first move it recommends equals the optimum (ties count: any optimal
move succeeds). One search per trial and variant is observed at every budget (see
:mod:`~roadmap_stealth.experiments.anytime`).
"""

from __future__ import annotations

from typing import Any

from ..plotting import new_figure
from . import Context, Section
from . import scenarios as S
from .anytime import CRITERIA, MCTS_LABELS, exact_trial, judge, mcts_trial, wilson
from .figures import save_png
from .report import markdown_table, write_csv

TITLE = "Figure 7: MCTS success rate vs iterations (T = 3, 10 x 10 grid)"

HORIZON = 3
PENALTY = 10.0

#: variant -> (MCTS preset, legend text)
VARIANTS = {name: (name, MCTS_LABELS[name]) for name in ("uct", "paper", "default")}

COLUMNS = ["instance", "agent", "guard", "variant", "seed", "budget", "iterations", "first_move",
           "optimal_move", "gap", "pv_value", "solution_optimal", "proven", "nodes", "seconds"]


def run(ctx: Context) -> Section:
    count = ctx.pick(4, 30, 50)
    budgets = ctx.pick([10, 100], [10, 30, 100, 300, 1000, 3000],
                       [10, 20, 50, 100, 200, 500, 1000, 2000, 5000])
    pairs = S.random_start_pairs(S.SMALL_GRID, count, S.trial_seed(ctx.seed, "mcts-success"))
    instances = [{"map": S.SMALL_GRID, "agent": a, "guard": g, "T": HORIZON, "P": PENALTY,
                  "instance": i} for i, (a, g) in enumerate(pairs)]
    exact = {r["key"]: r for r in ctx.map(exact_trial, instances, "mcts-success: exact")}
    trials = [{**inst, "preset": preset, "variant": name, "budgets": budgets,
               "seed": S.trial_seed(ctx.seed, "mcts-success", inst["instance"]),
               "cost": 3.0 if preset == "default" else 1.0}
              for inst in instances for name, (preset, _) in VARIANTS.items()]
    runs = ctx.map(mcts_trial, trials, "mcts-success: MCTS")
    rows = []
    for trial, run_rows in zip(trials, runs, strict=True):
        for row in run_rows:
            rows.append({**row, "variant": trial["variant"]})
    judge(rows, exact)
    csv_path = write_csv(ctx.outdir / "mcts_success.csv", rows, COLUMNS)
    tables = {c: success_table(rows, budgets, key) for c, (key, _) in CRITERIA.items()}
    fig_path = _figure(ctx, tables, budgets, count)
    ties = sum(1 for r in exact.values()
               if sum(v >= r["optimum"] - 1e-9 * max(1, abs(r["optimum"]))
                      for v in r["values"].values()) > 1)
    gaps = sorted(_second_gap(r) for r in exact.values())
    text = _section(ctx, tables, budgets, count, ties, gaps, exact)
    return Section("mcts-success", text, [csv_path, fig_path])


def _second_gap(ref: dict[str, Any]) -> float:
    """Exact value lost by the best non-optimal first move (inf when every move is optimal)."""
    opt = ref["optimum"]
    tol = 1e-9 * max(1.0, abs(opt))
    worse = [opt - v for v in ref["values"].values() if v < opt - tol]
    return min(worse) if worse else float("inf")




def success_table(rows: list[dict[str, Any]], budgets: list[int],
                  key: str = "optimal_move") -> dict[str, dict[int, tuple]]:
    """variant -> budget -> (successes, trials) under the criterion ``key``."""
    out: dict[str, dict[int, tuple]] = {}
    for variant in VARIANTS:
        out[variant] = {}
        for b in budgets:
            sel = [r for r in rows if r["variant"] == variant and r["budget"] == b]
            out[variant][b] = (sum(r[key] for r in sel), len(sel))
    return out


def _figure(ctx: Context, tables, budgets, count):
    fig, axes = new_figure(width=10.8, ncols=2, height=4.2, sharey=True)
    colours = {"uct": "tab:gray", "paper": "tab:green", "default": "tab:blue"}
    for ax, (criterion, (_, title)) in zip(axes[0], CRITERIA.items(), strict=True):
        table = tables[criterion]
        for variant, (_, label) in VARIANTS.items():
            frac, lo, hi = [], [], []
            for b in budgets:
                s, n = table[variant][b]
                f = s / n if n else 0.0
                w = wilson(s, n)
                frac.append(f)
                lo.append(f - w[0])
                hi.append(w[1] - f)
            ax.errorbar(budgets, frac, yerr=[lo, hi], fmt="o-", capsize=3,
                        color=colours[variant], label=label)
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("MCTS iterations (log scale)")
        ax.set_title(f"success = {title}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel(f"fraction of {count} trials that succeed")
    axes[0][1].legend(fontsize=7, loc="lower right", title="95% Wilson intervals",
                      title_fontsize=7)
    fig.suptitle(f"MCTS success vs iterations (T = {HORIZON}, P = {PENALTY:g}, 10 x 10 grid)",
                 fontsize=11)
    return save_png(fig, ctx.outdir / "mcts_success.png")


def _section(ctx, tables, budgets, count, ties, gaps, exact) -> str:
    header = ["success = ... / iterations", *[f"{b:,}" for b in budgets]]
    body = []
    for criterion, (_, title) in CRITERIA.items():
        for variant, (_, label) in VARIANTS.items():
            body.append([f"{title}: {label}", *[f"{s}/{n}" for s, n in
                                                (tables[criterion][variant][b] for b in budgets)]])
    table = tables["move"]
    finite = [g for g in gaps if g != float("inf")]
    close = sum(1 for g in finite if g < 0.25)
    seconds = sum(r["seconds"] for r in exact.values())
    first_full = {v: next((b for b in budgets if table[v][b][0] == table[v][b][1]), None)
                  for v in VARIANTS}
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"{count} trials on `{S.SMALL_GRID}`, T = {HORIZON}, P = {PENALTY:g} (the paper does not "
        "state its penalty): each trial is a seeded random (agent, guard) start pair and its own "
        "MCTS seed. The reference is the exact value of every first move (minimax on the "
        f"sub-game after each first move and guard reply; {seconds:.1f} s in all). Two success "
        "criteria: the recommended first move has the optimal exact value (what a user "
        "executes), and the paper's: the value of the solution found (the principal variation "
        "played out) equals the optimum. "
        f"{ties} of {count} instances have several optimal first moves; in {close} the best "
        "non-optimal move loses less than 0.25 area units (hard cases). Table: "
        "`mcts_success.csv` (one row per trial, variant and budget).",
        "",
        "Successes / trials:",
        "",
        markdown_table(header, body),
        "",
        "![MCTS success vs iterations](mcts_success.png)",
        "",
        "**Beside the paper.** The paper (Figure 7, 50 trials, T = 3, 10 x 10 grid) gives no "
        "numbers in the text, only two observations: (1) pruning raises the likelihood of finding "
        "the optimal solution at the same number of iterations, and (2) the likelihood grows with "
        "the iterations. Our runs test both: compare the 'without pruning' and 'with pruning' "
        "rows column by column, and read each row left to right. Budget at which every trial "
        "had an optimal first move: "
        + ", ".join(f"{VARIANTS[v][1]}: {first_full[v] or 'none'}" for v in VARIANTS) + ".",
        "",
        "**Why they may differ.** The paper judged success by the value of the solution MCTS "
        "returns (our second criterion, stricter: the whole principal variation must be "
        "optimal play); the first move is what a user executes and what a receding-horizon "
        "mission replans from. 'With pruning' here is the paper's variant as our MCTS "
        "implements it (Theorems 1-2 on siblings with the paper's bounds, random rollouts, random "
        "child order); the exploration constant is scaled to the root's value range rather than "
        "the paper's unstated c. Our default MCTS also backs proven bounds up the tree and stops "
        "once the root is proven, so its runs at large budgets end early with a certified move.",
    ])
