"""Planners compared in online missions: the game-theoretic search against the baselines a user
tries first (greedy, cautious, random walk), on several plans, against every guard policy.

Each mission is one :func:`roadmap_stealth.online.simulate` call; its totals (area seen,
detections, value = area - P * detections) are copied from the returned mission, never
recomputed. Seed k of a plan draws the starts (agent and guard on distinct roadmap nodes, the
guard not seeing the agent) and is the mission's seed (random guard, random walk, MCTS), so every
planner meets the same starts for the same seed: the comparison is paired.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import shapely

from ..errors import InputError
from ..loaders import bundled_map, load_plan
from ..online import GUARD_POLICIES, PLANNERS, MissionSpec, simulate
from ..plotting import new_figure
from ..roadmaps import build_roadmap
from ..visibility import visibility_polygons
from .figures import save_png
from .report import markdown_table, read_csv, write_csv

COLUMNS = ["plan", "nodes", "planner", "guard_policy", "seed", "agent_start", "guard_start",
           "steps", "horizon", "penalty", "iterations", "initial_area", "area", "detections",
           "value", "planning_seconds", "mission_seconds"]
DEFAULT_PLANNERS = ("mcts", "greedy", "cautious", "random")


@dataclass(frozen=True)
class PlanSetup:
    """A bundled plan and the roadmap the missions run on."""

    map: str
    method: str = "grid"
    roadmap_options: tuple[tuple[str, Any], ...] = field(default=())

    @property
    def label(self) -> str:
        return self.map.rsplit(".", 1)[0]


#: The office (2 m grid, 150 nodes), the 100 m building (2.5 m grid, 656 nodes: coarser grids
#: lose the 3 m corridor and fall apart into rooms)
#: and the paper's 25 x 15 grid (one node per free cell).
DEFAULT_PLANS = (
    PlanSetup("office.geojson", "grid", (("cell", 2.0),)),
    PlanSetup("building_100m.geojson", "grid", (("cell", 2.5),)),
    PlanSetup("paper_25x15.txt", "grid"),
)


def plans_by_label(labels: Sequence[str]) -> list[PlanSetup]:
    """The bundled plan setups named by ``labels`` (``office``, ``building_100m``, ...)."""
    by_label = {p.label: p for p in DEFAULT_PLANS}
    unknown = [p for p in labels if p not in by_label]
    if unknown:
        raise InputError(f"unknown plan {unknown[0]!r}; choose from {', '.join(by_label)}")
    return [by_label[p] for p in labels]


def mission_starts(plan: Any, graph: Any, seed: int, tries: int = 200) -> tuple[int, int]:
    """Agent and guard start nodes drawn with ``seed``: distinct, on the roadmap's largest
    connected component (a coarse grid can leave a room cut off), and the guard's (unlimited)
    visibility region does not contain the agent, so no mission starts caught."""
    nodes = sorted(max(nx.connected_components(graph), key=len))
    if len(nodes) < 2:
        raise InputError("the roadmap needs at least two nodes for mission starts")
    rng = np.random.default_rng(seed)
    for _ in range(tries):
        a, g = (nodes[int(i)] for i in rng.choice(len(nodes), size=2, replace=False))
        seen = visibility_polygons(plan, [graph.nodes[g]["pos"]])[0]
        if not shapely.intersects(seen, shapely.Point(graph.nodes[a]["pos"])):
            return a, g
    raise InputError(f"no start pair with the agent hidden from the guard in {tries} draws")


def run_mission(plan: Any, graph: Any, setup: PlanSetup, planner: str, guard_policy: str,
                seed: int, *, steps: int, horizon: int, penalty: float,
                iterations: int) -> dict[str, Any]:
    """One mission's row (:data:`COLUMNS`): the totals of :func:`simulate`'s result."""
    agent, guard = mission_starts(plan, graph, seed)
    options = {"iterations": iterations} if planner == "mcts" else {}
    t0 = time.perf_counter()
    mission = simulate(plan, graph, MissionSpec(
        agent, guard, steps, horizon, penalty, planner=planner, planner_options=options,
        guard_policy=guard_policy, seed=seed))
    return {
        "plan": setup.label, "nodes": graph.number_of_nodes(), "planner": planner,
        "guard_policy": guard_policy, "seed": seed, "agent_start": agent, "guard_start": guard,
        "steps": steps, "horizon": horizon, "penalty": float(penalty),
        "iterations": iterations if planner == "mcts" else None,
        "initial_area": mission.initial_area, "area": mission.area,
        "detections": mission.detections, "value": mission.value,
        "planning_seconds": mission.planning_seconds,
        "mission_seconds": time.perf_counter() - t0,
    }


def run_comparison(plans: Sequence[PlanSetup] = DEFAULT_PLANS,
                   planners: Sequence[str] = DEFAULT_PLANNERS,
                   guard_policies: Sequence[str] = GUARD_POLICIES, seeds: Sequence[int] = (0, 1, 2),
                   *, steps: int = 30, horizon: int = 3, penalty: float = 10.0,
                   iterations: int = 300,
                   progress: Callable[[dict[str, Any]], None] | None = None,
                   ) -> list[dict[str, Any]]:
    """Every (plan, planner, guard policy, seed) mission, in that nesting order."""
    for name, chosen, allowed in (("planner", planners, PLANNERS),
                                  ("guard policy", guard_policies, GUARD_POLICIES)):
        unknown = [c for c in chosen if c not in allowed]
        if unknown:
            raise InputError(f"unknown {name} {unknown[0]!r}; choose from {', '.join(allowed)}")
    rows = []
    for setup in plans:
        plan = load_plan(bundled_map(setup.map))
        graph = build_roadmap(plan, setup.method, **dict(setup.roadmap_options))
        for planner in planners:
            for policy in guard_policies:
                for seed in seeds:
                    row = run_mission(plan, graph, setup, planner, policy, seed, steps=steps,
                                      horizon=horizon, penalty=penalty, iterations=iterations)
                    rows.append(row)
                    if progress is not None:
                        progress(row)
    return rows


def _groups(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str, str], list[dict[str, Any]]]:
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["plan"], row["planner"], row["guard_policy"]), []).append(row)
    return groups


def _spread(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value)."""
    mean = statistics.fmean(values)
    return mean, (statistics.stdev(values) if len(values) > 1 else 0.0)


def summary_table(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown: per plan, planner and guard policy, mean +- standard deviation over seeds."""
    header = ["plan", "planner", "guard", "seeds", "value", "area seen", "detections",
              "planning s / step"]
    body = []
    for (plan, planner, policy), sel in _groups(rows).items():
        cells = []
        for key in ("value", "area", "detections"):
            mean, sd = _spread([float(r[key]) for r in sel])
            cells.append(f"{mean:.1f} ± {sd:.1f}")
        per_step = statistics.fmean(r["planning_seconds"] / r["steps"] for r in sel)
        body.append([plan, planner, policy, len(sel), *cells, f"{per_step:.3f}"])
    return markdown_table(header, body)


def comparison_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Grouped bars (guard policies on x, one bar per planner, error bars: standard deviation
    over seeds): mission value, area seen and detections, one column per plan."""
    plans = list(dict.fromkeys(r["plan"] for r in rows))
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    policies = list(dict.fromkeys(r["guard_policy"] for r in rows))
    groups = _groups(rows)
    metrics = (("value", "mission value (m^2 - P x det.)"), ("area", "area seen (plan units^2)"),
               ("detections", "detections (count)"))
    fig, axes = new_figure(width=4.2 * len(plans), ncols=len(plans), nrows=len(metrics),
                           height=8.4)
    width = 0.8 / len(planners)
    xs = np.arange(len(policies))
    for col, plan in enumerate(plans):
        for row_index, (key, label) in enumerate(metrics):
            ax = axes[row_index][col]
            for k, planner in enumerate(planners):
                stats = [_spread([float(r[key]) for r in groups[(plan, planner, p)]])
                         for p in policies]
                ax.bar(xs + (k - (len(planners) - 1) / 2) * width, [m for m, _ in stats], width,
                       yerr=[s for _, s in stats], capsize=2, label=planner)
            ax.set_xticks(xs, policies, fontsize=7)
            ax.axhline(0.0, color="0.3", linewidth=0.6)
            ax.grid(True, axis="y", alpha=0.3)
            ax.set_ylabel(label, fontsize=8)
            if row_index == 0:
                ax.set_title(plan, fontsize=9)
            if row_index == len(metrics) - 1:
                ax.set_xlabel("guard policy", fontsize=8)
    axes[0][0].legend(fontsize=7, title="planner", title_fontsize=7)
    first = rows[0]
    fig.suptitle(f"{first['steps']}-step missions, P = {first['penalty']:g}, horizon "
                 f"{first['horizon']} (mean and standard deviation over seeds)", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


_INTEGER = ("nodes", "seed", "agent_start", "guard_start", "steps", "horizon", "detections")
_FLOAT = ("penalty", "initial_area", "area", "value", "planning_seconds", "mission_seconds")


def read_results(paths: Sequence[Path]) -> list[dict[str, Any]]:
    """Rows of one or more CSVs written by :func:`write_results` (runs split by plan, rejoined
    for one table and figure), typed as :func:`run_mission` returns them."""
    rows = []
    for path in paths:
        for row in read_csv(path):
            typed: dict[str, Any] = dict(row)
            typed.update({k: int(row[k]) for k in _INTEGER})
            typed.update({k: float(row[k]) for k in _FLOAT})
            typed["iterations"] = int(row["iterations"]) if row["iterations"] else None
            rows.append(typed)
    return rows


def write_results(rows: Sequence[dict[str, Any]], csv_path: Path) -> Path:
    """The per-mission CSV (:data:`COLUMNS`), written atomically."""
    return write_csv(csv_path, rows, COLUMNS)
