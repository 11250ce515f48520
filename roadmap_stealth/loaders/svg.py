"""SVG floor plans -> :class:`FloorPlan`.

Safety first: the bytes are parsed with ``defusedxml`` (no DTDs, no entities, no external
references) and only the vetted tree, re-serialised, is handed to ``svgelements``, which resolves
shapes, ``<use>``, transforms and units.

Conventions (markings, CubiCasa5k and unmarked drawings: :mod:`.svg_roles`):

* A shape is *boundary* (floor, unioned) or an *obstacle* (subtracted), or blocks motion only
  (window, glass, railing) or opens walls (door), by the nearest marking of it, an enclosing
  ``<g>`` or the ``<use>`` that draws it: ``data-role``, else whole ``id``/``class`` tokens.
* An unmarked shape is an obstacle when it is filled (SVG's default fill is black) and is
  ignored when it has ``fill="none"`` (strokes, dimension lines, labels): drawing a filled shape
  inside a plan means "solid here". Its stroke is ignored, unless nothing marks a boundary:
  then unmarked strokes are walls and the floor is the region the walls enclose.
* A marked obstacle is what it paints: its fill (unless ``fill="none"``) plus its stroke, so a
  ``<line class="wall" stroke-width="0.2"/>`` is a wall 0.2 units thick (caps and joins follow
  ``stroke-linecap``/``stroke-linejoin``/``stroke-miterlimit``; the width is the transformed
  one, exact for uniform scales). A marked obstacle that paints nothing gives its fill region.
  A boundary is always its fill region: its stroke neither grows nor shrinks the free space.
* Every shape's fill region is used, honouring ``fill-rule`` (nonzero or evenodd); open paths and
  polylines are closed for filling as SVG does. Curves (arcs, Béziers, circles, ellipses) are
  flattened so no point strays more than :data:`FLATTEN_TOLERANCE` plan units from the curve.
* Axes: with ``viewBox="x0 y0 w h"``, plan ``x = s*(x - x0)`` and ``y = s*(y0 + h - y)``, so the
  viewBox's bottom-left corner is the plan origin and y points up. Without a viewBox the root's
  ``height`` H plays that part (``y = s*(H - y)``), and without either ``y = -s*y``.
* Scale ``s`` (metres per user unit): the ``scale=`` argument, else the root's ``data-scale``,
  else ``1 / data-units-per-metre``, else 1.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterator

import numpy as np
import shapely
import svgelements as se
from shapely.geometry import LinearRing, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import FloorPlanError
from ..floorplan import MAX_COORDINATE, MAX_PLAN_VERTICES, FloorPlan, repair_free_space
from .roles import assemble, enclosed_region
from .safe_xml import parse_safe_xml
from .svg_roles import ROLE_ATTR, cubicasa_scale, stamp_roles

#: An unmarked stroked shape: its stroke region and its fill region (None for open lines).
Stroke = tuple[BaseGeometry, BaseGeometry | None]

#: Largest distance (plan units) between a curve and its flattened polyline.
FLATTEN_TOLERANCE = 0.01

#: How far (metres) a CubiCasa door is widened before it cuts its wall: the annotations draw
#: doors a few millimetres thinner than the walls they sit in, which would leave a sliver of
#: wall closing the doorway.
DOOR_SLACK = 0.05

#: Most segments one curve may be cut into, whatever the tolerance asks.
MAX_SEGMENTS_PER_CURVE = 4096

#: Most elements a drawing may have once every ``<use>`` is expanded (checked before any shape
#: is built, so a ``<use>`` "billion laughs" fails at once).
MAX_SVG_ELEMENTS = 50_000

#: Deepest element nesting (``<use>`` expansion included).
MAX_SVG_DEPTH = 100

#: Most coordinate numbers in ``d``/``points`` attributes once every ``<use>`` is expanded.
MAX_SVG_NUMBERS = 2 * MAX_PLAN_VERTICES

#: Most vertices flattening and stroking may produce in total (a plan has at most
#: :data:`~roadmap_stealth.floorplan.MAX_PLAN_VERTICES`; overlaps may remove some).
MAX_SVG_VERTICES = 2 * MAX_PLAN_VERTICES

SVG_NS = "{http://www.w3.org/2000/svg}"
_XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _number(text: str | None, what: str, source: str | None) -> float | None:
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise FloorPlanError(f"{what}={text!r} is not a number", source) from None
    if not (math.isfinite(value) and value > 0):
        raise FloorPlanError(f"{what}={text!r} must be a positive number", source)
    return value


def _vet(data: bytes, source: str | None) -> ET.Element:
    root = parse_safe_xml(data, source)
    if root.tag not in (f"{SVG_NS}svg", "svg"):
        raise FloorPlanError(f"not an SVG document: the root element is <{root.tag}>", source)
    return root


def _numbers_in(elem: ET.Element) -> int:
    """Coordinate numbers in an element's geometry attributes."""
    total = 0
    for key in ("d", "points"):
        text = elem.get(key)
        if text:
            total += sum(1 for _ in _NUMBER.finditer(text.encode("ascii", "replace")))
    return total


def check_drawing_size(root: ET.Element, source: str | None = None) -> tuple[int, int, int]:
    """(elements, coordinate numbers, depth) of the drawing once every ``<use>`` is expanded.

    Computed from the vetted tree with one memoised pass (a ``<use>`` costs what it draws), so
    files that expand exponentially, nest absurdly deep or reference themselves are refused
    before svgelements sees them: :data:`MAX_SVG_ELEMENTS`, :data:`MAX_SVG_NUMBERS`,
    :data:`MAX_SVG_DEPTH`.
    """
    by_id = {e.get("id"): e for e in root.iter() if e.get("id")}
    cost: dict[int, tuple[int, int, int]] = {}
    active: set[int] = set()
    stack: list[tuple[ET.Element, bool]] = [(root, False)]
    while stack:
        elem, expanded = stack.pop()
        key = id(elem)
        if key in cost:
            continue
        deps = list(elem)
        href = (elem.get("href") or elem.get(_XLINK_HREF) or "").strip()
        if elem.tag in (f"{SVG_NS}use", "use") and href.startswith("#") and href[1:] in by_id:
            deps.append(by_id[href[1:]])
        if not expanded:
            active.add(key)
            stack.append((elem, True))
            for dep in deps:
                if id(dep) in active:
                    label = href or elem.get("id") or elem.tag.rpartition("}")[2]
                    raise FloorPlanError(f"<use> cycle: {label!r} ends up drawing itself",
                                         source)
                if id(dep) not in cost:
                    stack.append((dep, False))
            continue
        active.discard(key)
        parts = [cost[id(d)] for d in deps]
        elements = 1 + sum(p[0] for p in parts)
        numbers = _numbers_in(elem) + sum(p[1] for p in parts)
        depth = 1 + max((p[2] for p in parts), default=0)
        if elements > MAX_SVG_ELEMENTS:
            raise FloorPlanError(f"the drawing has more than {MAX_SVG_ELEMENTS} elements once "
                                 "<use> is expanded; refused before building it", source)
        if numbers > MAX_SVG_NUMBERS:
            raise FloorPlanError(f"the drawing has more than {MAX_SVG_NUMBERS} coordinate "
                                 "numbers once <use> is expanded; refused before building it",
                                 source)
        if depth > MAX_SVG_DEPTH:
            raise FloorPlanError(f"the drawing nests more than {MAX_SVG_DEPTH} levels deep "
                                 "(<use> included)", source)
        cost[key] = (elements, numbers, depth)
    return cost[id(root)]


def _segment_count(seg: se.PathSegment, tol: float) -> int:
    """Pieces that keep the chord error of ``seg`` below ``tol`` (bounds on the curvature)."""
    if isinstance(seg, se.Arc):
        radius = max(abs(seg.rx), abs(seg.ry))
        sweep = abs(seg.sweep)
        n = sweep * math.sqrt(radius / (8 * tol)) if radius > 0 else 1
    elif isinstance(seg, se.CubicBezier):
        p = [complex(q) for q in (seg.start, seg.control1, seg.control2, seg.end)]
        bend = max(abs(p[0] - 2 * p[1] + p[2]), abs(p[1] - 2 * p[2] + p[3]))
        n = math.sqrt(0.75 * bend / tol)
    elif isinstance(seg, se.QuadraticBezier):
        p = [complex(q) for q in (seg.start, seg.control, seg.end)]
        n = math.sqrt(0.25 * abs(p[0] - 2 * p[1] + p[2]) / tol)
    else:
        return 1
    return int(min(MAX_SEGMENTS_PER_CURVE, max(1, math.ceil(n))))


class VertexBudget:
    """Vertices flattening and stroking may still produce; running out is a FloorPlanError
    raised before the arrays are allocated."""

    def __init__(self, limit: int = MAX_SVG_VERTICES, source: str | None = None) -> None:
        self.limit, self.left, self.source = limit, limit, source

    def take(self, count: int) -> None:
        self.left -= count
        if self.left < 0:
            raise FloorPlanError(
                f"flattening the curves and strokes would give more than {self.limit} vertices; "
                "refused before building them", self.source)


def _subpaths(path: se.Path, tol: float,
              budget: VertexBudget | None = None) -> list[tuple[np.ndarray, bool]]:
    """Flattened subpaths of ``path``: ((k, 2) vertex array, closed by a ``Z``?) pairs."""
    budget = budget or VertexBudget()
    rings: list[list[np.ndarray]] = []
    closed: list[bool] = []
    for seg in path:
        if isinstance(seg, se.Move):
            rings.append([np.array([[seg.end.x, seg.end.y]])])
            closed.append(False)
            continue
        if seg.start is None or seg.end is None:
            continue
        if not rings:
            rings.append([np.array([[seg.start.x, seg.start.y]])])
            closed.append(False)
        if isinstance(seg, se.Close):
            closed[-1] = True
        if isinstance(seg, se.Line | se.Close):
            budget.take(1)
            rings[-1].append(np.array([[seg.end.x, seg.end.y]]))
            continue
        n = _segment_count(seg, tol)
        budget.take(n)
        pts = seg.npoint(np.linspace(0, 1, n + 1)[1:])
        rings[-1].append(np.asarray(pts, dtype=float).reshape(-1, 2))
    return [(np.vstack(parts), shut) for parts, shut in zip(rings, closed, strict=True)]


_CAPS = {"butt": "flat", "square": "square", "round": "round"}
_JOINS = {"miter": "mitre", "miter-clip": "mitre", "arcs": "mitre", "round": "round",
          "bevel": "bevel"}


def _painted(paint) -> bool:
    return paint is not None and paint.value is not None


def stroke_region(elem: se.Shape, subpaths: list[tuple[np.ndarray, bool]], tol: float,
                  budget: VertexBudget | None = None) -> Polygon | MultiPolygon | None:
    """The area a shape's stroke paints: each subpath buffered by half the stroke width, with
    the shape's line caps and joins (``miter`` uses ``stroke-miterlimit``, default 4)."""
    half = float(elem.stroke_width or 0) / 2
    if not (_painted(elem.stroke) and math.isfinite(half) and half > 0):
        return None
    cap = _CAPS.get(str(elem.values.get("stroke-linecap", "butt")).strip(), "flat")
    join = _JOINS.get(str(elem.values.get("stroke-linejoin", "miter")).strip(), "mitre")
    try:
        limit = float(elem.values.get("stroke-miterlimit", 4))
    except ValueError:
        limit = 4.0
    quad = 1 if tol >= half else math.ceil(math.pi / (4 * math.acos(1 - tol / half)))
    quad = min(quad, 256)
    rounded = cap == "round" or join == "round"
    (budget or VertexBudget()).take(sum(2 * len(p) * (quad if rounded else 1) for p, _ in subpaths))
    pieces = []
    for pts, closed in subpaths:
        if len(pts) < 2:
            continue
        if closed and len(pts) >= 3:
            line = LinearRing(pts)
        else:
            line = shapely.LineString(pts)
        pieces.append(shapely.buffer(line, half, quad_segs=quad, cap_style=cap,
                                     join_style=join, mitre_limit=max(limit, 1.0)))
    merged = shapely.union_all(pieces) if pieces else None
    return merged if isinstance(merged, Polygon | MultiPolygon) and merged.area > 0 else None


def _winding(point: tuple[float, float], ring: np.ndarray) -> int:
    """Winding number of the closed polyline ``ring`` around ``point`` (Sunday's rule)."""
    px, py = point
    a = ring
    b = np.roll(ring, -1, axis=0)
    left = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (px - a[:, 0]) * (b[:, 1] - a[:, 1])
    up = (a[:, 1] <= py) & (b[:, 1] > py) & (left > 0)
    down = (a[:, 1] > py) & (b[:, 1] <= py) & (left < 0)
    return int(up.sum() - down.sum())


def fill_region(rings: list[np.ndarray], rule: str = "nonzero") -> Polygon | MultiPolygon | None:
    """The area SVG fills for closed ``rings`` under ``rule`` (``nonzero`` or ``evenodd``).

    The rings are noded into faces; a face is filled when the winding number of an interior point
    is non-zero (or odd). Exact for self-intersecting and nested rings alike.
    """
    rings = [r for r in rings if len(r) >= 3]
    if not rings:
        return None
    lines = [LinearRing(r) for r in rings]
    if len(lines) == 1 and lines[0].is_simple:
        poly = Polygon(lines[0])
        return poly if poly.area > 0 else None
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.node(
        shapely.MultiLineString([np.vstack([r, r[:1]]) for r in rings])))))
    kept = []
    for face in faces:
        probe = face.point_on_surface()
        w = sum(_winding((probe.x, probe.y), r) for r in rings)
        if (w % 2 == 1) if rule == "evenodd" else (w != 0):
            kept.append(face)
    if not kept:
        return None
    merged = shapely.union_all(kept)
    return merged if isinstance(merged, Polygon | MultiPolygon) and merged.area > 0 else None


@contextlib.contextmanager
def _interpreting(label: str, source: str | None) -> Iterator[None]:
    """Odd geometry inside the block (svgelements or GEOS failing) becomes one FloorPlanError
    naming the shape."""
    try:
        yield
    except (ArithmeticError, ValueError, TypeError, IndexError,
            shapely.errors.GEOSException) as exc:
        raise FloorPlanError(f"cannot interpret shape {label!r}: {type(exc).__name__}: {exc}",
                             source) from None


def _flattened(elem: se.Shape, tol: float, label: str, source: str | None,
               budget: VertexBudget) -> list[tuple[np.ndarray, bool]]:
    """The shape's subpaths, flattened once: its fill and its stroke both read them, so the
    vertex budget is charged once per shape."""
    with _interpreting(label, source):
        path = se.Path(elem)
        path.reify()
        subpaths = _subpaths(path, tol, budget)
    if not all(np.isfinite(pts).all() for pts, _ in subpaths):
        raise FloorPlanError(f"shape {label!r} has non-finite coordinates", source)
    return subpaths


def _shape_region(elem: se.Shape, subpaths: list[tuple[np.ndarray, bool]], tol: float,
                  role: str, marked: bool, label: str, source: str | None,
                  budget: VertexBudget) -> Polygon | MultiPolygon | None:
    """The area one SVG shape contributes, in user units, from its flattened subpaths.

    Boundaries and unmarked shapes give their fill region. A marked obstacle gives what it
    paints: its fill region (unless ``fill="none"``) plus its stroke; when it paints nothing,
    its fill region.
    """
    with _interpreting(label, source):
        rule = str(elem.values.get("fill-rule", "nonzero")).strip().lower()
        fill = fill_region([pts for pts, _ in subpaths],
                           "evenodd" if rule == "evenodd" else "nonzero")
        if role in ("boundary", "door") or not marked:
            return fill
        stroke = stroke_region(elem, subpaths, tol, budget)
        painted = [g for g in (fill if _painted(elem.fill) else None, stroke) if g is not None]
        if not painted:
            return fill
        return painted[0] if len(painted) == 1 else shapely.union_all(painted)


def _viewbox_height(root: ET.Element, source: str | None) -> float | None:
    """The viewBox height (for the y flip), or None without a viewBox; makes the viewport the
    viewBox so svgelements leaves user units unscaled (only shifted by the viewBox origin)."""
    view = root.get("viewBox")
    if view is not None:
        try:
            box = tuple(float(v) for v in view.replace(",", " ").split())
        except ValueError:
            box = ()
        if len(box) != 4 or not all(math.isfinite(v) for v in box) or box[2] <= 0 or box[3] <= 0:
            raise FloorPlanError(f"viewBox={view!r} must be four numbers with positive size",
                                 source)
        root.set("width", repr(box[2]))
        root.set("height", repr(box[3]))
        return box[3]
    return None


def plan_from_svg(
    data: bytes, source: str | None = None, *, repair: bool = False, scale: float | None = None,
    name: str = "", level: str | None = None,
) -> FloorPlan:
    """Build a plan from SVG bytes (see the module docstring for the conventions; ``level``
    picks a CubiCasa5k drawing's floor)."""
    # Extreme coordinates overflow inside GEOS and numpy; the results are non-finite and the
    # plan's validation refuses them, so the floating-point warnings would only be noise.
    with np.errstate(all="ignore"):
        return _plan_from_svg(data, source, repair, scale, name, level)


def _plan_from_svg(data: bytes, source: str | None, repair: bool, scale: float | None,
                   name: str, level: str | None = None) -> FloorPlan:
    root = _vet(data, source)
    check_drawing_size(root, source)
    scale_note = None
    if scale is None:
        scale = _number(root.get("data-scale"), "data-scale", source)
    if scale is None and (read := cubicasa_scale(root)) is not None:
        scale, scale_note = read
    if scale is None:
        per_metre = _number(root.get("data-units-per-metre"), "data-units-per-metre", source)
        scale = 1.0 / per_metre if per_metre else 1.0
    if not (math.isfinite(scale) and scale > 0):
        raise FloorPlanError(f"scale must be a positive number, got {scale}", source)
    height = _viewbox_height(root, source)
    reading, notes = stamp_roles(root, level, source)
    if scale_note:
        notes.insert(0, scale_note)
    try:
        doc = se.SVG.parse(io.BytesIO(ET.tostring(root)), reify=True)
    except Exception as exc:  # svgelements raises assorted errors on malformed attributes
        raise FloorPlanError(f"cannot interpret the SVG: {type(exc).__name__}: {exc}",
                             source) from None
    if height is None and root.get("height") is not None:
        height = float(doc.height)
    parts, stroked = _regions(doc, FLATTEN_TOLERANCE / scale, source)
    parts = _floor_of(parts, stroked, reading, notes, source)
    flip_h = 0.0 if height is None else height

    def to_plan(xy: np.ndarray) -> np.ndarray:  # user units, y down -> metres, y up
        return np.column_stack((scale * xy[:, 0], scale * (flip_h - xy[:, 1])))

    placed = [(role, shapely.transform(g, to_plan)) for role, g in parts]
    if reading == "CubiCasa5k":  # a door drawn a hair thinner than its wall still opens it
        placed = [(role, shapely.buffer(g, DOOR_SLACK, join_style="mitre") if role == "door"
                   else g) for role, g in placed]
    _check_extent([g for _, g in placed], source)
    spaces = assemble(placed, source)
    space = spaces.motion
    if not space.is_valid:
        if not repair:
            reason = shapely.is_valid_reason(space)
            raise FloorPlanError(
                f"invalid free space ({reason}); pass `repair=True` to fix it",
                source,
            )
        space, note = repair_free_space(space, source)
        notes.append(note)
    sight = spaces.sight if spaces.sight is None or spaces.sight.is_valid else None
    counts = Counter(role for role, _ in parts)
    return FloorPlan(free=space, units="m", name=name, source=source, notes=tuple(notes),
                     format="svg", sight=sight, reading=reading, role_counts=dict(counts))


#: Smallest extent of a scaled drawing, in metres: far below any floor plan, and far above the
#: magnitudes (around 1e-150) where the geometry's products underflow to zero.
MIN_PLAN_SPAN = 1e-6


def _check_extent(geoms: list[BaseGeometry], source: str | None) -> None:
    """Refuse coordinates past the plan's limit before any overlay (GEOS cannot node them)."""
    coords = shapely.get_coordinates(geoms)
    if len(coords) and not np.isfinite(coords).all():
        raise FloorPlanError("the plan has non-finite coordinates (NaN or infinity)", source)
    largest = float(np.abs(coords).max()) if len(coords) else 0.0
    if largest > MAX_COORDINATE:
        raise FloorPlanError(
            f"a coordinate of magnitude {largest:g} exceeds the limit of {MAX_COORDINATE:g} plan "
            "units; shift or rescale the plan", source)
    span = float(np.ptp(coords, axis=0).max()) if len(coords) else 0.0
    if 0 < span < MIN_PLAN_SPAN:
        raise FloorPlanError(
            f"the drawing spans only {span:g} m at this scale (less than {MIN_PLAN_SPAN:g} m, "
            "too small to be a floor plan and below what the geometry can resolve); check the "
            "scale (metres per SVG user unit)", source)


def _regions(doc: se.SVG, tol: float, source: str | None
             ) -> tuple[list[tuple[str, BaseGeometry]], list[Stroke]]:
    """(role, region) of every shape in user units, and the (stroke, fill region) of unmarked
    stroked shapes (the line work of a drawing that marks nothing)."""
    parts: list[tuple[str, BaseGeometry]] = []
    stroked: list[Stroke] = []
    budget = VertexBudget(MAX_SVG_VERTICES, source)
    for k, elem in enumerate(doc.elements()):
        if not isinstance(elem, se.Shape):
            continue
        role = elem.values.get(ROLE_ATTR, "")
        if role == "ignore":
            continue
        marked = bool(role)
        filled = elem.fill is not None and elem.fill.value is not None
        line_work = not marked and _painted(elem.stroke)
        if not (marked or filled or line_work):
            continue
        label = elem.id or f"{type(elem).__name__.lower()} #{k}"
        subpaths = _flattened(elem, tol, label, source, budget)
        role = role or "obstacle"
        region = _shape_region(elem, subpaths, tol, role, marked, label, source, budget)
        if line_work:
            with _interpreting(label, source):
                line = stroke_region(elem, subpaths, tol, budget)
            if line is not None:
                stroked.append((line, region))
        if not (marked or filled):
            continue
        if region is None:
            if marked:
                raise FloorPlanError(f"shape {label!r} is marked {role} but encloses no area",
                                     source)
            continue
        parts.append(("floor" if role == "boundary" else role, region))
    return parts, stroked


def _stroke_width(stroke: BaseGeometry) -> float:
    """How wide a stroke region is: twice its area over its perimeter (exact for a long thin
    band, whatever transform drew it)."""
    return 2 * stroke.area / stroke.length if stroke.length > 0 else 0.0


def _line_work(stroked: list[Stroke]) -> tuple[list[BaseGeometry], list[BaseGeometry], float]:
    """The walls and windows of a drawing that marks nothing, and the gap its enclosure closes.

    Strokes at least half the median stroke width are walls, as thick as their stroke. Thinner
    ones are the drawing's fine line work: a thin closed shape no wider than two median strokes
    (a window frame set in the wall line) is a window, blocking motion but not sight; the rest
    (door swings and leaves, stairs, dimension lines) block nothing, so a door drawn with its
    swing does not seal its doorway. All of them bound the floor, whose enclosure closes gaps
    narrower than the median stroke (lines that meet only on screen)."""
    widths = [_stroke_width(line) for line, _ in stroked]
    typical = float(np.median(widths)) if widths else 0.0
    walls, windows = [], []
    for (line, fill), width in zip(stroked, widths, strict=True):
        if width >= typical / 2:
            walls.append(line)
        elif fill is not None and _thinner_than(fill, 2 * typical):
            windows.append(shapely.union(fill, line))
    return walls, windows, typical


def _thinner_than(region: BaseGeometry, width: float) -> bool:
    circle = shapely.maximum_inscribed_circle(region, tolerance=width / 100)
    return 2 * float(circle.length) <= width


def _floor_of(parts: list[tuple[str, BaseGeometry]], stroked: list[Stroke], reading: str,
              notes: list[str], source: str | None) -> list[tuple[str, BaseGeometry]]:
    """The parts with their floor settled: CubiCasa's floor is everything drawn (spaces, walls
    and their openings: doors join rooms through the walls); a drawing with no boundary has
    the region its walls enclose (unmarked stroked paths are walls too)."""
    if reading == "CubiCasa5k":
        drawn = [g for role, g in parts if role in ("floor", "obstacle", "window", "door")]
        if not any(role == "floor" for role, _ in parts):
            raise FloorPlanError("the CubiCasa drawing has no Space polygon on that floor",
                                 source)
        return [("floor", shapely.union_all(drawn)), *[(r, g) for r, g in parts if r != "floor"]]
    if any(role == "floor" for role, _ in parts):
        return parts
    walls, windows, typical = _line_work(stroked)
    enclosed = enclosed_region([g for role, g in parts if role == "obstacle"]
                               + [line for line, _ in stroked], gap=typical)
    if enclosed is None:
        raise FloorPlanError(
            "no boundary shape: mark the outer free region with data-role=\"boundary\" or an "
            "id/class token 'boundary' or 'outline' (no walls enclose a region either)",
            source,
        )
    notes.append("no boundary marked: the floor is the region the walls enclose (unmarked "
                 f"stroked paths count as walls, as thick as their stroke: {len(walls)} walls; "
                 f"{len(windows)} thin closed shapes in the wall line are windows; "
                 f"{len(stroked) - len(walls) - len(windows)} finer lines, door swings and "
                 "stairs, block nothing)")
    return [("floor", enclosed), *parts, *(("obstacle", g) for g in walls),
            *(("window", g) for g in windows)]
