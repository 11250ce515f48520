"""Scenes: everything a page or a picture draws, as one JSON-ready dict.

A scene holds the plan (free space, motion-only obstacles), the roadmap, a table of shared
regions (visibility polygons, sweep cells), the agent's track and a *list* of guard tracks
(one path and one region per step each; today's results have one guard), per-step totals
(area, detections, value, which guards detected the agent), a summary (a solve's value, bounds
and proof), a sweep's heat map and, for geographic plans, a fit of longitude/latitude over the
plan frame. The interactive page (:mod:`.page`) and the static SVG (:mod:`.svg`) read the same
scene, so a notebook picture and a page always agree.

Strings from the user's files (names, notes) are plain data here; the page embeds the scene as
escaped JSON and sets text with ``textContent``, the SVG writer escapes it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely

from .geometry import VertexTable, lonlat_fit

AGENT_COLOR = "#d62728"
#: Guard k is drawn in GUARD_COLORS[k % len(GUARD_COLORS)].
GUARD_COLORS = ("#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#e377c2")


class SceneBuilder:
    """Collects one scene: the plan, then tracks and regions, sharing one vertex table."""

    def __init__(self, plan: Any, kind: str, title: str = "") -> None:
        self.plan = plan
        minx, miny, maxx, maxy = plan.bounds
        pad = 0.02 * max(maxx - minx, maxy - miny)
        self.bounds = (minx - pad, miny - pad, maxx + pad, maxy + pad)
        self.table = VertexTable(self.bounds)
        self._regions: list[list[list[int]]] = []
        self._region_ids: dict[int, int] = {}
        self._kept: list[Any] = []  # keeps keyed geometries alive, so ids stay unique
        name = plan.name or (os.path.basename(plan.source) if plan.source else "")
        self.scene: dict[str, Any] = {
            "version": 1, "kind": kind, "title": title or name or "floor plan",
            "plan_name": name, "units": plan.units or "", "notes": list(plan.notes),
            "quantum": self.table.quantum, "origin": [self.table.minx, self.table.maxy],
            "plan": self._plan_layers(plan), "roadmap": None, "regions": self._regions,
            "agent": None, "guards": [], "base_seen": [], "steps": None, "summary": [],
            "sweep": None, "lonlat": None, "colors": {"agent": AGENT_COLOR,
                                                      "guards": list(GUARD_COLORS)},
        }
        if getattr(plan, "frame", None) is not None:
            self.scene["lonlat"] = lonlat_fit(plan.frame, plan.bounds)

    def _plan_layers(self, plan: Any) -> dict[str, Any]:
        see_through = None
        if plan.sight is not None:
            see_through = self.table.polygon(plan.sight.difference(plan.free))
        return {"free": self.table.polygon(plan.free, simplify=False),
                "see_through": see_through or None}

    def region(self, geom: Any) -> int:
        """Index of ``geom`` in the shared region table (-1 for none); the same object twice
        is stored once."""
        if geom is None:
            return -1
        key = id(geom)
        if key not in self._region_ids:
            self._kept.append(geom)
            self._region_ids[key] = len(self._regions)
            self._regions.append(self.table.polygon(geom))
        return self._region_ids[key]

    def roadmap(self, graph: Any) -> None:
        """The roadmap's nodes (those with a ``pos``) and edges between them."""
        if graph is None:
            return
        nodes = [(v, pos) for v, pos in graph.nodes(data="pos") if pos is not None]
        index = {v: k for k, (v, _) in enumerate(nodes)}
        points = self.table.points([pos for _, pos in nodes]) if nodes else []
        edges: list[int] = []
        for u, v in graph.edges:
            if u != v and u in index and v in index:
                edges.extend((index[u], index[v]))
        self.scene["roadmap"] = {"nodes": points, "edges": edges,
                                 "method": str(graph.graph.get("method", ""))}

    def track(self, name: str, positions: Sequence[Any], regions: Sequence[Any]) -> dict:
        """One player's path (a point per step) and its region per step."""
        regions = list(regions)[: len(positions)]
        regions += [None] * (len(positions) - len(regions))
        return {"name": name, "path": self.table.points([tuple(p) for p in positions]),
                "regions": [self.region(r) for r in regions]}

    def players(self, agent: dict | None, guards: Sequence[dict], base_seen: Sequence[Any] = ()
                ) -> None:
        self.scene["agent"] = agent
        self.scene["guards"] = list(guards)
        self.scene["base_seen"] = [self.region(r) for r in base_seen]

    def steps(self, area: Sequence[float | None], detections: Sequence[int], penalty: float,
              detected_by: Sequence[Sequence[int]],
              values: Sequence[float | None] | None = None) -> None:
        """Totals after each step t = 0..L; ``values`` default to area - penalty x
        detections (the exploration reward's)."""
        if values is None:
            values = [None if a is None else a - penalty * d
                      for a, d in zip(area, detections, strict=True)]
        self.scene["steps"] = {"count": len(area), "area": [_num(a) for a in area],
                               "detections": [int(d) for d in detections],
                               "value": [_num(v) for v in values], "penalty": float(penalty),
                               "detected_by": [list(map(int, d)) for d in detected_by]}

    def summary(self, *items: tuple[str, Any]) -> None:
        self.scene["summary"].extend([str(k), _text(v)] for k, v in items)

    def finish(self) -> dict[str, Any]:
        self.scene["size"] = list(self.table.size)
        self.scene["pts"] = self.table.flat
        return self.scene


def guard_tracks(result: Any) -> list[tuple[list, list]]:
    """(positions, regions) of every guard of a mission: the one place that reads guards off a
    result. A team's result holds one list per guard (``guard_positions[k][t]``,
    ``guard_regions[k][t]``); a single guard's, one flat list (``guard_positions[t]``)."""
    positions = list(result.guard_positions)
    regions = list(getattr(result, "guard_regions", None) or [])
    if positions and _is_point(positions[0]):
        return [(positions, regions)]
    regions = regions or [[] for _ in positions]
    return [(list(p), list(r)) for p, r in zip(positions, regions, strict=True)]


def _is_point(p: Any) -> bool:
    return p is None or (len(p) == 2 and all(isinstance(c, int | float | np.number) for c in p))


def plan_scene(plan: Any, graph: Any = None, viewpoints: Sequence[Any] = (),
               polygons: Sequence[Any] = (), title: str = "") -> dict[str, Any]:
    """The plan and its roadmap; ``viewpoints`` with their visibility ``polygons`` become steps
    (step k shows the union of the first k + 1 polygons)."""
    builder = SceneBuilder(plan, "plot", title)
    builder.roadmap(graph)
    if len(viewpoints):
        track = builder.track("viewpoints", viewpoints, polygons)
        builder.players(track, [])
        areas = [float(shapely.union_all(list(polygons[: k + 1])).area)
                 for k in range(len(polygons))]
        builder.steps(areas, [0] * len(areas), 0.0, [[] for _ in areas])
    return builder.finish()


def mission_scene(plan: Any, graph: Any, mission: Any, title: str = "") -> dict[str, Any]:
    """An online mission: both tracks, the seen region growing, each guard's region per step."""
    builder = SceneBuilder(plan, "simulate", title or (
        f"{mission.planner} planner against "
        f"{'a ' if mission.team_size == 1 else ''}{mission.opponents}"))
    builder.roadmap(graph)
    agent_regions = list(getattr(mission, "agent_regions", None) or [])
    if not agent_regions:  # results made before per-step polygons: the unions themselves
        agent_regions = list(mission.seen_regions)
    agent = builder.track("agent", mission.agent_positions, agent_regions)
    tracks = guard_tracks(mission)
    guards = [builder.track(_guard_name(k, len(tracks)), p, r)
              for k, (p, r) in enumerate(tracks)]
    _routes_and_chases(builder, graph, mission, guards)
    builder.players(agent, guards)
    data = mission.to_json()
    detected_by = [[]] + [list(getattr(s, "detected_by", [0] if s.detected else []))
                          for s in mission.steps]
    builder.steps(data["area_over_time"], data["detections_over_time"], mission.penalty,
                  detected_by)
    builder.summary(("value", mission.value), ("area seen", mission.area),
                    ("detections", mission.detections), ("penalty P", mission.penalty),
                    ("horizon H", mission.horizon), ("steps", len(mission.steps)),
                    ("planning", f"{mission.planning_seconds:.2f} s"))
    builder.scene["notes"] += list(mission.notes)
    return builder.finish()


def _routes_and_chases(builder: SceneBuilder, graph: Any, mission: Any,
                       guards: list[dict]) -> None:
    """Against guards with behaviours, each guard track's patrol ``route`` (points) and its
    ``chase`` target after each step t = 0..L (a point, or None when it chases nobody; only
    for a guard that chases at some step)."""
    if getattr(mission, "plan_against", None) is None or graph is None:
        return
    routes = mission.patrol_route if len(guards) > 1 else [mission.patrol_route]
    for k, (track, route) in enumerate(zip(guards, routes, strict=True)):
        if route:
            track["route"] = builder.table.points([graph.nodes[v]["pos"] for v in route])
        targets = [None, *(step.chase[k] if step.chase else None for step in mission.steps)]
        if any(v is not None for v in targets):
            track["chase"] = [None if v is None else builder.table.points(
                [graph.nodes[v]["pos"]])[0] for v in targets]


def solve_scene(plan: Any, graph: Any, result: Any, guard_regions: Sequence[Any] | None = None,
                title: str = "") -> dict[str, Any]:
    """A solved game: the principal variation played step by step, the value, its bounds and
    whether it is proven. Per-step totals and polygons come from ``result.drawing``;
    ``guard_regions`` (one per step, or one such list per guard of a team) from the caller,
    who knows the guards' ranges."""
    builder = SceneBuilder(plan, "solve", title or (
        f"T = {len(result.agent_path) - 1}, P = {result.drawing.penalty:g}, {result.method}"))
    builder.roadmap(graph)
    add_play(builder, result, guard_regions)
    return builder.finish()


def add_play(builder: SceneBuilder, result: Any, guard_regions: Sequence[Any] | None) -> None:
    """A solve's principal variation as the scene's tracks, steps and summary.
    ``guard_regions``: the guard's region per step, or against a team one such list per guard
    (None: no regions)."""
    drawing = result.drawing
    agent = builder.track("agent", result.agent_positions, drawing.agent_regions)
    paths = _guard_paths(result)
    per_guard = ([guard_regions] if len(paths) == 1 else list(guard_regions)
                 ) if guard_regions is not None else [[] for _ in paths]
    guards = []
    for k, (path, regions) in enumerate(zip(paths, per_guard, strict=True)):
        regions = list(regions) + [None] * (len(path) - len(regions))
        guards.append(builder.track(_guard_name(k, len(paths)), path, regions))
    builder.players(agent, guards, drawing.base_regions)
    builder.steps(drawing.areas, drawing.detections, drawing.penalty,
                  _detected_by(drawing, len(paths)), drawing.values)
    low, high = solve_bounds(result)
    builder.summary(("value", result.value),
                    ("bounds", f"[{_text(low)}, {_text(high)}]"),
                    ("proven optimal", "yes" if result.optimal else "no"),
                    ("area seen", result.area), ("detections", result.detections),
                    ("method", result.method), ("nodes", result.nodes),
                    ("search", f"{result.seconds:.3f} s"))


def _guard_paths(result: Any) -> list[list[Any]]:
    """Every guard's positions along a solve's principal variation, in team order."""
    paths = getattr(result, "guard_paths_positions", None)
    return [list(p) for p in paths] if paths and len(paths) > 1 else [result.guard_positions]


def _detected_by(drawing: Any, guards: int) -> list[list[int]]:
    """The guards (0-based) that detect the agent at each step of the drawn play; one guard:
    [0] at the steps it detects (the drawing's own count)."""
    if guards == 1:
        return [[0] if hit else [] for hit in drawing.detected]
    game = drawing.game
    out: list[list[int]] = [[]]
    for t in range(1, len(drawing.agent)):
        a = drawing.agent[t]
        out.append([k for k, (rows, path) in enumerate(zip(game.guard_detect, drawing.guards,
                                                           strict=True)) if rows[path[t]][a]])
    return out


def solve_bounds(result: Any) -> tuple[float | None, float | None]:
    """The proven interval of the game value: ``value_lower``/``value_upper`` when the solver
    reports them; else [value, value] for a proven optimum and [value, unknown] otherwise
    (a budgeted answer's value is a lower bound)."""
    low = getattr(result, "value_lower", None)
    high = getattr(result, "value_upper", None)
    if low is None:
        low = result.value
    if high is None and result.optimal:
        high = result.value
    return low, high


def sweep_scene(plan: Any, graph: Any, result: Any, cells: Sequence[Any],
                play: Any = None, play_guard_regions: Sequence[Any] | None = None,
                title: str = "") -> dict[str, Any]:
    """A sweep's heat map (``cells[i]``: the free space nearest the i-th located row) and,
    when given, the play of its best candidate (a solve result with a drawing)."""
    builder = SceneBuilder(plan, "sweep", title)
    builder.roadmap(graph)
    if play is not None:
        add_play(builder, play, play_guard_regions)
    question = ("guard placement: the agent's value per guard post (lower is a better post)"
                if result.vary == "guard" else
                "exposure: the agent's value per start (higher is safer)")
    builder.scene["title"] = title or question
    rows = [r for r in result.rows if r.x is not None]
    values = [float(r.value) for r in rows]
    low, high = (min(values), max(values)) if values else (0.0, 1.0)
    colors = heat_colors(values, low, high, reverse=result.vary == "guard")
    best = result.best.node if result.best is not None else None
    builder.scene["sweep"] = {
        "vary": result.vary, "low": low, "high": high, "complete": bool(result.complete),
        "cells": [{"region": builder.region(cell), "value": _num(r.value), "node": int(r.node),
                   "area": _num(r.area), "detections": (  # an expected count: a float
                       int(r.detections) if isinstance(r.detections, int)
                       else _num(r.detections)),
                   "optimal": bool(r.optimal), "at": builder.table.point((r.x, r.y)),
                   "color": color, "best": r.node == best}
                  for r, cell, color in zip(rows, cells, colors, strict=True)],
        "fixed": {"player": result.fixed["player"], "node": result.fixed.get("node"),
                  "at": (builder.table.point(result.fixed["position"])
                         if result.fixed.get("position") else None)},
    }
    marks = sweep_marks(builder, result)
    if marks:
        builder.scene["sweep"]["marks"] = marks
    head = [("candidates", f"{len(result.rows)} of {len(result.candidates)} solved"),
            ("T, P", f"{result.horizon}, {result.penalty:g}"), ("method", result.method)]
    if result.best is not None:
        what = "best guard post" if result.vary == "guard" else "safest agent start"
        head.insert(0, (what, f"node {result.best.node}, value {_text(result.best.value)}"))
    if play is not None:
        head.append(("played below", "the best candidate's principal variation"))
    builder.scene["summary"] = [[k, _text(v)] for k, v in head] + builder.scene["summary"]
    builder.scene["notes"] += list(result.notes)
    return builder.finish()


def sweep_marks(builder: SceneBuilder, result: Any) -> list[dict[str, Any]]:
    """The fixed guards of a team sweep (``kind`` guard, numbered in team order) and a
    placement's posts (``kind`` post, numbered in posting order, the value after each)."""
    marks = [{"kind": "guard", "k": k, "at": builder.table.point(g["position"]),
              "title": f"fixed guard {k + 1} (node {g['node']})"}
             for k, g in enumerate(result.fixed.get("guards", []))]
    marks += [{"kind": "post", "k": k, "at": builder.table.point((r.x, r.y)),
               "title": f"post {k + 1}: node {r.node}, value after it {_text(r.value)}"}
              for k, r in enumerate(getattr(result, "posts", [])) if r.x is not None]
    return marks


def heat_colors(values: Sequence[float], low: float, high: float, reverse: bool = False
                ) -> list[str]:
    """Hex colours of ``values`` on a perceptual dark-to-light ramp (viridis' end points and
    middle); ``reverse``: low values light (guard placement: a low value is a good post)."""
    stops = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98),
                      (253, 231, 37)], dtype=float)
    span = high - low if high - low > 1e-12 else 1.0
    out = []
    for v in values:
        f = min(max((v - low) / span, 0.0), 1.0)
        if reverse:
            f = 1.0 - f
        pos = f * (len(stops) - 1)
        k = min(int(pos), len(stops) - 2)
        rgb = stops[k] + (stops[k + 1] - stops[k]) * (pos - k)
        out.append("#" + "".join(f"{int(round(c)):02x}" for c in rgb))
    return out


def _guard_name(k: int, count: int) -> str:
    return "guard" if count == 1 else f"guard {k + 1}"


def _num(x: Any) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _text(v: Any) -> str:
    if v is None:
        return "unknown"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else "unknown"
    return str(v)
