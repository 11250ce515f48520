"""Pictures of plans, graphs, solutions and missions (matplotlib, Agg backend, no display).

The base layer every picture shares: the plan (walls dark, free space light, equal aspect),
translucent polygons (visibility regions), labelled points, and an atomic ``save_figure``.
Figures are built with :func:`new_figure`, which never touches pyplot's global state, so drawing
works in threads, tests and servers alike.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Patch, PathPatch, Rectangle
from matplotlib.path import Path
from matplotlib.transforms import Affine2D
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..atomic import atomic_path
from ..floorplan import UNKNOWN_CELL, FloorPlan
from .geographic import label_geographic_axes

WALL_COLOR = "#3b3b3b"
FREE_COLOR = "#f7f5ef"
#: Obstacles that block motion but not sight (windows, glass, railings).
SEE_THROUGH_COLOR = "#5fa8d3"
#: Unknown cells of an occupancy map: neither wall nor floor, so neither colour.
UNKNOWN_COLOR = "#b7a6cf"

__all__ = ["FREE_COLOR", "UNKNOWN_COLOR", "WALL_COLOR", "new_figure", "plot_plan",
           "plot_points", "plot_polygons", "plot_unknown_cells", "polygon_path", "save_figure"]


def new_figure(plan: FloorPlan | None = None, width: float = 7.0, ncols: int = 1,
               nrows: int = 1, *, height: float | None = None,
               **subplot_options: bool | str) -> tuple[Figure, np.ndarray]:
    """A Figure on an Agg canvas and its axes (a 2-D array), ``width`` inches wide and sized to
    the plan's aspect ratio unless ``height`` is given; ``subplot_options`` (``sharex``,
    ``sharey``) go to ``Figure.subplots``."""
    if height is None:
        aspect = 0.75
        if plan is not None:
            minx, miny, maxx, maxy = plan.bounds
            aspect = (maxy - miny) / max(maxx - minx, 1e-12)
        height = float(np.clip(width / ncols * aspect * nrows, 2.0, 4 * width)) + 0.6
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **subplot_options)
    return fig, axes


def polygon_path(geom: BaseGeometry) -> Path:
    """A matplotlib Path of a (Multi)Polygon, holes included (drawn with the even-odd rule)."""
    vertices, codes = [], []
    for poly in shapely.get_parts(geom):
        if not isinstance(poly, Polygon) or poly.is_empty:
            continue
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)
            vertices.append(xy)
            codes.append([Path.MOVETO] + [Path.LINETO] * (len(xy) - 2) + [Path.CLOSEPOLY])
    if not vertices:
        return Path(np.zeros((1, 2)), [Path.MOVETO])
    return Path(np.vstack(vertices), np.concatenate(codes))


def plot_plan(ax: Axes, plan: FloorPlan, *, margin: float = 0.02, title: str | None = None,
              wall_color: str = WALL_COLOR, free_color: str = FREE_COLOR) -> None:
    """Draw ``plan``: everything in its (slightly padded) bounding box that is not free as walls
    (dark), the free space light, with equal aspect."""
    minx, miny, maxx, maxy = plan.bounds
    pad = margin * max(maxx - minx, maxy - miny)
    ax.add_patch(Rectangle((minx - pad, miny - pad), maxx - minx + 2 * pad,
                           maxy - miny + 2 * pad, facecolor=wall_color, edgecolor="none",
                           zorder=0))
    ax.add_patch(PathPatch(polygon_path(plan.free), facecolor=free_color, edgecolor=wall_color,
                           linewidth=0.8, zorder=1))
    if plan.sight is not None:  # motion-only obstacles (windows, railings): sight passes them
        see_through = plan.sight.difference(plan.free)
        if not see_through.is_empty:
            ax.add_patch(PathPatch(polygon_path(see_through), facecolor=SEE_THROUGH_COLOR,
                                   edgecolor="none", zorder=1, label="blocks motion only"))
    if plan.raster is not None:
        plot_unknown_cells(ax, plan)
    ax.set_xlim(minx - pad, maxx + pad)
    ax.set_ylim(miny - pad, maxy + pad)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    if plan.frame is not None:  # drawn in local metres: name the origin, add lon/lat axes
        label_geographic_axes(ax, plan)
    elif plan.units:
        ax.set_xlabel(f"x ({plan.units})", fontsize=7)
        ax.set_ylabel(f"y ({plan.units})", fontsize=7)
    if title is None:
        title = plan.name or (os.path.basename(plan.source) if plan.source else "")
    if title:
        ax.set_title(title, fontsize=9)


def plot_unknown_cells(ax: Axes, plan: FloorPlan, color: str = UNKNOWN_COLOR) -> None:
    """Overlay an occupancy map's unknown cells in their own colour, in the map frame (rotated
    by the map's yaw), solid when they are read as blocked, translucent when read as free."""
    raster = plan.raster
    unknown = raster.cells == UNKNOWN_CELL
    if not unknown.any():
        return
    rgba = np.zeros((*unknown.shape, 4))
    rgba[unknown] = to_rgba(color, 1.0 if raster.unknown == "blocked" else 0.45)
    rows, cols = unknown.shape
    r = raster.resolution
    image = ax.imshow(rgba, extent=(0, cols * r, 0, rows * r), interpolation="nearest",
                      origin="upper", zorder=1.5)
    ox, oy = raster.origin
    image.set_transform(Affine2D().rotate(raster.yaw).translate(ox, oy) + ax.transData)
    ax.legend(handles=[Patch(color=color, label=f"unknown (read as {raster.unknown})"),
                       Patch(color=WALL_COLOR, label="occupied")],
              loc="upper right", fontsize=6, framealpha=0.8)


def plot_polygons(ax: Axes, polygons: Iterable[BaseGeometry], *,
                  color: str | Sequence[str] = "tab:orange", alpha: float = 0.35,
                  edgecolor: str | None = None, label: str | None = None,
                  zorder: float = 2.0) -> None:
    """Draw polygons translucently (e.g. visibility regions); ``color`` may be one per polygon."""
    polys = list(polygons)
    colors = [color] * len(polys) if isinstance(color, str) else list(color)
    for k, (poly, col) in enumerate(zip(polys, colors, strict=False)):
        ax.add_patch(PathPatch(polygon_path(poly), facecolor=col, alpha=alpha,
                               edgecolor=edgecolor or col, linewidth=0.8, zorder=zorder,
                               label=label if k == 0 else None))


def plot_points(ax: Axes, points: Iterable[Sequence[float]], *, color: str = "tab:red",
                marker: str = "o", size: float = 40.0, labels: Sequence[str] | None = None,
                label: str | None = None, zorder: float = 4.0) -> None:
    """Draw points (with optional text labels beside each)."""
    pts = np.asarray(list(points), dtype=float).reshape(-1, 2)
    if not len(pts):
        return
    ax.scatter(pts[:, 0], pts[:, 1], s=size, c=color, marker=marker, edgecolors="black",
               linewidths=0.6, zorder=zorder, label=label)
    for (x, y), text in zip(pts, labels or [], strict=False):
        ax.annotate(text, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8,
                    zorder=zorder + 0.1)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> str:
    """Save atomically (format from the suffix: png, pdf, svg, ...); returns the path."""
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return str(path)
