"""Side-by-side comparison of discretisations of one plan: size, reach, clearance, build time.

Experiment work on top of the roadmap stage (``scripts/compare_roadmaps.py`` runs it): build
each method's roadmap, measure it, write the table (CSV, markdown) and the figure.

Measures, per roadmap:

* ``nodes``, ``edges``, ``mean_edge_length``;
* ``coverage``: area of the union of the nodes' visibility polygons over the free area (how much
  of the plan an agent standing on the roadmap could ever see);
* ``min_clearance`` and ``median_clearance``: distance of each edge segment to the nearest wall,
  minimum and median over edges (a one-node graph: the node's distance);
* ``build_seconds``: wall time of ``build_roadmap``, imports excluded (noisy on a shared
  machine: compare within one run). The first method built also builds the plan's cached
  visibility index when it checks edges.
"""

from __future__ import annotations

import csv
import importlib
import time
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import shapely

from ..atomic import atomic_write
from ..errors import GraphError
from ..floorplan import FloorPlan
from ..loaders import bundled_map, load_plan
from ..plotting import new_figure, plot_plan, save_figure
from ..plotting.graphs import plot_graph
from ..roadmaps import METHODS, build_roadmap, checks
from ..visibility import visibility_polygons

DEFAULT_METHODS = ("grid", "prm", "medial-axis")

#: Columns of the comparison table, in order.
COLUMNS = (
    "method", "nodes", "edges", "mean_edge_length", "coverage", "min_clearance",
    "median_clearance", "build_seconds",
)


def load_map(name_or_path: str) -> FloorPlan:
    """A plan from a file, or else a bundled map by name (``office.geojson`` or ``office``)."""
    path = Path(name_or_path)
    return load_plan(path if path.exists() else bundled_map(name_or_path))


def build_roadmaps(
    plan: FloorPlan, methods: Iterable[str] = DEFAULT_METHODS, **options: Mapping[str, Any]
) -> dict[str, tuple[nx.Graph, float]]:
    """Build each method's roadmap, timed. ``options`` are per method, keyed by the method name
    with ``_`` for ``-`` (``prm={"samples": 500}``, ``medial_axis={"step": 1.0}``)."""
    methods = list(methods)
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise GraphError(f"unknown roadmap method(s) {unknown}; choose from {', '.join(METHODS)}")
    stray = [key for key in options if key.replace("_", "-") not in methods]
    if stray:
        raise GraphError(f"options given for method(s) not compared: {stray}")
    for method in methods:  # imports are not build time
        importlib.import_module(f"roadmap_stealth.roadmaps.{METHODS[method][0]}")
    built = {}
    for method in methods:
        opts = dict(options.get(method.replace("-", "_"), {}))
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", checks.RoadmapWarning)
            graph = build_roadmap(plan, method, **opts)
        built[method] = (graph, time.perf_counter() - start)
    return built


def roadmap_metrics(plan: FloorPlan, graph: nx.Graph, seconds: float | None = None) -> dict:
    """The comparison row of one roadmap (see the module docstring)."""
    pos = checks.positions(graph)
    edges = checks.edge_array(graph)
    lengths = np.hypot(*(pos[edges[:, 0]] - pos[edges[:, 1]]).T) if len(edges) else np.zeros(1)
    seen = shapely.union_all(visibility_polygons(plan, pos))
    clearance = checks.edge_clearances(plan, graph)
    return {
        "method": graph.graph.get("method", "file"),
        "nodes": graph.number_of_nodes(),
        "edges": graph.number_of_edges(),
        "mean_edge_length": float(lengths.mean()),
        "coverage": float(seen.intersection(plan.free).area / plan.area),
        "min_clearance": float(clearance.min()),
        "median_clearance": float(np.median(clearance)),
        "build_seconds": None if seconds is None else float(seconds),
    }


def compare_roadmaps(
    plan: FloorPlan, methods: Iterable[str] = DEFAULT_METHODS, **options: Mapping[str, Any]
) -> list[dict]:
    """Discretise ``plan`` with each method and measure the roadmaps (one dict per method)."""
    return [
        roadmap_metrics(plan, graph, seconds)
        for graph, seconds in build_roadmaps(plan, methods, **options).values()
    ]


def write_table(rows: list[dict], csv_path: str | None = None, md_path: str | None = None) -> str:
    """Write the rows as CSV and/or a markdown table; returns the markdown text."""
    if csv_path:
        with atomic_write(csv_path, newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(_cell(row.get(c)) for c in COLUMNS) + " |" for row in rows]
    text = "\n".join(lines) + "\n"
    if md_path:
        with atomic_write(md_path) as handle:
            handle.write(text)
    return text


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) < 1000 else f"{value:.0f}"
    return "" if value is None else str(value)


def comparison_figure(plan: FloorPlan, graphs: Mapping[str, nx.Graph], path: str) -> str:
    """Save a figure with each graph drawn on the plan, side by side, titled by method."""
    if not graphs:
        raise GraphError("comparison_figure needs at least one graph")
    fig, axes = new_figure(plan, width=5.0 * len(graphs), ncols=len(graphs))
    for ax, (name, graph) in zip(axes[0], graphs.items(), strict=True):
        title = f"{name}: {graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges"
        plot_plan(ax, plan, title=title)
        plot_graph(ax, graph)
    return save_figure(fig, path)
