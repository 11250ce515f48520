"""Drawing helpers the experiment figures share: a plan, a seen region, two paths, a graph."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import shapely
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath

AGENT_COLOUR = "tab:red"
GUARD_COLOUR = "tab:blue"
SEEN_COLOUR = "#f6d55c"


def _patch(geom: Any, **style: Any) -> PathPatch | None:
    """A matplotlib patch for a (Multi)Polygon, holes included."""
    polys = getattr(geom, "geoms", [geom])
    verts, codes = [], []
    for poly in polys:
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        for ring in (poly.exterior, *poly.interiors):
            xy = list(ring.coords)
            verts += xy
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY]
    if not verts:
        return None
    return PathPatch(MplPath(verts, codes), **style)


def draw_region(ax: Any, geom: Any, **style: Any) -> None:
    patch = _patch(geom, **style)
    if patch is not None:
        ax.add_patch(patch)


def draw_plan(ax: Any, plan: Any, unit: str = "m") -> None:
    """Free space light, obstacles and outside dark, equal axes in plan units."""
    minx, miny, maxx, maxy = plan.bounds
    ax.set_facecolor("#555555")
    draw_region(ax, plan.free, facecolor="white", edgecolor="black", linewidth=0.8)
    ax.set_xlim(minx - 0.5, maxx + 0.5)
    ax.set_ylim(miny - 0.5, maxy + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")


def draw_seen(ax: Any, polygons: Sequence[Any]) -> None:
    """The union of the given visibility polygons, shaded."""
    polys = [p for p in polygons if p is not None and not p.is_empty]
    if polys:
        draw_region(ax, shapely.union_all(polys), facecolor=SEEN_COLOUR, alpha=0.55,
                    edgecolor="none", label="seen by the agent")


def draw_path(ax: Any, points: Sequence[Any], colour: str, label: str) -> None:
    """A path with its start (square) and current end (circle)."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    ax.plot(xs, ys, "-", color=colour, linewidth=2, label=label)
    ax.plot(xs[:1], ys[:1], "s", color=colour, markersize=6)
    ax.plot(xs[-1:], ys[-1:], "o", color=colour, markersize=7)


def draw_play(ax: Any, plan: Any, game: Any, agent_nodes: Sequence[int],
              guard_nodes: Sequence[int], t: int, unit: str = "m") -> None:
    """Plan, the region the agent has seen by step t, both paths up to step t."""
    index = {v: i for i, v in enumerate(game.node_ids)}
    a = [index[v] for v in agent_nodes[: t + 1]]
    g = [index[v] for v in guard_nodes[: t + 1]]
    draw_plan(ax, plan, unit)
    draw_seen(ax, [game.polygons[v] for v in (*game.visited, *a)])
    draw_path(ax, [game.positions[v] for v in a], AGENT_COLOUR, "agent")
    draw_path(ax, [game.positions[v] for v in g], GUARD_COLOUR, "guard")


def draw_graph(ax: Any, graph: Any, colour: str = "0.6") -> None:
    """Roadmap edges (thin) and nodes (dots)."""
    pos = {v: graph.nodes[v]["pos"] for v in graph.nodes}
    for u, v in graph.edges:
        if u != v:
            ax.plot([pos[u][0], pos[v][0]], [pos[u][1], pos[v][1]], "-", color=colour,
                    linewidth=0.5, zorder=1)
    ax.plot([p[0] for p in pos.values()], [p[1] for p in pos.values()], ".", color=colour,
            markersize=2, zorder=1)
