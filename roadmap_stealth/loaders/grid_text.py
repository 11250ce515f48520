"""ASCII grid maps and boolean arrays -> :class:`FloorPlan`.

Conventions (docs/semantics.md): ``#`` or ``X`` is a blocked cell, every other character is
free; the top line is north. Cell (row r from the top, column c) is the square
``[c, c+1] x [H-r-1, H-r]`` (times ``cell_size``, shifted by ``origin``), so the free space is the
exact union of the free cells, with integer vertices for unit cells.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from ..errors import FloorPlanError
from ..floorplan import MAX_PLAN_VERTICES, FloorPlan

#: Characters that mark a blocked cell.
BLOCKED_CHARS = frozenset("#X")

#: Largest grid accepted (rows x columns); bigger grids are refused before any allocation.
MAX_GRID_CELLS = 1_000_000


def parse_ascii_grid(text: str, source: str | None = None) -> np.ndarray:
    """Parse ASCII grid text into a boolean array (row 0 = top line, True = free).

    A trailing newline (and Windows line ends) are fine; an empty text, lines of unequal length
    and grids above :data:`MAX_GRID_CELLS` raise :class:`FloorPlanError`.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = text.split("\n")
    if lines and lines[-1] in ("", "\r"):
        lines.pop()
    lines = [line[:-1] if line.endswith("\r") else line for line in lines]
    if not lines or not lines[0]:
        raise FloorPlanError("empty grid: the first line has no cells", source)
    width = len(lines[0])
    if len(lines) * width > MAX_GRID_CELLS:
        raise FloorPlanError(
            f"grid of {len(lines)} x {width} cells exceeds the limit of {MAX_GRID_CELLS} cells",
            source,
        )
    for number, line in enumerate(lines, start=1):
        if len(line) != width:
            raise FloorPlanError(
                f"ragged grid: line {number} has {len(line)} characters, line 1 has {width} "
                "(every line must be equally long; spaces count as free cells)",
                source,
            )
    codes = np.frombuffer("".join(lines).encode("utf-32-le"), dtype="<u4")
    codes = codes.reshape(len(lines), width)
    blocked = np.isin(codes, [ord(ch) for ch in BLOCKED_CHARS])
    return ~blocked


def grid_corner_count(free: np.ndarray) -> int:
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


def grid_free_space(
    free: np.ndarray, cell_size: float = 1.0, origin: tuple[float, float] = (0.0, 0.0)
) -> Polygon | MultiPolygon:
    """Exact union of the free cells of ``free`` as a (Multi)Polygon.

    The cells form an exact coverage (every corner coordinate comes from one shared array, so
    neighbouring cells share their edges bit for bit), which GEOS's coverage union dissolves
    much faster than a general overlay; vertices in the middle of straight walls are dropped.
    """
    rows, cols = free.shape
    if not free.any():
        raise FloorPlanError("the grid has no free cell")
    xs = origin[0] + np.arange(cols + 1) * cell_size
    ys = origin[1] + (rows - np.arange(rows + 1)) * cell_size  # ys[r] = top edge of row r
    rr, cc = np.nonzero(free)
    cells = shapely.box(xs[cc], ys[rr + 1], xs[cc + 1], ys[rr])
    merged = shapely.coverage_union_all(cells)
    if not isinstance(merged, Polygon | MultiPolygon) or not merged.is_valid:
        merged = shapely.union_all(cells)  # pragma: no cover - GEOS fallback, never seen
    return _drop_straight_vertices(merged)


def _drop_straight_vertices(geom: Polygon | MultiPolygon) -> Polygon | MultiPolygon:
    """Remove ring vertices in the middle of a straight axis-parallel run.

    Exact: grid corners come from shared coordinate arrays, so "straight" is equality of x (or y)
    of three consecutive vertices; the point set does not change, only the vertex count.
    """

    def ring(coords: np.ndarray) -> np.ndarray:
        pts = coords[:-1]
        prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
        straight = ((prev[:, 0] == pts[:, 0]) & (pts[:, 0] == nxt[:, 0])) | (
            (prev[:, 1] == pts[:, 1]) & (pts[:, 1] == nxt[:, 1])
        )
        kept = pts[~straight]
        return np.vstack([kept, kept[:1]])

    parts = list(geom.geoms) if isinstance(geom, MultiPolygon) else [geom]
    rebuilt = [
        Polygon(ring(np.asarray(p.exterior.coords)),
                [ring(np.asarray(h.coords)) for h in p.interiors])
        for p in parts
    ]
    merged = rebuilt[0] if len(rebuilt) == 1 else MultiPolygon(rebuilt)
    return shapely.normalize(merged)  # type: ignore[return-value]


def plan_from_array(
    free: np.ndarray,
    cell_size: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    *,
    name: str = "",
    source: str | None = None,
    units: str = "m",
    format: str = "",
) -> FloorPlan:
    """A grid plan from a boolean array (row 0 = north/top, True = free); ``format`` names
    the file format it came from ("" for an array built in memory)."""
    grid = np.asarray(free)
    if grid.ndim != 2 or grid.size == 0:
        raise FloorPlanError(f"a grid must be a non-empty 2-D array, got shape {grid.shape}",
                             source)
    if grid.dtype != bool:
        if not np.isin(grid, (0, 1)).all():
            raise FloorPlanError("a grid array must hold booleans (or 0/1)", source)
        grid = grid.astype(bool)
    if grid.size > MAX_GRID_CELLS:
        raise FloorPlanError(
            f"grid of {grid.shape[0]} x {grid.shape[1]} cells exceeds the limit of "
            f"{MAX_GRID_CELLS} cells",
            source,
        )
    cell_size = float(cell_size)
    ox, oy = (float(v) for v in origin)
    if not (np.isfinite(cell_size) and cell_size > 0):
        raise FloorPlanError(f"cell_size must be a positive number, got {cell_size}", source)
    if not (np.isfinite(ox) and np.isfinite(oy)):
        raise FloorPlanError(f"origin must be finite, got {origin}", source)
    corners = grid_corner_count(grid)
    if corners > MAX_PLAN_VERTICES:
        raise FloorPlanError(
            f"the grid's free space would have {corners} corners, more than the plan limit of "
            f"{MAX_PLAN_VERTICES} vertices",
            source,
        )
    grid = grid.copy()
    grid.flags.writeable = False
    try:
        space = grid_free_space(grid, cell_size, (ox, oy))
    except FloorPlanError as exc:
        raise FloorPlanError(exc.message, source) from None
    return FloorPlan(
        free=space, units=units, name=name, source=source, grid=grid, cell_size=cell_size,
        origin=(ox, oy), format=format,
    )


def plan_from_ascii(text: str, source: str | None = None, *, name: str = "") -> FloorPlan:
    """A grid plan from ASCII text (``#``/``X`` blocked, anything else free, top line north)."""
    return plan_from_array(parse_ascii_grid(text, source), name=name, source=source,
                           format="ascii")
