"""SVG loader: safety, conventions (roles, fill rules, transforms, y flip, scale), curves,
and a differential check against the GeoJSON loader on the same drawings."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, box

from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.loaders import bundled_map, load_plan, plan_from_svg
from roadmap_stealth.loaders.svg import FLATTEN_TOLERANCE, fill_region

NS = 'xmlns="http://www.w3.org/2000/svg"'


def svg(body: str, root_attrs: str = 'viewBox="0 0 100 50"') -> bytes:
    return f"<svg {NS} {root_attrs}>{body}</svg>".encode()


BOUNDARY = '<rect id="outline" width="100" height="50"/>'


def test_office_svg_and_geojson_have_the_same_free_space():
    a = load_plan(bundled_map("office.geojson"))
    b = load_plan(bundled_map("office.svg"))
    assert a.free.symmetric_difference(b.free).area < 1e-9 * a.area
    assert len(a.free.interiors) == len(b.free.interiors) == 5


def test_y_axis_is_flipped_about_the_viewbox():
    # an obstacle at the top of the drawing (small SVG y) lands at the top of the plan (large y)
    plan = plan_from_svg(svg(BOUNDARY + '<rect class="wall" x="10" y="0" width="10" height="5"/>'))
    assert not plan.contains(15, 47) and plan.contains(15, 3)
    shifted = plan_from_svg(svg(
        '<rect id="outline" x="-20" y="30" width="100" height="50"/>',
        'viewBox="-20 30 100 50"'))
    assert shifted.bounds == (0.0, 0.0, 100.0, 50.0)


def test_without_viewbox_height_or_minus_y_is_used():
    with_height = plan_from_svg(svg('<rect class="boundary" y="10" width="5" height="5"/>',
                                    'width="5" height="40"'))
    assert with_height.bounds == (0.0, 25.0, 5.0, 30.0)
    bare = plan_from_svg(svg('<rect class="boundary" y="10" width="5" height="5"/>', ""))
    assert bare.bounds == (0.0, -15.0, 5.0, -10.0)


def test_scale_precedence():
    body = BOUNDARY
    assert plan_from_svg(svg(body)).area == 5000
    assert math.isclose(plan_from_svg(svg(body), scale=0.5).area, 1250)
    rooted = 'viewBox="0 0 100 50" data-scale="0.1"'
    assert math.isclose(plan_from_svg(svg(body, rooted)).area, 50)
    assert math.isclose(plan_from_svg(svg(body, rooted), scale=2).area, 20000)
    per_metre = 'viewBox="0 0 100 50" data-units-per-metre="10"'
    assert math.isclose(plan_from_svg(svg(body, per_metre)).area, 50)
    with pytest.raises(FloorPlanError, match="data-scale"):
        plan_from_svg(svg(body, 'viewBox="0 0 100 50" data-scale="-1"'))


def test_roles_inherit_from_groups_and_unmarked_shapes():
    body = BOUNDARY + (
        '<g class="walls"><rect x="0" y="0" width="10" height="10"/></g>'  # inherited: obstacle
        '<g data-role="boundary"><rect x="100" y="0" width="10" height="10"/></g>'  # extra free
        '<rect x="50" y="20" width="10" height="10"/>'  # unmarked, filled: obstacle
        '<rect x="70" y="20" width="10" height="10" fill="none" stroke="red"/>'  # ignored
        '<circle cx="30" cy="30" r="3" style="fill:none"/>'  # ignored
        '<line x1="0" y1="0" x2="100" y2="50" stroke="black"/>'  # no area: ignored
    )
    plan = plan_from_svg(svg(body))
    assert math.isclose(plan.area, 5000 - 100 + 100 - 100)
    assert not plan.contains(5, 45) and plan.contains(105, 45)
    assert not plan.contains(55, 25) and plan.contains(75, 25) and plan.contains(30, 20)


def test_use_clones_take_the_marking_of_the_use_element():
    body = ('<defs><rect id="tile" width="10" height="10"/></defs>'
            '<use href="#tile" x="0" y="0" class="boundary"/>'
            '<use href="#tile" x="10" y="0" data-role="boundary"/>'
            '<g class="walls"><use href="#tile" x="5" y="0" transform="scale(0.5)"/></g>'
            '<g class="obstacles"><rect x="40" width="10" height="10" data-role="floor"/></g>')
    plan = plan_from_svg(svg(body, 'viewBox="0 0 50 10"'))
    # boundary: [0, 20] x [0, 10] plus the re-marked floor [40, 50]; wall clone [2.5, 7.5] x
    # [5, 10] after scale(0.5) of the tile at (5, 0), y flipped about 10
    expected = box(0, 0, 20, 10).union(box(40, 0, 50, 10)).difference(box(2.5, 5, 7.5, 10))
    assert plan.free.symmetric_difference(expected).area < 1e-9


def test_transforms_are_honoured():
    body = BOUNDARY + (
        '<g transform="translate(40,10) rotate(45)"><rect class="obstacle" x="-5" y="-5" '
        'width="10" height="10"/></g>'
    )
    plan = plan_from_svg(svg(body))
    hole = box(-5, -5, 5, 5)
    expected = shapely.affinity.translate(shapely.affinity.rotate(hole, -45, origin=(0, 0)),
                                          40, 40)
    assert box(0, 0, 100, 50).difference(expected).symmetric_difference(plan.free).area < 1e-9


def test_circle_is_flattened_within_tolerance():
    plan = plan_from_svg(svg('<circle class="boundary" cx="0" cy="0" r="20"/>', ""))
    exact_boundary = Point(0, 0).buffer(20, quad_segs=4096).exterior
    ring = plan.free.exterior
    coords = shapely.get_coordinates(ring)
    assert np.allclose(np.hypot(*coords.T), 20)  # vertices on the circle
    assert ring.hausdorff_distance(exact_boundary) <= FLATTEN_TOLERANCE
    assert len(coords) < 400  # not absurdly fine


@pytest.mark.parametrize("d", [
    "M0,0 C 30,60 70,-60 100,0 L 100,50 L 0,50 Z",
    "M0,0 Q 50,60 100,0 L 100,50 L 0,50 Z",
    "M0,25 A 50,25 0 0 1 100,25 L 100,50 L 0,50 Z",
])
def test_curves_are_flattened_within_tolerance(d):
    import svgelements as se

    plan = plan_from_svg(svg(f'<path class="boundary" d="{d}"/>', ""))
    dense = se.Path(d)
    pts = np.asarray(dense.npoint(np.linspace(0, 1, 20001))) * [1, -1]  # y flipped: y' = -y
    assert shapely.LineString(pts).hausdorff_distance(plan.free.exterior) <= \
        FLATTEN_TOLERANCE + 1e-9


def test_fill_rules_on_nested_squares():
    outer = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    inner = np.array([[3, 3], [7, 3], [7, 7], [3, 7]], float)
    assert fill_region([outer, inner], "nonzero").area == 100  # same orientation: filled
    assert fill_region([outer, inner], "evenodd").area == 84
    assert fill_region([outer, inner[::-1]], "nonzero").area == 84  # opposite: a hole


def _angle_winding(point, ring):
    """Independent winding number: the summed turning angle seen from ``point`` over 2 pi."""
    x, y = point
    total = 0.0
    n = len(ring)
    for i in range(n):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % n]
        total += math.atan2((x1 - x) * (y2 - y) - (y1 - y) * (x2 - x),
                            (x1 - x) * (x2 - x) + (y1 - y) * (y2 - y))
    return round(total / (2 * math.pi))


def _crossings(point, ring):
    """Independent even-odd test: count edges crossed by a ray to +x (pure Python)."""
    x, y = point
    inside = False
    n = len(ring)
    for i in range(n):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=3,
                         max_size=7), min_size=1, max_size=3),
       st.integers(0, 2**32 - 1))
def test_fill_region_matches_independent_point_tests(raw_rings, seed):
    rings = [np.array(r, float) for r in raw_rings]
    probes = np.random.default_rng(seed).uniform(-0.5, 12.5, size=(60, 2))
    for rule in ("nonzero", "evenodd"):
        region = fill_region(rings, rule)
        for px, py in probes:
            if region is not None and region.boundary.distance(Point(px, py)) < 1e-6:
                continue  # on an edge: either answer is right
            if any(shapely.LineString(np.vstack([r, r[:1]])).distance(Point(px, py)) < 1e-6
                   for r in rings):
                continue
            inside = region is not None and region.covers(Point(px, py))
            winding = sum(_angle_winding((px, py), r) for r in rings)
            if rule == "nonzero":
                assert inside == (winding != 0), (rule, px, py)
            else:
                assert inside == (winding % 2 == 1), (rule, px, py)
                assert inside == (sum(_crossings((px, py), r) for r in rings) % 2 == 1)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 18), st.integers(0, 8), st.integers(1, 6),
                          st.integers(1, 6)), max_size=6),
       st.sampled_from([0.1, 0.25, 1.0, 3.0]), st.integers(-30, 30), st.integers(-30, 30))
def test_svg_and_geojson_agree_on_random_rectangle_plans(rects, scale, tx, ty):
    width, height = 20, 10
    # SVG: obstacles drawn in a translated group, coordinates shifted back by the translation
    shapes = "".join(
        f'<rect x="{x - tx}" y="{height - y - h - ty}" width="{w}" height="{h}"/>'
        for x, y, w, h in rects
    )
    body = (f'<rect class="boundary" width="{width}" height="{height}"/>'
            f'<g class="obstacles" transform="translate({tx},{ty})">{shapes}</g>')
    root = f'viewBox="0 0 {width} {height}" data-scale="{scale}"'
    walls = [box(x, y, x + w, y + h) for x, y, w, h in rects]
    free = box(0, 0, width, height).difference(shapely.union_all(walls)) if walls else \
        box(0, 0, width, height)
    if free.area == 0:
        with pytest.raises(FloorPlanError):
            plan_from_svg(svg(body, root))
        return
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {},
         "geometry": shapely.geometry.mapping(shapely.affinity.scale(
             box(0, 0, width, height), scale, scale, origin=(0, 0)))}] + [
        {"type": "Feature", "properties": {"role": "obstacle"},
         "geometry": shapely.geometry.mapping(shapely.affinity.scale(w, scale, scale,
                                                                     origin=(0, 0)))}
        for w in walls]}
    from roadmap_stealth.loaders import plan_from_geojson

    a = plan_from_svg(svg(body, root))
    b = plan_from_geojson(json.loads(json.dumps(doc)))
    assert a.free.symmetric_difference(b.free).area < 1e-9 * b.area
    assert math.isclose(a.area, free.area * scale * scale, rel_tol=1e-9)


@pytest.mark.parametrize("data, fragment", [
    (b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY x "y">]><svg/>', "unsafe"),
    (b'<?xml version="1.0"?><!DOCTYPE svg SYSTEM "http://example.invalid/a.dtd"><svg/>',
     "unsafe"),
    (b'<!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]><svg>&b;</svg>', "unsafe"),
    (b"<svg><rect></svg>", "well-formed"),
    (b"<html/>", "not an SVG"),
    (svg('<rect class="wall" width="1" height="1"/>'), "no boundary"),
    (svg('<polygon class="boundary" points="0,0 10,0 20,0"/>'), "no area"),
    (svg(BOUNDARY + '<rect class="wall" width="100" height="50"/>'), "cover all"),
    (svg(BOUNDARY, 'viewBox="0 0 -1 5"'), "viewBox"),
])
def test_svg_errors(tmp_path, data, fragment):
    path = tmp_path / "bad.svg"
    path.write_bytes(data)
    with pytest.raises(FloorPlanError, match=fragment) as info:
        load_plan(path)
    assert "bad.svg" in str(info.value)


def test_external_entity_is_never_resolved(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP SECRET")
    data = (f'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY s SYSTEM "file://{secret}">]>'
            f'<svg {NS}><text>&s;</text></svg>').encode()
    with pytest.raises(FloorPlanError, match="unsafe") as info:
        plan_from_svg(data)
    assert "TOP SECRET" not in str(info.value)


def test_stroked_walls_are_as_thick_as_their_stroke():
    line = ('<line class="wall" x1="0" y1="25" x2="100" y2="25" stroke="black" '
            'stroke-width="2"/>')
    split = plan_from_svg(svg(BOUNDARY + line))
    expected = box(0, 0, 100, 50).difference(box(0, 24, 100, 26))
    assert split.free.symmetric_difference(expected).area < 1e-9
    assert len(split.polygons) == 2
    capped = plan_from_svg(svg(BOUNDARY + '<g transform="scale(2)"><line class="wall" x1="5" '
                               'y1="10" x2="45" y2="10" stroke="red" stroke-width="1" '
                               'stroke-linecap="square"/></g>'))
    # scale(2): width 2, from x = 10 - 1 to 90 + 1 at y = 50 - 20
    assert capped.free.symmetric_difference(
        box(0, 0, 100, 50).difference(box(9, 29, 91, 31))).area < 1e-9


def test_stroked_polyline_joins_and_unfilled_marked_frames():
    ell = ('<polyline class="wall" points="10,10 60,10 60,40" fill="none" stroke="#000" '
           'stroke-width="2"/>')
    plan = plan_from_svg(svg(BOUNDARY + ell))
    # mitre join: the union of two rectangles, corner square included (y flipped: 50 - y)
    walls = box(10, 39, 61, 41).union(box(59, 10, 61, 41))
    assert plan.free.symmetric_difference(box(0, 0, 100, 50).difference(walls)).area < 1e-9
    frame = ('<rect data-role="obstacle" x="20" y="10" width="40" height="30" fill="none" '
             'stroke="black" stroke-width="2"/>')
    framed = plan_from_svg(svg(BOUNDARY + frame))
    ring = box(19, 9, 61, 41).difference(box(21, 11, 59, 39))
    assert framed.free.symmetric_difference(box(0, 0, 100, 50).difference(ring)).area < 1e-9
    assert framed.contains(40, 25)  # the room inside the frame stays free


def test_round_caps_follow_the_tolerance():
    dot = ('<line class="wall" x1="50" y1="25" x2="50" y2="25.000001" stroke="black" '
           'stroke-width="20" stroke-linecap="round"/>')
    plan = plan_from_svg(svg(BOUNDARY + dot))
    hole = shapely.geometry.Polygon(plan.free.interiors[0])
    assert hole.hausdorff_distance(Point(50, 25).buffer(10, quad_segs=2048)) <= \
        FLATTEN_TOLERANCE + 1e-6



def _charged(monkeypatch, data: bytes) -> tuple[int, int]:
    """Vertices a reading charges to the SVG vertex budget, and how many paths it flattens."""
    from roadmap_stealth.loaders import svg as svg_module

    taken: list[int] = []
    flattened: list[int] = []
    take, subpaths = svg_module.VertexBudget.take, svg_module._subpaths

    def counting_take(self, count):
        taken.append(count)
        take(self, count)

    def counting_subpaths(*args, **kwargs):
        flattened.append(1)
        return subpaths(*args, **kwargs)

    monkeypatch.setattr(svg_module.VertexBudget, "take", counting_take)
    monkeypatch.setattr(svg_module, "_subpaths", counting_subpaths)
    plan_from_svg(data)
    monkeypatch.setattr(svg_module.VertexBudget, "take", take)
    monkeypatch.setattr(svg_module, "_subpaths", subpaths)
    return sum(taken), len(flattened)


def test_an_unmarked_shape_is_flattened_once_for_its_fill_and_its_stroke(monkeypatch):
    """One flattening serves a shape's fill and its stroke, so a shape both filled and stroked
    costs the vertex budget what its stroked outline costs, and loads at that limit."""
    from roadmap_stealth.loaders import svg as svg_module

    ring = " ".join(f"{50 + 20 * math.cos(a):.6f},{25 + 15 * math.sin(a):.6f}"
                    for a in np.linspace(0, 2 * math.pi, 300, endpoint=False))
    shape = '<polygon points="{}" fill="{}" stroke="{}" stroke-width="0.5"/>'
    filled = svg(BOUNDARY + shape.format(ring, "#888", "none"))
    stroked = svg(BOUNDARY + shape.format(ring, "none", "#000"))
    both = svg(BOUNDARY + shape.format(ring, "#888", "#000"))
    fill_cost, fill_passes = _charged(monkeypatch, filled)
    stroke_cost, stroke_passes = _charged(monkeypatch, stroked)
    both_cost, both_passes = _charged(monkeypatch, both)
    assert fill_passes == stroke_passes == both_passes == 2  # the outline rectangle and the ring
    assert fill_cost > 300 and stroke_cost > fill_cost
    assert both_cost == stroke_cost
    monkeypatch.setattr(svg_module, "MAX_SVG_VERTICES", both_cost)
    plan = plan_from_svg(both)
    assert not plan.contains(50, 25) and plan.contains(5, 5)
    monkeypatch.setattr(svg_module, "MAX_SVG_VERTICES", both_cost - 1)
    with pytest.raises(FloorPlanError, match="more than"):
        plan_from_svg(both)
