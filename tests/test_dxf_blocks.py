"""Block references placed without copies: a block's LINEs are read once and each INSERT places
them with one matrix product; its ELLIPSEs and LWPOLYLINEs go through ezdxf's construction
tools straight into paths. The reference is ezdxf's own explosion (``Insert.virtual_entities``:
a transformed copy of each entity), which every point drawn must match float for float, and
the plans read both ways must be the same geometry byte for byte (WKB), with the same notes and
counts.
"""

from __future__ import annotations

import io
import math

import ezdxf
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.loaders import bundled_map, dxf_blocks, plan_from_dxf
from roadmap_stealth.loaders import dxf as dxf_loader

coordinate = st.floats(-50, 50, allow_nan=False, width=64)
scale = st.sampled_from([1.0, -1.0, 0.5999999999767169, -10.0, 100.0, 2.5, -0.25])
placement = st.tuples(coordinate, coordinate, st.floats(0, 360), scale, scale)


def _xy(points) -> bytes:
    return np.array([(v.x, v.y) for v in points], dtype=float).reshape(-1, 2).tobytes()


def _reference_polylines(layout) -> list[bytes]:
    """What every drawn entity of ``layout`` flattens to, INSERTs exploded by ezdxf's
    ``virtual_entities`` (nested INSERTs likewise): a LINE's end points, a curve's or
    polyline's path flattened to the loader's tolerance."""
    from ezdxf import path as dxfpath

    out: list[bytes] = []
    for entity in layout:
        kind = entity.dxftype()
        if kind == "INSERT":
            out.extend(_reference_polylines(list(entity.virtual_entities())))
        elif kind == "LINE":
            out.append(_xy([entity.dxf.start, entity.dxf.end]))
        elif kind in dxf_loader.PATH_KINDS:
            try:
                path = dxfpath.make_path(entity)
            except ValueError:  # a degenerate curve (a null axis) draws nothing, as in the loader
                continue
            out.append(_xy(path.flattening(dxf_loader.FLATTEN_TOLERANCE)))
    return out


def _placed_polylines(msp) -> list[bytes]:
    """The same, as the loader explodes the drawing (every layer given a role)."""
    from ezdxf import path as dxfpath

    roles = dxf_loader._LayerRoles({})
    return [np.ascontiguousarray(line).tobytes()
            for entity, _layer, _group in dxf_loader._entities(msp, roles, {}, None)
            for line in dxf_loader._polylines(entity, 1.0, dxfpath)]


def _blocks(doc, ends, ellipse, polyline, inner) -> None:
    """LEAF: LINEs (some off the plane), an ELLIPSE arc, a LWPOLYLINE with bulges; OUTER:
    a LINE and LEAF placed by ``inner``."""
    leaf = doc.blocks.new("LEAF")
    for x0, y0, x1, y1, z in ends:
        leaf.add_line((x0, y0, z), (x1, y1, 0.0), dxfattribs={"layer": "0"})
    cx, cy, ax, ay, ratio, start = ellipse
    leaf.add_ellipse((cx, cy), (ax, ay), ratio, start, start + 2.5)
    points, closed, elevation, extrusion = polyline
    attribs = {"elevation": elevation, "extrusion": extrusion}
    leaf.add_lwpolyline(points, format="xyb", close=closed, dxfattribs=attribs)
    outer = doc.blocks.new("OUTER")
    outer.add_line((0, 0), (1, 2), dxfattribs={"layer": "wall"})
    x, y, angle, sx, sy = inner
    outer.add_blockref("LEAF", (x, y), dxfattribs={"rotation": angle, "xscale": sx,
                                                   "yscale": sy})


@settings(max_examples=60, deadline=None)
@given(ends=st.lists(st.tuples(coordinate, coordinate, coordinate, coordinate,
                               st.sampled_from([0.0, 0.0, 1.5])), min_size=1, max_size=6),
       ellipse=st.tuples(coordinate, coordinate, st.floats(0.5, 9), st.floats(-9, 9),
                         st.floats(0.1, 1.0), st.floats(0, 6)),
       polyline=st.tuples(st.lists(st.tuples(coordinate, coordinate,
                                             st.sampled_from([0.0, 0.0, 0.5, -1.0])),
                                   min_size=2, max_size=5),
                          st.booleans(), st.sampled_from([0.0, 2.0]),
                          st.sampled_from([(0, 0, 1), (0, 0, -1), (0.6, 0, 0.8)])),
       place=placement, inner=placement)
def test_placed_entities_are_ezdxfs_own_transformed_copies(ends, ellipse, polyline, place,
                                                           inner):
    """Rotated, mirrored, non-uniformly scaled and nested INSERTs of a block of LINEs, an
    ELLIPSE and a LWPOLYLINE (elevated, with bulges, in a flipped or tilted OCS): every point
    the loader draws is the float ezdxf's own explosion gives."""
    doc = ezdxf.new("R2010", units=6)
    _blocks(doc, ends, ellipse, polyline, inner)
    msp = doc.modelspace()
    x, y, angle, sx, sy = place
    attribs = {"layer": "wall", "rotation": angle, "xscale": sx, "yscale": sy}
    msp.add_blockref("LEAF", (x, y), dxfattribs=attribs)
    msp.add_blockref("OUTER", (y, x), dxfattribs=attribs)
    assert _placed_polylines(msp) == _reference_polylines(msp)


def _general_way(monkeypatch) -> None:
    """Read every block entity as ezdxf explodes it: a transformed copy each time."""
    read = dxf_blocks.BlockLines.__init__

    def no_lines(self, block):
        read(self, block)
        self.line_at = {}

    monkeypatch.setattr(dxf_blocks.BlockLines, "__init__", no_lines)
    monkeypatch.setattr(dxf_blocks, "_placed_path", lambda child, m, kind, layer: None)


def _digest(plan) -> tuple:
    return (shapely.to_wkb(plan.free), None if plan.sight is None else shapely.to_wkb(plan.sight),
            plan.notes, plan.role_counts)


def _furnished_office() -> bytes:
    """Rooms walled by a block inserted rotated and mirrored, door blocks (leaf and swing),
    chairs and tables on layer 0 inside blocks on the furniture layer, a window pane."""
    doc = ezdxf.new("R2010", units=4)  # millimetres
    wall = doc.blocks.new("WALLRUN")
    wall.add_line((0, 0), (4000, 0))
    wall.add_line((0, 200), (4000, 200))
    wall.add_line((0, 0), (0, 200))
    wall.add_line((4000, 0), (4000, 200))
    door = doc.blocks.new("DOOR")
    door.add_line((0, 0), (900, 0))
    door.add_arc((0, 0), 900, 0, 90)
    chair = doc.blocks.new("CHAIR")
    for a, b in (((0, 0), (450, 0)), ((450, 0), (450, 450)), ((450, 450), (0, 450)),
                 ((0, 450), (0, 0))):
        chair.add_line(a, b)
    chair.add_circle((225, 225), 100)
    table = doc.blocks.new("TABLE")
    table.add_lwpolyline([(0, 0), (1600, 0), (1600, 800), (0, 800)], close=True)
    table.add_blockref("CHAIR", (200, -500))
    table.add_blockref("CHAIR", (1400, 1300), dxfattribs={"rotation": 180})
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (12000, 0), (12000, 8000), (0, 8000)], close=True,
                       dxfattribs={"layer": "floor"})
    for k in range(3):
        msp.add_blockref("WALLRUN", (k * 4000, 4000), dxfattribs={"layer": "A-WALL"})
    msp.add_blockref("WALLRUN", (6000, 0), dxfattribs={"layer": "A-WALL", "rotation": 90})
    msp.add_blockref("WALLRUN", (6200, 8000), dxfattribs={"layer": "A-WALL", "rotation": 270,
                                                          "xscale": -1})
    msp.add_blockref("DOOR", (2000, 4000), dxfattribs={"layer": "doors"})
    msp.add_blockref("DOOR", (6000, 2000), dxfattribs={"layer": "doors", "rotation": 90,
                                                       "xscale": -1})
    for k, (x, y) in enumerate(((1000, 1000), (7500, 1500), (8000, 6000))):
        msp.add_blockref("TABLE", (x, y), dxfattribs={"layer": "furniture",
                                                      "rotation": 30 * k})
    msp.add_line((12000, 1000), (12000, 3000), dxfattribs={"layer": "window"})
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode()


@pytest.mark.parametrize("drawing", ["furnished", "office.dxf"])
def test_the_plan_is_the_one_read_by_transformed_copies(drawing, monkeypatch):
    data = (_furnished_office() if drawing == "furnished"
            else bundled_map("office.dxf").read_bytes())
    placed = plan_from_dxf(data, drawing)
    _general_way(monkeypatch)
    copied = plan_from_dxf(data, drawing)
    assert _digest(placed) == _digest(copied)
    assert placed.role_counts["obstacle"] > 0 or drawing != "furnished"


def test_a_furnished_drawing_reads_its_blocks():
    """The synthetic drawing above means what it draws: walls split the floor into rooms joined
    by the doors; the tables and chairs in blocks (nested, rotated) are obstacles."""
    plan = plan_from_dxf(_furnished_office(), "furnished")
    assert plan.role_counts["door"] == 2 and plan.role_counts["wall"] == 20
    assert plan.role_counts["obstacle"] == 3 * (1 + 2 * 5)  # a table, two chairs (4 lines, a ring)
    assert 0.5 * 96 < plan.area < 96
    x, y = 1.0 + 0.8 * math.cos(0.0), 1.0 + 0.4  # inside the first table
    assert not plan.contains(x, y)
