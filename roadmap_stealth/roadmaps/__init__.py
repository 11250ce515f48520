"""Discretisations of a floor plan into a roadmap graph.

Every method returns a ``networkx.Graph`` whose nodes are the integers ``0..n-1`` with a node
attribute ``pos=(x, y)`` (floats, in plan units) and whose edges are straight segments lying in the
closed free space. ``graph.graph["method"]`` names the method that built it. Waiting in place is the
game's business, not an edge.
"""

from __future__ import annotations

import importlib
from typing import Any

import networkx as nx

from ..config import ROADMAP_METHODS
from ..errors import GraphError
from ..floorplan import FloorPlan

#: method name -> (module, function). Each function takes (plan, **options) -> nx.Graph.
METHODS = ROADMAP_METHODS


def build_roadmap(plan: FloorPlan, method: str = "grid", **options: Any) -> nx.Graph:
    """Discretise ``plan`` with ``method`` (``grid``, ``prm`` or ``medial-axis``)."""
    if method not in METHODS:
        raise GraphError(f"unknown roadmap method {method!r}; choose from {', '.join(METHODS)}")
    module_name, function_name = METHODS[method]
    module = importlib.import_module(f".{module_name}", __name__)
    return getattr(module, function_name)(plan, **options)


def grid_graph(plan: FloorPlan, cell: float | None = None) -> nx.Graph:
    """4-neighbour grid graph of ``plan`` (see :mod:`roadmap_stealth.roadmaps.grid`)."""
    from .grid import grid_graph as _grid_graph

    return _grid_graph(plan, cell=cell)
