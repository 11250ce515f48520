"""CAD floor plans (DXF, read with ``ezdxf``) -> :class:`FloorPlan`.

CAD draws a building as line work on layers. This loader:

* converts the drawing's units (``$INSUNITS``: millimetres, centimetres, metres, inches, feet,
  ...) to metres; a unitless drawing is taken as metres, with a note;
* gives each layer a role by its name (:data:`LAYER_ROLES`: ``wall``, ``walls``, ``A-WALL``,
  ``window``, ``A-GLAZ``, ``door``, ``A-DOOR``, ``floor``, ``A-AREA``, ``A-FURN``, ...; the
  caller's ``layers`` rules ``NAME:ROLE`` come first); layers with no role are ignored and
  listed in a note;
* reads LINE, LWPOLYLINE, POLYLINE, ARC, CIRCLE, ELLIPSE, SPLINE and HATCH, and explodes INSERT
  (blocks, nested too) with their transforms; curves are flattened to within
  :data:`FLATTEN_TOLERANCE` metres;
* closes the line work of each layer into regions: vertices are snapped to a
  :data:`SNAP_TOLERANCE` grid, the lines noded and polygonized. On wall layers a region no wider
  than :data:`MAX_WALL_THICKNESS` is a wall body and a wider one is a room; wall, window and
  glass lines that close nothing are bodies :data:`LINE_WALL_THICKNESS` thick; a HATCH is a
  filled wall. Doors cut the walls over the convex hull of each door entity (a door block's
  leaf and swing);
* takes the floor from floor layers (completed where the walls close a floor drawn up to
  them), else the outer boundary the walls enclose (rooms and wall bodies together).
"""

from __future__ import annotations

import io
import math
import re
from collections import Counter
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import FloorPlanError
from ..floorplan import MAX_PLAN_VERTICES, FloorPlan
from ..threads import thread_map
from .dxf_blocks import PLACED, BlockLines, PlacedLine, PlacedPath, exploded
from .roles import ROLES, assemble, polygonal

#: $INSUNITS code -> metres per drawing unit (0 = unitless: taken as metres).
INSUNITS_METRES = {0: 1.0, 1: 0.0254, 2: 0.3048, 3: 1609.344, 4: 0.001, 5: 0.01, 6: 1.0,
                   7: 1000.0, 8: 2.54e-8, 9: 2.54e-5, 10: 0.9144, 11: 1e-10, 12: 1e-9,
                   13: 1e-6, 14: 0.1, 15: 10.0, 16: 100.0, 21: 0.3048006096012192}
UNIT_NAMES = {0: "unitless", 1: "inches", 2: "feet", 4: "millimetres", 5: "centimetres",
              6: "metres", 14: "decimetres", 21: "US survey feet"}

#: Layer names (lower case, whole name) -> role; a name also matches with an ``A-`` prefix
#: and a ``-SUFFIX`` (``A-WALL-EXTR``).
LAYER_ROLES = {
    "wall": "wall", "walls": "wall", "a-wall": "wall", "mauer": "wall", "wand": "wall",
    "column": "obstacle", "columns": "obstacle", "a-cols": "obstacle", "s-cols": "obstacle",
    "window": "window", "windows": "window", "a-glaz": "window", "glazing": "window",
    "glass": "glass", "railing": "railing", "a-rail": "railing", "handrail": "railing",
    "door": "door", "doors": "door", "a-door": "door",
    "floor": "floor", "flooring": "floor", "a-flor": "floor", "a-area": "floor", "area": "floor",
    "room": "floor", "rooms": "floor", "space": "floor", "boundary": "floor", "outline": "floor",
    "furniture": "obstacle", "a-furn": "obstacle", "obstacle": "obstacle",
    "obstacles": "obstacle", "equipment": "obstacle", "a-eqpm": "obstacle",
}

FLATTEN_TOLERANCE = 0.01   # metres between a curve and its polyline
SNAP_TOLERANCE = 0.001     # metres: endpoints closer than this meet
MAX_WALL_THICKNESS = 0.6   # metres: a closed region on a wall layer no wider is a wall body
LINE_WALL_THICKNESS = 0.1  # metres: a single wall line that closes nothing
#: Roles whose line work that closes nothing is a body LINE_WALL_THICKNESS thick: walls, and
#: the glass, windows and railings that real plans draw as single lines.
LINE_BODY_ROLES = frozenset({"wall", "window", "glass", "railing", "barrier"})
MAX_DXF_ENTITIES = 100_000  # after exploding blocks
MAX_BLOCK_DEPTH = 16


def layer_role(name: str, rules: dict[str, str]) -> str | None:
    """The role of a layer: the caller's rule, else :data:`LAYER_ROLES` by whole name (an
    ``A-``/``S-`` prefix and ``-SUFFIX`` allowed)."""
    key = name.strip().lower()
    if key in rules:
        return rules[key]
    if key in LAYER_ROLES:
        return LAYER_ROLES[key]
    parts = [p for p in re.split(r"[-_\s]+", key) if p]
    for n in range(len(parts), 0, -1):  # A-WALL-EXTR -> a-wall; "windows line" -> windows
        stem = "-".join(parts[:n])
        if stem in LAYER_ROLES:
            return LAYER_ROLES[stem]
    return LAYER_ROLES.get(parts[0]) if parts else None


def parse_layer_rules(text: str | None, source: str | None = "layers") -> dict[str, str]:
    """``NAME:ROLE,...`` -> {lower-case layer name: role}."""
    rules: dict[str, str] = {}
    for item in (p.strip() for p in (text or "").split(",")):
        if not item:
            continue
        name, colon, role = item.rpartition(":")
        role = role.strip().lower()
        if not colon or not name.strip():
            raise FloorPlanError(f"layer rule {item!r} is not NAME:ROLE", source)
        if role not in ROLES:
            raise FloorPlanError(f"layer rule {item!r}: unknown role {role!r} (use one of "
                                 f"{', '.join(ROLES)})", source)
        rules[name.strip().lower()] = role
    return rules


def plan_from_dxf(data: bytes, source: str | None = None, *, layers: str | None = None,
                  name: str = "") -> FloorPlan:
    """Build a plan from the bytes of a DXF file (see the module docstring)."""
    import ezdxf
    from ezdxf import recover

    rules = parse_layer_rules(layers)
    try:
        doc = _read(data, ezdxf, recover)
    except (ezdxf.DXFError, ValueError, TypeError, IndexError, KeyError, EOFError,
            UnicodeError, AttributeError) as exc:
        raise FloorPlanError(f"not a readable DXF file ({type(exc).__name__}: {exc})",
                             source) from None
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    scale = INSUNITS_METRES.get(code)
    notes: list[str] = []
    if scale is None:
        raise FloorPlanError(f"unsupported drawing units ($INSUNITS = {code})", source)
    notes.append(f"drawing units: {UNIT_NAMES.get(code, f'$INSUNITS {code}')}"
                 + (" (taken as metres)" if code == 0 else f", {scale:g} m each"))
    by_role: dict[str, dict[str, list]] = {}
    ignored: Counter = Counter()
    used_rules: set[str] = set()
    roles = _LayerRoles(rules)
    blocks: dict[int, BlockLines] = {}
    for entity, layer, group in _entities(doc.modelspace(), roles, blocks, source):
        role = roles(layer)
        if layer.strip().lower() in rules:
            used_rules.add(layer.strip().lower())
        if role is None or role == "ignore":
            ignored[layer] += 1
            continue
        shapes = by_role.setdefault(role, {"regions": [], "lines": {}, "hulls": []})
        _add_entity(entity, scale, shapes, group, role == "door", blocks, source)
    missing = sorted(set(rules) - used_rules)
    if missing:
        raise FloorPlanError(f"layer rule(s) for {', '.join(missing)} name no layer with "
                             "entities", source)
    if ignored:
        notes.append("layers without a role, ignored: " + ", ".join(
            f"{k} ({n})" for k, n in sorted(ignored.items())))
    try:
        parts, counts = _parts(by_role)
    except shapely.errors.GEOSException as exc:
        raise FloorPlanError(f"the drawing's line work cannot be closed into regions ({exc})",
                             source) from None
    if not any(role == "floor" for role, _ in parts):
        raise FloorPlanError("no closed region: the drawing's floor and wall layers enclose no "
                             "area (give floor layers, or close the wall line work; `layers` "
                             "NAME:ROLE,... names layers)", source)
    notes.append("features by role: " + ", ".join(f"{n} {r}" for r, n in sorted(counts.items())))
    spaces = assemble(parts, source)
    return FloorPlan(free=spaces.motion, units="m", name=name, source=source,
                     notes=tuple(notes), format="dxf", sight=spaces.sight, reading="DXF layers",
                     role_counts=dict(counts))


def _read(data: bytes, ezdxf, recover):
    """The document: the fast reader for well-formed ASCII DXF, ezdxf's recovering reader
    (binary DXF, broken structure, odd encodings) when that fails."""
    if not data.startswith(b"AutoCAD Binary DXF"):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            text = None
        if text is not None:
            try:  # universal newlines: DXF saved on Windows ends lines with CR LF, which
                # ezdxf's text reader would otherwise misparse into an empty drawing
                return ezdxf.read(io.StringIO(text, newline=None))
            except ezdxf.DXFError:
                pass
    return recover.read(io.BytesIO(data))[0]


def _entities(space, roles: _LayerRoles, blocks: dict[int, BlockLines], source: str | None
              ) -> Iterator[tuple[Any, str, int]]:
    """(entity, layer, group) of every entity, INSERTs exploded (nested, with transforms);
    entities inside a block on layer ``0`` take the INSERT's layer, as CAD draws them.
    ``group`` numbers the top-level INSERT an entity came from (-1: drawn directly), so each
    block's line work is closed on its own. Block entities the loader draws come transformed
    (:func:`.dxf_blocks.exploded`, some as a :class:`PlacedLine` or :class:`PlacedPath`);
    the others (on a layer without a role, or of a kind it does not draw) come as the block
    holds them: only their layer is read. ``blocks`` keeps each block definition's
    :class:`BlockLines`."""
    count = 0
    stack: list[tuple[Any, str | None, int, int]] = [
        (e, None, 0, k) for k, e in reversed(list(enumerate(space)))]
    while stack:
        entity, inherited, depth, group = stack.pop()
        count += 1
        if count > MAX_DXF_ENTITIES:
            raise FloorPlanError(f"the drawing has more than {MAX_DXF_ENTITIES} entities once "
                                 "blocks are exploded; refused", source)
        layer = _layer(entity, inherited)
        role = roles(layer)
        if entity.dxftype() != "INSERT" or role in (None, "ignore"):
            yield entity, layer, -1 if depth == 0 else group  # a block without a role: whole
            continue
        if depth >= MAX_BLOCK_DEPTH:
            raise FloorPlanError(f"blocks nest more than {MAX_BLOCK_DEPTH} deep", source)
        if role == "door":  # its hull cuts the wall (:func:`_add_entity` explodes it)
            yield entity, layer, group
            continue

        def drawn(kind: str, own: str, layer: str = layer) -> bool:
            return ((kind in DRAWN_KINDS or kind == "INSERT")
                    and roles(layer if own == "0" else own) not in (None, "ignore"))

        children = exploded(entity, drawn, source, blocks)
        stack.extend((c, layer, depth + 1, group) for c in reversed(children))


class _LayerRoles:
    """:func:`layer_role` under fixed rules, each layer name worked out once (a drawing's
    block entities ask for the same few layers tens of thousands of times)."""

    def __init__(self, rules: dict[str, str]) -> None:
        self.rules = rules
        self.known: dict[str, str | None] = {}

    def __call__(self, layer: str) -> str | None:
        if layer not in self.known:
            self.known[layer] = layer_role(layer, self.rules)
        return self.known[layer]


def _layer(entity: Any, inherited: str | None) -> str:
    """An entity's layer; one on layer ``0`` inside a block takes the INSERT's."""
    layer = entity.layer if isinstance(entity, PLACED) else entity.dxf.get("layer", "0")
    return inherited if inherited is not None and layer == "0" else layer


#: Entity kinds the loader reads geometry from (INSERTs are exploded).
PATH_KINDS = frozenset({"LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE"})
DRAWN_KINDS = PATH_KINDS | {"HATCH"}


def _add_entity(entity: Any, scale: float, shapes: dict[str, Any], group: int,
                door: bool, blocks: dict[int, BlockLines], source: str | None) -> None:
    from ezdxf import path as dxfpath

    kind = entity.dxftype()
    if kind == "INSERT":  # a door block: the convex hull of everything it draws
        drawn = [line for child in exploded(entity, lambda kind, _: kind in PATH_KINDS,
                                            source, blocks)
                 for line in _polylines(child, scale, dxfpath)]
        pts = np.concatenate(drawn) if drawn else np.empty((0, 2))
        if len(pts) >= 3:
            shapes["hulls"].append(shapely.multipoints(pts).convex_hull)
        return
    if kind == "HATCH":
        paths = list(dxfpath.from_hatch(entity))
        flags = [b.path_type_flags for b in entity.paths.paths]
        if len(flags) == len(paths):  # skip text-box and open ("not closed") boundary loops
            paths = [p for p, f in zip(paths, flags, strict=True) if not f & (8 | 32)]
        loops = [_flatten(p, scale) for p in paths]
        region = None
        for loop in loops:
            if len(loop) >= 3:
                poly = shapely.make_valid(Polygon(loop))
                region = poly if region is None else shapely.symmetric_difference(region, poly)
        if region is not None and not region.is_empty:
            shapes["regions"].append(region)
        return
    for pts in _polylines(entity, scale, dxfpath):
        if len(pts) < 2:
            continue
        shapes["lines"].setdefault(group, []).append(pts)
        if door:
            shapes["hulls"].append(shapely.MultiPoint(pts).convex_hull)


def _polylines(entity: Any, scale: float, dxfpath) -> list[np.ndarray]:
    """The entity's drawn polylines in metres (:func:`_paths` flattened). A LINE's are its
    two end points, read directly: the same floats its path's flattening gives, without the
    path (most entities of a drawing are lines); a :class:`PlacedLine`'s are its points, a
    :class:`PlacedPath`'s its path flattened."""
    if isinstance(entity, PlacedLine):
        arr = entity.points * scale
        return [arr if np.isfinite(arr).all() else arr[:0]]
    if isinstance(entity, PlacedPath):
        return [] if entity.path is None else [_flatten(entity.path, scale)]
    if entity.dxftype() == "LINE":
        try:
            start, end = entity.dxf.start, entity.dxf.end
        except Exception:  # a broken line draws nothing, as its path would not
            return []
        arr = np.array([[start.x * scale, start.y * scale], [end.x * scale, end.y * scale]])
        return [arr if np.isfinite(arr).all() else arr[:0]]
    return [_flatten(p, scale) for p in _paths(entity, dxfpath)]


def _paths(entity: Any, dxfpath) -> list:
    if entity.dxftype() not in PATH_KINDS:
        return []
    try:
        return [dxfpath.make_path(entity)]
    except Exception:  # degenerate entities (zero-length splines, ...) draw nothing
        return []


def _flatten(p, scale: float) -> np.ndarray:
    """The path's polyline, in metres: an (n, 2) array (empty when a point is not finite)."""
    pts = [(v.x * scale, v.y * scale) for v in p.flattening(FLATTEN_TOLERANCE / scale)]
    arr = np.asarray(pts, dtype=float).reshape(-1, 2)
    return arr if np.isfinite(arr).all() else arr[:0]


def _faces(lines: Sequence[np.ndarray], loose: bool = True
           ) -> tuple[list[Polygon], BaseGeometry]:
    """Regions the line work (polylines as (n, 2) arrays) closes, snapped to
    :data:`SNAP_TOLERANCE`, and the lines that close nothing (dangles and cut edges; left
    empty unless ``loose``: their union is a tenth of the work on a furnished floor)."""
    if not lines:
        return [], shapely.GeometryCollection()
    index = np.repeat(np.arange(len(lines)), [len(line) for line in lines])
    drawn = shapely.multilinestrings(shapely.linestrings(np.concatenate(lines), indices=index))
    snapped = shapely.set_precision(drawn, SNAP_TOLERANCE)
    noded = shapely.node(snapped)
    polys, cuts, dangles, _invalid = shapely.polygonize_full(shapely.get_parts(noded))
    if shapely.get_num_coordinates(polys) > 2 * MAX_PLAN_VERTICES:
        raise FloorPlanError("the line work closes into too many vertices", None)
    faces = list(shapely.get_parts(polys))
    return faces, shapely.union_all([cuts, dangles]) if loose else shapely.GeometryCollection()


def _parts(by_role: dict[str, dict[str, Any]]) -> tuple[list[tuple[str, BaseGeometry]], Counter]:
    """Classified regions of every role; walls from wall line work; the floor from floor
    layers (completed against the walls, see :func:`_floor_closed_by_walls`), else from
    everything the walls enclose."""
    parts: list[tuple[str, BaseGeometry]] = []
    counts: Counter = Counter()
    enclosed: list[BaseGeometry] = []
    floor_faces: list[Polygon] = []
    floor_loose: list[BaseGeometry] = []
    # each group's line work is closed on its own (GEOS noding and polygonising): side by side
    # on the build's threads, the results taken in the groups' order
    groups = [(role, key) for role, shapes in by_role.items() if role != "door"
              for key in shapes["lines"]]
    closed = dict(zip(groups, thread_map(
        lambda group: _faces(by_role[group[0]]["lines"][group[1]],
                             loose=group[0] == "floor" or group[0] in LINE_BODY_ROLES),
        groups), strict=True))
    for role, shapes in by_role.items():
        counts[role] += sum(map(len, shapes["lines"].values())) + len(shapes["regions"])
        if role == "door":
            hulls = [h for h in shapes["hulls"] if h.area > 0]
            parts.extend(("door", h) for h in hulls)
            counts["door"] = len(hulls)
            continue
        regions = list(shapes["regions"])
        for key in shapes["lines"]:
            faces, loose = closed[role, key]
            if role == "floor":
                floor_faces.extend(faces)
                floor_loose.append(loose)
            if role == "wall":
                enclosed.extend(faces)
                regions.extend(_wall_bodies(faces))
            else:
                regions.extend(faces)
            if role in LINE_BODY_ROLES and not loose.is_empty:  # a wall or pane drawn as a line
                regions.append(shapely.buffer(loose, LINE_WALL_THICKNESS / 2, cap_style="flat"))
        parts.extend((role, r) for r in regions if not r.is_empty)
    if floor_faces and any(not g.is_empty for g in floor_loose):
        bounds = [line for role, shapes in by_role.items() if role not in ("floor", "door")
                  for lines in shapes["lines"].values() for line in lines]
        parts.extend(("floor", cell) for cell in _floor_closed_by_walls(
            by_role["floor"]["lines"], shapely.union_all(floor_loose), floor_faces, bounds))
    if not any(role == "floor" for role, _ in parts) and enclosed:
        footprint = polygonal(shapely.union_all(enclosed))
        if footprint is not None:
            parts.append(("floor", footprint))
    return parts, counts


def _floor_closed_by_walls(floor_lines: dict[int, list], loose: BaseGeometry,
                           faces: Sequence[Polygon], bounds: Sequence[np.ndarray]
                           ) -> list[Polygon]:
    """Floor cells that the floor line work closes only together with the walls, glass and
    obstacles: a paving grid drawn up to the walls leaves its edge cells open on the floor
    layer. A cell counts when a loose floor line bounds it and it is no larger than the
    largest cell the floor layer closes alone (so a pool or a courtyard the paving surrounds,
    larger than any tile or room the floor layer draws, stays outside)."""
    if not bounds:
        return []
    largest = max(f.area for f in faces)
    edge = shapely.buffer(loose, SNAP_TOLERANCE)
    cells = _faces_meeting([line for lines in floor_lines.values() for line in lines]
                           + list(bounds), edge)
    own = shapely.union_all(list(faces))
    return [c for c in cells if c.area <= largest * (1 + 1e-9)
            and shapely.intersection(c.boundary, edge).length > SNAP_TOLERANCE
            and shapely.area(shapely.intersection(c, own)) < 0.5 * c.area]


#: Metres around the place of interest that :func:`_faces_meeting` closes first (doubled on
#: each side that a face it needs crosses).
FIRST_WINDOW_MARGIN = 1.0


def _faces_meeting(lines: Sequence[np.ndarray], place: BaseGeometry,
                   first_margin: float = FIRST_WINDOW_MARGIN) -> list[Polygon]:
    """The faces of :func:`_faces` of ``lines`` that meet ``place``, in its order, found by
    closing only the lines that reach a window around ``place`` (a furnished floor's paving
    edge is a corner of its line work) and those that pass within a grid step of them.

    Exact: noding snaps each segment through the grid cells of the vertices and crossings on
    it, and all of those on a kept line are there, so inside the window the kept lines are
    noded into the pieces of all the line work, and no other line enters it: a face of the
    windowed work inside the window is a face of all the line work. A face of all the line
    work that meets ``place`` has inner points in ``place`` grown by a grid step; each lies in
    a face of the windowed work (which only merges faces), which is that face when it lies
    inside the window, or outside every face: the open outside too when that part of the
    window's outside reaches a side of the window beyond all the line work. Else the window
    grows on the sides it reaches."""
    if not lines:
        return []
    points = np.concatenate(lines)
    lengths = np.array([len(line) for line in lines])
    starts = np.cumsum(lengths) - lengths
    low = np.column_stack([np.minimum.reduceat(points[:, k], starts) for k in (0, 1)])
    high = np.column_stack([np.maximum.reduceat(points[:, k], starts) for k in (0, 1)])
    drawn = np.concatenate([low.min(axis=0), high.max(axis=0)])
    outward = np.array([-1.0, -1.0, 1.0, 1.0])
    near = np.asarray(place.bounds)
    grown = shapely.buffer(place, SNAP_TOLERANCE)
    rim_box = drawn + outward  # a rectangle a metre beyond all the line work: the outside
    x0, y0, x1, y1 = rim_box  # of the windowed work is the face it closes around that work
    rim = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    tree: shapely.STRtree | None = None
    margin = np.full(4, first_margin)
    while True:
        window = near + margin * outward
        beyond = (window - drawn) * outward > 2 * SNAP_TOLERANCE  # past every line
        if beyond.all():
            faces = _faces(lines, loose=False)[0]
            return [f for f, m in zip(faces, shapely.intersects(faces, place), strict=True) if m]
        if tree is None:
            index = np.repeat(np.arange(len(lines)), lengths)
            tree = shapely.STRtree(shapely.linestrings(points, indices=index))
        reach = window + 2 * SNAP_TOLERANCE * outward
        kept = np.flatnonzero((low[:, 0] <= reach[2]) & (high[:, 0] >= reach[0])
                              & (low[:, 1] <= reach[3]) & (high[:, 1] >= reach[1]))
        kept_work = shapely.multilinestrings(tree.geometries[kept])
        shapely.prepare(kept_work)
        passing = tree.query(kept_work, predicate="dwithin", distance=4 * SNAP_TOLERANCE)
        every = _faces([lines[k] for k in np.union1d(kept, passing)] + [rim], loose=False)[0]
        box = shapely.bounds(every).reshape(-1, 4)
        around = ((box - rim_box) * outward >= -SNAP_TOLERANCE).all(axis=1)  # the outside
        faces = [f for f, a in zip(every, around, strict=True) if not a]
        box = box[~around]
        meets = shapely.intersects(faces, grown) if faces else np.zeros(0, bool)
        crosses = (box - window) * outward > -2 * SNAP_TOLERANCE  # (face, side)
        grow = crosses[meets].any(axis=0)
        view = np.where(outward > 0, np.minimum(window, rim_box), np.maximum(window, rim_box))
        for outside in (f for f, a in zip(every, around, strict=True) if a):
            for part in shapely.get_parts(shapely.intersection(outside, shapely.box(*view))):
                if shapely.intersects(part, grown):
                    sides = (np.asarray(part.bounds) - view) * outward > -2 * SNAP_TOLERANCE
                    if not (sides & beyond).any():  # (none: not the outside, no face either)
                        grow |= sides
        if not grow.any():
            return [f for f, m, c in zip(faces, meets, crosses.any(axis=1), strict=True)
                    if m and not c and shapely.intersects(f, place)]
        grow &= ~beyond  # (a side past every line only ever holds the outside)
        margin = np.where(grow, 2 * margin, margin) if grow.any() else np.full(4, np.inf)


def _wall_bodies(faces: Sequence[Polygon]) -> list[Polygon]:
    """The faces no wider than :data:`MAX_WALL_THICKNESS` (:func:`_width`). A face whose point
    on surface lies farther than half that width from its boundary, by more than the circle's
    tolerance, is wider for certain: rooms are settled without the circle (the costly part)."""
    if not faces:
        return []
    inner = shapely.distance(shapely.point_on_surface(faces), shapely.boundary(faces))
    wide = inner - 2 * SNAP_TOLERANCE > MAX_WALL_THICKNESS / 2
    return [f for f, sure in zip(faces, wide, strict=True)
            if not sure and _width(f) <= MAX_WALL_THICKNESS]


def _width(face: Polygon) -> float:
    """Twice the radius of the largest circle inside ``face``: how thick a region is."""
    circle = shapely.maximum_inscribed_circle(face, tolerance=SNAP_TOLERANCE)
    return 2 * float(circle.length) if not math.isnan(circle.length) else 0.0
