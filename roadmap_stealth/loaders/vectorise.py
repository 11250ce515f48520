"""Boolean cell grids (ASCII grids, MovingAI maps, occupancy rasters) -> exact free-space polygons.

The outline is traced directly on the grid instead of unioning one square per cell, so a map of
millions of pixels vectorises in well under a second: every boundary between a free and a
blocked cell is a unit edge, edges along one grid line merge into maximal straight runs, and runs
link corner to corner into rings with the free space on their left. Shells are the rings that
turn counter-clockwise; each hole belongs to the 4-connected component of the cells on its left.

Pinch points (two free cells touching only at a corner) follow the game's rule that obstacles
touching at a corner are one solid obstacle: the point set is the closed union of the free
cells, and the rings are linked so that the result is valid (OGC): when the two free cells are
in different components the rings turn towards the free cell (two polygons meeting at a point);
when they are in the same component they turn towards the obstacle (a hole touching its shell,
or two holes touching, at the point) -- never a ring that touches itself.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..errors import FloorPlanError

# Run directions on the (row i downwards, column j rightwards) vertex lattice.
EAST, WEST, NORTH, SOUTH = 0, 1, 2, 3
_LEFT_OF = {EAST: NORTH, NORTH: WEST, WEST: SOUTH, SOUTH: EAST}
_RIGHT_OF = {v: k for k, v in _LEFT_OF.items()}


def cell_corner_count(free: np.ndarray) -> int:
    """Vertices the free space's outline will have: grid points where the 2 x 2 cells around
    them hold one or three free cells (a corner), or two diagonal ones (a pinch, counted twice).

    Cheap (one pass of array arithmetic), so a grid too intricate for the plan's vertex limit is
    refused before its outline is built.
    """
    pad = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=np.int8)
    pad[1:-1, 1:-1] = free
    a, b, c, d = pad[:-1, :-1], pad[:-1, 1:], pad[1:, :-1], pad[1:, 1:]
    count = a + b + c + d
    diagonal = (count == 2) & (a == d)
    return int(np.count_nonzero((count == 1) | (count == 3)) + 2 * np.count_nonzero(diagonal))


def _runs(step: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of equal non-zero values along the rows of ``step``: (line, first, last,
    value) arrays, with first/last the indices of the run's first and last unit edge."""
    nonzero = step != 0
    before = np.zeros_like(nonzero)
    before[:, 1:] = step[:, 1:] == step[:, :-1]
    after = np.zeros_like(nonzero)
    after[:, :-1] = step[:, :-1] == step[:, 1:]
    line, first = np.nonzero(nonzero & ~before)
    _, last = np.nonzero(nonzero & ~after)
    return line, first, last, step[line, first]


def _boundary_runs(free: np.ndarray):
    """Every maximal straight boundary run as (tail vertex, head vertex, direction, cell on its
    left), vertices as (i, j) on the (rows + 1) x (cols + 1) lattice."""
    rows, cols = free.shape
    f = free.astype(np.int8)
    padded_rows = np.zeros((rows + 2, cols), dtype=np.int8)
    padded_rows[1:-1] = f
    # horizontal line i: +1 = free cell below (run heads west), -1 = free above (heads east)
    i, first, last, value = _runs(padded_rows[1:] - padded_rows[:-1])
    west = value > 0
    h_tail = np.stack([i, np.where(west, last + 1, first)], axis=1)
    h_head = np.stack([i, np.where(west, first, last + 1)], axis=1)
    h_dir = np.where(west, WEST, EAST)
    h_cell = np.stack([np.where(west, i, i - 1), first], axis=1)
    padded_cols = np.zeros((cols + 2, rows), dtype=np.int8)
    padded_cols[1:-1] = f.T
    # vertical line j: +1 = free cell to the east (run heads south), -1 = to the west (north)
    j, first, last, value = _runs(padded_cols[1:] - padded_cols[:-1])
    south = value > 0
    v_tail = np.stack([np.where(south, first, last + 1), j], axis=1)
    v_head = np.stack([np.where(south, last + 1, first), j], axis=1)
    v_dir = np.where(south, SOUTH, NORTH)
    v_cell = np.stack([first, np.where(south, j, j - 1)], axis=1)
    return (np.concatenate([h_tail, v_tail]), np.concatenate([h_head, v_head]),
            np.concatenate([h_dir, v_dir]), np.concatenate([h_cell, v_cell]))


def _successors(free: np.ndarray, labels: np.ndarray, tail, head, direction) -> np.ndarray:
    """For each run, the run that continues its ring at its head vertex."""
    width = free.shape[1] + 1
    keys = (tail[:, 0] * width + tail[:, 1]) * 4 + direction
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    head_id = head[:, 0] * width + head[:, 1]
    left = np.vectorize(_LEFT_OF.get, otypes=[np.int64])(direction) if len(direction) else \
        direction
    right = np.vectorize(_RIGHT_OF.get, otypes=[np.int64])(direction) if len(direction) else \
        direction
    # a pinch whose two free cells are one component turns right (around the obstacle)
    pf, pl = np.pad(free, 1), np.pad(labels, 1)
    i, j = head[:, 0], head[:, 1]  # vertex (i, j): cells (i-1, j-1) .. (i, j) = padded (i, j) ..
    nw, ne, sw, se = pf[i, j], pf[i, j + 1], pf[i + 1, j], pf[i + 1, j + 1]
    pinch = (nw == se) & (ne == sw) & (nw != ne)
    lab_a = np.where(nw, pl[i, j], pl[i, j + 1])
    lab_b = np.where(nw, pl[i + 1, j + 1], pl[i + 1, j])
    wanted = np.where(pinch & (lab_a == lab_b), right, left)
    found = _lookup(sorted_keys, head_id * 4 + wanted)
    other = np.where(found < 0, _lookup(sorted_keys, head_id * 4 + np.where(
        wanted == left, right, left)), found)
    if (other < 0).any():  # pragma: no cover - every head is some run's tail by construction
        raise FloorPlanError("internal error: an outline run has no successor")
    return order[other]


def _lookup(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Position of each key in ``sorted_keys`` or -1."""
    pos = np.searchsorted(sorted_keys, keys)
    pos = np.minimum(pos, len(sorted_keys) - 1)
    return np.where(sorted_keys[pos] == keys, pos, -1)


def _rings(successor: np.ndarray) -> list[np.ndarray]:
    """The cycles of the permutation ``successor``, each as an array of run indices."""
    nxt = successor.tolist()
    seen = bytearray(len(nxt))
    rings = []
    for start in range(len(nxt)):
        if seen[start]:
            continue
        ring = []
        k = start
        while not seen[k]:
            seen[k] = 1
            ring.append(k)
            k = nxt[k]
        rings.append(np.asarray(ring, dtype=np.int64))
    return rings


def label_components(free: np.ndarray) -> np.ndarray:
    """The 4-connected components of the True cells of ``free``: an int array, 0 on False
    cells, components numbered 1, 2, ... in the raster order of their first cell (as
    ``scipy.ndimage.label`` numbers them, without importing scipy on every grid's path).

    The cells' horizontal runs are joined where runs of consecutive rows share a column, and
    the joined runs are merged by union-find: work in the number of runs, not of cells."""
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    labels = np.zeros((rows, cols), dtype=np.int32)
    if not free.any():
        return labels
    step = np.zeros((rows, cols + 2), dtype=np.int8)
    step[:, 1:-1] = free
    edges = np.diff(step, axis=1)  # +1 where a run starts, -1 one past where it ends
    run_row, start = np.nonzero(edges == 1)
    end = np.nonzero(edges == -1)[1] - 1  # the same row-major order: one end per start
    width = cols + 1
    start_key, end_key = run_row * width + start, run_row * width + end
    # runs of row r - 1 overlapping run k of row r: a contiguous range of the sorted runs
    below = run_row > 0
    lo = np.searchsorted(end_key, (run_row - 1) * width + start, side="left")
    hi = np.searchsorted(start_key, (run_row - 1) * width + end, side="right")
    count = np.where(below, np.maximum(hi - lo, 0), 0)
    upper_run = np.repeat(np.arange(len(start)), count)
    offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    lower_run = np.repeat(lo, count) + offsets
    parent = list(range(len(start)))
    for a, b in zip(upper_run.tolist(), lower_run.tolist(), strict=True):
        while parent[a] != a:  # find with path halving
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:  # the earlier run is the root: roots stay first in raster order
            parent[max(a, b)] = min(a, b)
    roots = np.array([_root(parent, k) for k in range(len(parent))], dtype=np.int64)
    first = roots == np.arange(len(roots))  # a component's root is its first run
    number = np.cumsum(first, dtype=np.int32)
    run_labels = number[roots]
    labels[free] = np.repeat(run_labels, end - start + 1)  # row-major, as the runs are
    return labels


def _root(parent: list[int], k: int) -> int:
    while parent[k] != k:
        k = parent[k]
    return k


def cells_free_space(
    free: np.ndarray,
    cell_size: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    yaw: float = 0.0,
) -> Polygon | MultiPolygon:
    """Exact closed union of the free cells of ``free`` (row 0 = top) as a valid (Multi)Polygon.

    Cell (r, c) is the square [c, c+1] x [rows-r-1, rows-r] scaled by ``cell_size``, rotated by
    ``yaw`` radians about the grid's lower-left corner and moved there to ``origin``. Every
    vertex is a corner of the outline (straight runs are merged), so nothing is simplified.
    """
    free = np.asarray(free, dtype=bool)
    if not free.any():
        raise FloorPlanError("the grid has no free cell")
    rows = free.shape[0]
    labels = label_components(free)
    tail, head, direction, cell = _boundary_runs(free)
    successor = _successors(free, labels, tail, head, direction)
    # vertex (i, j) -> local x = j * s, y = (rows - i) * s, then rotate and shift
    lx = tail[:, 1] * float(cell_size)
    ly = (rows - tail[:, 0]) * float(cell_size)
    if yaw:
        c, s = math.cos(yaw), math.sin(yaw)
        x, y = origin[0] + c * lx - s * ly, origin[1] + s * lx + c * ly
    else:
        x, y = origin[0] + lx, origin[1] + ly
    xy = np.stack([x, y], axis=1)
    shells: dict[int, np.ndarray] = {}
    holes: dict[int, list[np.ndarray]] = {}
    for ring in _rings(successor):
        coords = xy[ring]
        label = int(labels[cell[ring[0], 0], cell[ring[0], 1]])
        # the lattice's own orientation decides (exact integers, immune to rotation)
        ti, tj = tail[ring, 0], tail[ring, 1]
        twice_area = int(np.dot(tj, np.roll(ti, -1)) - np.dot(ti, np.roll(tj, -1)))
        if twice_area < 0:  # counter-clockwise in (x, y) = clockwise in (j, i downwards)
            shells[label] = coords
        else:
            holes.setdefault(label, []).append(coords)
    parts = [Polygon(shells[k], holes.get(k, [])) for k in sorted(shells)]
    merged = parts[0] if len(parts) == 1 else MultiPolygon(parts)
    return shapely.normalize(merged)  # type: ignore[return-value]


def simplify_plan(plan, tolerance: float):
    """``plan`` with its free space simplified (Douglas-Peucker, topology kept) to within
    ``tolerance`` plan units, and a note saying how much area and how many vertices changed.

    Pixel-exact outlines of occupancy maps carry a vertex at every step of a diagonal wall; a
    user who wants fewer vertices trades them for a stated area change. The simplified space no
    longer follows the cells, so the plan's own grid is dropped (grid graphs rasterise it).
    """
    try:
        tolerance = float(tolerance)
    except (TypeError, ValueError):
        raise FloorPlanError(f"simplify tolerance must be a number, got {tolerance!r}",
                             plan.source) from None
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise FloorPlanError(f"simplify tolerance must be a positive number, got {tolerance}",
                             plan.source)

    def simplified(space):
        out = shapely.simplify(space, tolerance, preserve_topology=True)
        if not out.is_valid:
            out = shapely.make_valid(out)
        parts = [g for g in getattr(out, "geoms", [out]) if isinstance(g, Polygon | MultiPolygon)]
        out = shapely.union_all(parts) if parts else Polygon()
        if out.is_empty or out.area <= 0:
            raise FloorPlanError(f"simplifying with tolerance {tolerance:g} leaves no free space",
                                 plan.source)
        return out

    before, vertices_before = plan.area, int(shapely.get_num_coordinates(plan.free))
    free = simplified(plan.free)
    sight = None if plan.sight is None else shapely.union_all([simplified(plan.sight), free])
    after, vertices_after = float(free.area), int(shapely.get_num_coordinates(free))
    note = (f"simplified with tolerance {tolerance:g} {plan.units}: free area {before:.6f} -> "
            f"{after:.6f} {plan.units}^2 ({(after - before) / before:+.4%}), vertices "
            f"{vertices_before:,} -> {vertices_after:,}"
            + ("; the plan's own grid no longer applies" if plan.grid is not None else ""))
    return replace(plan, free=free, sight=sight, grid=None, notes=(*plan.notes, note))
