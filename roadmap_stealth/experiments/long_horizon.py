"""Long horizons: plain MCTS against MCTS with macro-actions under the same time budget.

Both planners get the same seconds per search on the same games (plan, horizon H, start pair);
they are judged by measures neither search computes for itself:

``plan``     the first search's whole plan (its principal variation's agent path, H moves) played
             open-loop against the guard that knows it: area the path sees (the game's reward
             model) minus P times the fewest detections any guard walk can suffer it (exact, a
             dynamic programme over guard positions);
``mission``  an online mission of ``steps`` steps (:func:`roadmap_stealth.online.simulate`,
             replanning every step with the same budget) against a guard policy: its realised
             value, area and detections.

Start pairs are :func:`.planner_comparison.mission_starts` of seeds 0, 1, ...; the search seed is
the start seed, so the comparison is paired (same starts, same seed, both variants).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write
from ..config import MACRO_OPTIONS
from ..errors import InputError
from ..game.build import build_game
from ..loaders import bundled_map, load_plan
from ..online import MissionSpec, simulate
from ..plotting import new_figure
from ..roadmaps import build_roadmap
from ..search import solve
from .figures import save_png
from .planner_comparison import DEFAULT_PLANS, PlanSetup, mission_starts
from .report import markdown_table, write_csv

#: The compared searches (solver options, subtree reuse in missions): the default MCTS, the
#: same with macro-actions (waypoints chosen by what their walk reveals; ``macro-nearest``: the
#: nearest waypoints, the first version; ``macro-coarse``: variable resolution, options only
#: from the third agent move on), and missions that reuse the previous step's subtree.
VARIANTS: dict[str, tuple[dict[str, Any], bool]] = {
    "plain": ({}, False), "macro": ({"macro": MACRO_OPTIONS}, False),
    "macro-nearest": ({"macro": MACRO_OPTIONS, "macro_choice": "nearest"}, False),
    "macro-coarse": ({"macro": MACRO_OPTIONS, "macro_fine_steps": 2}, False),
    "reuse": ({}, True), "macro+reuse": ({"macro": MACRO_OPTIONS}, True),
}
BASELINE = "plain"
COLUMNS = ["plan", "nodes", "kind", "horizon", "start", "agent_start", "guard_start", "variant",
           "seconds_budget", "area", "detections", "value", "estimate", "iterations",
           "planning_seconds"]


def worst_case_detections(game: Any, agent_path: Sequence[int]) -> int:
    """Fewest detections a guard walk from the guard's start can suffer the agent on
    ``agent_path`` (t = 0 included; each step the agent moves, then the guard; detections at
    steps 1..T), i.e. the open-loop path's exact worst case."""
    inf = np.iinfo(np.int64).max // 2
    best = np.full(game.n, inf, dtype=np.int64)
    best[game.guard_start] = 0
    det = np.asarray(game.detect_matrix, dtype=np.int64)
    sources = np.repeat(np.arange(game.n), [len(m) for m in game.moves])
    targets = np.fromiter((h for m in game.moves for h in m), dtype=np.int64, count=len(sources))
    for a in agent_path[1:]:
        reach = np.full(game.n, inf, dtype=np.int64)
        np.minimum.at(reach, targets, best[sources])
        best = np.where(reach < inf, reach + det[:, a], inf)
    return int(best.min())


def open_loop_value(game: Any, agent_path: Sequence[Any]) -> tuple[float, int]:
    """(area seen along the path, node ids, by the game's reward model; its worst-case
    detections)."""
    index = {v: i for i, v in enumerate(game.node_ids)}
    agent_path = [index[v] for v in agent_path]
    reward = game.reward
    token = game.initial_token()
    for a in agent_path[1:]:
        token = reward.advance(token, a)
    return float(reward.value(token)), worst_case_detections(game, agent_path)


def warm_tables(game: Any) -> None:
    """Make the game's one-off tables (the hide-and-seek evasion tables, the reach sets of the
    start) before any timed search, so that the first variant to search does not pay them."""
    game.evasion_tables()
    s0 = game.initial_state()
    game.reward.gain_bound(s0.token, s0.agent, game.horizon, True)


def plan_trial(game: Any, variant: str, seed: int, seconds: float) -> dict[str, Any]:
    """One search of ``game``; its plan judged open-loop against the best-informed guard."""
    result = solve(game, "mcts", max_seconds=seconds, iterations=10**9, seed=seed,
                   **VARIANTS[variant][0])
    area, detections = open_loop_value(game, result.agent_path)
    return {"area": area, "detections": detections, "value": area - game.penalty * detections,
            "estimate": float(result.value), "iterations": result.stats["iterations"],
            "planning_seconds": result.seconds}


def mission_trial(plan: Any, graph: Any, agent: Any, guard: Any, variant: str, seed: int,
                  seconds: float, *, steps: int, horizon: int, penalty: float,
                  guard_policy: str) -> dict[str, Any]:
    """One online mission replanning with ``variant`` at ``seconds`` per step."""
    solver_options, reuse = VARIANTS[variant]
    options = {"max_seconds": seconds, "iterations": 10**9, **solver_options}
    mission = simulate(plan, graph, MissionSpec(
        agent, guard, steps, horizon, penalty, planner="mcts", planner_options=options,
        guard_policy=guard_policy, seed=seed, reuse=reuse))
    return {"area": mission.area, "detections": mission.detections, "value": mission.value,
            "estimate": float("nan"), "iterations": None,
            "planning_seconds": mission.planning_seconds}


def check_variants(names: Sequence[str]) -> None:
    """InputError naming the first name that is not one of :data:`VARIANTS`."""
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        raise InputError(f"unknown variant {unknown[0]!r}; choose from {', '.join(VARIANTS)}")


def run_long_horizon(plans: Sequence[PlanSetup] = DEFAULT_PLANS,
                     horizons: Sequence[int] = (20, 30, 40), starts: int = 3, *,
                     seconds: float = 1.0, penalty: float = 10.0, mission_steps: int = 0,
                     guard_policy: str = "chase",
                     variants: Sequence[str] = ("plain", "macro"),
                     progress: Callable[[dict[str, Any]], None] | None = None,
                     plans_too: bool = True,
                     ) -> list[dict[str, Any]]:
    """Every (plan, horizon, start) game, the ``variants`` in turn: plans (variants without
    reuse; skipped when ``plans_too`` is false) and, when ``mission_steps`` is positive,
    missions of that many steps."""
    check_variants(variants)
    rows = []
    for setup in plans:
        plan = load_plan(bundled_map(setup.map))
        graph = build_roadmap(plan, setup.method, **dict(setup.roadmap_options))
        pairs = [mission_starts(plan, graph, k) for k in range(starts)]
        for horizon in horizons:
            for k, (agent, guard) in enumerate(pairs):
                base = {"plan": setup.label, "nodes": graph.number_of_nodes(),
                        "horizon": horizon, "start": k, "agent_start": agent,
                        "guard_start": guard, "seconds_budget": seconds}
                trials = [("plan", v) for v in variants if plans_too and not VARIANTS[v][1]]
                if mission_steps > 0:
                    trials += [("mission", v) for v in variants]
                game = None
                if any(kind == "plan" for kind, _ in trials):
                    game = build_game(plan, graph, agent, guard, horizon, penalty)
                    warm_tables(game)
                # the order rotates with the start pair: no variant always searches first (the
                # reward's caches fill as the searches of one game go)
                shift = k % max(1, len(trials))
                for kind, variant in trials[shift:] + trials[:shift]:
                    if kind == "plan":
                        out = plan_trial(game, variant, k, seconds)
                    else:
                        out = mission_trial(plan, graph, agent, guard, variant, k, seconds,
                                            steps=mission_steps, horizon=horizon,
                                            penalty=penalty, guard_policy=guard_policy)
                    row = {**base, "kind": kind, "variant": variant, **out}
                    rows.append(row)
                    if progress is not None:
                        progress(row)
    return rows


def _paired(rows: Sequence[dict[str, Any]]) -> dict[tuple, dict[str, dict[str, Any]]]:
    """(plan, kind, horizon, start) -> variant -> row."""
    out: dict[tuple, dict[str, dict[str, Any]]] = {}
    for r in rows:
        key = (r["plan"], r["kind"], int(r["horizon"]), int(r["start"]))
        out.setdefault(key, {})[r["variant"]] = r
    return out


def summary(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (plan, measure, horizon, variant other than plain): mean values of plain and the
    variant on the games both ran, the mean paired gain with its standard deviation, and the
    variant's wins / ties / losses."""
    groups: dict[tuple, list[tuple[dict[str, Any], dict[str, Any]]]] = {}
    for key, pair in _paired(rows).items():
        for variant, row in pair.items():
            if variant != BASELINE and BASELINE in pair:
                groups.setdefault((*key[:3], variant), []).append((pair[BASELINE], row))
    out = []
    for (plan, kind, horizon, variant), pairs in groups.items():
        base = [float(b["value"]) for b, _ in pairs]
        other = [float(o["value"]) for _, o in pairs]
        gain = [o - b for o, b in zip(other, base, strict=True)]
        tie = 1e-9
        out.append({
            "plan": plan, "kind": kind, "horizon": horizon, "variant": variant,
            "games": len(pairs), "plain": statistics.fmean(base),
            "other": statistics.fmean(other), "gain": statistics.fmean(gain),
            "gain_sd": statistics.stdev(gain) if len(gain) > 1 else 0.0,
            "wins": sum(g > tie for g in gain), "ties": sum(abs(g) <= tie for g in gain),
            "losses": sum(g < -tie for g in gain),
            **{f"{side}_{m}": statistics.fmean(float(r[side_i][col]) for r in pairs)
               for side_i, side in enumerate(("plain", "other"))
               for m, col in (("area", "area"), ("det", "detections"))},
        })
    return out


def summary_table(rows: Sequence[dict[str, Any]]) -> str:
    header = ["plan", "measure", "H", "variant", "games", "plain value", "variant value",
              "gain (mean ± sd)", "wins / ties / losses", "area plain / variant",
              "detections plain / variant"]
    body = [[s["plan"], s["kind"], s["horizon"], s["variant"], s["games"], f"{s['plain']:.1f}",
             f"{s['other']:.1f}", f"{s['gain']:+.1f} ± {s['gain_sd']:.1f}",
             f"{s['wins']} / {s['ties']} / {s['losses']}",
             f"{s['plain_area']:.1f} / {s['other_area']:.1f}",
             f"{s['plain_det']:.2f} / {s['other_det']:.2f}"] for s in summary(rows)]
    return markdown_table(header, body)


def long_horizon_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Mean value against the horizon, plain and each variant, one panel per plan and measure
    (error bars: standard deviation of the paired gain, drawn on the variant's curve)."""
    stats = summary(rows)
    plans = list(dict.fromkeys(s["plan"] for s in stats))
    kinds = list(dict.fromkeys(s["kind"] for s in stats))
    fig, axes = new_figure(width=4.0 * len(plans), ncols=len(plans), nrows=len(kinds),
                           height=3.4 * len(kinds))
    for col, plan in enumerate(plans):
        for row_index, kind in enumerate(kinds):
            ax = axes[row_index][col]
            sel = sorted((s for s in stats if s["plan"] == plan and s["kind"] == kind),
                         key=lambda s: s["horizon"])
            base = {s["horizon"]: s["plain"] for s in sel}
            ax.plot(sorted(base), [base[h] for h in sorted(base)], "o-", label="plain MCTS")
            for variant in dict.fromkeys(s["variant"] for s in sel):
                mine = [s for s in sel if s["variant"] == variant]
                ax.errorbar([s["horizon"] for s in mine], [s["other"] for s in mine],
                            yerr=[s["gain_sd"] for s in mine], fmt="s-", capsize=3,
                            label=variant)
            ax.set_title(f"{plan}: {kind}", fontsize=9)
            ax.set_xlabel("horizon H", fontsize=8)
            ax.set_ylabel("value (area - P x detections)", fontsize=8)
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    first = rows[0]
    fig.suptitle(f"plain MCTS vs variants, {float(first['seconds_budget']):g} s per search "
                 "(mean over start pairs)", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def write_results(rows: Sequence[dict[str, Any]], csv_path: Path) -> Path:
    return write_csv(csv_path, rows, COLUMNS)


def write_outputs(rows: Sequence[dict[str, Any]], out: Path) -> str:
    """OUT/long_horizon.csv, .md (the summary table, returned) and .png, each atomically."""
    write_results(rows, out / "long_horizon.csv")
    table = summary_table(rows)
    with atomic_write(out / "long_horizon.md") as fh:
        fh.write(table + "\n")
    long_horizon_figure(rows, out / "long_horizon.png")
    return table

