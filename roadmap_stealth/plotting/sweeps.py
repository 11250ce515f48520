"""A sweep as a heat map: each candidate colours the free space nearest to it by its value.

The cells are the candidates' Voronoi cells clipped to the free space (on a full grid sweep these
are the grid cells themselves); the fixed player is a star, the best candidate a thick outline
and a marked point (candidates tied with it thin outlines), and a colour bar gives the value in
the plan's area units.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.patches import PathPatch

from ..viewer.geometry import candidate_cells
from . import new_figure, plot_plan, plot_points, polygon_path, save_figure
from .solutions import AGENT_COLOR, GUARD_COLOR


def plot_sweep(plan: Any, result: Any, path: str | os.PathLike[str], dpi: int = 120) -> str:
    """Write the heat map of ``result`` (a :class:`~roadmap_stealth.sweeps.SweepResult`)."""
    fig, axes = new_figure(plan, width=8.0)
    ax = axes[0, 0]
    plot_plan(ax, plan)
    rows = [r for r in result.rows if r.x is not None]
    values = np.array([r.value for r in rows], dtype=float)
    low, high = (float(values.min()), float(values.max())) if len(rows) else (0.0, 1.0)
    if high - low < 1e-12:
        low, high = low - 0.5, high + 0.5
    norm = Normalize(low, high)
    # guard placement: low values are good posts (dark); exposure: high values are safe starts
    cmap = colormaps["viridis" if result.vary == "guard" else "magma"]
    cells: list[Any] = []
    if rows:
        points = np.array([(r.x, r.y) for r in rows], dtype=float)
        cells = candidate_cells(plan, points)
        for cell, value in zip(cells, values, strict=True):
            ax.add_patch(PathPatch(polygon_path(cell), facecolor=cmap(norm(value)),
                                   edgecolor="none", zorder=2))
        ax.scatter(points[:, 0], points[:, 1], s=4, c="black", alpha=0.35, zorder=3)
    best = result.best
    if best is not None and best.x is not None:
        # every candidate tied with the best gets a thin outline, the one reported a thick one
        tied = [i for i, r in enumerate(rows) if r.value == best.value]
        for i in tied:
            ax.add_patch(PathPatch(polygon_path(cells[i]), facecolor="none", edgecolor="white",
                                   linewidth=2.5 if rows[i] is best else 0.6, zorder=4))
        ties = len(tied) - 1
        also = f"; {ties} more tie (thin outlines)" if ties else ""
        what = "best guard post" if result.vary == "guard" else "safest agent start"
        plot_points(ax, [(best.x, best.y)], color="white", marker="o", size=60, zorder=5,
                    label=f"{what}: node {best.node}, value {best.value:.2f}{also}")
    _plot_fixed(ax, result)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=7,
              frameon=False)
    units = getattr(plan, "units", "") or ""
    area_units = f"{units}²" if units else "area units"
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.85)
    bar.set_label(f"value ({area_units} seen − P × detections)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    question = _question(result)
    behaviours = getattr(result, "guard_behaviours", None)
    if behaviours is not None:
        question += f"\nexpected values against guards with behaviours ({', '.join(behaviours)})"
    status = "" if result.complete else (
        f" — INCOMPLETE: {len(result.rows)} of {len(result.candidates)} candidates")
    ax.set_title(f"{question}\nT={result.horizon}, P={result.penalty:g}, "
                 f"{len(result.rows)} candidates, {result.method}{status}", fontsize=9)
    return save_figure(fig, path, dpi=dpi)


def _plot_fixed(ax: Any, result: Any) -> None:
    """The fixed player as a star; against a team every fixed guard as a numbered square, and a
    placement's posts as numbered diamonds."""
    fixed = result.fixed
    if fixed.get("position"):
        color = AGENT_COLOR if fixed["player"] == "agent" else GUARD_COLOR
        plot_points(ax, [fixed["position"]], color=color, marker="*", size=220, zorder=6,
                    label=f"fixed {fixed['player']} (node {fixed['node']})")
    guards = fixed.get("guards", [])
    if guards:
        plot_points(ax, [g["position"] for g in guards], color=GUARD_COLOR, marker="s", size=90,
                    zorder=6, labels=[f"G{k}" for k in range(1, len(guards) + 1)],
                    label="fixed guards: " + ", ".join(
                        f"G{k} node {g['node']}" for k, g in enumerate(guards, start=1)))
    posts = [r for r in result.posts if r.x is not None]
    if posts:
        plot_points(ax, [(r.x, r.y) for r in posts], color="orange", marker="D", size=90,
                    zorder=7, labels=[str(k) for k in range(1, len(posts) + 1)],
                    label="posts, value after each: " + ", ".join(
                        f"{k}: {r.value:.2f}" for k, r in enumerate(posts, start=1)))


def _question(result: Any) -> str:
    """The title's question: which player varies, against whom."""
    team = len(result.fixed.get("guards", []))
    if result.posts:
        return (f"greedy placement of {len(result.posts)} guard"
                f"{'s' if len(result.posts) != 1 else ''}: the last post's round "
                "(lower is a better post)")
    if result.vary == "guard":
        more = f" of one more guard, {team} fixed" if team else ""
        return f"guard placement: agent's value per guard post{more} (lower is a better post)"
    against = f" against {team} guards" if team > 1 else ""
    return f"exposure: agent's value per start{against} (higher is safer)"
