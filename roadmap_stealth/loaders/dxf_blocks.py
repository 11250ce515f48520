"""Block references (INSERT) of a DXF drawing, exploded for :mod:`.dxf`.

A real plan draws its furniture, doors and wall runs as blocks inserted hundreds of times, so
an explosion is most of the reading. ezdxf explodes an INSERT by copying each entity of the
block and transforming the copy; this module gives the same floats for less:

* a block's LINEs are read once (:class:`BlockLines`) and placed per INSERT by one matrix
  product in ezdxf's own arithmetic and order (:class:`PlacedLine`);
* an ELLIPSE or a LWPOLYLINE is transformed by ezdxf's own construction tools without copying
  the entity, straight into the path the loader flattens (:class:`PlacedPath`);
* everything else is copied and transformed as ezdxf does it (:func:`transformed`), without
  the copy's XDATA, application data and extension dictionaries, which no geometry reads.

Anything the short ways cannot settle exactly as ezdxf would (a degenerate transform, a
non-uniform scaling of a polyline with arcs) goes the general way.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..errors import FloorPlanError


class PlacedLine(NamedTuple):
    """A block's LINE placed by an INSERT: its end points in drawing units, (2, 2)."""

    points: np.ndarray
    layer: str

    def dxftype(self) -> str:
        return "LINE"


class PlacedPath(NamedTuple):
    """A block's ELLIPSE or LWPOLYLINE placed by an INSERT: the ezdxf path its transformed
    copy would make (None: it draws nothing, as that copy's path would fail)."""

    path: Any
    layer: str
    kind: str

    def dxftype(self) -> str:
        return self.kind


#: What :func:`exploded` can give in place of an ezdxf entity.
PLACED = (PlacedLine, PlacedPath)


class BlockLines:
    """A block definition's entities (ATTDEFs left out: ezdxf leaves them out too, they are
    the INSERT's attribs), their kinds and layers, with the end points of its LINEs read once,
    (k, 2, 3) in block coordinates, so that each INSERT places them by one matrix product
    instead of copying and transforming every line (most entities of a drawing's blocks are
    lines)."""

    def __init__(self, block: Any) -> None:
        self.children = [c for c in block if c.dxftype() != "ATTDEF"]
        self.kinds = [c.dxftype() for c in self.children]
        self.layers = [c.dxf.get("layer", "0") for c in self.children]
        ends: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
        self.line_at: dict[int, int] = {}  # child position -> row of ``ends``
        for k, (child, kind) in enumerate(zip(self.children, self.kinds, strict=True)):
            if kind != "LINE":
                continue
            try:
                start, end = tuple(child.dxf.start), tuple(child.dxf.end)
            except Exception:  # noqa: S112  a broken line goes the general way
                continue
            self.line_at[k] = len(ends)
            ends.append((start, end))
        self.ends = np.array(ends, dtype=float).reshape(-1, 2, 3)

    def placed(self, m: Any) -> np.ndarray:
        """The LINEs' end points under the 4 x 4 matrix ``m``, (k, 2, 2): the arithmetic of
        ezdxf's ``Matrix44.transform`` (``x m0 + y m4 + z m8 + m12``), in its order, so each
        coordinate is the float a transformed copy of the LINE would hold."""
        v = tuple(m)
        x, y, z = self.ends[..., 0], self.ends[..., 1], self.ends[..., 2]
        return np.stack([x * v[0] + y * v[4] + z * v[8] + v[12],
                         x * v[1] + y * v[5] + z * v[9] + v[13]], axis=-1)


def exploded(insert: Any, wanted: Callable[[str, str], bool], source: str | None,
             blocks: dict[int, BlockLines]) -> list[Any]:
    """The entities of an INSERT's block, in the block's order: those ``wanted`` (by kind and
    own layer) as
    ``insert.virtual_entities()`` yields them (ezdxf's copy, then its transform to the
    INSERT's place; a LINE, ELLIPSE or LWPOLYLINE placed without the copy), the others
    untransformed. Copying is most of an explosion (hatch boundaries and nested blocks are
    deep copies), and a door's hatches, text and furniture layers without a role are never
    drawn. ``blocks`` keeps each block definition's :class:`BlockLines`."""
    from ezdxf.entities.copy import CopyNotSupported

    try:
        block = insert.block()
        if block is None:
            raise ValueError(f"block {insert.dxf.get('name', '?')!r} is not defined")
        content = blocks.get(id(block))
        if content is None:
            content = blocks[id(block)] = BlockLines(block)
        m = insert.matrix44()
        placed = content.placed(m) if content.line_at else None
        out: list[Any] = []
        for k, (child, kind, layer) in enumerate(zip(content.children, content.kinds,
                                                      content.layers, strict=True)):
            if not wanted(kind, layer):
                out.append(child)
                continue
            row = content.line_at.get(k)
            if row is not None:
                out.append(PlacedLine(placed[row], layer))
                continue
            path = _placed_path(child, m, kind, layer)
            if path is not None:
                out.append(path)
                continue
            try:
                copy = child.copy(copy_strategy=_geometry_copy())
            except CopyNotSupported:
                if hasattr(child, "virtual_entities"):
                    out.extend(t for part in child.virtual_entities()
                               for t in transformed(part, m))
                continue
            if hasattr(copy, "remove_association"):
                copy.remove_association()
            out.extend(transformed(copy, m))
        return out
    except FloorPlanError:
        raise
    except Exception as exc:  # ezdxf raises assorted errors on broken blocks
        raise FloorPlanError(f"cannot explode block {insert.dxf.get('name', '?')!r}: "
                             f"{type(exc).__name__}: {exc}", source) from None


def _placed_path(child: Any, m: Any, kind: str, layer: str) -> PlacedPath | None:
    """An ELLIPSE or LWPOLYLINE under ``m`` as the path ezdxf makes of its transformed copy,
    computed from the entity's own attributes by the steps ``Ellipse.transform`` and
    ``LWPolyline.transform`` take and that ``make_path`` then reads back; None (the general
    way) for other kinds and for whatever those steps would refuse or repair. ``kind`` and
    ``layer``: the child's."""
    try:
        if kind == "ELLIPSE":
            build = _ellipse_path(child, m)
        elif kind == "LWPOLYLINE":
            build = _lwpolyline_path(child, m)
        else:
            return None
    except Exception:  # noqa: BLE001  the general way settles (or reports) it as before
        return None
    if build is None:
        return None
    try:
        path = build()
    except Exception:  # noqa: BLE001  make_path fails on it too: it draws nothing
        path = None
    return PlacedPath(path, layer, kind)


def _ellipse_path(child: Any, m: Any) -> Callable[[], Any] | None:
    """``Ellipse.transform`` (its construction tool transformed, then stored as DXF
    attributes) and ``make_path`` (a construction tool of those attributes, as an ellipse
    path); None where storing would repair or refuse a value."""
    from ezdxf import path as dxfpath
    from ezdxf.entities.ellipse import is_valid_ratio
    from ezdxf.math import NULLVEC, ConstructionEllipse

    tool = child.construction_tool()
    tool.transform(m)
    a = tool.dxfattribs()
    if (not is_valid_ratio(a["ratio"]) or NULLVEC.isclose(a["major_axis"])
            or NULLVEC.isclose(a["extrusion"])):
        return None

    def build() -> Any:
        stored = ConstructionEllipse(a["center"], a["major_axis"], a["extrusion"], a["ratio"],
                                     a["start_param"], a["end_param"])
        path = dxfpath.Path()
        dxfpath.add_ellipse(path, stored, segments=1, reset=True)
        return path

    return build


def _lwpolyline_path(child: Any, m: Any) -> Callable[[], Any] | None:
    """``LWPolyline.transform`` (each OCS vertex through ``OCSTransform``, the elevation
    from the first, the new extrusion) and ``make_path`` (a 2D polyline in that OCS); None
    for a non-uniform scaling of arcs (ezdxf explodes those) or a null extrusion."""
    from ezdxf import path as dxfpath
    from ezdxf.math import NULLVEC, OCS, OCSTransform

    ocs = OCSTransform(child.dxf.extrusion, m)
    if not ocs.scale_uniform and child.has_arc:
        return None
    vertices = [ocs.transform_vertex(v) for v in child.vertices_in_ocs()]
    points = [(v.x, v.y, p[4]) for v, p in zip(vertices, child.lwpoints, strict=True)]
    elevation = vertices[0].z if vertices else child.dxf.elevation
    extrusion = ocs.new_extrusion
    if NULLVEC.isclose(extrusion):
        return None
    closed = child.closed

    def build() -> Any:
        path = dxfpath.Path()
        dxfpath.add_2d_polyline(path, points, close=closed, ocs=OCS(extrusion),
                                elevation=elevation, segments=1)
        return path

    return build


@functools.cache
def _geometry_copy() -> Any:
    """ezdxf's copy strategy without what a drawn entity's geometry never reads: XDATA,
    application data, extension dictionaries, proxy graphics, the link to the source (deep
    copies of XDATA were a fifth of copying a block's entities)."""
    from ezdxf.entities.copy import CopySettings, CopyStrategy

    return CopyStrategy(CopySettings(copy_extension_dict=False, copy_xdata=False,
                                     copy_appdata=False, copy_proxy_graphic=False,
                                     set_source_of_copy=False))


def transformed(entity: Any, m: Any) -> list[Any]:
    """``entity`` transformed by ``m`` as ezdxf's block explosion does it: an arc or circle
    scaled non-uniformly becomes an ellipse, a polyline with arcs its parts, an INSERT that the
    transform cannot express its own block's entities; what cannot be transformed is left out."""
    from ezdxf.entities import Ellipse
    from ezdxf.explode import virtual_block_reference_entities
    from ezdxf.math import ABS_TOL
    from ezdxf.math.transformtools import InsertTransformationError, NonUniformScalingError

    try:
        entity.transform(m)
    except NotImplementedError:
        return []
    except NonUniformScalingError:
        kind = entity.dxftype()
        if kind in ("ARC", "CIRCLE"):
            return [Ellipse.from_arc(entity).transform(m)] if abs(
                entity.dxf.radius) > ABS_TOL else []
        if kind in ("LWPOLYLINE", "POLYLINE"):
            return [t for part in entity.virtual_entities() for t in transformed(part, m)]
        return []
    except InsertTransformationError:
        return [t for part in virtual_block_reference_entities(entity)
                for t in transformed(part, m)]
    return [entity]
