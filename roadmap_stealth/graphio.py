"""Roadmap graphs on disk: networkx node-link JSON with a ``pos`` on every node.

``write_graph`` writes what ``read_graph`` reads (atomically); ``read_graph`` also accepts files
written by other tools: the edge list may be under ``edges`` (networkx >= 3.4) or ``links``
(older networkx), node ids may be any JSON value, and the graph may be marked directed or multi.
What comes back is always a simple undirected ``nx.Graph`` with nodes relabelled 0..n-1 in file
order (the file's id kept as node attribute ``id``), ``pos`` as a pair of floats, and self-loops
dropped (waiting in place is the game's business).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import networkx as nx
import numpy as np
import shapely

from .atomic import atomic_write
from .errors import GraphError
from .floorplan import FloorPlan
from .roadmaps.checks import edges_outside

#: Node-link files above this size are refused before they are read.
MAX_GRAPH_FILE_BYTES = 256 * 1024 * 1024


def _pos(value: Any, node: Any, source: str | None) -> tuple[float, float]:
    if (
        not isinstance(value, list | tuple | np.ndarray)
        or len(value) != 2
        or not all(isinstance(v, int | float | np.integer | np.floating)
                   and not isinstance(v, bool) for v in value)
    ):
        raise GraphError(f"node {node!r}: 'pos' must be a pair of numbers [x, y], got {value!r}",
                         source)
    try:
        x, y = float(value[0]), float(value[1])
    except OverflowError:  # a JSON integer beyond the float range
        x = y = math.inf
    if not (math.isfinite(x) and math.isfinite(y)):
        raise GraphError(f"node {node!r}: 'pos' ({x}, {y}) is not finite", source)
    return x, y


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    raise TypeError(f"cannot write a {type(value).__name__} to JSON")


def write_graph(graph: nx.Graph, path: str | os.PathLike[str]) -> None:
    """Write ``graph`` as node-link JSON (key ``edges``); every node must have a finite ``pos``."""
    source = str(path)
    for node, pos in graph.nodes(data="pos"):
        if pos is None:
            raise GraphError(f"node {node!r} has no 'pos' attribute; cannot write it", source)
        _pos(pos, node, source)
    data = nx.node_link_data(graph, edges="edges")
    try:
        text = json.dumps(data, default=_jsonable, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise GraphError(f"graph attributes cannot be written as JSON: {exc}", source) from None
    with atomic_write(source) as handle:
        handle.write(text)
        handle.write("\n")


def _read_json(source: str) -> Any:
    from .loaders import read_input

    raw = read_input(source, GraphError, "graph file", MAX_GRAPH_FILE_BYTES)
    try:
        return json.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise GraphError(f"not UTF-8 text (bad byte at offset {exc.start})", source) from None
    except json.JSONDecodeError as exc:
        raise GraphError(f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                         source) from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise GraphError(f"not valid JSON: {exc}", source) from None
    except RecursionError:
        raise GraphError("not valid JSON: nested too deeply", source) from None


def read_graph(path: str | os.PathLike[str], plan: FloorPlan | None = None) -> nx.Graph:
    """Read and validate a node-link JSON graph (see the module docstring for what comes back).

    With ``plan``, every node must lie in the closed free space and every edge must be a segment
    in it (exactly, as :func:`roadmap_stealth.roadmaps.checks.edges_outside` decides: no edge
    through a wall or a pinch point); the first node or edge that does not is named in the
    :class:`GraphError` by the file's ids.
    """
    source = str(path)
    data = _read_json(source)
    if not isinstance(data, dict) or not isinstance(data.get("nodes"), list):
        raise GraphError("not a node-link graph: expected an object with a 'nodes' list", source)
    if data.get("graph") is None:
        data["graph"] = {}
    if not isinstance(data["graph"], dict):
        raise GraphError("not a node-link graph: 'graph' (the graph's attributes) must be an "
                         "object", source)
    key = "edges" if "edges" in data else "links"
    data.setdefault(key, [])
    if not isinstance(data[key], list):
        raise GraphError(f"not a node-link graph: {key!r} must be a list", source)
    for k, node in enumerate(data["nodes"]):
        if not isinstance(node, dict) or "id" not in node:
            raise GraphError(f"nodes[{k}] must be an object with an 'id'", source)
    for k, edge in enumerate(data[key]):
        if not isinstance(edge, dict) or "source" not in edge or "target" not in edge:
            raise GraphError(f"{key}[{k}] must be an object with 'source' and 'target'", source)
    ids = [_id_key(node["id"]) for node in data["nodes"]]
    if len(set(ids)) != len(ids):
        raise GraphError("node ids are not unique", source)
    original = {i: _tupled(node["id"]) for node, i in zip(data["nodes"], ids, strict=True)}
    known = set(ids)
    for k, edge in enumerate(data[key]):
        for end in ("source", "target"):
            if _id_key(edge[end]) not in known:
                raise GraphError(f"{key}[{k}] {end} {edge[end]!r} is not a node", source)
    nodes = [dict(node, id=i) for node, i in zip(data["nodes"], ids, strict=True)]
    edges = [dict(e, source=_id_key(e["source"]), target=_id_key(e["target"]))
             for e in data[key]]
    try:
        loaded = nx.node_link_graph(
            {**data, "nodes": nodes, key: edges}, directed=False, multigraph=False, edges=key
        )
    except (nx.NetworkXError, KeyError, TypeError, ValueError) as exc:
        raise GraphError(f"not a node-link graph: {exc}", source) from None
    graph = nx.Graph()
    graph.graph.update(loaded.graph)
    graph.graph["source"] = source
    index = {node: i for i, node in enumerate(ids)}
    for node in ids:
        attrs = dict(loaded.nodes[node])
        attrs["pos"] = _pos(attrs.get("pos"), original[node], source)
        if isinstance(attrs.get("cell"), list):
            attrs["cell"] = tuple(attrs["cell"])  # the grid's (row, col), as grid_graph gives it
        attrs["id"] = original[node]
        graph.add_node(index[node], **attrs)
    for u, v, attrs in loaded.edges(data=True):
        if u != v:
            graph.add_edge(index[u], index[v], **attrs)
    if plan is not None:
        _require_in_free_space(plan, graph, source)
    return graph


def _tupled(value: Any) -> Any:
    """JSON lists as tuples (a grid cell id [r, c] reads back as (r, c))."""
    return tuple(_tupled(v) for v in value) if isinstance(value, list) else value


def _id_key(value: Any) -> str:
    """A node id as a key: its canonical JSON text, so any JSON value (objects and lists
    included) can be an id, and 1, 1.0 and true stay different ids as they are in JSON."""
    return json.dumps(value, sort_keys=True)


def _require_in_free_space(plan: FloorPlan, graph: nx.Graph, source: str) -> None:
    if graph.number_of_nodes() == 0:
        raise GraphError("the graph has no nodes", source)
    pos = np.array([graph.nodes[i]["pos"] for i in range(graph.number_of_nodes())])
    inside = shapely.covers(plan.free, shapely.points(pos))
    if not inside.all():
        bad = int(np.flatnonzero(~inside)[0])
        x, y = pos[bad]
        raise GraphError(
            f"node {graph.nodes[bad]['id']!r} at ({x:g}, {y:g}) is outside the free space of "
            f"{plan.source or plan.name or 'the plan'} ({int((~inside).sum())} node(s) outside)",
            source,
        )
    bad_edges = edges_outside(plan, graph)
    if bad_edges:
        u, v = bad_edges[0]
        raise GraphError(
            f"edge {graph.nodes[u]['id']!r} - {graph.nodes[v]['id']!r} leaves the free space of "
            f"{plan.source or plan.name or 'the plan'} (through a wall or a pinch point; "
            f"{len(bad_edges)} edge(s) like it)",
            source,
        )
