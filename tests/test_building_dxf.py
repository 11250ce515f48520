"""DXF floor plans through ezdxf: the office drawn in CAD, a real office floor, broken files.

References: the GeoJSON and SVG offices (same free space), and ezdxf's own reading of the real
drawing's entities (layer counts, extents, wall polylines) with shapely, not our reader.
"""

from __future__ import annotations

import subprocess
import sys
from collections import Counter
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import shapely
from conftest import assert_sight_stops_at, plan_digest, skip_unless_pinned_versions
from ezdxf import bbox
from shapely.geometry import Polygon

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import bundled_map, plan_from_dxf
from roadmap_stealth.loaders.dxf import layer_role

ROOT = Path(__file__).resolve().parent.parent
REAL = Path(__file__).parent / "data" / "real" / "dxf" / "wrld-example-office.dxf"


def test_the_office_in_dxf_geojson_and_svg_is_one_free_space():
    dxf = load_plan(bundled_map("office.dxf"))
    geo = load_plan(bundled_map("office.geojson"))
    svg = load_plan(bundled_map("office.svg"))
    assert dxf.format == "dxf" and dxf.units == "m"
    for other in (geo, svg):
        assert dxf.free.symmetric_difference(other.free).area < 1e-9
    kinds = Counter(e.dxftype() for e in ezdxf.readfile(bundled_map("office.dxf")).modelspace())
    assert {"LWPOLYLINE", "POLYLINE", "LINE", "HATCH", "INSERT"} <= set(kinds)
    assert ezdxf.readfile(bundled_map("office.dxf")).header["$INSUNITS"] == 4  # millimetres


def test_the_office_script_draws_the_bundled_file(tmp_path):
    out = tmp_path / "office.dxf"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "make_office_dxf.py"), "-o", str(out)],
                   check=True, capture_output=True)
    assert load_plan(out).free.symmetric_difference(
        load_plan(bundled_map("office.dxf")).free).area < 1e-12


@pytest.fixture(scope="module")
def office_floor():
    return load_plan(REAL)


def test_real_drawing_units_extents_and_layers(office_floor):
    doc = ezdxf.readfile(REAL)
    assert doc.header["$INSUNITS"] == 4
    lo, hi = bbox.extents(doc.modelspace().query('*[layer=="floor"]'))
    minx, miny, maxx, maxy = office_floor.bounds
    assert (minx, miny, maxx, maxy) == pytest.approx((lo.x / 1e3, lo.y / 1e3, hi.x / 1e3,
                                                      hi.y / 1e3), abs=0.05)
    extent = (hi.x - lo.x) * (hi.y - lo.y) / 1e6
    assert 0.4 * extent < office_floor.area < extent  # walls, furniture and the atrium void
    walls = sum(1 for e in doc.modelspace() if e.dxf.layer == "wall")
    assert walls == 138 and office_floor.role_counts["wall"] >= walls  # plus walls in blocks
    assert office_floor.role_counts["door"] > 80  # 83 door blocks, a few loose door lines
    assert any("millimetres" in n for n in office_floor.notes)


def test_real_drawing_reads_as_pinned(office_floor):
    """The real drawing's free and sight geometry, notes and counts, byte for byte as the
    reading by transformed copies of every block entity gave them."""
    skip_unless_pinned_versions()
    assert plan_digest(office_floor) == "e047da8053e1c699"
    assert plan_digest(load_plan(bundled_map("office.dxf"))) == "966edc5ea1153632"


def test_real_drawing_sight_stops_at_its_wall_polylines(office_floor):
    """Segments crossing a closed wall polyline of the drawing (read by ezdxf, doors' extents
    cut out) by more than 5 cm are never lines of sight."""
    doc = ezdxf.readfile(REAL)
    msp = doc.modelspace()
    walls = shapely.union_all([
        shapely.make_valid(Polygon(np.asarray(e.get_points("xy")) / 1e3))
        for e in msp.query('LWPOLYLINE[layer=="wall"]') if e.closed and len(e) >= 3])
    doors = shapely.union_all([
        shapely.box(*(np.array([b.extmin.x, b.extmin.y, b.extmax.x, b.extmax.y]) / 1e3))
        for b in (bbox.extents([e]) for e in msp.query('INSERT[layer=="doors"]')) if b.has_data])
    walls = walls.difference(doors.buffer(0.3))
    assert assert_sight_stops_at(office_floor, walls, seed=8, pairs=150, depth=0.05) > 20


def test_layer_names_and_rules():
    assert layer_role("A-WALL-EXTR", {}) == "wall"
    assert layer_role("windows line", {}) == "window"
    assert layer_role("Furniture", {}) == "obstacle"
    assert layer_role("Flooring", {}) == "floor"
    assert layer_role("plants", {}) is None
    assert layer_role("plants", {"plants": "barrier"}) == "barrier"


def test_windows_line_ends_read_the_same(tmp_path):
    """A DXF saved on Windows (CR LF line ends) is the same drawing: the text reader once saw
    an empty one and refused a real plan with "no closed region"."""
    data = bundled_map("office.dxf").read_bytes().replace(b"\r\n", b"\n")
    crlf = tmp_path / "office-crlf.dxf"
    crlf.write_bytes(data.replace(b"\n", b"\r\n"))
    plan = load_plan(crlf)
    assert shapely.equals(plan.free, load_plan(bundled_map("office.dxf")).free)


def _dxf(build) -> bytes:
    import io

    doc = ezdxf.new("R2010", units=6)
    build(doc.modelspace())
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode()


def test_broken_dxf_inputs_are_one_line_errors(tmp_path, capsys):
    lone_line = _dxf(lambda m: m.add_line((0, 0), (5, 5), dxfattribs={"layer": "wall"}))
    with pytest.raises(FloorPlanError, match="no closed region"):
        plan_from_dxf(lone_line, "x.dxf")
    room = _dxf(lambda m: m.add_lwpolyline([(0, 0), (4, 0), (4, 3), (0, 3)], close=True,
                                           dxfattribs={"layer": "floor"}))
    assert plan_from_dxf(room, "r.dxf").area == pytest.approx(12)
    with pytest.raises(FloorPlanError, match="name no layer"):
        plan_from_dxf(room, "r.dxf", layers="ghost:wall")
    with pytest.raises(FloorPlanError, match="not NAME:ROLE"):
        plan_from_dxf(room, "r.dxf", layers="ghost")
    path = tmp_path / "garbage.dxf"
    path.write_bytes(b"\x00\x01 this is not a drawing")
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "garbage.dxf" in err[0]


def test_walls_drawn_as_double_lines_enclose_their_rooms():
    """No floor layer: a room whose walls are two concentric polylines 0.2 m apart; the floor
    is what the walls enclose and the wall body (thin) is not free."""
    def build(m):
        m.add_lwpolyline([(0, 0), (10, 0), (10, 6), (0, 6)], close=True,
                         dxfattribs={"layer": "wall"})
        m.add_lwpolyline([(0.2, 0.2), (9.8, 0.2), (9.8, 5.8), (0.2, 5.8)], close=True,
                         dxfattribs={"layer": "wall"})
    plan = plan_from_dxf(_dxf(build), "d.dxf")
    assert plan.area == pytest.approx(9.6 * 5.6)


def test_paving_drawn_up_to_the_walls_is_floor_but_a_pool_is_not(tmp_path):
    """A floor layer of 1 m tiles whose edge row is closed only by the wall (as the Barcelona
    Pavilion's paving is), and a 15 m^2 basin the paving and a wall surround: the tiles are
    floor, the basin (larger than any tile) is not."""
    def build(msp):
        for x in (1, 2, 3):
            msp.add_line((x, 0), (x, 3), dxfattribs={"layer": "Flooring"})
        for y in (0, 1, 2, 3):
            end = (8, y) if y in (0, 3) else (3, y)  # the outer edges run on round the basin
            msp.add_line((0, y), end, dxfattribs={"layer": "Flooring"})
        for x0, x1 in ((-0.2, 0.0), (8.0, 8.2)):  # wall bodies at both ends
            msp.add_lwpolyline([(x0, -0.2), (x1, -0.2), (x1, 3.2), (x0, 3.2)], close=True,
                               dxfattribs={"layer": "Walls"})
    path = tmp_path / "paving.dxf"
    path.write_bytes(_dxf(build))
    plan = load_plan(path)
    assert plan.area == pytest.approx(9.0)
    assert plan.contains(0.5, 1.5) and not plan.contains(5.0, 1.5)
