"""A coarse grid that keeps the free space's connectivity: one hub per connected piece of a cell.

A grid of cell centres cuts every corridor narrower than its cell that misses a centre, so two
points of one connected piece of the free space can snap to different components of the graph.
As hierarchical path-finding abstractions of grid maps do (HPA*, the map abstractions of HOG2),
:func:`join_pieces` looks at each connected part of the free space that holds no node or more
than one component of the graph, cuts it by the coarse cells into *pieces* (connected parts of
the free space inside one cell), gives each piece a hub (the cell's own node when the piece holds
the cell centre, else a point of the piece) and joins the hubs of two pieces that touch along a
cell side through the middle of their common side (a *portal*), along the shortest path inside
each piece (through the piece's corners where it bends). Parts the grid already serves are left
as they are, so their nodes and edges are unchanged.
"""

from __future__ import annotations

from collections import deque

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from ..floorplan import FloorPlan
from .checks import positions, segments_in_free_space

#: Pieces smaller than this fraction of a cell are rounding slivers of the cut, not free space.
_SLIVER = 1e-9


def join_pieces(plan: FloorPlan, graph: nx.Graph) -> nx.Graph:
    """``graph`` (a grid of cells of side ``graph.graph["cell_size"]`` laid from the plan's
    north-west corner, nodes 0..n-1 carrying ``cell=(row, col)``) with hubs and portals added
    wherever a connected part of the free space holds no node or several components of the
    graph (module docstring). Parts smaller than a rounding sliver of a cell get no node."""
    parts = list(shapely.get_parts(plan.free))
    todo, owner = _parts_to_join(graph, parts)
    if not todo:
        return graph
    graph = graph.copy()
    builder = _Builder(plan, graph, float(graph.graph["cell_size"]), owner)
    for k in todo:
        builder.join(parts[k], k)
    return graph


def _parts_to_join(graph: nx.Graph, parts: list[BaseGeometry]) -> tuple[list[int], np.ndarray]:
    """Indices of the free-space parts holding no node or more than one graph component, and
    the part of each node (a node on a point two parts share: the first of them)."""
    n = graph.number_of_nodes()
    component = np.empty(n, dtype=np.int64)
    for k, nodes in enumerate(nx.connected_components(graph)):
        component[list(nodes)] = k
    owner = np.full(n, -1)
    if n:
        node, part = shapely.STRtree(parts).query(shapely.points(positions(graph)),
                                                  predicate="intersects")
        owner[node[::-1]] = part[::-1]  # a node on two parts' common point: the first part
    todo = []
    for k in range(len(parts)):
        if len(np.unique(component[owner == k])) != 1:
            todo.append(k)
    return todo, owner


class _Builder:
    """Adds hubs, portals and the paths between them to a grid graph, one part at a time."""

    def __init__(self, plan: FloorPlan, graph: nx.Graph, cell: float, owner: np.ndarray) -> None:
        self.plan, self.graph, self.cell, self.owner = plan, graph, cell, owner
        self.minx, _, _, self.maxy = plan.bounds
        self.by_cell = {tuple(c): v for v, c in graph.nodes(data="cell")}
        self.at: dict[tuple[float, float], int] = {}  # point -> node added there
        self.joined = nx.utils.UnionFind(graph.nodes)  # components so far
        for u, v in graph.edges:
            self.joined.union(u, v)

    def join(self, part: BaseGeometry, k: int) -> None:
        """Join the graph's components inside ``part`` (or give it a first node) along chains
        of touching pieces: a multi-source breadth-first search from the pieces holding a node
        labels every piece with its nearest component, and the cheapest chains between
        differently labelled neighbours join the components as in Kruskal's algorithm (the
        shortest-path heuristic for Steiner trees), so only the pieces on those chains get
        hubs and portals."""
        keys, pieces = [], []
        for key, group in self._pieces(part).items():
            keys += [key] * len(group)
            pieces += group
        if not pieces:
            return  # a rounding sliver of a part
        hubs = [self._own_node(key, piece, k) for key, piece in zip(keys, pieces, strict=True)]
        if all(h is None for h in hubs):
            hubs[0] = self._hub(keys[0], pieces[0])
        sides = self._sides(keys, pieces)
        label, parent, dist = self._nearest_components(hubs, sides, len(pieces))
        bridges = sorted((dist[i] + dist[j] + 1, i, j) for i, j in sides
                         if label[i] is not None and label[j] is not None
                         and label[i] != label[j])
        merged = nx.utils.UnionFind()
        for _, i, j in bridges:
            if merged[label[i]] == merged[label[j]]:
                continue
            chain = _chain_to_source(i, parent)[::-1] + _chain_to_source(j, parent)
            links = [self._through_portal(x, y, keys, pieces, hubs, sides)
                     for x, y in zip(chain[:-1], chain[1:], strict=True)]
            if all(links):  # else a later, longer chain may still join them
                merged.union(label[i], label[j])

    def _own_node(self, key: tuple[int, int], piece: BaseGeometry, k: int) -> int | None:
        """The cell's own node when ``piece`` (of part k) holds it and it belongs to part k."""
        node = self.by_cell.get(key)
        if (node is not None and self.owner[node] == k
                and piece.covers(shapely.Point(self.graph.nodes[node]["pos"]))):
            return node
        return None

    def _hub(self, key: tuple[int, int], piece: BaseGeometry) -> int:
        """A node at a point of ``piece`` (its own node, or one added inside it)."""
        point = piece.point_on_surface()
        return self._node((point.x, point.y), key)

    def _sides(self, keys, pieces) -> dict[tuple[int, int], list[BaseGeometry]]:
        """Common sides (of positive length) of pieces in east and south neighbour cells."""
        where: dict[tuple[int, int], list[int]] = {}
        for i, key in enumerate(keys):
            where.setdefault(key, []).append(i)
        sides = {}
        for i, (r, c) in enumerate(keys):
            for other in ((r, c + 1), (r + 1, c)):
                for j in where.get(other, []):
                    common = [g for g in shapely.get_parts(pieces[i].intersection(pieces[j]))
                              if g.geom_type == "LineString" and g.length > 0]
                    if common:
                        sides[(i, j)] = common
        return sides

    def _nearest_components(self, hubs, sides, n: int) -> tuple[list, list, list]:
        """Per piece: the component of the nearest piece holding a node (breadth-first, in
        piece order), the next piece towards it and the number of steps."""
        neighbours: list[list[int]] = [[] for _ in range(n)]
        for i, j in sides:
            neighbours[i].append(j)
            neighbours[j].append(i)
        label: list = [None] * n
        parent: list = [None] * n
        dist = [0] * n
        queue = deque()
        for i, hub in enumerate(hubs):
            if hub is not None:
                label[i] = self.joined[hub]
                queue.append(i)
        while queue:
            i = queue.popleft()
            for j in neighbours[i]:
                if label[j] is None:
                    label[j], parent[j], dist[j] = label[i], i, dist[i] + 1
                    queue.append(j)
        return label, parent, dist

    def _through_portal(self, x: int, y: int, keys, pieces, hubs, sides) -> bool:
        """Join the hubs of neighbouring pieces x and y through the middle of their common
        side, adding hubs to pieces that have none; False when no path was found."""
        for i in (x, y):
            if hubs[i] is None:
                hubs[i] = self._hub(keys[i], pieces[i])
        for side in sides[(x, y)] if (x, y) in sides else sides[(y, x)]:
            if self.joined[hubs[x]] == self.joined[hubs[y]]:
                return True
            mid = side.interpolate(0.5, normalized=True)
            portal = self._node((mid.x, mid.y), keys[x])
            self._path(pieces[x], hubs[x], portal)
            self._path(pieces[y], hubs[y], portal)
        return self.joined[hubs[x]] == self.joined[hubs[y]]

    def _pieces(self, part: BaseGeometry) -> dict[tuple[int, int], list[BaseGeometry]]:
        """The polygons of ``part`` inside each coarse cell it meets, by (row, col)."""
        x0, y0, x1, y1 = part.bounds
        c0, c1 = int((x0 - self.minx) // self.cell), int((x1 - self.minx) // self.cell)
        r0, r1 = int((self.maxy - y1) // self.cell), int((self.maxy - y0) // self.cell)
        keys = [(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)]
        boxes = [box(self.minx + c * self.cell, self.maxy - (r + 1) * self.cell,
                     self.minx + (c + 1) * self.cell, self.maxy - r * self.cell) for r, c in keys]
        shapely.prepare(part)
        met = np.nonzero(shapely.intersects(part, boxes))[0]  # the overlay of the others is empty
        cut = _cut_by_cells(part, [boxes[i] for i in met], self.cell)
        out: dict[tuple[int, int], list[BaseGeometry]] = {}
        for key, geom in zip([keys[i] for i in met], cut, strict=True):
            polys = [g for g in shapely.get_parts(geom)
                     if g.geom_type == "Polygon" and g.area > _SLIVER * self.cell**2]
            if polys:
                out[key] = polys
        return out

    def _node(self, xy: tuple[float, float], key: tuple[int, int]) -> int:
        xy = (float(xy[0]), float(xy[1]))
        if xy not in self.at:
            self.at[xy] = node = self.graph.number_of_nodes()
            self.graph.add_node(node, pos=xy, cell=key)
        return self.at[xy]

    def _path(self, piece: BaseGeometry, start: int, end: int) -> None:
        """Edges from ``start`` to ``end`` inside ``piece``, accepted by the exact motion
        test: straight when it can be, else through the piece's triangulation (see
        :func:`_through_triangles`), the path then pulled straight where it stays inside."""
        p, q = self.graph.nodes[start]["pos"], self.graph.nodes[end]["pos"]
        ends = np.array([p, q], dtype=float)
        if shapely.LineString(ends).covered_by(piece) and self._free(ends[None]).all():
            points = ends
        else:
            points = _through_triangles(piece, ends)
            if points is None:
                return
            points = self._pulled(piece, points)
        key = tuple(self.graph.nodes[start]["cell"])
        nodes = [start] + [self._node(xy, key) for xy in points[1:-1].tolist()] + [end]
        hops = np.stack([points[:-1], points[1:]], axis=1)
        if not self._free(hops).all():
            return  # the triangulation's path touches a pinch point: no join here
        for u, v in zip(nodes[:-1], nodes[1:], strict=True):
            if u != v and not self.graph.has_edge(u, v):
                self.graph.add_edge(u, v)
            self.joined.union(u, v)

    def _free(self, segments: np.ndarray) -> np.ndarray:
        """The exact motion test on (k, 2, 2) segments."""
        return segments_in_free_space(self.plan, segments[:, 0], segments[:, 1])

    def _pulled(self, piece: BaseGeometry, points: np.ndarray) -> np.ndarray:
        """The path through ``points`` with every stretch replaced by one straight segment
        where that stays inside the piece and passes the exact motion test (greedy, from the
        start: the farthest point in reach next)."""
        kept = [0]
        while kept[-1] < len(points) - 1:
            i = kept[-1]
            reach = np.arange(len(points) - 1, i + 1, -1)  # farthest first
            lines = shapely.linestrings(np.stack([np.broadcast_to(points[i], (len(reach), 2)),
                                                  points[reach]], axis=1))
            inside = reach[shapely.covered_by(lines, piece)]
            nxt = i + 1
            for j in inside[:8]:  # the exact test on the few farthest candidates only
                if self._free(np.array([[points[i], points[j]]])).all():
                    nxt = int(j)
                    break
            kept.append(nxt)
        return points[kept]


def _cut_by_cells(part: BaseGeometry, boxes: list[BaseGeometry], cell: float) -> np.ndarray:
    """``shapely.intersection(part, boxes)``: on a precision grid, each box cut from the part
    with only the holes whose envelopes come within a cell side (and four grid steps) of it.

    Exact: when its first operand lies on a grid, GEOS overlays by snap rounding on that grid
    straight away, after clipping each ring to the two envelopes' overlap grown by three grid
    steps; a ring whose envelope misses that window is dropped unread, and the points it
    locates there are outside every dropped hole, so both overlays see the same edges, vertex
    for vertex, and give the same polygon. The part's costs an index of all its vertices,
    built anew for every box (a furnished floor has hundreds of holes); the cut-down part's
    does not. The cut-down parts are built a batch of boxes at a time (at most
    :data:`STAND_IN_COORDINATES` coordinates held at once). Without a grid GEOS may fall back to
    snap rounding at a scale read from every coordinate, so the part is cut whole."""
    grid = float(shapely.get_precision(part))
    count = int(shapely.get_num_interior_rings(part))
    if not boxes or grid <= 0 or count == 0:
        return shapely.intersection(part, boxes)
    holes = shapely.get_interior_ring(part, np.arange(count))
    reach = cell + 4 * grid
    window = shapely.bounds(boxes) + np.array([-reach, -reach, reach, reach])
    cells, near = shapely.STRtree(holes).query(shapely.box(*window.T))
    order = np.lexsort((near, cells))  # each box's holes in the part's order
    cells, near = cells[order], near[order]
    sizes = shapely.get_num_coordinates(part.exterior) + np.bincount(
        cells, shapely.get_num_coordinates(holes)[near], minlength=len(boxes)).astype(np.int64)
    batch = np.cumsum(sizes) // STAND_IN_COORDINATES  # consecutive boxes, one batch each
    cells_batch = batch[cells]
    boxes = np.asarray(boxes, dtype=object)
    out = np.empty(len(boxes), dtype=object)
    for b in np.unique(batch):
        own = np.flatnonzero(batch == b)
        mine = cells_batch == b
        rings = np.concatenate([np.full(len(own), part.exterior, dtype=object),
                                holes[near[mine]]])
        index = np.concatenate([own, cells[mine]])
        order = np.argsort(index, kind="stable")  # per box: the shell, then its holes
        stand_ins = shapely.polygons(rings[order], indices=index[order] - own[0])
        out[own] = shapely.intersection(
            shapely.set_precision(stand_ins, grid, mode="pointwise"), boxes[own])
    return out


#: Most coordinates :func:`_cut_by_cells` holds in its cut-down parts at once.
STAND_IN_COORDINATES = 1_000_000


def _through_triangles(piece: BaseGeometry, ends: np.ndarray) -> np.ndarray | None:
    """A path from ends[0] to ends[1] inside ``piece`` through the midpoints of the inner
    edges of its constrained Delaunay triangulation, along the fewest triangles; every stretch
    lies inside one triangle and off the piece's boundary (None: no triangle holds an end)."""
    triangles = shapely.get_parts(shapely.constrained_delaunay_triangles(piece))
    corners = shapely.get_coordinates(triangles).reshape(-1, 4, 2)[:, :3]
    holds = [np.nonzero(shapely.intersects_xy(triangles, x, y))[0] for x, y in ends]
    if not all(len(h) for h in holds):
        return None
    dual = nx.Graph()
    midpoint: dict[tuple[int, int], tuple[float, float]] = {}
    owner: dict[tuple[tuple[float, float], tuple[float, float]], int] = {}
    for t, tri in enumerate(corners.tolist()):
        for k in range(3):
            edge = tuple(sorted((tuple(tri[k]), tuple(tri[(k + 1) % 3]))))
            if edge in owner:
                u = owner[edge]
                dual.add_edge(u, t)
                midpoint[(u, t)] = midpoint[(t, u)] = (
                    (edge[0][0] + edge[1][0]) / 2, (edge[0][1] + edge[1][1]) / 2)
            else:
                owner[edge] = t
    dual.add_nodes_from(range(len(corners)))
    try:
        route = nx.shortest_path(dual, int(holds[0][0]), int(holds[1][0]))
    except nx.NetworkXNoPath:
        return None
    inner = [midpoint[(u, v)] for u, v in zip(route[:-1], route[1:], strict=True)]
    return np.array([ends[0], *inner, ends[1]], dtype=float)


def _chain_to_source(i: int, parent: list) -> list[int]:
    """Piece i, its parent, ... up to the piece holding a node that labelled it."""
    chain = [i]
    while parent[chain[-1]] is not None:
        chain.append(parent[chain[-1]])
    return chain
