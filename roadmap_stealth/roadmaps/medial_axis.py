"""Medial-axis skeleton roadmap: a graph down the middle of corridors and rooms.

The medial axis of the free space is the set of points with two or more nearest walls; there an
agent is farthest from the walls, so it sees most and is seen only from the room it is in.
We approximate it the classic way and then make a roadmap out of it:

1. **Sample the walls** every ``spacing`` (default ``step / 4``) along every ring of the free
   space (outer walls and obstacle outlines).
2. **Voronoi diagram** of those samples (scipy/Qhull). Ridges separating samples on *different*
   walls trace the medial axis; ridges between neighbouring samples on one wall cross that wall.
   Keep the finite ridges that lie in the closed free space (vectorised ``covers``).
3. **Prune spurs.** A leaf branch (from a dead end to the first junction) whose length is at most
   ``prune * clearance(junction)`` is a spur into a room corner or a sampling artefact; remove
   it, and repeat until nothing changes (lengths count from the first tip pruned, so a corridor
   does not erode once its dead-end corner branches are gone). A corner branch of a
   rectangular room is ``sqrt(2)`` times the junction's clearance long, so the default
   ``prune=1.5`` removes corner branches and keeps corridors and alcoves longer than that. A
   junction whose branches all go (a square room) stays as a lone node.
4. **Resample.** Each chain between junctions and dead ends becomes ``round(length / step)``
   (at least one) straight edges of equal arc length. A chord that is not in the closed free
   space (exact check, :func:`checks.segments_in_free_space`) is split at its arc-length middle
   until it is; one that never is (a chain through a pinch point) is dropped.
5. **Bottlenecks** (doors, gaps beside furniture: where the skeleton's clearance has a local
   minimum well below its surroundings, see :func:`bottlenecks`) are listed, narrowest first, in
   ``graph.graph["bottlenecks"]`` as ``[x, y]`` points; the PRM puts milestones there.
6. **Connected:** the largest connected component is kept (a plan whose free space falls into
   several parts keeps the part with the biggest skeleton), with a warning when anything was
   dropped.

Nodes are numbered in order of (x, y), so the same plan and options give the same graph.
"""

from __future__ import annotations

import math
from collections import defaultdict

import networkx as nx
import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import QhullError, Voronoi

from ..errors import GraphError
from ..floorplan import FloorPlan
from . import checks

#: Default step is the longer side of the plan's bounding box over this (the grid's default cell).
STEPS_PER_SIDE = 40
#: Refuse to sample more wall points than this (raise ``spacing``).
MAX_BOUNDARY_SAMPLES = 400_000
#: Halvings allowed when a chord leaves the free space before the chord is dropped.
MAX_SPLITS = 12


def default_step(plan: FloorPlan) -> float:
    """Target edge length when none is given: the longer bounding-box side / 40."""
    minx, miny, maxx, maxy = plan.bounds
    return max(maxx - minx, maxy - miny) / STEPS_PER_SIDE


def medial_axis_graph(
    plan: FloorPlan,
    step: float | None = None,
    spacing: float | None = None,
    prune: float = 1.5,
) -> nx.Graph:
    """Medial-axis roadmap of ``plan`` with edges about ``step`` long (see the module docstring).

    ``spacing`` is the wall-sampling distance (default ``step / 4``; smaller is more faithful and
    slower); ``prune`` the spur-length factor (0 keeps every branch).
    """
    step = default_step(plan) if step is None else _number(step, "step")
    spacing = step / 4 if spacing is None else _number(spacing, "spacing")
    prune = _number(prune, "prune", zero_ok=True)
    vertices, ridges = skeleton_ridges(plan, spacing)
    if len(ridges) == 0:
        raise GraphError(
            "medial-axis: no skeleton inside the free space; try a smaller `spacing`", "step"
        )
    used = np.unique(ridges)  # far-off Voronoi vertices outside the plan need no clearance
    clearance = np.full(len(vertices), np.nan)
    clearance[used] = checks.node_clearances(plan, vertices[used])
    skeleton = nx.Graph()
    skeleton.add_edges_from(map(tuple, ridges.tolist()))
    prune_spurs(skeleton, vertices, clearance, prune)
    points, edges, anchors = resample(plan, skeleton, vertices, step)
    graph, relabel = _largest_component(points, edges)
    narrow = [n for n in bottlenecks(skeleton, vertices, clearance) if anchors[n] in relabel]
    graph.graph.update(
        method="medial-axis", step=float(step), spacing=float(spacing), prune=float(prune),
        bottlenecks=[[float(x), float(y)] for x, y in vertices[narrow]],
    )
    return graph


def bottlenecks(
    skeleton: nx.Graph, xy: np.ndarray, clearance: np.ndarray, ratio: float = 0.8,
    reach: float = 3.0,
) -> list[int]:
    """Skeleton nodes at narrow passages (doors, gaps beside furniture), narrowest first.

    A node is one when its clearance c is no larger than its neighbours' and at most ``ratio``
    times the largest clearance within ``reach * c`` along the skeleton: the skeleton widens on
    both sides, as it does through a door, but not along a corridor of constant width. Of nodes
    within that distance of a narrower one (the same door) only the narrowest is kept. Works on
    the dense Voronoi skeleton, before resampling, so a door shorter than the step is not missed.
    """
    nodes = np.array(sorted(skeleton), dtype=np.int64)
    if len(nodes) == 0 or skeleton.number_of_edges() == 0:
        return []
    index = np.full(int(nodes.max()) + 1, -1, dtype=np.int64)
    index[nodes] = np.arange(len(nodes))
    edges = np.asarray(list(skeleton.edges), dtype=np.int64)
    u, v = index[edges[:, 0]], index[edges[:, 1]]
    length = np.hypot(*(xy[edges[:, 0]] - xy[edges[:, 1]]).T)
    matrix = csr_matrix((length, (u, v)), shape=(len(nodes), len(nodes)))
    c = clearance[nodes]
    # local minima among direct neighbours
    neighbour_min = np.full(len(nodes), np.inf)
    np.minimum.at(neighbour_min, u, c[v])
    np.minimum.at(neighbour_min, v, c[u])
    candidates = np.flatnonzero(c <= neighbour_min)
    if len(candidates) == 0:
        return []
    limit = reach * float(c[candidates].max())
    along = dijkstra(matrix, directed=False, indices=candidates, limit=limit)  # inf beyond
    within = along <= reach * c[candidates][:, None]
    widest = np.where(within, c[None, :], 0.0).max(axis=1)
    narrow = candidates[c[candidates] <= ratio * widest]
    kept: list[int] = []
    taken = np.zeros(len(nodes), dtype=bool)
    rows = {int(n): r for r, n in enumerate(candidates)}
    for n in sorted(narrow.tolist(), key=lambda n: (c[n], int(nodes[n]))):
        if not taken[n]:
            kept.append(int(nodes[n]))
            taken |= within[rows[n]]
    return kept


def _number(value: float, name: str, zero_ok: bool = False) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``zero_ok``), else a GraphError naming it."""
    want = "a number >= 0" if zero_ok else "a positive number"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise GraphError(f"medial-axis: must be {want}, got {value!r}", name) from None
    if not (math.isfinite(number) and (number > 0 or (zero_ok and number == 0))):
        raise GraphError(f"medial-axis: must be {want}, got {value!r}", name)
    return number


def boundary_samples(plan: FloorPlan, spacing: float) -> np.ndarray:
    """Points at most ``spacing`` apart along all rings of the free space, without duplicates."""
    perimeter = float(plan.free.boundary.length)
    if perimeter / spacing > MAX_BOUNDARY_SAMPLES:
        raise GraphError(
            f"medial-axis: sampling {perimeter:g} of wall every {spacing:g} needs more than "
            f"{MAX_BOUNDARY_SAMPLES} points; use a larger `step`",
            "step",
        )
    dense = shapely.segmentize(plan.free, spacing)
    rings = []
    for part in getattr(dense, "geoms", [dense]):
        rings.append(np.asarray(part.exterior.coords)[:-1])
        rings.extend(np.asarray(hole.coords)[:-1] for hole in part.interiors)
    return np.unique(np.concatenate(rings), axis=0)


def skeleton_ridges(plan: FloorPlan, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Voronoi vertices and the finite ridges (vertex index pairs) lying in the free space."""
    samples = boundary_samples(plan, spacing)
    try:
        voronoi = Voronoi(samples)
    except QhullError as exc:  # pragma: no cover - a polygon with area has no flat sample set
        raise GraphError(f"medial-axis: Voronoi diagram failed: {exc}") from None
    vertices = np.asarray(voronoi.vertices, dtype=float)
    ridges = np.asarray(voronoi.ridge_vertices, dtype=np.int64).reshape(-1, 2)  # 2-D: pairs
    ridges = ridges[ridges.min(axis=1) >= 0]  # -1: the vertex at infinity
    inside = checks.points_in_free_space(plan, vertices)
    ridges = ridges[inside[ridges[:, 0]] & inside[ridges[:, 1]]]
    ridges = ridges[ridges[:, 0] != ridges[:, 1]]
    lines = shapely.linestrings(np.stack([vertices[ridges[:, 0]], vertices[ridges[:, 1]]], axis=1))
    ridges = ridges[np.asarray(shapely.covers(plan.free, lines), dtype=bool)]
    return vertices, np.sort(ridges, axis=1)


def _leaf_branch(graph: nx.Graph, leaf: int, xy: np.ndarray) -> tuple[list[int], int | None, float]:
    """Walk from a degree-1 node to the first node of degree >= 3.

    Returns (nodes walked, junction excluded; the junction or None if the walk ended at another
    dead end; length walked).
    """
    path, previous, current, length = [leaf], None, leaf, 0.0
    while True:
        onward = [n for n in graph.neighbors(current) if n != previous]
        if not onward:
            return path, None, length
        nxt = onward[0]
        length += float(np.hypot(*(xy[nxt] - xy[current])))
        if graph.degree(nxt) >= 3:
            return path, nxt, length
        previous, current = current, nxt
        path.append(nxt)


def prune_spurs(graph: nx.Graph, xy: np.ndarray, clearance: np.ndarray, factor: float) -> None:
    """Remove, in place and until stable, leaf branches no longer than factor * junction clearance.

    A branch's length counts from the tip of whatever was pruned before it, so removing the two
    corner branches at a corridor's dead end does not make the corridor itself look like a spur.
    """
    if factor <= 0:
        return
    tail: dict[int, float] = defaultdict(float)  # longest branch already pruned behind a node
    while True:
        by_junction: dict[int, list[tuple[float, list[int]]]] = defaultdict(list)
        for leaf in sorted(n for n in graph if graph.degree(n) == 1):
            path, junction, length = _leaf_branch(graph, leaf, xy)
            if junction is not None:
                by_junction[junction].append((tail[leaf] + length, path))
        doomed: list[int] = []
        for junction, branches in sorted(by_junction.items()):
            short = [b for b in branches if b[0] <= factor * clearance[junction]]
            # all would go (a square room's four corner branches): the junction stays, alone
            for length, path in short:
                doomed.extend(path)
                tail[junction] = max(tail[junction], length)
        if not doomed:
            return
        graph.remove_nodes_from(doomed)


def _chains(graph: nx.Graph) -> list[list[int]]:
    """Split a graph into chains whose inner nodes have degree 2 and whose ends do not.

    A component that is one cycle gives one chain starting and ending at its smallest node.
    """
    key = {n for n in graph if graph.degree(n) != 2}
    for component in nx.connected_components(graph):
        if not key & component:
            key.add(min(component))
    seen: set[tuple[int, int]] = set()
    chains = []
    for start in sorted(key):
        for first in sorted(graph.neighbors(start)):
            if (start, first) in seen:
                continue
            chain, previous, current = [start], start, first
            seen.add((start, first))
            while current not in key:
                chain.append(current)
                nxt = next(n for n in graph.neighbors(current) if n != previous)
                seen.add((current, nxt))
                previous, current = current, nxt
            chain.append(current)
            seen.add((current, previous))
            chains.append(chain)
    return chains


def _arc_points(polyline: np.ndarray, cumulative: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Points at arc lengths ``at`` along ``polyline`` (cumulative lengths given)."""
    return np.column_stack(
        [np.interp(at, cumulative, polyline[:, 0]), np.interp(at, cumulative, polyline[:, 1])]
    )


def resample(
    plan: FloorPlan, graph: nx.Graph, xy: np.ndarray, step: float
) -> tuple[np.ndarray, list[tuple[int, int]], dict[int, int]]:
    """Replace each chain by straight edges about ``step`` long that pass the exact check.

    Returns the new points, the edges (index pairs into the points), and for every skeleton node
    the new point that starts its chain (to tell which part of the graph it ended up in).
    """
    ids: dict[object, int] = {}
    points: list[tuple[float, float]] = []

    def node_id(tag: object, point: np.ndarray) -> int:
        if tag not in ids:
            ids[tag] = len(points)
            points.append((float(point[0]), float(point[1])))
        return ids[tag]

    # pieces: (chain number, arc start, arc end, start id, end id)
    pieces: list[tuple[int, float, float, int, int]] = []
    polylines: list[tuple[np.ndarray, np.ndarray]] = []
    joined: set[tuple[int, int]] = set()
    anchors: dict[int, int] = {}
    for lone in sorted(n for n in graph if graph.degree(n) == 0):
        anchors[lone] = node_id(("v", lone), xy[lone])
    for c, chain in enumerate(_chains(graph)):
        line = xy[chain]
        cumulative = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
        total = float(cumulative[-1])
        polylines.append((line, cumulative))
        ends = tuple(sorted((chain[0], chain[-1])))
        count = max(1, round(total / step))
        if chain[0] == chain[-1]:
            count = max(count, 3)
        elif ends in joined:
            count = max(count, 2)
        joined.add(ends)
        at = np.linspace(0.0, total, count + 1)
        inner = _arc_points(line, cumulative, at[1:-1])
        tags = [("v", chain[0])] + [("c", c, i) for i in range(1, count)] + [("v", chain[-1])]
        coords = [line[0], *inner, line[-1]]
        chain_ids = [node_id(t, p) for t, p in zip(tags, coords, strict=True)]
        anchors.update((raw, chain_ids[0]) for raw in chain)
        pieces.extend(
            (c, float(at[i]), float(at[i + 1]), chain_ids[i], chain_ids[i + 1])
            for i in range(count)
        )
    edges = _exact_pieces(plan, pieces, polylines, points, node_id)  # may add points
    return np.asarray(points, dtype=float).reshape(-1, 2), edges, anchors


def _exact_pieces(plan, pieces, polylines, points, node_id) -> list[tuple[int, int]]:
    """Keep pieces whose chord passes the exact check; split the others at their arc middle."""
    edges: list[tuple[int, int]] = []
    depth = 0
    while pieces:
        xy = np.asarray(points, dtype=float)
        starts = xy[[p[3] for p in pieces]]
        ends = xy[[p[4] for p in pieces]]
        ok = checks.segments_in_free_space(plan, starts, ends)
        edges.extend((p[3], p[4]) for p, good in zip(pieces, ok, strict=True) if good)
        depth += 1
        if depth > MAX_SPLITS:
            break  # what is left never passed: chains through pinch points
        retry = []
        for (c, a, b, u, v), good in zip(pieces, ok, strict=True):
            if good:
                continue
            line, cumulative = polylines[c]
            middle = 0.5 * (a + b)
            w = node_id(("m", c, middle), _arc_points(line, cumulative, np.array([middle]))[0])
            retry.extend([(c, a, middle, u, w), (c, middle, b, w, v)])
        pieces = retry
    return edges


def _largest_component(
    points: np.ndarray, edges: list[tuple[int, int]]
) -> tuple[nx.Graph, dict[int, int]]:
    """The largest connected component, nodes renumbered in (x, y) order; and old -> new ids."""
    full = nx.Graph()
    full.add_nodes_from(range(len(points)))
    full.add_edges_from((u, v) for u, v in edges if u != v)
    if full.number_of_nodes() == 0:
        raise GraphError("medial-axis: the skeleton has no nodes")
    components = sorted(nx.connected_components(full), key=lambda c: (-len(c), min(c)))
    keep = components[0]
    dropped = len(points) - len(keep)
    if dropped:
        checks.warn(
            f"medial-axis: dropped {dropped} of {len(points)} skeleton nodes in "
            f"{len(components) - 1} smaller part(s)"
        )
    order = sorted(keep, key=lambda n: (points[n][0], points[n][1]))
    relabel = {old: new for new, old in enumerate(order)}
    graph = nx.Graph()
    for old in order:
        graph.add_node(relabel[old], pos=(float(points[old][0]), float(points[old][1])))
    graph.add_edges_from(
        sorted(tuple(sorted((relabel[u], relabel[v]))) for u, v in full.subgraph(keep).edges)
    )
    graph.graph["dropped"] = int(dropped)
    return graph, relabel
