"""Exact checks every roadmap must pass, and the clearance measures the comparison reports.

A roadmap edge is a straight segment an agent walks along, so it must lie in the *closed* free
space and must not slip through a pinch point (two obstacles touching at a corner): exactly the
visibility predicate :func:`roadmap_stealth.visibility.sees`; :func:`segments_in_free_space` gives
its answers for many segments at once, settling the plainly clear and plainly blocked ones with
vectorised float geometry and asking ``sees`` about the rest.
"""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Iterable

import networkx as nx
import numpy as np
import shapely

from ..errors import GraphError
from ..floorplan import FloorPlan


class RoadmapWarning(UserWarning):
    """A roadmap was built but something was given up on the way (samples dropped, parts lost)."""


def warn(message: str) -> None:
    """Issue a :class:`RoadmapWarning` attributed to the code that asked for the roadmap."""
    warnings.warn(message, RoadmapWarning, stacklevel=4)


def positions(graph: nx.Graph) -> np.ndarray:
    """Node positions as an (n, 2) float array, row i for node i (nodes must be 0..n-1)."""
    n = graph.number_of_nodes()
    if sorted(graph.nodes) != list(range(n)):
        raise GraphError("roadmap nodes must be the integers 0..n-1")
    out = np.empty((n, 2), dtype=float)
    for node, pos in graph.nodes(data="pos"):
        if pos is None:
            raise GraphError(f"node {node} has no 'pos' attribute")
        out[node] = pos
    return out


def edge_array(graph: nx.Graph) -> np.ndarray:
    """Edges as an (m, 2) int array, in the graph's edge order."""
    return np.asarray(list(graph.edges), dtype=np.int64).reshape(-1, 2)


def points_in_free_space(plan: FloorPlan, points: np.ndarray) -> np.ndarray:
    """Boolean mask: which (x, y) rows lie in the closed free space."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.asarray(shapely.covers(plan.free, shapely.points(pts)), dtype=bool)


#: Margin, relative to the plan's extent, beyond which float geometry decides a segment: GEOS's
#: rounding errors are ~1e-15 relative, a million times smaller.
DECIDED_MARGIN = 1e-9


def segments_in_free_space(plan: FloorPlan, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Boolean mask: which segments starts[i] -> ends[i] lie in the closed free space, exactly.

    The answer is ``visibility.sees(plan, starts[i], ends[i])`` for every i. Most segments are
    far from deciding cases, so the float geometry settles them in vectorised passes first:

    * both ends free and the segment farther than a margin from every wall: clear (pinch points
      lie on walls, so none is near);
    * reaching into the walls shrunk by the margin, or more than a margin of its length outside
      the free space: blocked.

    The margin is :data:`DECIDED_MARGIN` times the plan's extent, far above GEOS's rounding, so
    these shortcuts cannot disagree with the exact predicate; every segment within the margin of
    a wall, a vertex or a pinch point (grazing, touching, passing through a corner) is decided by
    ``sees`` itself.
    """
    a = np.asarray(starts, dtype=float).reshape(-1, 2)
    b = np.asarray(ends, dtype=float).reshape(-1, 2)
    if len(a) != len(b):
        raise GraphError(f"{len(a)} segment starts but {len(b)} ends")
    mask = np.zeros(len(a), dtype=bool)
    if len(a) == 0:
        return mask
    todo = np.flatnonzero(points_in_free_space(plan, a) & points_in_free_space(plan, b))
    if len(todo) == 0:
        return mask
    minx, miny, maxx, maxy = plan.bounds
    margin = DECIDED_MARGIN * max(maxx - minx, maxy - miny, 1.0)
    lines = shapely.linestrings(np.stack([a[todo], b[todo]], axis=1))
    clear = _distances(walls(plan), lines) > margin
    mask[todo[clear]] = True
    todo, lines = todo[~clear], lines[~clear]
    crossing = np.flatnonzero(~np.asarray(shapely.covers(plan.free, lines), dtype=bool))  # hint
    deep = np.asarray(shapely.intersects(_deep_walls(plan, margin), lines[crossing]), dtype=bool)
    unsure = crossing[~deep]
    with np.errstate(all="ignore"):
        outside = shapely.length(shapely.difference(lines[unsure], plan.free)) > margin
    blocked = np.zeros(len(todo), dtype=bool)
    blocked[crossing[deep]] = True
    blocked[unsure[outside]] = True
    todo = todo[~blocked]
    if len(todo):
        from ..visibility import sees

        motion = plan.motion_plan  # edges are moves: windows block them, sight passes
        mask[todo] = [sees(motion, tuple(a[i]), tuple(b[i])) for i in todo]
    return mask


_DEEP_WALLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _deep_walls(plan: FloorPlan, margin: float) -> shapely.Geometry:
    """Everything not free, shrunk by ``margin`` and prepared (cached per plan): a segment that
    meets it runs more than the margin deep into a wall, so it is blocked."""
    cached = _DEEP_WALLS.get(plan)
    if cached is None:
        minx, miny, maxx, maxy = plan.bounds
        pad = max(maxx - minx, maxy - miny, 1.0)
        frame = shapely.box(minx - pad, miny - pad, maxx + pad, maxy + pad)
        with np.errstate(all="ignore"):
            cached = shapely.buffer(frame.difference(plan.free), -margin)
        shapely.prepare(cached)
        _DEEP_WALLS[plan] = cached
    return cached


def nodes_outside(plan: FloorPlan, graph: nx.Graph) -> list[int]:
    """Nodes whose position is not in the closed free space."""
    return [int(i) for i in np.flatnonzero(~points_in_free_space(plan, positions(graph)))]


def edges_outside(plan: FloorPlan, graph: nx.Graph) -> list[tuple[int, int]]:
    """Edges whose segment leaves the closed free space or passes a pinch point."""
    pos = positions(graph)
    edges = edge_array(graph)
    if len(edges) == 0:
        return []
    ok = segments_in_free_space(plan, pos[edges[:, 0]], pos[edges[:, 1]])
    return [(int(u), int(v)) for u, v in edges[~ok]]


def check_roadmap(plan: FloorPlan, graph: nx.Graph, connected: bool = True) -> None:
    """Raise :class:`GraphError` unless ``graph`` is a valid roadmap of ``plan``.

    Valid: nodes 0..n-1 with ``pos``, at least one node, no self-loops, every node in the closed
    free space, every edge a segment in the closed free space (exact), and (if ``connected``) one
    connected component.
    """
    name = graph.graph.get("method", "roadmap")
    if graph.number_of_nodes() == 0:
        raise GraphError(f"{name} graph has no nodes")
    loops = list(nx.selfloop_edges(graph))
    if loops:
        raise GraphError(f"{name} graph has self-loops at nodes {sorted(u for u, _ in loops)[:5]}")
    bad_nodes = nodes_outside(plan, graph)
    if bad_nodes:
        raise GraphError(
            f"{name} graph: {len(bad_nodes)} node(s) outside the free space, e.g. {bad_nodes[:5]}"
        )
    bad_edges = edges_outside(plan, graph)
    if bad_edges:
        raise GraphError(
            f"{name} graph: {len(bad_edges)} edge(s) leave the closed free space, "
            f"e.g. {bad_edges[:5]}"
        )
    if connected and not nx.is_connected(graph):
        parts = nx.number_connected_components(graph)
        raise GraphError(f"{name} graph is not connected ({parts} components)")


_WALLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def walls(plan: FloorPlan) -> shapely.Geometry:
    """The walls: boundary of the free space (outer walls and obstacle outlines), prepared
    (cached per plan: a roadmap's build asks for them once per batch of segments)."""
    boundary = _WALLS.get(plan)
    if boundary is None:
        boundary = _WALLS[plan] = plan.free.boundary
        shapely.prepare(boundary)
    return boundary


def edge_clearances(plan: FloorPlan, graph: nx.Graph) -> np.ndarray:
    """Distance from each edge segment (in edge order) to the nearest wall.

    A graph without edges reports its nodes' clearances instead, so a one-node roadmap still has
    a clearance.
    """
    pos = positions(graph)
    edges = edge_array(graph)
    boundary = walls(plan)
    if len(edges) == 0:
        return _distances(boundary, shapely.points(pos))
    lines = shapely.linestrings(np.stack([pos[edges[:, 0]], pos[edges[:, 1]]], axis=1))
    return _distances(boundary, lines)


def node_clearances(plan: FloorPlan, points: Iterable) -> np.ndarray:
    """Distance from each point to the nearest wall."""
    pts = np.asarray(list(points), dtype=float).reshape(-1, 2)
    return _distances(walls(plan), shapely.points(pts))


def _distances(walls_geometry, geometries) -> np.ndarray:
    """Vectorised distances. GEOS may raise floating-point flags on degenerate coordinates
    (subnormal offsets) while still answering correctly; numpy would turn those flags into
    RuntimeWarnings on the user's terminal, so they are silenced here."""
    with np.errstate(all="ignore"):
        return np.asarray(shapely.distance(walls_geometry, geometries), dtype=float)


def largest_clearance(plan: FloorPlan) -> float:
    """Radius of the largest disc that fits in the free space (maximum inscribed circle)."""
    radii = [shapely.maximum_inscribed_circle(part).length for part in plan.polygons]
    return float(max(radii))
