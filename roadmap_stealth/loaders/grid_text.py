"""ASCII grid maps and boolean arrays -> :class:`FloorPlan`.

Conventions (docs/semantics.md): ``#`` or ``X`` is a blocked cell, every other character is
free; the top line is north. Cell (row r from the top, column c) is the square
``[c, c+1] x [H-r-1, H-r]`` (times ``cell_size``, shifted by ``origin``), so the free space is the
exact union of the free cells, with integer vertices for unit cells.
"""

from __future__ import annotations

import numpy as np

from ..errors import FloorPlanError
from ..floorplan import MAX_PLAN_VERTICES, FloorPlan, RasterMap
from .vectorise import cell_corner_count, cells_free_space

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


def plan_from_array(
    free: np.ndarray,
    cell_size: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    *,
    name: str = "",
    source: str | None = None,
    units: str = "m",
    format: str = "",
    max_cells: int = MAX_GRID_CELLS,
    notes: tuple[str, ...] = (),
    raster: RasterMap | None = None,
) -> FloorPlan:
    """A grid plan from a boolean array (row 0 = north/top, True = free); ``format`` names
    the file format it came from ("" for an array built in memory).

    ``raster`` (occupancy maps) is kept on the plan; a non-zero ``raster.yaw`` rotates the
    cells about the grid's lower-left corner, and such a plan has no axis-aligned ``grid``.
    """
    grid = np.asarray(free)
    if grid.ndim != 2 or grid.size == 0:
        raise FloorPlanError(f"a grid must be a non-empty 2-D array, got shape {grid.shape}",
                             source)
    if grid.dtype != bool:
        if not np.isin(grid, (0, 1)).all():
            raise FloorPlanError("a grid array must hold booleans (or 0/1)", source)
        grid = grid.astype(bool)
    if grid.size > max_cells:
        raise FloorPlanError(
            f"grid of {grid.shape[0]} x {grid.shape[1]} cells exceeds the limit of "
            f"{max_cells} cells",
            source,
        )
    cell_size = float(cell_size)
    ox, oy = (float(v) for v in origin)
    if not (np.isfinite(cell_size) and cell_size > 0):
        raise FloorPlanError(f"cell_size must be a positive number, got {cell_size}", source)
    if not (np.isfinite(ox) and np.isfinite(oy)):
        raise FloorPlanError(f"origin must be finite, got {origin}", source)
    corners = cell_corner_count(grid)
    if corners > MAX_PLAN_VERTICES:
        raise FloorPlanError(
            f"the grid's free space would have {corners} corners, more than the plan limit of "
            f"{MAX_PLAN_VERTICES} vertices",
            source,
        )
    grid = grid.copy()
    grid.flags.writeable = False
    try:
        space = cells_free_space(grid, cell_size, (ox, oy), raster.yaw if raster else 0.0)
    except FloorPlanError as exc:
        raise FloorPlanError(exc.message, source) from None
    turned = raster is not None and raster.yaw != 0.0
    return FloorPlan(
        free=space, units=units, name=name, source=source, grid=None if turned else grid,
        cell_size=cell_size, origin=(ox, oy), format=format, notes=notes, raster=raster,
    )


def plan_from_ascii(text: str, source: str | None = None, *, name: str = "") -> FloorPlan:
    """A grid plan from ASCII text (``#``/``X`` blocked, anything else free, top line north)."""
    return plan_from_array(parse_ascii_grid(text, source), name=name, source=source,
                           format="ascii")
