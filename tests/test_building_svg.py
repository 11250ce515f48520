"""SVG from real tools: CubiCasa5k annotations (real files), whole-token markings, drawings
that mark nothing (Inkscape line work).

The CubiCasa reference is computed without our SVG reader: ElementTree and shapely on the
file's own ``points``, the y axis flipped with the viewBox, scaled by the room labels.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely
import shapely.affinity
from conftest import assert_sight_stops_at
from shapely.geometry import Polygon

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import plan_from_svg
from roadmap_stealth.loaders.svg import DOOR_SLACK
from roadmap_stealth.visibility import sees

REAL = Path(__file__).parent / "data" / "real" / "cubicasa"
DEV = ["model.svg", "example_2.svg"]
HELD_OUT = ["example.svg"]
NS = "{http://www.w3.org/2000/svg}"


def _matrix(elem) -> np.ndarray:
    """The element's own ``transform`` (CubiCasa writes only ``matrix(a,b,c,d,e,f)``)."""
    found = re.search(r"matrix\(([^)]*)\)", elem.get("transform") or "")
    if not found:
        return np.eye(3)
    a, b, c, d, e, f = (float(v) for v in re.split(r"[\s,]+", found.group(1).strip()))
    return np.array([[a, c, e], [b, d, f], [0, 0, 1]])


def _reference(path: Path, floor: int = 0):
    """Regions by CubiCasa class in plan metres (y up), read with ElementTree: each element's
    own polygon children (furniture: those of its BoundaryPolygon group), transforms applied."""
    root = ET.parse(path).getroot()
    height = float(root.get("viewBox").split()[3])
    floors = [e for e in root.iter() if "Floorplan" in (e.get("class") or "").split()]
    out: dict[str, list] = {}

    def walk(elem, m):
        m = m @ _matrix(elem)
        classes = (elem.get("class") or "").split()
        if classes:
            holder, hm = elem, m
            if classes[0] == "FixedFurniture":
                holder = next((c for c in elem if "BoundaryPolygon" in (c.get("class") or "")),
                              elem)
                hm = m @ _matrix(holder) if holder is not elem else m
            for child in holder:
                if child.tag == f"{NS}polygon" and child.get("points"):
                    nums = [float(v) for v in re.split(r"[\s,]+", child.get("points").strip())]
                    xy = hm @ _matrix(child) @ np.vstack([nums[0::2], nums[1::2],
                                                          np.ones(len(nums) // 2)])
                    pts = np.column_stack([xy[0], height - xy[1]])
                    out.setdefault(classes[0], []).append(shapely.make_valid(Polygon(pts)))
        for child in elem:
            walk(child, m)

    chain, parents = [], {c: p for p in root.iter() for c in p}
    node = floors[floor]
    while node is not None:
        chain.append(node)
        node = parents.get(node)
    m = np.eye(3)
    for node in reversed(chain[1:]):
        m = m @ _matrix(node)
    walk(floors[floor], m)
    return out


def _union(regions, *kinds):
    return shapely.union_all([g for k in kinds for g in regions.get(k, [])])


def _doors(reg):
    """Door polygons widened by the documented slack (CubiCasa draws doors a hair thinner than
    their walls), in drawing units (0.01 m)."""
    return _union(reg, "Door").buffer(DOOR_SLACK / 0.01, join_style="mitre")


def _scaled(geom, s):
    return shapely.affinity.scale(geom, s, s, origin=(0, 0))


@pytest.mark.parametrize("name", DEV + HELD_OUT)
def test_cubicasa_free_area_matches_an_independent_reading(name):
    inferred = load_plan(REAL / name)
    assert inferred.reading == "CubiCasa5k"
    note = next(n for n in inferred.notes if "room dimension label" in n)
    s = 0.01  # CubiCasa drawings are a centimetre per unit (the labels say so)
    assert float(re.search(r"= ([\d.]+) m", note).group(1)) == pytest.approx(s, rel=1e-3)
    assert inferred.area == pytest.approx(load_plan(REAL / name, scale=s).area, rel=2e-3)
    plan = load_plan(REAL / name, scale=s)
    reg = _reference(REAL / name)
    openings = _doors(reg).union(_union(reg, "Window"))
    walls = _union(reg, "Wall", "Column").difference(openings)
    drawn = _union(reg, "Space", "Wall", "Door", "Window")
    motion = drawn.difference(walls).difference(
        _union(reg, "Window", "Railing", "Stairs", "FixedFurniture").difference(_doors(reg)))
    assert plan.area == pytest.approx(_scaled(motion, s).area, rel=5e-3)
    assert len(plan.polygons) <= 4  # doorways join the rooms (closets and outdoor bits apart)
    # walls block sight, windows block motion only
    wall_m = _scaled(walls, s)
    # slivers where the reference and svgelements disagree on a corner (measured 0.06-0.2% of
    # the wall area on these files): far below one wall's area
    assert plan.sight_space.intersection(wall_m).area < 5e-3 * wall_m.area
    window_m = _scaled(_union(reg, "Window").difference(_doors(reg)), s)
    assert plan.free.intersection(window_m).area < 1e-6
    assert plan.sight_space.intersection(window_m).area > 0.5 * window_m.area


@pytest.mark.parametrize("name", ["example_2.svg", "example.svg"])
def test_cubicasa_rooms_do_not_see_through_walls(name):
    plan = load_plan(REAL / name, scale=0.01)
    reg = _reference(REAL / name)
    walls = _scaled(_union(reg, "Wall", "Column").difference(
        _doors(reg).union(_union(reg, "Window"))), 0.01)
    assert assert_sight_stops_at(plan, walls, seed=5, pairs=200, depth=0.02) > 30


def test_cubicasa_levels(capsys):
    first = load_plan(REAL / "model.svg")
    second = load_plan(REAL / "model.svg", level="Floor-2")
    assert load_plan(REAL / "model.svg", level="2").area == pytest.approx(second.area)
    reg = _reference(REAL / "model.svg", floor=1)
    assert second.area < _scaled(_union(reg, "Space", "Wall", "Door", "Window"), 0.01).area
    assert abs(first.area - second.area) > 1
    assert main(["info", str(REAL / "model.svg"), "--level", "Floor-9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no level 'Floor-9'" in err[0] and "Floor-1, Floor-2" in err[0]


SVG = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">{}</svg>'


def test_markings_match_whole_tokens_not_substrings():
    body = ('<rect class="boundary" width="100" height="100"/>'
            '<g class="BoundaryPolygon"><rect x="10" y="10" width="10" height="10" '
            'fill="none" stroke="black"/></g>'
            '<rect id="wallpaper-sample" x="40" y="40" width="10" height="10" fill="none"/>'
            '<rect id="outer-wall" x="0" y="60" width="100" height="2" fill="none"/>')
    plan = plan_from_svg(SVG.format(body).encode())
    assert plan.area == pytest.approx(100 * 100 - 100 * 2)


def test_glass_in_svg_blocks_motion_only():
    body = ('<rect class="boundary" width="100" height="100"/>'
            '<rect class="glass" x="49" y="0" width="2" height="100"/>')
    plan = plan_from_svg(SVG.format(body).encode())
    assert plan.sight is not None and plan.free.geom_type == "MultiPolygon"
    assert sees(plan, (10, 50), (90, 50))


def test_unmarked_line_drawing_encloses_the_floor():
    """An Inkscape-style plan: walls are unmarked stroked paths, nothing marks a boundary."""
    body = ('<path d="M 10 10 H 90 V 90 H 10 Z" fill="none" stroke="#000" stroke-width="2"/>'
            '<path d="M 50 10 V 60" fill="none" stroke="#000" stroke-width="2"/>')
    plan = plan_from_svg(SVG.format(body).encode())
    assert any("region the walls enclose" in n for n in plan.notes)
    assert plan.area == pytest.approx(78 * 78 - 2 * 49)  # inside the 2-wide outer wall
    # y points up: the partition runs from the north wall (y = 89) down to y = 40
    assert not sees(plan, (30, 70), (70, 70))
    assert sees(plan, (30, 20), (70, 20))
    with pytest.raises(FloorPlanError, match="no boundary shape"):
        plan_from_svg(SVG.format('<path d="M 0 0 L 50 50" stroke="#000"/>').encode())
