"""Grids versus roadmaps: the same plan and starts discretised as a grid, a PRM and a medial
axis at comparable node counts, each solved exactly.

The start points are seeded random points of the free space, snapped to each graph's nearest
node (the snap distance is reported). Values are comparable across discretisations because the
reward is the exact area seen from the graph's nodes and detection is exact mutual visibility.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

import networkx as nx
import shapely

from ..game import GameOptions, build_game
from ..plotting import new_figure
from ..roadmaps import build_roadmap
from ..roadmaps.prm import sample_free_points
from ..search import solve
from . import Context, Section
from . import scenarios as S
from .figures import draw_mission, save_png
from .report import markdown_table, write_csv

TITLE = "Discretisations: grid vs PRM vs medial axis on the same plans"

MAPS = ("office.geojson", "slanted.geojson")
METHODS = ("grid", "prm", "medial-axis")
PENALTY = 10.0

COLUMNS = ["map", "method", "option", "graph_nodes", "graph_edges", "components", "agent_snap_m",
           "guard_snap_m", "value", "area", "detections", "optimal", "tree_nodes",
           "solve_seconds", "build_seconds", "agent_path", "guard_path"]


def sized_roadmap(plan: Any, method: str, target: int, seed: int) -> tuple[Any, str]:
    """A roadmap of ``method`` with about ``target`` nodes (its size option adjusted a few times
    by the ratio of node counts), and the option used."""
    if method == "grid":
        name, value = "cell", math.sqrt(plan.area / target)
    elif method == "prm":
        name, value = "samples", float(target)
    else:
        name, value = "step", math.sqrt(plan.area / target)
    best = None
    for attempt in range(8):
        option = int(round(value)) if name == "samples" else value
        opts = {name: option, "seed": seed} if method == "prm" else {name: option}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            graph = build_roadmap(plan, method, **opts)
        n = graph.number_of_nodes()
        if best is None or abs(n - target) < abs(best[0].number_of_nodes() - target):
            best = (graph, f"{name}={option:.4g}" if isinstance(option, float)
                    else f"{name}={option}")
        if abs(n - target) <= 0.05 * target:
            break
        if name == "samples":  # PRM keeps its largest component: the count jumps, so sweep up
            value = target * (1.0 + 0.25 * (attempt + 1))
        else:  # node count ~ 1 / cell^2 (grid), ~ 1 / step (skeleton)
            ratio = n / target
            value = value * math.sqrt(ratio) if name == "cell" else value * ratio
    assert best is not None
    return best


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """Build one discretisation of one plan, snap the starts, solve exactly."""
    plan = S.plan(trial["map"])
    t0 = time.perf_counter()
    graph, option = sized_roadmap(plan, trial["method"], trial["target"], trial["seed"])
    starts = sample_free_points(plan, 2, S.trial_seed(trial["seed"], "starts"))
    agent, guard = (tuple(map(float, p)) for p in starts)
    minx, miny, maxx, maxy = plan.bounds
    g = build_game(plan, graph, agent=agent, guard=guard, horizon=trial["T"], penalty=PENALTY,
                   options=GameOptions(snap_tolerance=math.hypot(maxx - minx, maxy - miny),
                                       allow_disconnected=True))
    build = time.perf_counter() - t0
    result = solve(g, method="minimax", max_seconds=trial["max_seconds"])
    index = {v: i for i, v in enumerate(g.node_ids)}
    agent_nodes = [index[v] for v in result.agent_path]
    seen = shapely.union_all([g.polygons[v] for v in agent_nodes])
    pos = {v: graph.nodes[v]["pos"] for v in graph.nodes}
    return {"map": trial["map"], "method": trial["method"], "option": option,
            "seen_wkb": shapely.to_wkb(seen),
            "edges_xy": [(pos[u], pos[v]) for u, v in graph.edges if u != v],
            "agent_xy": [g.positions[v] for v in agent_nodes],
            "guard_xy": [g.positions[index[v]] for v in result.guard_path],
            "graph_nodes": graph.number_of_nodes(), "graph_edges": graph.number_of_edges(),
            "components": nx.number_connected_components(graph),
            "agent_snap_m": g.build_info.snaps["agent"].distance,
            "guard_snap_m": g.build_info.snaps["guard"].distance,
            "value": result.value, "area": result.area, "detections": result.detections,
            "optimal": result.optimal, "tree_nodes": result.nodes,
            "solve_seconds": result.seconds, "build_seconds": build,
            "agent_path": result.agent_path, "guard_path": result.guard_path,
            "agent": agent, "guard": guard, "T": trial["T"], "seed": trial["seed"]}


def run(ctx: Context) -> Section:
    maps = ctx.pick(MAPS[:1], MAPS, MAPS)
    T = ctx.pick(2, 4, 6)
    target = ctx.pick(30, 60, 80)
    budget = ctx.pick(20.0, 60.0, 900.0)
    trials = [{"map": m, "method": method, "T": T, "target": target, "max_seconds": budget,
               "seed": S.trial_seed(ctx.seed, "discretisations", m),
               "cost": 3.0 if method == "prm" else 1.0}
              for m in maps for method in METHODS]
    rows = ctx.map(run_trial, trials, "discretisations")
    csv_path = write_csv(ctx.outdir / "discretisations.csv", rows, COLUMNS)
    fig_path = _figure(ctx, rows, maps)
    return Section("discretisations", _section(ctx, rows, T, target),
                   [csv_path, fig_path])


def _figure(ctx: Context, rows, maps):
    fig, axes = new_figure(width=4.2 * len(METHODS), ncols=len(METHODS), nrows=len(maps),
                           height=3.2 * len(maps))
    for i, m in enumerate(maps):
        plan = S.plan(m)
        for j, method in enumerate(METHODS):
            row = next(r for r in rows if r["map"] == m and r["method"] == method)
            ax = axes[i][j]
            draw_mission(ax, plan, shapely.from_wkb(row["seen_wkb"]), row["agent_xy"],
                         row["guard_xy"], row["edges_xy"])
            ax.set_title(f"{m.split('.')[0]}: {method}, {row['graph_nodes']} nodes\n"
                         f"value {row['value']:.1f}, seen {row['area']:.0f} m^2, "
                         f"{row['detections']} det.", fontsize=8)
            ax.tick_params(labelsize=6)
    axes[0][-1].legend(fontsize=6, loc="upper right")
    fig.suptitle(f"Exact solutions on three discretisations of the same plans (T = "
                 f"{rows[0]['T']}, P = {PENALTY:g})", fontsize=10)
    return save_png(fig, ctx.outdir / "discretisations.png")


def _section(ctx, rows, T, target) -> str:
    header = ["plan", "method", "size option", "graph nodes", "edges", "parts", "start snaps (m)",
              "value", "area seen (m^2)", "detections", "exact", "tree nodes", "solve s",
              "build s"]
    body = [[r["map"], r["method"], r["option"], r["graph_nodes"], r["graph_edges"],
             r["components"], f"{r['agent_snap_m']:.2f} / {r['guard_snap_m']:.2f}", r["value"],
             r["area"], r["detections"], r["optimal"], r["tree_nodes"], r["solve_seconds"],
             r["build_seconds"]] for r in rows]
    best = {}
    for r in rows:
        if r["map"] not in best or r["value"] > best[r["map"]]["value"]:
            best[r["map"]] = r
    return "\n".join([
        f"## {TITLE}",
        "",
        ctx.size_note,
        "",
        f"Each plan discretised three ways at about {target} nodes (the size option of each "
        "method adjusted until the node count is within 5%, or closest after eight builds), "
        f"T = {T}, P = {PENALTY:g}, solved exactly by minimax with all sound pruning. The two "
        "start points are seeded random points of the free space, the same for every method, "
        "snapped to each graph's nearest node. Table: `discretisations.csv`.",
        "",
        markdown_table(header, body),
        "",
        "![three discretisations](discretisations.png)",
        "",
        "**What it shows.** The paper only mentions that medial axes, PRMs and RRTs could replace "
        "its grid; it reports no numbers. Best value per plan: "
        + "; ".join(f"{m}: {r['method']} ({r['value']:.1f})" for m, r in best.items())
        + ". A grid's moves are short and uniform; a PRM's edges are long and many (more "
        "branching, so bigger trees per step, but more ground covered per step); a medial "
        "axis keeps to the middle of rooms and corridors, where the view is wide but the guard "
        "sees far too. Values differ because one step of the game means a different distance on "
        "each graph, and the snapped starts are not the same points. 'Parts' counts the graph's "
        "connected components: a grid whose cells are wider than a corridor or a door falls "
        "apart into rooms, and a player alone in its part can never reach the other.",
    ])
