"""The experiment figures' drawing, on the shared :mod:`roadmap_stealth.plotting` layer: a plan
with axis labels, a seen region, two paths, a play up to step t, and saving as PNG."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import shapely
from matplotlib.patches import PathPatch

from ..plotting import plot_plan, polygon_path, save_figure

__all__ = ["AGENT_COLOUR", "GUARD_COLOUR", "SEEN_COLOUR", "draw_mission", "draw_path", "draw_plan",
           "draw_play", "draw_region", "save_png"]

AGENT_COLOUR = "tab:red"
GUARD_COLOUR = "tab:blue"
SEEN_COLOUR = "#f6d55c"
#: Resolution of every experiment figure.
FIGURE_DPI = 130


def save_png(fig: Any, path: Path) -> Path:
    """Save an experiment figure atomically (:func:`plotting.save_figure`) at ``FIGURE_DPI``."""
    return Path(save_figure(fig, path, dpi=FIGURE_DPI))


def draw_region(ax: Any, geom: Any, **style: Any) -> None:
    """A (Multi)Polygon, holes included, as one patch."""
    if geom is not None and not geom.is_empty:
        ax.add_patch(PathPatch(polygon_path(geom), **style))


def draw_plan(ax: Any, plan: Any, unit: str = "m") -> None:
    """The plan (:func:`plotting.plot_plan`, untitled), axes labelled in plan units."""
    plot_plan(ax, plan, title="")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")


def draw_mission(ax: Any, plan: Any, seen: Any, agent_xy: Sequence[Any],
                 guard_xy: Sequence[Any], edges_xy: Sequence[Any] = ()) -> None:
    """A play on the plan: the region seen (shaded), roadmap edges if given, both paths."""
    draw_plan(ax, plan)
    draw_region(ax, seen, facecolor=SEEN_COLOUR, alpha=0.55, edgecolor="none",
                label="seen by the agent", zorder=2)
    for (x0, y0), (x1, y1) in edges_xy:
        ax.plot([x0, x1], [y0, y1], "-", color="0.65", linewidth=0.5, zorder=2)
    draw_path(ax, agent_xy, AGENT_COLOUR, "agent")
    draw_path(ax, guard_xy, GUARD_COLOUR, "guard")


def draw_path(ax: Any, points: Sequence[Any], colour: str, label: str) -> None:
    """A path with its start (square) and current end (circle)."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    ax.plot(xs, ys, "-", color=colour, linewidth=2, label=label, zorder=3)
    ax.plot(xs[:1], ys[:1], "s", color=colour, markersize=6, zorder=3)
    ax.plot(xs[-1:], ys[-1:], "o", color=colour, markersize=7, zorder=3)


def draw_play(ax: Any, plan: Any, game: Any, agent_nodes: Sequence[int],
              guard_nodes: Sequence[int], t: int) -> None:
    """Plan, the region the agent has seen by step t, both paths up to step t."""
    index = {v: i for i, v in enumerate(game.node_ids)}
    a = [index[v] for v in agent_nodes[: t + 1]]
    g = [index[v] for v in guard_nodes[: t + 1]]
    polys = [game.polygons[v] for v in (*game.visited, *a)]
    seen = shapely.union_all([p for p in polys if p is not None and not p.is_empty])
    draw_mission(ax, plan, seen, [game.positions[v] for v in a], [game.positions[v] for v in g])
