"""Looking at results: an interactive page in the browser, and SVG pictures for notebooks.

Both draw a *scene* (:mod:`.scene`): the plan, the roadmap, the agent's and every guard's track
with their regions per step, per-step totals, a solve's value and bounds, a sweep's heat map.
:func:`write_page` writes the self-contained page (:mod:`.page`), :func:`~.svg.scene_svg` the
static picture. Pure Python and SVG: no matplotlib, so the pipeline stages' notebook reprs
(``FloorPlan``, ``SolveResult``, ``MissionResult``, ``SweepResult``) can call it without importing
the plotting layer.
"""

from __future__ import annotations

from typing import Any

from .page import page_html, write_page
from .scene import mission_scene, plan_scene, solve_scene, sweep_scene
from .svg import scene_svg

__all__ = ["Picture", "draw_graph", "mission_scene", "mission_svg",
           "page_html", "plan_scene", "plan_svg", "result_svg", "scene_svg", "solve_scene",
           "solve_page_scene", "sweep_cells", "sweep_scene", "sweep_svg", "write_page"]


class Picture:
    """An SVG picture that shows itself in a notebook; ``str()`` is its SVG text."""

    def __init__(self, svg: str) -> None:
        self.svg = svg

    def _repr_svg_(self) -> str:
        return self.svg

    def __str__(self) -> str:
        return self.svg

    def save(self, path: Any) -> str:
        """Write the SVG to ``path`` atomically."""
        from ..atomic import atomic_write

        with atomic_write(path, encoding="utf-8") as fh:
            fh.write(self.svg)
        return str(path)


def draw_graph(plan: Any, graph: Any, title: str = "") -> Picture:
    """A roadmap (any networkx graph with ``pos`` on its nodes) drawn on its plan."""
    method = graph.graph.get("method", "graph") if graph is not None else ""
    return Picture(scene_svg(plan_scene(plan, graph, title=title or (
        f"{method} roadmap: {graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges"
        if graph is not None else ""))))


def plan_svg(plan: Any) -> str:
    return scene_svg(plan_scene(plan))


def solve_page_scene(result: Any, graph: Any = None, guard_range: Any = "game",
                     title: str = "") -> dict[str, Any] | None:
    """The scene of a solve result (None without a plan to draw on), every guard's track and
    visibility region per step; ``guard_range``: the guard's range (one for all guards, or one
    per guard), or "game" for the ones its game was built with."""
    drawing = result.drawing
    plan = drawing.plan if drawing is not None else None
    if plan is None:
        return None
    guards = len(drawing.guards)
    if guards == 1:
        regions = drawing.guard_regions(guard_range)
    else:
        ranges = (guard_range if isinstance(guard_range, list | tuple)
                  else [guard_range] * guards)
        regions = [drawing.guard_regions(r, guard=k) for k, r in enumerate(ranges)]
    return solve_scene(plan, graph if graph is not None else drawing.graph, result, regions,
                       title)


def result_svg(result: Any) -> str | None:
    scene = solve_page_scene(result)
    return None if scene is None else scene_svg(scene)


def mission_svg(mission: Any) -> str | None:
    if mission.plan is None:
        return None
    return scene_svg(mission_scene(mission.plan, mission.graph, mission))


def sweep_cells(plan: Any, result: Any) -> list[Any]:
    """The heat map's cells: the free space nearest each located candidate."""
    import numpy as np

    from .geometry import candidate_cells

    rows = [r for r in result.rows if r.x is not None]
    if not rows:
        return []
    return candidate_cells(plan, np.array([(r.x, r.y) for r in rows], dtype=float))


def sweep_svg(result: Any) -> str | None:
    if result.plan is None:
        return None
    return scene_svg(sweep_scene(result.plan, None, result, sweep_cells(result.plan, result)))
