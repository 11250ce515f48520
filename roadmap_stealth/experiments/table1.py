"""Table I: nodes generated versus horizon, brute force against alpha-beta and all pruning.

One seeded random start pair on the 25 x 15 grid, T = 3..7 (full size),
each pruned solver run with 30 seeded random child orders (the paper's spread). Brute-force
counts come from :func:`roadmap_stealth.search.bruteforce_nodes` (exact walk-count arithmetic,
no enumeration) and are checked against real enumeration where that is affordable.
"""

from __future__ import annotations

import statistics
from typing import Any

from ..plotting import new_figure
from ..search import bruteforce_nodes, solve
from . import Context, Section
from . import scenarios as S
from .figures import save_png
from .report import finish_axes, markdown_table, paper_number, write_csv

TITLE = "Table I: nodes generated, brute force vs pruning"

PENALTY = 3.0

#: Solver variants: label -> solve() keyword arguments (child order and seed added per trial).
VARIANTS: dict[str, dict[str, Any]] = {
    "alphabeta": {"method": "alphabeta"},
    "paper-rules": {"method": "minimax", "prune": ("alphabeta", "sibling", "history")},
    "all-rules": {"method": "minimax"},
}

#: The paper's Table I (T = 3..6) and the T = 7 numbers quoted in its text.
PAPER = {
    "bruteforce": {3: 625, 4: 1.56e4, 5: 3.90e5, 6: 9.76e6, 7: 3.05e8},
    "alphabeta": {"max": {3: 403, 4: 3844, 5: 7.08e4, 6: 1.70e6},
                  "median": {3: 206, 4: 2822, 5: 1.80e4, 6: 2.46e5},
                  "min": {3: 104, 4: 1444, 5: 7860, 6: 1.86e5}},
    "all": {"max": {3: 388, 4: 1389, 5: 3.3e4, 6: 4.81e5},
            "median": {3: 105, 4: 639, 5: 4064, 6: 3.74e4},
            "min": {3: 78, 4: 563, 5: 3016, 6: 2.94e4, 7: 2.45e5}},
}

COLUMNS = ["map", "T", "variant", "order_seed", "nodes", "value", "optimal", "seconds", "agent",
           "guard"]


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """One solve (or one exact count) of the Table I instance."""
    T, variant = trial["T"], trial["variant"]
    g = S.game(trial["map"], trial["agent"], trial["guard"], T, PENALTY)
    row = {k: trial[k] for k in ("map", "T", "variant", "agent", "guard")}
    if variant == "count":
        return {**row, "order_seed": "", "nodes": bruteforce_nodes(g), "value": "",
                "optimal": True, "seconds": 0.0}
    if variant == "bruteforce":
        result = solve(g, method="bruteforce", max_seconds=trial["max_seconds"])
        order_seed: Any = ""
    else:
        result = solve(g, order="random", seed=trial["order_seed"],
                       max_seconds=trial["max_seconds"], **VARIANTS[variant])
        order_seed = trial["order_seed"]
    return {**row, "order_seed": order_seed, "nodes": result.nodes, "value": result.value,
            "optimal": result.optimal, "seconds": result.seconds}


def plan_trials(ctx: Context) -> list[dict[str, Any]]:
    horizons = ctx.pick(range(3, 5), range(3, 7), range(3, 8))
    orders = ctx.pick(3, 10, 30)
    enumerate_upto = ctx.pick(3, 4, 5)
    budget = ctx.pick(30.0, 60.0, 1800.0)
    grid = S.paper_map(ctx.size)
    agent, guard = S.random_start_pairs(grid, 1, ctx.seed)[0]
    base = {"map": grid, "agent": agent, "guard": guard, "max_seconds": budget}
    trials = []
    for T in horizons:
        trials.append({**base, "T": T, "variant": "count", "cost": 0.0})
        if T <= enumerate_upto:
            trials.append({**base, "T": T, "variant": "bruteforce", "cost": 5.0 ** (2 * T - 8)})
        for variant in VARIANTS:
            for i in range(orders):
                trials.append({**base, "T": T, "variant": variant, "cost": 4.0 ** (T - 4),
                               "order_seed": S.trial_seed(ctx.seed, "table1", T, i)})
    return trials


def spread(rows: list[dict[str, Any]]) -> dict[str, float] | None:
    """max / median / min of the node counts of finished (optimal) runs."""
    counts = [r["nodes"] for r in rows if r["optimal"]]
    if not counts:
        return None
    return {"max": max(counts), "median": statistics.median(counts), "min": min(counts),
            "n": len(counts), "unfinished": len(rows) - len(counts)}


def run(ctx: Context) -> Section:
    trials = plan_trials(ctx)
    rows = ctx.map(run_trial, trials, "table1")
    out = ctx.outdir
    csv_path = write_csv(out / "table1_nodes.csv", rows, COLUMNS)
    horizons = sorted({r["T"] for r in rows})
    by = {(T, v): [r for r in rows if r["T"] == T and r["variant"] == v]
          for T in horizons for v in ("count", "bruteforce", *VARIANTS)}
    counts = {T: by[T, "count"][0]["nodes"] for T in horizons}
    enumerated = {T: by[T, "bruteforce"][0] for T in horizons if by[T, "bruteforce"]}
    stats = {(T, v): spread(by[T, v]) for T in horizons for v in VARIANTS}
    values_agree = _values_agree(rows)
    fig_path = _figure(out, rows[0]["map"], horizons, counts, stats)
    text = _section(ctx, rows, horizons, counts, enumerated, stats, values_agree)
    return Section("table1", text, [csv_path, fig_path])


def _values_agree(rows: list[dict[str, Any]]) -> bool:
    """Every finished solver run at the same T found the same value (to 1e-9 relative)."""
    for T in {r["T"] for r in rows}:
        vals = [r["value"] for r in rows if r["T"] == T and r["optimal"] and r["value"] != ""]
        if vals and max(vals) - min(vals) > 1e-9 * max(1.0, abs(max(vals))):
            return False
    return True


def _figure(out, grid, horizons, counts, stats):
    fig, axes = new_figure(width=6.4, height=4.6)
    ax = axes[0][0]
    ax.plot(horizons, [counts[T] for T in horizons], "k-o", label="brute force (ours, exact count)")
    paper_bf = PAPER["bruteforce"]
    ax.plot(sorted(paper_bf), [paper_bf[T] for T in sorted(paper_bf)], "k--x",
            label="brute force (paper)")
    styles = {"alphabeta": ("tab:orange", "alpha-beta only"),
              "paper-rules": ("tab:green", "alpha-beta + Thm 1-3 (paper's rules)"),
              "all-rules": ("tab:blue", "all our rules")}
    offsets = {"alphabeta": -0.12, "paper-rules": 0.0, "all-rules": 0.12}
    for variant, (colour, label) in styles.items():
        xs, med, lo, hi = [], [], [], []
        for T in horizons:
            s = stats[T, variant]
            if s is None:
                continue
            xs.append(T + offsets[variant])
            med.append(s["median"])
            lo.append(s["median"] - s["min"])
            hi.append(s["max"] - s["median"])
        ax.errorbar(xs, med, yerr=[lo, hi], fmt="o-", color=colour, capsize=3,
                    label=f"{label}: median, min-max")
    for key, colour, label in (("alphabeta", "tab:orange", "alpha-beta (paper, median)"),
                               ("all", "tab:green", "all pruning (paper, median)")):
        med = PAPER[key]["median"]
        ax.plot(sorted(med), [med[T] for T in sorted(med)], linestyle=":", marker="s",
                mfc="none", color=colour, label=label)
    ax.set_yscale("log")
    finish_axes(ax, "planning horizon T (steps)", "tree nodes generated (log scale)",
                f"Nodes generated vs horizon ({grid})")
    return save_png(fig, out / "table1_nodes.png")


def _uniform_tree(T: int) -> int:
    """Nodes of a uniform 5-way tree of 2T plies, root excluded (an open grid with staying)."""
    return sum(5**k for k in range(1, 2 * T + 1))


def _section(ctx, rows, horizons, counts, enumerated, stats, values_agree) -> str:
    grid, agent, guard = rows[0]["map"], rows[0]["agent"], rows[0]["guard"]
    g = S.game(grid, agent, guard, horizons[0], PENALTY)
    pa, pg = g.positions[g.agent_start], g.positions[g.guard_start]
    header = ["", *[f"T = {T}" for T in horizons]]
    table = [["brute force (paper)", *[paper_number(PAPER["bruteforce"].get(T)) for T in horizons]],
             ["brute force (ours, exact count)", *[paper_number(counts[T]) for T in horizons]],
             ["  enumerated by the brute-force solver",
              *[paper_number(enumerated[T]["nodes"]) if T in enumerated else "-"
                for T in horizons]],
             ["uniform 5-way tree of 2T plies", *[paper_number(_uniform_tree(T))
                                                  for T in horizons]]]
    names = {"alphabeta": ("alpha-beta only", "alphabeta"),
             "paper-rules": ("alpha-beta + sibling + sound history (paper's rules)", "all"),
             "all-rules": ("all our rules", None)}
    for variant, (label, paper_key) in names.items():
        for stat in ("max", "median", "min"):
            if paper_key:
                table.append([f"{label}, {stat} (paper)",
                              *[paper_number(PAPER[paper_key][stat].get(T)) for T in horizons]])
            table.append([f"{label}, {stat} (ours)",
                          *[paper_number(stats[T, variant][stat]) if stats[T, variant] else "-"
                            for T in horizons]])
    orders = max((s["n"] + s["unfinished"]) for s in stats.values() if s) if stats else 0
    unfinished = sum(s["unfinished"] for s in stats.values() if s)
    reduction = {T: counts[T] / stats[T, "all-rules"]["median"] for T in horizons
                 if stats[T, "all-rules"]}
    enum_ok = all(enumerated[T]["nodes"] == counts[T] for T in enumerated if enumerated[T]
                  ["optimal"])
    last = horizons[-1]
    lines = [
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"Instance: `{grid}` (4-neighbour grid, staying allowed), P = {PENALTY:g}, one "
        f"seeded random start pair: agent at {pa}, guard at {pg}; each pruned solver ran with "
        f"{orders} seeded random child orders (the paper: 30). Every finished run at the same T "
        f"returned the same value: {'yes' if values_agree else 'NO'}. Runs that hit the time "
        f"budget: {unfinished}. Table: `table1_nodes.csv`; figure: `table1_nodes.png`.",
        "",
        markdown_table(header, table),
        "",
        "![nodes vs horizon](table1_nodes.png)",
        "",
        "**How the brute-force counts are computed.** The full tree has, for each step t = 1..T, "
        "one node after the agent's move per pair (agent walk of length t, guard walk of length "
        "t-1) and one after the guard's move per pair (agent walk of length t, guard walk of "
        "length t); walks from a start are counted by repeated multiplication with the move "
        "matrix (exact integers), so `bruteforce_nodes` is a sum of products of walk counts and "
        "costs O(T * edges) whatever the tree size. "
        + ("It equals the nodes the brute-force solver really creates at every T where we "
           f"enumerated ({', '.join(str(T) for T in enumerated)})." if enum_ok and enumerated
           else "It DISAGREES with enumeration: see the CSV.") ,
        "",
        "**How and why the numbers differ.**",
        "",
        "- *Brute force.* The paper's row is exactly 5^(2T-2) (625 = 5^4, 1.56E4 = 5^6, "
        "3.90E5 = 5^8, 9.76E6 = 5^10): the leaves of a uniform 5-way tree of 2(T-1) plies; its "
        "T = 7 figure in the text, 3.05E8 = 5 + 5^2 + ... + 5^12, is every node of that tree "
        "(our 'uniform' row at T = 6). So the paper's horizon T appears to count T-1 moves of "
        "each player, and Table I counts leaves while the text counts all nodes. We count every "
        "node created, root excluded, over T moves of each player (2T plies, docs/semantics.md), "
        "with the true branching (walls and map edges cut moves; staying is a move): our exact "
        "counts lie below the uniform 5-way tree of the same depth wherever walls hem the walkers "
        "in.",
        "- *Pruned search.* Our alpha-beta is the textbook fail-soft one with the same random "
        "child orders; the paper's 'all pruning' used Theorem 3 as printed, which is unsound "
        "(docs/pruning.md); our 'paper's rules' row uses the sound version instead. 'All our "
        "rules' adds tighter reachable-area bounds, hide-and-seek detection bounds, a "
        "transposition table, move ordering and an aspiration window.",
    ]
    if reduction:
        last = max(reduction)  # the largest T at which every all-rules run finished
        lines.append(
            f"- *Savings.* All our rules generate {reduction[last]:.3g} times fewer "
            f"nodes than brute force at T = {last} (median over orders); the paper reports about "
            "three orders of magnitude (3.05E8 vs 2.45E5 at T = 7)."
        )
    return "\n".join(lines)
