"""The 4-neighbour grid roadmap: the paper's discretisation, for any floor plan.

A grid plan (from an ASCII file, a MovingAI map, an occupancy map or an array) gets one node per
free cell, at the cell's centre, joined to its free north/south/east/west neighbours -- unless it
has more free cells than a default grid holds (:data:`DEFAULT_GRID_NODES`; the game itself takes
more, but builds and searches on such graphs take minutes): then, like any other plan, it is
rasterised at about 1/40 of its longer side, rounded to a whole number of its own cells (and
coarser still if needed to stay within that size), with a :class:`RoadmapWarning` saying which
cell was chosen; asking for the plan's own cell size gives its own grid whatever its size.
Any other plan is rasterised: square cells of side ``cell`` (default: 1/40 of the plan's longer
side) laid from the plan's north-west corner
(``minx``, ``maxy``); a cell centre in the closed free space becomes a node, and two 4-adjacent
nodes are joined when the segment between them lies in the closed free space without slipping
through a pinch point (the exact predicate of :func:`roadmap_stealth.visibility.sees`).
Nodes are numbered 0..n-1 row-major from the top, so the same plan always gives the same graph.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from ..errors import GraphError
from ..floorplan import FloorPlan
from .checks import points_in_free_space, segments_in_free_space, warn
from .pieces import join_pieces

#: Rasterising a plan at the default cell gives about this many cells along the longer side.
DEFAULT_CELLS_ALONG_LONGER_SIDE = 40

#: Most raster cells a grid may have; a finer ``cell`` is refused instead of exhausting memory.
MAX_RASTER_CELLS = 4_000_000


def default_cell(plan: FloorPlan) -> float:
    """1/40 of the longer side of the plan's bounding box."""
    minx, miny, maxx, maxy = plan.bounds
    return max(maxx - minx, maxy - miny) / DEFAULT_CELLS_ALONG_LONGER_SIDE


#: Most nodes the *default* grid graph of a grid plan has. The game accepts up to
#: ``game.build.MAX_GAME_NODES`` (20,000), but building and solving on a 15,000-node grid took
#: minutes and several GB (a 272 x 232 MovingAI map), while ~1,000 nodes take well under a
#: minute; a plan with more free cells gets a coarser default grid, and its own grid on request.
DEFAULT_GRID_NODES = 2_000


def _coarse_grid(plan: FloorPlan) -> nx.Graph:
    """Default grid graph of a big grid plan: whole multiples of its own cell."""
    limit = DEFAULT_GRID_NODES
    s = plan.cell_size
    free_cells = int(np.count_nonzero(plan.grid))
    factor = max(2, round(default_cell(plan) / s), math.ceil(math.sqrt(free_cells / limit)))
    while True:
        graph = _raster_graph(plan, factor * s)
        if graph.number_of_nodes() <= limit:
            break
        factor = math.ceil(factor * 1.25)
    warn(f"the plan's own grid has {free_cells:,} free cells, more than a default grid's "
         f"{limit:,} nodes; grid cells of {factor} x {factor} plan cells ({factor * s:g} "
         f"{plan.units}) used instead: {graph.number_of_nodes():,} nodes (ask for cell "
         f"{s:g} for the plan's own grid)")
    return graph


def _assemble(free: np.ndarray, centres: np.ndarray, joined: dict[str, np.ndarray],
              cell: float) -> nx.Graph:
    """Graph from a (rows, cols) node mask, centre coordinates and east/south edge masks."""
    ids = np.full(free.shape, -1, dtype=np.int64)
    ids[free] = np.arange(int(free.sum()))
    graph = nx.Graph(method="grid", cell_size=float(cell))
    rr, cc = np.nonzero(free)
    xy = centres[rr, cc].tolist()
    graph.add_nodes_from(
        (i, {"pos": (x, y), "cell": (r, c)})
        for i, (x, y), r, c in zip(ids[rr, cc].tolist(), xy, rr.tolist(), cc.tolist(), strict=True)
    )
    east, south = joined["east"], joined["south"]
    er, ec = np.nonzero(east)
    sr, sc = np.nonzero(south)
    graph.add_edges_from(zip(ids[er, ec].tolist(), ids[er, ec + 1].tolist(), strict=True))
    graph.add_edges_from(zip(ids[sr, sc].tolist(), ids[sr + 1, sc].tolist(), strict=True))
    return graph


def _own_grid_graph(plan: FloorPlan) -> nx.Graph:
    grid = np.asarray(plan.grid, dtype=bool)
    rows, cols = grid.shape
    s = plan.cell_size
    ox, oy = plan.origin
    xs = ox + (np.arange(cols) + 0.5) * s
    ys = oy + (rows - np.arange(rows) - 0.5) * s
    centres = np.stack(np.meshgrid(xs, ys), axis=-1)
    joined = {"east": grid[:, :-1] & grid[:, 1:], "south": grid[:-1, :] & grid[1:, :]}
    return _assemble(grid, centres, joined, s)


def _raster_graph(plan: FloorPlan, cell: float) -> nx.Graph:
    minx, miny, maxx, maxy = plan.bounds
    width, height = (maxx - minx) / cell, (maxy - miny) / cell
    if not width * height <= MAX_RASTER_CELLS:  # also an infinite count (cell 5e-324)
        raise GraphError(
            f"grid cell {cell:g} gives about {width:.3g} x {height:.3g} cells, more than the "
            f"limit of {MAX_RASTER_CELLS}; choose a larger cell", "cell"
        )
    cols = max(1, math.ceil((maxx - minx) / cell))
    rows = max(1, math.ceil((maxy - miny) / cell))
    if rows * cols > MAX_RASTER_CELLS:
        raise GraphError(
            f"grid cell {cell:g} gives {rows} x {cols} cells, more than the limit of "
            f"{MAX_RASTER_CELLS}; choose a larger cell"
        )
    xs = minx + (np.arange(cols) + 0.5) * cell
    ys = maxy - (np.arange(rows) + 0.5) * cell
    centres = np.stack(np.meshgrid(xs, ys), axis=-1)
    free = points_in_free_space(plan, centres.reshape(-1, 2)).reshape(rows, cols)
    joined = {}
    for name, (a, b) in {
        "east": (np.s_[:, :-1], np.s_[:, 1:]),
        "south": (np.s_[:-1, :], np.s_[1:, :]),
    }.items():
        both = free[a] & free[b]
        mask = np.zeros_like(both)
        if both.any():
            mask[both] = segments_in_free_space(plan, centres[a][both], centres[b][both])
        joined[name] = mask
    return _assemble(free, centres, joined, cell)


def grid_graph(plan: FloorPlan, cell: float | None = None) -> nx.Graph:
    """4-neighbour grid graph of ``plan`` (see the module docstring).

    ``cell=None`` uses the plan's own grid when it has one, else :func:`default_cell`. Nodes carry
    ``pos=(x, y)`` and ``cell=(row, col)``; ``graph.graph`` has ``method="grid"`` and
    ``cell_size``.
    """
    if cell is not None:
        cell = float(cell)
        if not (math.isfinite(cell) and cell > 0):
            raise GraphError(f"grid cell size must be a positive number, got {cell}")
    if plan.grid is not None and cell is None and np.count_nonzero(plan.grid) > \
            DEFAULT_GRID_NODES:
        graph = join_pieces(plan, _coarse_grid(plan))
    elif plan.grid is not None and (cell is None or cell == plan.cell_size):
        graph = _own_grid_graph(plan)
    elif cell is None:
        graph = join_pieces(plan, _raster_graph(plan, default_cell(plan)))
    else:
        graph = _raster_graph(plan, cell)
    if graph.number_of_nodes() == 0:
        raise GraphError(
            f"grid of cell {graph.graph['cell_size']:g} has no cell centre in the free space; "
            "choose a smaller cell"
        )
    return graph
