"""MovingAI benchmark grids (``.map`` files whose first line is ``type ...``) -> FloorPlan.

The format of the grid-planning benchmarks (Sturtevant 2012): ``type octile``, ``height H``,
``width W``, ``map``, then H rows of W characters. ``.`` ``G`` ``S`` are passable; ``@`` ``O``
(out of bounds), ``T`` (trees) and ``W`` (water: a ground robot cannot cross it, and in the
benchmarks it is impassable for a walking agent) are blocked. Cells follow the ASCII convention:
row 0 is the top, cell (r, c) is [c, c+1] x [H-r-1, H-r], in cell units.
"""

from __future__ import annotations

import numpy as np

from ..errors import FloorPlanError
from ..floorplan import FloorPlan
from .grid_text import plan_from_array

PASSABLE = frozenset(".GS")
BLOCKED = frozenset("@OTW")

#: Largest MovingAI grid accepted (the benchmark's largest maps are about 1,000 x 1,000 cells,
#: the StarCraft and street maps; beyond this the file is refused before any allocation).
MAX_MOVINGAI_CELLS = 16_000_000


def is_movingai(text: str) -> bool:
    """A ``.map`` text is a MovingAI map when its first line starts with ``type``."""
    first = text.lstrip("\ufeff").split("\n", 1)[0].strip()
    return first == "type" or first.startswith(("type ", "type\t"))


def _header_value(line: str, key: str, number: int, source: str | None) -> int:
    parts = line.split()
    if len(parts) != 2 or parts[0] != key:
        raise FloorPlanError(
            f"MovingAI header line {number} should be '{key} N', got {line.strip()[:40]!r}", source)
    try:
        value = int(parts[1])
    except ValueError:
        raise FloorPlanError(
            f"MovingAI header line {number}: {key} {parts[1][:20]!r} is not a whole number",
            source) from None
    if value < 1:
        raise FloorPlanError(f"MovingAI header line {number}: {key} must be >= 1, got {value}",
                             source)
    return value


def parse_movingai(text: str, source: str | None = None) -> np.ndarray:
    """The free-cell array (row 0 = top) of a MovingAI map; any disagreement between the header
    and the rows, or an unknown character, raises :class:`FloorPlanError` naming the line."""
    lines = text.lstrip("\ufeff").replace("\r\n", "\n").split("\n")
    if len(lines) < 4:
        raise FloorPlanError("MovingAI header is incomplete: expected type, height, width, map",
                             source)
    if lines[0].split()[:1] != ["type"] or len(lines[0].split()) != 2:
        raise FloorPlanError(f"MovingAI header line 1 should be 'type NAME', got "
                             f"{lines[0].strip()[:40]!r}", source)
    height = _header_value(lines[1], "height", 2, source)
    width = _header_value(lines[2], "width", 3, source)
    if lines[3].strip() != "map":
        raise FloorPlanError(f"MovingAI header line 4 should be 'map', got "
                             f"{lines[3].strip()[:40]!r}", source)
    if height * width > MAX_MOVINGAI_CELLS:
        raise FloorPlanError(f"MovingAI map of {height} x {width} cells exceeds the limit of "
                             f"{MAX_MOVINGAI_CELLS:,} cells", source)
    rows = lines[4:]
    while rows and rows[-1].strip() == "":
        rows.pop()
    if len(rows) != height:
        raise FloorPlanError(f"the header says height {height} but the map has {len(rows)} rows "
                             f"(lines 5 to {4 + len(rows)})", source)
    for number, row in enumerate(rows, start=5):
        if len(row) != width:
            raise FloorPlanError(f"line {number} has {len(row)} cells, the header says width "
                                 f"{width}", source)
    codes = np.frombuffer("".join(rows).encode("utf-32-le"), dtype="<u4").reshape(height, width)
    passable = np.isin(codes, [ord(ch) for ch in PASSABLE])
    known = passable | np.isin(codes, [ord(ch) for ch in BLOCKED])
    if not known.all():
        r, c = (int(v) for v in np.argwhere(~known)[0])
        raise FloorPlanError(
            f"line {r + 5}, column {c + 1}: unknown MovingAI cell {chr(codes[r, c])!r} "
            "(passable: . G S; blocked: @ O T W)", source)
    return passable


def plan_from_movingai(text: str, source: str | None = None, *, name: str = "") -> FloorPlan:
    """A grid plan (cell units) from MovingAI ``.map`` text."""
    free = parse_movingai(text, source)
    if not free.any():
        raise FloorPlanError("the MovingAI map has no passable cell", source)
    return plan_from_array(free, name=name, source=source, units="cell", format="movingai",
                           max_cells=MAX_MOVINGAI_CELLS)
