"""A solved game as a picture: the plan, the agent's seen region, the principal paths of the
agent and of every guard."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import shapely

from ..viewer.scene import GUARD_COLORS  # guard k of a team: the page's colours
from . import new_figure, plot_plan, plot_points, plot_polygons, save_figure

AGENT_COLOR = "tab:red"
GUARD_COLOR = "tab:blue"


def draw_solution(ax, plan: Any, game: Any, result: Any) -> None:
    """Draw onto ``ax``: plan, union of the agent's visibility polygons, the agent's path and
    every guard's (guard 1..k in distinct colours, named in the legend), their starts."""
    if plan is not None:
        plot_plan(ax, plan)
    index = {v: i for i, v in enumerate(game.node_ids)}
    agent = [index[v] for v in result.agent_path]
    polys = getattr(game, "polygons", None)
    if polys is not None:
        seen = [polys[v] for v in [*game.visited, *agent] if polys[v] is not None]
        if seen:
            plot_polygons(ax, [shapely.union_all(seen)], color=AGENT_COLOR, alpha=0.18)
    offset = _path_offset(plan)
    for k, (path, color, name) in enumerate(_players(result)):
        xy = np.array([p for p in path if p is not None], dtype=float)
        if len(xy) == 0:
            continue
        # a small offset keeps the paths apart where they share edges
        shift = (1 if k == 0 else -k) * offset
        ax.plot(xy[:, 0] + shift, xy[:, 1] + shift, "-o", color=color, lw=2, ms=3.5,
                label=f"{name} path", zorder=5)
        plot_points(ax, [xy[0]], color=color, labels=[f"{name} t=0"])
    status = "optimal" if result.optimal else "best found (not proven optimal)"
    ax.set_title(f"T={game.horizon}, P={game.penalty:g}: value {result.value:.2f} "
                 f"(area {result.area or 0:.2f}, {result.detections} detections), {status}",
                 fontsize=9)
    ax.legend(loc="upper right", fontsize=7)


def _players(result: Any) -> list[tuple[list, str, str]]:
    """(positions, colour, name) of the agent and of every guard, in team order."""
    paths = getattr(result, "guard_paths_positions", None) or [result.guard_positions]
    if len(paths) == 1:
        guards = [(result.guard_positions, GUARD_COLOR, "guard")]
    else:
        guards = [(path, GUARD_COLORS[k % len(GUARD_COLORS)], f"guard {k + 1}")
                  for k, path in enumerate(paths)]
    return [(result.agent_positions, AGENT_COLOR, "agent"), *guards]


def _path_offset(plan: Any) -> float:
    """A small offset, in plan units, that keeps the paths apart where they share edges:
    0.2% of the plan's larger side (0.06 for plans without bounds)."""
    if plan is None:
        return 0.06
    minx, miny, maxx, maxy = plan.bounds
    return 0.002 * max(maxx - minx, maxy - miny)


def plot_solution(plan: Any, game: Any, result: Any, path: str | os.PathLike[str],
                  dpi: int = 120) -> str:
    """Write the picture of ``result`` to ``path`` (atomically; format from the suffix)."""
    fig, axes = new_figure(plan)
    draw_solution(axes[0, 0], plan, game, result)
    return save_figure(fig, path, dpi=dpi)
